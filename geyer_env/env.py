"""Gymnasium environment of the GH10 walker: 14 (or 18) muscle stimulations in, reflex sensors
out.

``gym.make("geyer_env/Walker-v0")`` (registered on ``import geyer_env``).

Action (``action_mode``)
    ``"muscles"`` (default): 14 muscle stimulations S in [0.01, 1], order SOL, TA, GAS, VAS,
    HAM, GLU, HFL of the right leg, then of the left leg. A parameter set with the rf_bfsh
    muscle set (``[options] muscle_set = "rf_bfsh"``) has 18: the fourteen, then RF_r,
    BFSH_r, RF_l, BFSH_l.
    ``"residual"``: 14 (18) values in [-1, 1] added to the reflex controller's stimulation (which
    runs inside the env), the sum clipped to [0.01, 1]; a zero action is the reflex walk, bit
    for bit.
    ``"exo"``: the torque command [N m, Geyer sign] of the device that a condition declares
    (``conditions=["exo-ankle"]``), one per leg it is worn on (right first), bounded by the
    declared peak: [0, peak] (a device assists in its declared direction only); the muscles
    run on their reflexes.
    ``frame_skip`` N: one env step is N physics steps with the action held (default 1, one
    0.5 ms step; the reflex delays of 5/10/20 ms are resolved at the physics rate either way).
    The reward is summed over the N steps.
Observation
    62 floats, see :mod:`geyer_env.observation` (normalised muscle force, CE length and
    velocity; Geyer joint angles and rates; trunk pitch and rate; per-foot load and GRF in BW;
    ankle positions relative to the hip); 74 with the rf_bfsh set (RF's and BFSH's force,
    length and velocity after the 62).
Reward
    :func:`geyer_env.fitness.step_reward`; the episode return is the gait fitness (100 is the
    unreachable best). ``objective`` names its weights (``"thesis"``, the default,
    ``"gait"``, the predictive gait objective, ``"gait-self-selected"``, the same with no
    target speed, or ``"gait-self-selected-per-distance"``, that with the activation charged
    per distance; geyer_env.fitness); a weight given explicitly overrides the objective's. In
    the self-selected speed mode ``target_speed`` is not used (the speed term penalises a walk
    below ``v_min`` only) and the effort is a cost per distance paid once, in the reward of the
    episode's last step (terminated or truncated; with activation per distance that step's
    ``penalty_gait`` carries the activation too): the env's summed rewards then equal
    :class:`~geyer_env.simulation.Simulation`'s return. ``info`` carries the step's terms by
    name (``reward_alive``, ``penalty_speed``, ``penalty_effort``, ``penalty_gait``), the
    episode's sums of every term so far (``fitness_terms``) and the gait state.
Termination
    A fall: hip below 0.6 m, trunk pitch beyond 1 rad, a contact point deeper than 0.1 m, or a
    non-finite state; ``info["fall_reason"]`` names it. Truncation after
    ``max_episode_seconds``.
Policy
    :meth:`WalkerEnv.reflex_policy` returns the GH10 reflex controller as a policy on this
    observation; driving the env with it reproduces :class:`geyer_env.simulation.Simulation`
    step for step, bit for bit.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from geyer_env import conditions as cn
from geyer_env import kernel as kn
from geyer_env import observation as ob
from geyer_env.controllers import params as pr
from geyer_env.controllers.reflex import ReflexPolicy
from geyer_env.cutoffs import OFF, Cutoffs
from geyer_env.errors import ConfigError
from geyer_env.fitness import Task, distance_activation, end_episode, terms_record
from geyer_env.model import diverged, load_biped
from geyer_env.pipeline import no_stage_timers
from geyer_env.simulation import Simulation

#: The action modes and what their action is.
ACTION_MODES = {
    "muscles": "14 (rf_bfsh set: 18) stimulations in [0.01, 1]",
    "residual": "14 (rf_bfsh set: 18) additions in [-1, 1] to the reflex stimulation",
    "exo": "the device's torque command per leg it is worn on, within [0, peak] N m",
}


class WalkerEnv(gym.Env):
    """The Geyer & Herr (2010) planar neuromuscular biped as a Gymnasium environment."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2000}

    def __init__(self, params: pr.ReflexParams | str = "default", target_speed: float = 1.3,
                 max_episode_seconds: float = 10.0, timestep: float | None = None,
                 w_speed: float | None = None, w_effort: float | None = None,
                 render_mode: str | None = None,
                 width: int = 640, height: int = 480, contact: str = "mujoco",
                 cutoffs: Cutoffs = OFF, conditions: object = None, seed: int = 0,
                 w_limit: float | None = None, w_grf: float | None = None,
                 grf_max: float | None = None, effort: str | None = None,
                 w_head: float | None = None, head_height: float | None = None,
                 frame_skip: int = 1, action_mode: str = "muscles", objective: str = "thesis",
                 w_ankle_limit: float | None = None,
                 w_activation: float | None = None, speed_mode: str | None = None,
                 v_min: float | None = None) -> None:
        if not (0.0 < target_speed <= 5.0):
            raise ConfigError(f"target_speed = {target_speed} m/s is outside (0, 5]")
        if not (0.0 < max_episode_seconds <= 3600.0):
            raise ConfigError(f"max_episode_seconds = {max_episode_seconds} is outside (0, 3600]")
        if isinstance(frame_skip, bool) or not isinstance(frame_skip, (int, np.integer)) \
                or not 1 <= frame_skip <= 10000:
            raise ConfigError(f"frame_skip = {frame_skip!r} must be an integer in [1, 10000]")
        if action_mode not in ACTION_MODES:
            raise ConfigError(f"action_mode = {action_mode!r} is not one of: "
                              + ", ".join(ACTION_MODES))
        if render_mode not in (None, "rgb_array"):
            raise ConfigError(f"render_mode = {render_mode!r}: only 'rgb_array' is supported")
        if not (16 <= width <= 1280 and 16 <= height <= 720):
            raise ConfigError(f"render size {width}x{height} is outside 16..1280 x 16..720 "
                              "(the model's offscreen buffer)")
        self.task = Task(target_speed=target_speed, duration=max_episode_seconds,
                         w_speed=w_speed, w_effort=w_effort, effort=effort, w_limit=w_limit,
                         w_grf=w_grf, grf_max=grf_max, w_head=w_head,
                         head_height=head_height, objective=objective,
                         w_ankle_limit=w_ankle_limit, w_activation=w_activation,
                         speed_mode=speed_mode, v_min=v_min)
        self.sim = Simulation(params, timestep=timestep, task=self.task, contact=contact,
                              cutoffs=cutoffs, conditions=conditions, seed=seed)
        self.render_mode = render_mode
        self.width, self.height = width, height
        self._renderer: mujoco.Renderer | None = None
        self.max_steps = int(round(max_episode_seconds / self.sim.dt))
        if self.max_steps < 1:
            raise ConfigError(f"max_episode_seconds = {max_episode_seconds} is shorter than one "
                              f"time step ({self.sim.dt} s)")
        self._steps = 0
        self._needs_reset = True
        self.frame_skip = int(frame_skip)
        self.action_mode = action_mode
        self.metadata = dict(self.metadata,
                             render_fps=1.0 / (self.sim.dt * self.frame_skip))
        self._exo_legs: tuple[int, ...] = ()
        n_mus = self.sim.n_muscles
        if action_mode == "muscles":
            self.action_space = gym.spaces.Box(0.01, 1.0, shape=(n_mus,), dtype=np.float64)
        elif action_mode == "residual":
            self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(n_mus,), dtype=np.float64)
        else:
            exo = self.sim.conditions.exo
            if exo is None:
                raise ConfigError("action_mode = 'exo' needs a device: give a condition with an "
                                  "[exo] table, e.g. conditions=['exo-ankle']")
            from geyer_env.conditions import SIDES

            self._exo_legs = tuple(SIDES[exo["side"]])
            peak = float(exo["peak_torque_Nm"])
            lo, hi = min(0.0, peak), max(0.0, peak)
            n = len(self._exo_legs)
            self.action_space = gym.spaces.Box(np.full(n, lo), np.full(n, hi), dtype=np.float64)
        self._no_residual = np.zeros(n_mus)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(ob.size(n_mus),),
                                                dtype=np.float64)
        self._task_vec = self.sim.task_vector()
        self._no_buf = np.zeros((2, 1, 1))
        self._no_gait = np.zeros(32)
        self._no_steps = np.zeros(15, dtype=np.int64)
        self._lm = np.zeros(n_mus // 2)
        self._cwork = np.zeros((4, 4))

    @property
    def dt(self) -> float:
        return self.sim.dt

    def reflex_policy(self) -> ReflexPolicy:
        """The reflex controller of this env's parameter set, as a fresh policy."""
        b = self.sim.biped
        return ReflexPolicy(self.sim.params, self.sim.dt, b.body_weight, b.hat_weight,
                            grf_lag=self.sim.grf_lag,
                            delay_factor=self.sim.conditions.delay_factor)

    def _sense(self) -> None:
        s, d, b = self.sim, self.sim.data, self.sim.biped
        mujoco.mj_step1(s.model, d)  # inside no_stage_timers (reset, step)
        kn.sense(d.qpos, d.qvel, d.qacc, d.sensordata, d.xpos, d.site_xpos, d.xipos, d.cvel,
                 d.subtree_com, s.model.body_mass, b.index, s.mus, s.geometry, s.l_mtu_ref,
                 s.mstate, b.body_weight, s.term, s.obs, s.aux, s.moment, self._lm, s.cp,
                 s.cstate, self._cwork)
        if s.aux[kn.A_DONE] == 0.0:  # early cut-offs, in the same place as the fast path
            cut = kn.check_cutoffs(s.obs, d.qpos, s.aux, self._steps * s.dt, s.kp, s.kstate,
                                   b.index)
            if cut:
                s.aux[kn.A_DONE] = kn.FIRST_CUTOFF - 1 + cut

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Back to the GH10 initial state (deterministic). ``seed`` seeds ``np_random`` and,
        from then on, the conditions' random numbers (as ``Simulation(seed=...)``); without it
        they keep the constructor's ``seed``."""
        super().reset(seed=seed)
        if seed is not None:
            s = self.sim
            s.seed = seed
            s.kcond = s.conditions.kernel(s.dt, seed, s.n_muscles)
        with no_stage_timers():
            self.sim.reset()
            if self.action_mode == "exo":
                self.sim.cst[cn.CS_EXO_CMD_ON] = 1.0
            self._steps = 0
            self._sense()
        self._needs_reset = False
        return self.sim.obs.copy(), self._info(reward_terms=(0.0, 0.0, 0.0, 0.0))

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._needs_reset:
            raise ConfigError("call reset() before step()")
        a = np.asarray(action, dtype=np.float64)
        shape = self.action_space.shape
        if a.shape != shape:
            raise ConfigError(f"action must have shape {shape} ({ACTION_MODES[self.action_mode]}"
                              f"), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ConfigError(f"action contains NaN or infinite values; allowed: "
                              f"[{self.action_space.low.min():g}, "
                              f"{self.action_space.high.max():g}]")
        s = self.sim
        if self.action_mode == "exo":
            tau = np.clip(a, self.action_space.low, self.action_space.high)
            for k, leg in enumerate(self._exo_legs):
                s.cst[cn.CS_EXO_CMD + leg] = tau[k]
            stim, reflex, residual = self._no_residual, True, False
        elif self.action_mode == "residual":
            stim, reflex, residual = np.ascontiguousarray(a), True, True
        else:
            stim, reflex, residual = np.ascontiguousarray(a), False, False
        if reflex:
            dsteps, buf, gait = s.dsteps, s.buf, s.gait
        else:
            dsteps, buf, gait = self._no_steps, self._no_buf, self._no_gait
        with no_stage_timers():  # geyer_env.pipeline: no clock reads per stage
            return self._advance(stim, reflex, residual, dsteps, buf, gait)

    def _advance(self, stim: np.ndarray, reflex: bool, residual: bool, dsteps: np.ndarray,
                 buf: np.ndarray, gait: np.ndarray
                 ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """``frame_skip`` physics steps with this stimulation input (see :meth:`step`)."""
        s, d, b = self.sim, self.sim.data, self.sim.biped
        reward = 0.0
        terms = [0.0, 0.0, 0.0, 0.0]
        terminated = truncated = False
        aux = s.aux
        for _ in range(self.frame_skip):
            t = self._steps * s.dt
            kn.act(s.obs, s.aux, s.moment, s.mus, s.mstate, stim, reflex, t, s.dt,
                   s.rp, s.ro, b.body_weight / b.hat_weight, b.body_weight, dsteps, buf, gait,
                   b.joint_inertia, s.limits, bool(s.params.options["joint_limit_damping_cap"]),
                   d.qfrc_applied, b.index, self._task_vec, s.met, s.kcond.cmus, s.kcond.cdev,
                   s.cst, s.hbuf, d.xfrc_applied, True, residual, s.terms, s.scratch[3])
            kn.apply_contact(s.cp, s.cstate, self._cwork, d.site_xpos, d.xipos,
                             d.xfrc_applied, b.index)
            reward += float(aux[kn.A_REWARD])
            terms[0] += aux[kn.A_R_ALIVE]
            terms[1] += aux[kn.A_R_SPEED]
            terms[2] += aux[kn.A_R_EFFORT]
            terms[3] += aux[kn.A_R_GAIT]
            mujoco.mj_step2(s.model, d)
            self._steps += 1
            self._sense()
            if diverged(d):  # MuJoCo reset the state after NaN/huge values
                s.aux[kn.A_DONE] = kn.FALL_REASONS.index("non_finite_state")
            terminated = bool(s.aux[kn.A_DONE] != 0.0)
            truncated = (not terminated) and self._steps >= self.max_steps
            if terminated or truncated:
                break
        if (terminated or truncated) and self.task.self_selected:
            # once: the cost per distance (and, per distance, the activation)
            act = distance_activation(self._task_vec, s.terms, s.dt)
            eff = end_episode(self._task_vec, s.terms, s.dt)
            reward = reward - eff
            terms[2] += eff - act
            terms[3] += act
        return s.obs.copy(), reward, terminated, truncated, self._info(tuple(terms))

    def _info(self, reward_terms: tuple[float, ...]) -> dict[str, Any]:
        aux = self.sim.aux
        contact = (bool(aux[kn.A_CONTACT]), bool(aux[kn.A_CONTACT + 1]))
        return {
            "time": self._steps * self.sim.dt,
            "reward_alive": float(reward_terms[0]),
            "penalty_speed": float(reward_terms[1]),
            "penalty_effort": float(reward_terms[2]),
            "penalty_gait": float(reward_terms[3]),
            "stance_r": contact[0],
            "stance_l": contact[1],
            "double_support": contact[0] and contact[1],
            "hip_x": float(aux[kn.A_HIP]),
            "hip_height": float(aux[kn.A_HIP + 1]),
            "forward_speed": float(aux[kn.A_HIP + 2]),
            "com_x": float(aux[kn.A_COM]),
            "stimulation": self.stimulation(),
            "metabolic_rate_W": float(aux[kn.A_MET_UMB]),  # Umberger 2003, incl. basal
            "device_torque_Nm": aux[kn.A_TAU_EXO:kn.A_TAU_EXO + 6].copy(),
            "gait_phase_pct": aux[kn.A_PHASE:kn.A_PHASE + 2].copy(),
            "fall_reason": kn.FALL_REASONS[int(aux[kn.A_DONE])],
            "fitness_terms": terms_record(self.sim.terms),  # episode sums so far (fitness.TERMS)
        }

    def stimulation(self) -> np.ndarray:
        """This step's stimulations, in the action's order (14, or 18 with RF and BFSH)."""
        aux = self.sim.aux
        if self.sim.n_muscles == 14:
            return aux[kn.A_STIM:kn.A_STIM + 14].copy()
        return np.concatenate([aux[kn.A_STIM:kn.A_STIM + 14], aux[kn.A_X_STIM:kn.A_X_STIM + 4]])

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:  # the physics model has no camera or segments to draw
            self._render_model = load_biped(
                visual=True, foot_contact=self.sim.params.options["foot_contact"]).model
            self._render_data = mujoco.MjData(self._render_model)
            self._renderer = mujoco.Renderer(self._render_model, self.height, self.width)
        d, rd = self.sim.data, self._render_data
        rd.qpos[:] = d.qpos
        rd.qvel[:] = d.qvel
        mujoco.mj_forward(self._render_model, rd)
        self._renderer.update_scene(rd, camera="side")
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
