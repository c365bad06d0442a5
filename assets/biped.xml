<!--
  Planar Geyer & Herr (2010) biped: head-arms-trunk (HAT) and two legs of thigh, shank and foot.

  Segment lengths, masses, inertias and COM positions: GH10 / Geyer's NMS_Model_MechInit
  (see docs/model.md). World axes: x forward, y to the left, z up. Every hinge turns about +y, so
  a positive joint angle q turns the distal segment backward (hip extension, knee flexion) and the
  foot toe-down (plantarflexion). Geyer's internal angles are derived from q once, in
  geyer_env/model.py: phi_hip = pi + q_hip, phi_knee = pi - q_knee, phi_ankle = pi/2 + q_ankle.

  Muscles, reflexes and the soft joint limits are not MuJoCo elements: they are computed per step
  by geyer_env and applied as generalized forces (qfrc_applied). Only the heel and ball spheres
  touch the floor, through explicit <pair>s; no other pair of geoms collides (both legs share
  one plane).
-->
<mujoco model="geyer2010_biped">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.0005" integrator="Euler" gravity="0 0 -9.81" cone="elliptic">
    <!-- Pipeline stages this model has nothing for (geyer_env/pipeline.py checks at load time
         that no element they would ignore has been added): island discovery (one island),
         midphase (contacts come from explicit pairs), equality, friction loss, joint limits
         (the soft limits are generalized forces), springs, dampers, actuators. -->
    <flag island="disable" midphase="disable" equality="disable" frictionloss="disable"
          limit="disable" spring="disable" damper="disable" actuation="disable"/>
  </option>
  <size nuserdata="0"/>

  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality shadowsize="0"/>
  </visual>

  <default>
    <joint type="hinge" axis="0 1 0" armature="0" damping="0" limited="false"/>
    <geom contype="0" conaffinity="0" group="1" rgba="0.75 0.6 0.5 1"/>
    <default class="contact">
      <!-- The heel and ball spheres. They collide only through the explicit <pair>s below
           (every geom has contype = conaffinity = 0), so MuJoCo's broad- and midphase find
           nothing to do and a geom's own solref/friction can never be mixed into the contact. -->
      <geom type="sphere" size="0.005" group="2" rgba="0.2 0.2 0.2 1"/>
    </default>
    <default class="foot_floor">
      <!-- The contact in effect, written once. condim 3: normal force plus friction in the
           plane; friction 0.9 = Geyer's mu_stick. solref (time constant 0.03 s, damping ratio
           1) calibrated to GH10's static deflection; see docs/model.md (Contact) and
           tests/test_physics.py. Until 2026-12 the spheres declared solref 0.04, which MuJoCo
           mixed with the floor's default 0.02 into the 0.03 that was simulated all along. -->
      <pair condim="3" friction="0.9 0.9 0.005 0.0001 0.0001" solref="0.03 1"
            solimp="0.9 0.95 0.001 0.5 2"/>
    </default>
    <default class="sensor_site">
      <site type="sphere" size="0.012" group="4" rgba="1 0 0 0.3"/>
    </default>
  </default>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.95 0.97 1.0"
             width="256" height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.82 0.82" rgb2="0.62 0.62 0.62"
             width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>
  </asset>

  <worldbody>
    <light pos="0 -3 4" dir="0 1 -1" directional="true" castshadow="false"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" group="0"/>

    <!-- HAT: frame origin at the hip joint centre; COM 0.35 m above it. -->
    <body name="hat" pos="0 0 0">
      <joint name="root_x" type="slide" axis="1 0 0"/>
      <joint name="root_z" type="slide" axis="0 0 1"/>
      <joint name="root_pitch" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 0.35" mass="53.5" diaginertia="3.0 3.0 3.0"/>
      <geom name="hat" type="capsule" fromto="0 0 0.05 0 0 0.75" size="0.12" rgba="0.45 0.55 0.7 1"/>
      <camera name="side" mode="trackcom" pos="0 -3.2 0.1" xyaxes="1 0 0 0 0 1" fovy="45"/>

      <body name="thigh_r" pos="0 -0.1 0">
        <joint name="hip_r"/>
        <inertial pos="0 0 -0.2" mass="8.5" diaginertia="0.15 0.15 0.15"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.06" rgba="0.8 0.35 0.3 1"/>
        <body name="shank_r" pos="0 0 -0.5">
          <joint name="knee_r"/>
          <inertial pos="0 0 -0.2" mass="3.5" diaginertia="0.05 0.05 0.05"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.045" rgba="0.8 0.35 0.3 1"/>
          <body name="foot_r" pos="0 0 -0.5">
            <joint name="ankle_r"/>
            <inertial pos="0.02 0 0" mass="1.25" diaginertia="0.005 0.005 0.005"/>
            <geom type="capsule" fromto="-0.04 0 0 0.16 0 0" size="0.02" rgba="0.8 0.35 0.3 1"/>
            <geom name="heel_r" class="contact" pos="-0.04 0 0"/>
            <geom name="ball_r" class="contact" pos="0.16 0 0"/>
            <site name="heel_r" class="sensor_site" pos="-0.04 0 0"/>
            <site name="ball_r" class="sensor_site" pos="0.16 0 0"/>
          </body>
        </body>
      </body>

      <body name="thigh_l" pos="0 0.1 0">
        <joint name="hip_l"/>
        <inertial pos="0 0 -0.2" mass="8.5" diaginertia="0.15 0.15 0.15"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.06" rgba="0.3 0.5 0.8 1"/>
        <body name="shank_l" pos="0 0 -0.5">
          <joint name="knee_l"/>
          <inertial pos="0 0 -0.2" mass="3.5" diaginertia="0.05 0.05 0.05"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.045" rgba="0.3 0.5 0.8 1"/>
          <body name="foot_l" pos="0 0 -0.5">
            <joint name="ankle_l"/>
            <inertial pos="0.02 0 0" mass="1.25" diaginertia="0.005 0.005 0.005"/>
            <geom type="capsule" fromto="-0.04 0 0 0.16 0 0" size="0.02" rgba="0.3 0.5 0.8 1"/>
            <geom name="heel_l" class="contact" pos="-0.04 0 0"/>
            <geom name="ball_l" class="contact" pos="0.16 0 0"/>
            <site name="heel_l" class="sensor_site" pos="-0.04 0 0"/>
            <site name="ball_l" class="sensor_site" pos="0.16 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <pair class="foot_floor" geom1="floor" geom2="heel_r"/>
    <pair class="foot_floor" geom1="floor" geom2="ball_r"/>
    <pair class="foot_floor" geom1="floor" geom2="heel_l"/>
    <pair class="foot_floor" geom1="floor" geom2="ball_l"/>
  </contact>

  <sensor>
    <!-- Net contact force of the floor on each heel/ball sphere, world frame (N): x forward, z up. -->
    <contact name="grf_heel_r" geom1="floor" geom2="heel_r" data="force" reduce="netforce"/>
    <contact name="grf_ball_r" geom1="floor" geom2="ball_r" data="force" reduce="netforce"/>
    <contact name="grf_heel_l" geom1="floor" geom2="heel_l" data="force" reduce="netforce"/>
    <contact name="grf_ball_l" geom1="floor" geom2="ball_l" data="force" reduce="netforce"/>
  </sensor>
</mujoco>
