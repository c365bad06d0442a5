"""Fast simulation of the reflex-controlled walker (the compiled path).

    sim = Simulation("default")
    result = sim.run(duration=10.0, record=True)

Each :meth:`Simulation.run` starts from the GH10 initial state with fresh muscle, delay-line and
gait states, so the same inputs always give the same numbers.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from geyer_env import conditions as cn
from geyer_env import cutoffs as co
from geyer_env import kernel as kn
from geyer_env import observation as ob
from geyer_env.contact import GEYER_MAX_DT, contact_vector
from geyer_env.controllers import params as pr
from geyer_env.controllers import reflex
from geyer_env.errors import ConfigError
from geyer_env.fitness import (
    ACC_PREV_TOTAL,
    N_ACC,
    Task,
    end_episode,
    self_selected_record,
    terminal_charge,
    terms_record,
)
from geyer_env.joint_limits import LIMITS
from geyer_env.metabolics import muscle_table
from geyer_env.model import I_QPOS, Biped, diverged, initial_state, load_biped
from geyer_env.muscles import (
    P_LSLACK,
    default_muscle_params,
    geometry_table,
    l_mtu_ref,
    mtu_geometry,
    muscle_index,
)
from geyer_env.pipeline import check_model, no_stage_timers


@dataclass
class Result:
    """Outcome of one run. ``records`` has one row per recorded step (see ``columns``)."""

    steps: int
    dt: float
    fell: bool          # a physical fall or divergence (not an early cut-off)
    fall_reason: str    # what ended the run early: a fall or "cutoff_<rule>"; "" if none
    episode_return: float
    records: np.ndarray
    columns: list[str]
    load_full: np.ndarray = field(repr=False)  # (steps, 2) vertical GRF per foot [BW], every step
    record_every: int = 1
    return_trace: list[float] = field(default_factory=list)  # return at each whole second
    #: (steps, nv + 6 nbody) forces handed to MuJoCo each step, [qfrc_applied, xfrc_applied]
    #: (``run(log_applied=True)``; kernel.replay_steps repeats the walk from them)
    applied: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)), repr=False)
    #: episode sums of the fitness' terms, fitness points (fitness.TERMS: alive, then the
    #: penalties; the return is alive minus the penalties up to rounding)
    terms: dict = field(default_factory=dict)
    #: the self-selected speed mode's effort basis (fitness.self_selected_record: metabolic
    #: energy, hip distance, cost of transport, mean speed); {} in target mode
    self_selected: dict = field(default_factory=dict)

    @property
    def cut_off(self) -> bool:
        return self.fall_reason.startswith("cutoff_")

    @property
    def time_alive(self) -> float:
        return self.steps * self.dt

    def column(self, name: str) -> np.ndarray:
        return self.records[:, self.columns.index(name)]


def record_columns(biped: Biped, n_muscles: int = 14) -> list[str]:
    """Names of the recorded columns, in the order of ``kernel.run_steps``' rows."""
    from geyer_env.recording import aux_names

    m = biped.model
    qnames = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    return (["time"] + [f"obs_{n}" for n in ob.names(n_muscles)] + aux_names(n_muscles)
            + [f"qpos_{n}" for n in qnames] + [f"qvel_{n}" for n in qnames])


class Simulation:
    """The GH10 walker driven by its reflex controller, stepped in compiled code.

    ``conditions``: names, files or :class:`geyer_env.conditions.Condition` objects (or a
    ``ConditionSet``) applied to the model (see geyer_env.conditions); ``seed`` seeds their
    random numbers (spasticity), any integer (taken modulo 2^53).
    """

    def __init__(self, params: pr.ReflexParams | str = "default", timestep: float | None = None,
                 task: Task | None = None, termination: np.ndarray | None = None,
                 contact: str = "mujoco", cutoffs: co.Cutoffs = co.OFF,
                 conditions: object = None, seed: int = 0) -> None:
        self.params = pr.load(params) if isinstance(params, str) else params
        self.conditions = cn.resolve(conditions)
        if timestep is not None and not (1e-5 <= timestep <= 2e-3):
            raise ConfigError(f"timestep = {timestep} s is outside its allowed range "
                              "[1e-05, 0.002]")
        self.contact = contact
        self.cp = contact_vector(contact)
        if contact == "geyer":
            if timestep is None:
                timestep = GEYER_MAX_DT
            elif timestep > GEYER_MAX_DT:
                raise ConfigError(f"timestep = {timestep} s is too large for contact 'geyer': "
                                  f"its explicit law needs <= {GEYER_MAX_DT} s")
        foot = self.params.options["foot_contact"]
        if contact == "geyer" and foot != "point":
            raise ConfigError(f"foot_contact = {foot!r} shapes MuJoCo's contact spheres; "
                              "contact 'geyer' takes the point contact (foot_contact = "
                              "'point')")
        self.biped = load_biped(timestep, foot_contact=foot)
        self.model = self.biped.model
        if contact == "geyer":  # MuJoCo's contact off (collision skipped); the kernel's law on
            self.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        self.cp = contact_vector(contact, self.biped.body_weight)
        self.g = -float(self.model.opt.gravity[2])  # |g| of the flat model [m/s^2]
        gravity = self.conditions.gravity(self.g)
        if gravity is not None:  # a slope: gravity rotated in the model's frame
            self.model.opt.gravity[:] = gravity
        self.data = mujoco.MjData(self.model)
        self.task = task or Task()
        self.cutoffs = cutoffs
        # the hip window: at the target speed, or (self-selected) behind v_min only
        self.kp = (cutoffs.vector(self.task.v_min, lower_only=True) if self.task.self_selected
                   else cutoffs.vector(self.task.target_speed))
        self.term = (kn.DEFAULT_TERMINATION if termination is None else termination).copy()
        muscle_set = self.params.options["muscle_set"]
        self.n_muscles = self.params.n_muscles
        self.conditions.check_muscles(self.n_muscles)
        self.mus = self.conditions.apply_muscles(default_muscle_params(muscle_set))
        self.seed = seed
        self.kcond = self.conditions.kernel(self.biped.dt, seed, self.n_muscles)
        self.geometry = geometry_table(muscle_set)
        self.l_mtu_ref = l_mtu_ref(muscle_set)
        self.limits = LIMITS.copy()
        self.columns = record_columns(self.biped, self.n_muscles)
        self.scratch = kn.new_scratch(self.n_muscles)
        self.reset()

    @property
    def dt(self) -> float:
        return self.biped.dt

    def task_vector(self) -> np.ndarray:
        """The task as the kernel reads it, with this model's body mass."""
        return self.task.vector(body_mass=self.biped.body_mass, g=self.g)

    @property
    def grf_lag(self) -> int:
        """Steps by which ground forces reach the controller late (see controllers.reflex)."""
        return 1 if self.contact == "mujoco" else 0

    def reset(self) -> None:
        """GH10 initial state; A = 0.01, tendons exactly slack, empty delay lines.

        Refuses (ConfigError) a model changed since loading so that a disabled pipeline stage
        would drop an element (say ``model.dof_damping`` set: enable the stage first with
        ``geyer_env.pipeline.enable``)."""
        check_model(self.model, "Simulation.model")
        self.rp = self.params.controller_vector()
        self.ro = self.params.option_vector()
        self.met = muscle_table(self.mus)  # muscle masses follow the current F_max, l_opt
        initial_state(self.biped, self.data,
                      trunk_pitch_deg=self.params.options["initial_trunk_pitch_deg"],
                      clearance=None if self.contact == "mujoco" else 0.0)
        self.mstate = initial_muscle_state(self.biped, self.data, self.mus, self.geometry,
                                           self.l_mtu_ref)
        self.dsteps, self.buf, self.gait = reflex.new_state(self.dt, self.ro, self.grf_lag,
                                                            self.conditions.delay_factor)
        self.cst, self.hbuf = self.kcond.new_state()  # conditions: device, random draws
        self.cstate = np.zeros((4, 2))  # Geyer contact: (sticking, anchor x) per point
        self.kstate = co.new_state()    # early cut-offs
        self.obs = np.zeros(ob.size(self.n_muscles))
        self.aux = np.zeros(kn.n_aux(self.n_muscles))
        self.aux[kn.A_STIM:kn.A_STIM + 14] = 0.01  # pre-stimulation before the first step
        self.aux[kn.A_SPAS:kn.A_SPAS + 14] = 1.0    # no random factor
        self.aux[kn.A_PHASE:kn.A_PHASE + 2] = -1.0  # no gait phase yet
        if self.n_muscles > 14:  # RF and BFSH
            self.aux[kn.A_X_STIM:kn.A_X_STIM + 4] = 0.01
            self.aux[kn.A_X_SPAS:kn.A_X_SPAS + 4] = 1.0
        self.moment = np.zeros((2, self.n_muscles // 2, 3))
        self.terms = np.zeros(N_ACC)  # episode sums of the fitness' terms (+ accumulators)
        self.k = 0

    def run(self, duration: float, record: bool = False, record_every: int = 1,
            progress: Callable[[float], None] | None = None, chunk_s: float = 1.0,
            best_trace: list[float] | None = None, log_applied: bool = False) -> Result:
        """Simulate up to ``duration`` seconds from the initial state (stops at a fall).

        ``record``: keep a row every ``record_every`` steps; ``progress(t)`` is called between
        chunks of ``chunk_s`` simulated seconds. ``best_trace``: the best trial's return at each
        whole second; with cut-offs on, the run stops once its return falls more than
        ``cutoffs.behind_best_margin`` below it (thesis 3.2.2). ``log_applied``: keep the
        forces handed to MuJoCo each step (``Result.applied``).

        In the self-selected speed mode the cost per distance is taken off once at the end
        (fitness.end_episode), the return then ``S_{N-1} + (r_N - effort)`` as the env's summed
        rewards; ``Result.return_trace`` holds the return had the episode ended at each second
        (the charges per distance so far taken off).
        """
        if not np.isfinite(duration) or duration <= 0:
            raise ConfigError(f"duration = {duration} s must be a positive number of seconds")
        if record_every < 1:
            raise ConfigError(f"record_every = {record_every} must be >= 1")
        b, m, d = self.biped, self.model, self.data
        n_total = int(round(duration / self.dt))
        n_rec = (n_total + record_every - 1) // record_every if record else 0
        row_bytes = 8 * ((len(self.columns) / record_every + 2) if record else 0.0)
        if log_applied:
            row_bytes += 8 * (m.nv + 6 * m.nbody)
        _check_recording(duration, self.dt, row_bytes, record_every)
        with no_stage_timers():
            self.reset()
        rec = np.zeros((n_rec, len(self.columns)))
        load_full = np.zeros((n_total if record else 0, 2))
        applied = np.zeros((n_total if log_applied else 0, m.nv + 6 * m.nbody))
        if best_trace is not None:
            chunk_s = 1.0  # the behind-best rule compares whole seconds
        chunk = max(record_every, int(round(chunk_s / self.dt)) // record_every * record_every)
        trace: list[float] = []
        per_second = int(round(1.0 / self.dt))
        total = 0.0
        code = 0
        done = 0
        limit_cap = bool(self.params.options["joint_limit_damping_cap"])
        ss = self.task.self_selected
        tv = self.task_vector()
        traced_at = -1  # the step count at the trace's last entry
        with no_stage_timers():  # geyer_env.pipeline: no clock reads per stage
            while done < n_total and code == 0:
                n = min(chunk, n_total - done)
                rec_view = rec[done // record_every:] if record else rec
                grf_view = load_full[done:] if record else load_full
                frc_view = applied[done:] if log_applied else applied
                steps, code, ret = kn.run_steps(
                    kn.MJ_STEP1, kn.MJ_STEP2, m._address, d._address, n, done, self.dt,
                    d.qpos, d.qvel, d.qacc, d.sensordata, d.xpos, d.site_xpos, d.xipos, d.cvel,
                    d.subtree_com, m.body_mass, d.qfrc_applied, b.index,
                    self.mus, self.geometry, self.l_mtu_ref, self.mstate, b.body_weight,
                    b.body_weight / b.hat_weight, self.rp, self.ro, self.dsteps, self.buf,
                    self.gait, b.joint_inertia, self.limits, limit_cap, tv,
                    self.term, self.obs, self.aux, self.moment, rec_view, record_every, grf_view,
                    self.cp, self.cstate, d.xfrc_applied, self.kp, self.kstate, total, self.met,
                    self.kcond.cmus, self.kcond.cdev, self.cst, self.hbuf, frc_view,
                    self.scratch, self.terms)
                done += steps
                total = ret
                if diverged(d):  # MuJoCo reset the state after NaN/huge values: a divergence
                    code = kn.FALL_REASONS.index("non_finite_state")
                if code == 0 and done % per_second == 0:
                    now = total - terminal_charge(tv, self.terms, self.dt) if ss else total
                    trace.append(now)
                    traced_at = done
                    sec = len(trace) - 1
                    if (best_trace is not None and self.cutoffs.enabled and sec < len(best_trace)
                            and now < best_trace[sec] - self.cutoffs.behind_best_margin):
                        code = kn.FALL_REASONS.index("cutoff_behind_best")
                if progress is not None:
                    progress(done * self.dt)
        if ss and done > 0:  # the cost per distance, once, where the episode ends
            eff = end_episode(tv, self.terms, self.dt)
            total = float(self.terms[ACC_PREV_TOTAL] + (self.aux[kn.A_REWARD] - eff))
            if traced_at == done:
                trace[-1] = total
        self.k = done
        if record:
            rec = rec[: (done + record_every - 1) // record_every]
            load_full = load_full[:done]
        applied = applied[:done]
        return Result(steps=done, dt=self.dt, fell=0 < code < kn.FIRST_CUTOFF,
                      fall_reason=kn.FALL_REASONS[code], episode_return=total, records=rec,
                      columns=self.columns, load_full=load_full, record_every=record_every,
                      return_trace=trace, applied=applied,
                      terms=terms_record(self.terms),
                      self_selected=self_selected_record(self.terms, self.task, self.dt,
                                                         self.biped.body_mass, self.g))


def available_memory_bytes() -> float:
    """Memory the system can still give this process [bytes] (Linux MemAvailable), else inf."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    return math.inf


def _check_recording(duration: float, dt: float, bytes_per_step: float,
                     record_every: int) -> None:
    """Refuse a run whose recording cannot fit in memory (one line, naming the allowed range)."""
    if bytes_per_step <= 0.0:
        return
    need = duration / dt * bytes_per_step
    have = 0.8 * available_memory_bytes()
    if need > have:
        longest = have / bytes_per_step * dt
        raise ConfigError(f"duration = {duration:g} s recorded every {record_every} step(s) "
                          f"needs {need / 2**30:.3g} GiB of memory, {have / 2**30:.3g} GiB are "
                          f"free; allowed: duration up to {longest:.0f} s at this recording "
                          "rate (record less often, e.g. --record-hz, or walk without "
                          "recording)")


def initial_muscle_state(biped: Biped, data: mujoco.MjData, mus: np.ndarray,
                         geometry: np.ndarray, l_mtu_ref: np.ndarray) -> np.ndarray:
    """(2, 14 or 18) array: activation 0.01 and l_CE = l_MTU - l_slack (tendon exactly slack)."""
    from geyer_env.model import JOINT_OFFSET, JOINT_SIGN

    per_leg = geometry.shape[0]
    state = np.zeros((2, 2 * per_leg))
    state[0, :] = 0.01
    lm = np.zeros(per_leg)
    moment = np.zeros((per_leg, 3))
    for leg in range(2):
        q = np.array([data.qpos[biped.index[I_QPOS + 3 + 3 * leg + j]] for j in range(3)])
        phi = JOINT_OFFSET + JOINT_SIGN * q
        mtu_geometry(phi, geometry, l_mtu_ref, lm, moment)
        for m in range(per_leg):
            i = muscle_index(leg, m)
            state[1, i] = lm[m] - mus[P_LSLACK, i]
    return state
