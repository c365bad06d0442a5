"""Conditions (geyer_env.conditions): declared pathologies, devices and perturbations.

Each shipped condition changes exactly the quantities it names; composition order does not
matter; spasticity is reproducible from its seed; the exoskeleton follows its profile over the
gait phase; the push and the slope act as declared; bad input is one line; the env reproduces
the fast path with conditions on. Runs are short (<= 4 s simulated).
"""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from geyer_env import conditions as cn
from geyer_env import kernel as kn
from geyer_env.cli import main
from geyer_env.controllers import reflex as rf
from geyer_env.env import WalkerEnv
from geyer_env.errors import ConfigError
from geyer_env.fitness import Task
from geyer_env.model import I_HAT
from geyer_env.muscles import (
    N_MUSCLE_PARAMS,
    P_EPS_REF,
    P_FMAX,
    P_K,
    P_LNC,
    P_LOPT,
    P_LSLACK,
    P_N,
    P_TAU_ACT,
    P_TAU_DEACT,
    P_VMAX,
    P_W,
    P_W_PE,
    default_muscle_params,
    muscle_labels,
)
from geyer_env.simulation import Simulation
from geyer_env.summary import heel_strikes

MUS = default_muscle_params()
LABELS = muscle_labels()
DT = 0.0005


def write(tmp_path, name: str, text: str) -> str:
    p = tmp_path / f"{name}.toml"
    p.write_text(text)
    return str(p)


def changed(mus: np.ndarray) -> set[tuple[int, str]]:
    """(row, muscle label) of every entry that differs from GH10's."""
    rows, cols = np.nonzero(mus != MUS)
    return {(int(r), LABELS[c]) for r, c in zip(rows, cols, strict=True)}


# ---- declared data -> model data -----------------------------------------------------------

def test_shipped_conditions_load_and_are_listed():
    names = cn.shipped()
    for n in ("aged", "weak-plantarflexors", "contracture-plantarflexors",
              "spastic-plantarflexors", "hemiparetic-r", "exo-ankle", "push", "slope-5deg",
              "slow-reflexes"):
        assert n in names
        c = cn.load(n)
        assert c.name == n and c.description and c.fields


def test_aged_scales_exactly_the_thelen_parameters():
    mus = cn.resolve("aged").apply_muscles(MUS)
    for row, f in ((P_FMAX, 0.7), (P_VMAX, 0.8), (P_W_PE, 0.833), (P_N, 1.286),
                   (P_TAU_ACT, 1.2), (P_TAU_DEACT, 1.2)):
        np.testing.assert_array_equal(mus[row], MUS[row] * f)
    for row in (P_LOPT, P_LSLACK, P_EPS_REF, P_W, P_LNC, P_K):  # everything else untouched
        np.testing.assert_array_equal(mus[row], MUS[row])
    assert mus.shape == (N_MUSCLE_PARAMS, 14)
    assert cn.resolve("aged").delay_factor == 1.0
    sim = Simulation("default", conditions=["aged"])
    np.testing.assert_array_equal(sim.mus, mus)
    np.testing.assert_array_equal(sim.dsteps, Simulation("default").dsteps)
    # the PE width is its own row: only the passive element changes, not the active f-L width
    assert np.all(mus[P_W] == 0.56) and np.all(mus[P_W_PE] == 0.56 * 0.833)


def test_weakness_and_contracture_touch_only_their_muscles_and_side(tmp_path):
    mus = cn.resolve("weak-plantarflexors").apply_muscles(MUS)
    assert changed(mus) == {(P_FMAX, f"{m}_{s}") for m in ("SOL", "GAS") for s in "rl"}
    np.testing.assert_array_equal(mus[P_FMAX, [0, 2, 7, 9]], MUS[P_FMAX, [0, 2, 7, 9]] * 0.6)
    left = write(tmp_path, "weak-l", '[[muscles]]\ntarget = ["SOL", "hip_flexors"]\n'
                 'side = "l"\nF_max_factor = 0.5\n')
    assert changed(cn.resolve(left).apply_muscles(MUS)) == {(P_FMAX, "SOL_l"),
                                                            (P_FMAX, "HFL_l")}
    mus = cn.resolve("contracture-plantarflexors").apply_muscles(MUS)
    assert changed(mus) == {(P_LOPT, f"{m}_{s}") for m in ("SOL", "GAS") for s in "rl"}
    # the skeleton path is GH10's: same l_MTU, tendon slack at the start, shorter fibres
    a, b = Simulation("default"), Simulation("default", conditions=["contracture-plantarflexors"])
    np.testing.assert_array_equal(a.l_mtu_ref, b.l_mtu_ref)
    np.testing.assert_array_equal(a.mstate[1], b.mstate[1])  # l_CE = l_MTU - l_slack
    hemi = cn.resolve("hemiparetic-r")
    assert {lab[-1] for _, lab in changed(hemi.apply_muscles(MUS))} == {"r"}
    k = hemi.kernel(DT).cmus
    assert set(np.flatnonzero(k[cn.CM_K] > 1)) == {0, 2}  # SOL_r, GAS_r only


def test_neural_delay_factor_scales_every_reflex_delay(tmp_path):
    slow = write(tmp_path, "slow", "[neural]\ndelay_factor = 1.5\n")
    sim = Simulation("default", conditions=[slow])
    n = sim.dsteps
    assert n[rf.D_F_SOL] == round(0.030 / DT) and n[rf.D_F_VAS] == round(0.015 / DT)
    assert n[rf.D_THETA] == round(0.0075 / DT)
    assert n[rf.D_LOAD] == round(0.0075 / DT) - 1  # still one step shorter for the GRF lag
    np.testing.assert_array_equal(rf.delay_steps(DT, sim.ro, 1, 1.0),
                                  Simulation("default").dsteps)


def test_shipped_slow_reflexes_compose_with_aged_to_24_12_6_ms():
    s = cn.resolve(["aged", "slow-reflexes"])
    assert s.delay_factor == 1.2 and cn.resolve(["slow-reflexes", "aged"]).delay_factor == 1.2
    np.testing.assert_array_equal(s.apply_muscles(MUS), cn.resolve("aged").apply_muscles(MUS))
    n = Simulation("default", conditions=["aged", "slow-reflexes"]).dsteps
    assert n[rf.D_F_SOL] == round(0.024 / DT) and n[rf.D_F_VAS] == round(0.012 / DT)
    assert n[rf.D_THETA] == round(0.006 / DT)


def test_composition_order_does_not_change_the_result(tmp_path):
    extra = write(tmp_path, "extra", '[[muscles]]\ntarget = "all"\nF_max_factor = 0.9\n'
                  'v_max_factor = 1.1\n[neural]\ndelay_factor = 1.1\n'
                  '[[spasticity]]\ntarget = "SOL"\ntone = 0.01\nvelocity_gain = 0.05\n')
    names = ["aged", "weak-plantarflexors", "spastic-plantarflexors", extra, "exo-ankle"]
    ref = None
    for perm in list(itertools.permutations(names))[::17]:  # 8 of the 120 orders
        s = cn.resolve(list(perm))
        k = s.kernel(DT, seed=4)
        got = (s.apply_muscles(MUS), k.cmus, k.cdev, s.delay_factor, s.exo)
        if ref is None:
            ref = got
            continue
        for x, y in zip(ref, got, strict=True):
            if isinstance(x, np.ndarray):
                np.testing.assert_array_equal(x, y)
            else:
                assert x == y
    mus, cmus = ref[0], ref[1]
    sol = LABELS.index("SOL_r")
    assert mus[P_FMAX, sol] == MUS[P_FMAX, sol] * math.prod(sorted([0.7, 0.6, 0.9]))
    assert mus[P_FMAX, LABELS.index("TA_r")] == MUS[P_FMAX, 1] * (0.7 * 0.9)
    assert cmus[cn.CM_TONE, sol] == 0.01 + 0.02 and cmus[cn.CM_KV, sol] == 0.05 + 0.1
    assert ref[3] == 1.1
    # and the simulation: two orders, identical records
    a = Simulation("default", conditions=names, seed=4).run(0.5, record=True)
    b = Simulation("default", conditions=names[::-1], seed=4).run(0.5, record=True)
    np.testing.assert_array_equal(a.records, b.records)


# ---- bad input --------------------------------------------------------------------------------

BAD = {
    "unknown_field": ("[[muscles]]\ntarget = 'SOL'\nFmax_factor = 0.5\n", "Fmax_factor"),
    "unknown_muscle": ("[[muscles]]\ntarget = 'SOLEUS'\nF_max_factor = 0.5\n", "SOLEUS"),
    "unknown_group": ("[[spasticity]]\ntarget = ['plantar']\ntone = 0.1\n", "plantar"),
    "bad_side": ("[[muscles]]\ntarget = 'SOL'\nside = 'right'\nF_max_factor = 0.5\n", "side"),
    "zero_factor": ("[[muscles]]\ntarget = 'all'\nF_max_factor = 0.0\n", "F_max_factor"),
    "negative_factor": ("[[muscles]]\ntarget = 'TA'\nv_max_factor = -1\n", "v_max_factor"),
    "nan_factor": ("[[muscles]]\ntarget = 'TA'\nl_opt_factor = nan\n", "l_opt_factor"),
    "string_factor": ("[neural]\ndelay_factor = 'slow'\n", "delay_factor"),
    "k_below_1": ("[[spasticity]]\ntarget = 'SOL'\nk = 0.5\n", "k"),
    "unknown_table": ("[orthosis]\ntorque = 3\n", "orthosis"),
    "missing_target": ("[[muscles]]\nF_max_factor = 0.5\n", "target"),
    "missing_peak": ("[exo]\njoint = 'ankle'\n", "peak_torque_Nm"),
    "bad_joint": ("[exo]\njoint = 'toe'\npeak_torque_Nm = 10\n", "joint"),
    "exo_timing": ("[exo]\npeak_torque_Nm = 10\npeak_time_pct = 95\nfall_pct = 10\n",
                   "peak_time_pct"),
    "slope": ("[ground]\nslope_deg = 45\n", "slope_deg"),
    "push_duration": ("[[push]]\nforce_N = 10\nstart_s = 1\nduration_s = 0\n", "duration_s"),
    "empty": ("description = 'nothing'\n", "declares nothing"),
    "malformed": ("[[muscles]\n", "malformed TOML"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_condition_files_raise_one_line_errors_naming_the_field(tmp_path, case):
    text, needle = BAD[case]
    with pytest.raises(ConfigError) as e:
        cn.resolve(write(tmp_path, case, text))
    msg = str(e.value)
    assert needle in msg and "\n" not in msg, msg
    if case.endswith("_factor") or case in ("k_below_1", "slope", "push_duration"):
        assert "allowed range" in msg


def test_conflicting_or_repeated_conditions_are_refused(tmp_path):
    a = write(tmp_path, "a", "[[spasticity]]\ntarget = 'SOL'\nk = 1.5\n")
    b = write(tmp_path, "b", "[[spasticity]]\ntarget = 'plantarflexors'\nk = 2.0\n")
    c = write(tmp_path, "c", "[exo]\npeak_torque_Nm = 10\n")
    d = write(tmp_path, "d", "[ground]\nslope_deg = -3\n")
    cases = [([a, b], "spasticity.k of SOL_r"), (["exo-ankle", c], "[exo]"),
             (["slope-5deg", d], "slope_deg"), (["aged", "aged"], "given twice")]
    for items, needle in cases:
        with pytest.raises(ConfigError, match="conflicting|twice") as e:
            cn.resolve(items)
        assert needle in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(ConfigError, match="not found: not a shipped condition"):
        cn.resolve("no-such-condition")
    same = write(tmp_path, "same", "[ground]\nslope_deg = 5.0\n")  # the same value is no conflict
    assert cn.resolve(["slope-5deg", same]).slope_deg == 5.0
    tone = write(tmp_path, "tone", "[[spasticity]]\ntarget = 'SOL'\ntone = 0.6\n")
    tone2 = write(tmp_path, "tone2", "[[spasticity]]\ntarget = 'SOL'\ntone = 0.5\n")
    with pytest.raises(ConfigError, match=r"tone 1\.1 exceeds its allowed range \[0, 1\]"):
        cn.resolve([tone, tone2])


def test_simulate_with_an_unknown_condition_is_one_line_exit_2(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "--condition", "nope", "--duration", "0.1", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "condition 'nope' not found" in err
    assert not (tmp_path / "runs").exists()


# ---- spasticity -------------------------------------------------------------------------------

def _uniform_reference(seed: int, stream: int, counter: int) -> float:
    """SplitMix64-based counter generator written out in plain Python (the documented one)."""
    mask = 2**64 - 1
    golden = 0x9E3779B97F4A7C15

    def mix(z: int) -> int:
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
        return z ^ (z >> 31)

    h = mix((seed + golden) & mask)
    h = mix(h ^ ((stream * golden + golden) & mask))
    h = mix((h + counter * golden) & mask)
    return (h >> 11) / 2.0**53


def test_the_compiled_generator_is_the_documented_counter_based_splitmix():
    for seed, stream, counter in ((0, 0, 0), (1, 3, 17), (2**40 + 5, 13, 123456)):
        assert cn.uniform(float(seed), stream, counter) == _uniform_reference(seed, stream,
                                                                              counter)


def test_seeded_spasticity_is_reproducible_and_its_factor_stays_in_1_to_k():
    def run(seed):
        return Simulation("default", conditions=["spastic-plantarflexors"], seed=seed).run(
            1.0, record=True)

    a, b, c = run(1), run(1), run(2)
    np.testing.assert_array_equal(a.records, b.records)
    assert not np.array_equal(a.records, c.records)
    k = cn.load("spastic-plantarflexors").fields["spasticity"][0]["k"]
    hold = round(0.020 / DT)
    for lab in LABELS:
        r = a.column(f"spastic_factor_{lab}")
        if lab[:3] in ("SOL", "GAS"):
            assert 1.0 <= r.min() and r.max() <= k
            assert r.min() < 1.05 and r.max() > k - 0.05  # it spans the range
            blocks = r[: len(r) // hold * hold].reshape(-1, hold)
            assert np.all(blocks == blocks[:, :1])  # held for hold_ms, then redrawn
            assert len(np.unique(blocks[:, 0])) == len(blocks)
        else:
            assert np.all(r == 1.0)
    # S = clip(S_reflex * r + tone + hyper): with tone the swing SOL is never at the 0.01 floor
    assert a.column("S_SOL_r").min() >= 0.03 - 1e-12


# ---- exoskeleton ------------------------------------------------------------------------------

def expected_exo_torque(res, leg: int, exo: dict) -> tuple[np.ndarray, np.ndarray]:
    """The declared torque profile over the gait phase, rebuilt from the recorded loads."""
    from geyer_env.model import load_biped

    on = res.load_full[:, leg] * load_biped().body_weight > 1.0
    gap = round(0.05 / res.dt)
    hs, off = [], (0 if not on[0] else None)  # a leg starting in the air is off from t = 0
    for k in range(1, len(on)):
        if on[k - 1] and not on[k]:
            off = k
        elif on[k] and not on[k - 1] and off is not None and k - off >= gap:
            hs.append(k)
    n = res.steps
    phase = np.full(n, -1.0)
    for j, h in enumerate(hs):
        end = hs[j + 1] if j + 1 < len(hs) else n
        strides = np.diff(hs[: j + 1]) * res.dt
        T = strides[-cn.N_STRIDE_AVG:].mean() if len(strides) else exo["initial_stride_s"]
        phase[h:end] = 100.0 * (np.arange(h, end) - h) * res.dt / T
    p, rise, fall = exo["peak_time_pct"], exo["rise_pct"], exo["fall_pct"]
    shape = np.zeros(n)
    up = (phase >= p - rise) & (phase < p)
    down = (phase >= p) & (phase < p + fall)
    shape[up] = 0.5 - 0.5 * np.cos(np.pi * (phase[up] - (p - rise)) / rise)
    shape[down] = 0.5 + 0.5 * np.cos(np.pi * (phase[down] - p) / fall)
    return exo["peak_torque_Nm"] * shape, phase


def test_exo_torque_follows_its_profile_over_the_gait_phase_and_is_recorded():
    sim = Simulation("default", conditions=["exo-ankle"])
    res = sim.run(4.0, record=True)
    exo = cn.load("exo-ankle").fields["exo"]
    for leg, side in enumerate("rl"):
        tau, phase = expected_exo_torque(res, leg, exo)
        np.testing.assert_allclose(res.column(f"gait_phase_{side}_pct"), phase, rtol=0,
                                   atol=1e-9)
        np.testing.assert_allclose(res.column(f"tau_exo_ankle_{side}_Nm"), tau, rtol=0,
                                   atol=1e-9)
        assert res.column(f"tau_exo_ankle_{side}_Nm").max() > 0.99 * exo["peak_torque_Nm"]
        assert np.all(res.column(f"tau_exo_knee_{side}_Nm") == 0.0)
        # power = tau * dphi_ankle, and the work is its running integral
        p = res.column(f"power_exo_{side}_W")
        np.testing.assert_allclose(p, tau * res.column(f"obs_dphi_ankle_{side}"), atol=1e-9)
        np.testing.assert_allclose(res.column(f"work_exo_{side}_J"), np.cumsum(p) * DT,
                                   rtol=1e-9, atol=1e-9)
    assert len(heel_strikes(res.load_full, DT, sim.biped.body_weight)[0]) >= 3  # strides
    assert res.column("gait_phase_r_pct")[1000] >= 0  # the first touchdown from the air counts


# ---- perturbations ----------------------------------------------------------------------------

def test_push_force_is_applied_to_the_hat_exactly_in_its_window(tmp_path):
    push = write(tmp_path, "p", "[[push]]\nforce_N = 200.0\nstart_s = 0.5\nduration_s = 0.1\n")
    res = Simulation("default", conditions=[push]).run(1.0, record=True)
    flat = Simulation("default").run(1.0, record=True)
    f = res.column("push_force_N")
    k = np.arange(res.steps)
    inside = (k >= 1000) & (k < 1200)
    assert np.all(f[inside] == 200.0) and np.all(f[~inside] == 0.0)
    np.testing.assert_array_equal(res.records[:1000], flat.records[:1000])  # nothing before
    # momentum balance of the whole body over the push: M dv_COM = (F + sum GRF_x) dt
    m = Simulation("default").biped.body_mass
    vx = res.column("com_vx_m_s")
    grf_x = sum(res.column(f"grf_{p}_x_N") for p in ("heel_r", "ball_r", "heel_l", "ball_l"))
    # GRF sensors report the previous step's contact: shift by one step
    impulse = (f[1000:1200].sum() + grf_x[1001:1201].sum()) * DT
    assert f[1000:1200].sum() * DT == pytest.approx(20.0)
    assert m * (vx[1200] - vx[1000]) == pytest.approx(impulse, rel=0.02, abs=0.2)
    # against the unpushed walk, the push added about F dt of forward momentum
    gain = m * ((vx[1200] - vx[1000]) - (flat.column("com_vx_m_s")[1200]
                                         - flat.column("com_vx_m_s")[1000]))
    assert 10.0 < gain < 30.0
    # and the env writes the same force into MuJoCo's xfrc_applied of the HAT
    env = WalkerEnv(conditions=[push], max_episode_seconds=0.6)
    obs, _ = env.reset()
    policy = env.reflex_policy()
    hat = env.sim.biped.index[I_HAT]
    for i in range(1001):
        obs, *_ = env.step(policy(obs))
        if i in (999, 1000):
            assert env.sim.data.xfrc_applied[hat, 0] == (200.0 if i == 1000 else 0.0)
    env.close()


def test_slope_rotates_gravity_in_the_model_frame():
    g = 9.81
    flat = Simulation("default")
    assert np.array_equal(flat.model.opt.gravity, [0.0, 0.0, -g])
    sim = Simulation("default", conditions=["slope-5deg"])
    a = math.radians(5.0)
    np.testing.assert_allclose(sim.model.opt.gravity, [-g * math.sin(a), 0.0, -g * math.cos(a)],
                               rtol=1e-15, atol=1e-15)
    assert np.linalg.norm(sim.model.opt.gravity) == pytest.approx(g, rel=1e-15)
    # body weight and the fitness' power normalisation keep |g|
    assert sim.biped.body_weight == flat.biped.body_weight
    np.testing.assert_array_equal(sim.task_vector(), flat.task_vector())
    # uphill: the walker is slowed (gravity pulls back along the ground)
    up = sim.run(1.0, record=True).column("com_vx_m_s")
    down = Simulation("default").run(1.0, record=True).column("com_vx_m_s")
    assert up[-1] < down[-1]


# ---- the env reproduces the fast path with conditions on ---------------------------------------

def test_env_with_reflex_policy_reproduces_the_fast_path_with_conditions(tmp_path):
    extra = write(tmp_path, "mix", "[neural]\ndelay_factor = 1.2\n"
                  "[[push]]\nforce_N = -80.0\nstart_s = 0.3\nduration_s = 0.05\n"
                  "[[spasticity]]\ntarget = 'VAS'\nside = 'l'\nk = 1.2\nforce_gain = 0.1\n"
                  "length_gain = 0.5\nlength_threshold = 0.9\ndelay_ms = 10\n")
    conds = ["spastic-plantarflexors", "exo-ankle", "aged", extra]
    dur = 1.0
    sim = Simulation("default", task=Task(duration=dur), conditions=conds, seed=9)
    res = sim.run(dur, record=True)
    env = WalkerEnv(max_episode_seconds=dur, conditions=conds, seed=3)
    policy = env.reflex_policy()
    assert policy.delay_factor == 1.2
    obs, _ = env.reset(seed=9)  # the reset seed takes over the conditions' random numbers
    seen, acted, total, done = [], [], 0.0, False
    # what act() writes (stimulations, torques, reward, metabolics, every condition output)
    slots = np.r_[kn.A_STIM:kn.A_STIM + 14, kn.A_TAU_M:kn.A_TAU_LIM + 6,
                  kn.A_REWARD:kn.A_R_EFFORT + 1, kn.A_MET_UMB, kn.A_MET_WANG,
                  kn.A_SPAS:kn.A_HAT_ACC, kn.A_HEAD_ACC]  # (A_HAT_ACC: sense's, of the next step)
    while not done:
        seen.append(obs)
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        acted.append(env.sim.aux[slots].copy())
        total += reward
        done = terminated or truncated
    env.close()
    n_obs = len(obs)
    fast_obs = res.records[:, 1:1 + n_obs]
    fast_aux = res.records[:, 1 + n_obs:1 + n_obs + kn.N_AUX][:, slots]
    assert len(seen) == res.steps == len(fast_obs)
    np.testing.assert_array_equal(np.array(seen), fast_obs)
    np.testing.assert_array_equal(np.array(acted), fast_aux)
    assert total == res.episode_return
    assert (res.column("tau_exo_ankle_r_Nm") + res.column("tau_exo_ankle_l_Nm")).max() > 0
    assert np.ptp(res.column("spastic_factor_VAS_l")) > 0 and res.column("push_force_N").min() < 0


# ---- command line -----------------------------------------------------------------------------

def test_simulate_with_conditions_writes_them_and_the_device_into_summary(tmp_path,
                                                                          monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "--condition", "aged", "--condition", "exo-ankle", "--duration",
                 "1.5", "--seed", "5", "--quiet"]) == 0
    out = tmp_path / "runs" / "default+aged+exo-ankle"
    s = json.loads((out / "summary.json").read_text())
    assert [c["name"] for c in s["conditions"]] == ["aged", "exo-ankle"]
    aged = s["conditions"][0]
    assert aged["source"].endswith("aged.toml")
    assert aged["fields"]["muscles"][0]["F_max_factor"] == 0.7
    assert aged["fields"]["muscles"][0]["muscles"] == LABELS  # resolved: every muscle
    assert aged["fields"]["neural"]["delay_factor"] == 1.0
    dev = s["device"]
    assert dev["joint"] == "ankle" and dev["declared_peak_torque_Nm"] == 30.0
    assert {"r", "l", "both"} <= set(dev) and dev["r"]["peak_torque_Nm"] > 0
    assert s["seed"] == 5
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert "tau_exo_ankle_r_Nm" in header and "spastic_factor_SOL_r" in header
    assert main(["simulate", "--duration", "0.2", "--quiet", "--out", "plain"]) == 0
    assert json.loads((tmp_path / "plain" / "summary.json").read_text())["conditions"] == []


def test_optimize_with_a_condition_and_a_device_field_in_the_space(tmp_path, monkeypatch,
                                                                  capsys):
    import optuna

    monkeypatch.chdir(tmp_path)
    space = tmp_path / "space.toml"
    space.write_text('[space.G_SOL]\nlow = 1.0\nhigh = 1.4\n\n'
                     '[space."exo.peak_torque_Nm"]\nlow = 0.0\nhigh = 60.0\n')
    args = ["optimize", "--study", "exo", "--sampler", "random", "--trials", "3",
            "--target-speed", "1.3", "--duration", "0.5", "--space", str(space),
            "--condition", "exo-ankle", "--seed", "3", "--quiet", "--export", "best.toml"]
    assert main(args) == 0, capsys.readouterr().err
    storage = optuna.storages.RDBStorage(f"sqlite:///{tmp_path}/runs/studies/exo.db")
    study = optuna.load_study(study_name="exo", storage=storage)
    a = study.user_attrs
    assert [c["name"] for c in a["conditions"]] == ["exo-ankle"]
    assert a["conditions"][0]["fields"]["exo"]["peak_torque_Nm"] == 30.0
    assert a["condition_seed"] == 3
    trials = sorted(study.trials, key=lambda t: t.number)
    assert trials[0].params == {"G_SOL": 1.2, "exo.peak_torque_Nm": 30.0}
    from geyer_env.cutoffs import Cutoffs

    ref = Simulation("default", task=Task(target_speed=1.3, duration=0.5),
                     conditions=["exo-ankle"], seed=3, cutoffs=Cutoffs())
    assert trials[0].value == ref.run(0.5).episode_return
    assert len({t.params["exo.peak_torque_Nm"] for t in trials}) == 3
    exported = (tmp_path / "best-exo-ankle.toml")
    assert exported.is_file() and cn.load(exported).fields["exo"]["peak_torque_Nm"] in {
        t.params["exo.peak_torque_Nm"] for t in trials}
    # the report shows the device field beside the reflex parameters
    assert main(["study-report", "exo"]) == 0
    header = (tmp_path / "runs" / "studies" / "exo" / "trials.csv").read_text().splitlines()[0]
    assert header.endswith(",G_SOL,exo.peak_torque_Nm")
    # resuming with other conditions is refused
    capsys.readouterr()
    other = [x for x in args if x not in ("--export", "best.toml")] + ["--condition", "aged"]
    assert main(other) == 2
    assert "conditions [exo-ankle]; got [exo-ankle, aged]" in capsys.readouterr().err
    assert main(args[:args.index("--condition")] + args[args.index("--seed"):]) == 2
    assert "no --condition is given" in capsys.readouterr().err
