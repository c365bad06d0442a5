"""Reflex parameter sets (controllers/params.py): Table I, TOML round trip, validation, options."""

from __future__ import annotations

import math

import numpy as np
import pytest

from geyer_env import observation as ob
from geyer_env.controllers import params as pr
from geyer_env.controllers import reflex as rf
from geyer_env.errors import ConfigError
from geyer_env.muscles import GLU, HAM, HFL

#: GH10 Table I, value column of spec 5.7, in the compiled order.
TABLE_I = {
    "G_SOL": 1.2, "G_TA": 1.1, "l_off_TA": 0.71, "G_SOLTA": 0.3, "G_GAS": 1.1,
    "S0_VAS": 0.09, "G_VAS": 1.15, "k_phi": 2.0, "phi_k_off": 2.97, "S0_BAL": 0.05,
    "k_p": 1.91, "theta_ref": 0.105, "k_d": 0.25, "k_bw": 1.2, "delta_S": 0.25,
    "G_HAM": 0.65, "G_GLU": 0.4, "G_HFL": 0.35, "l_off_HFL": 0.6, "G_HAMHFL": 4.0,
    "l_off_HAM": 0.85, "k_lean": 1.15,
}
OPTION_DEFAULTS = {name: ch.default for name, ch in pr.OPTIONS.items()}
BW = 784.8
BW_OVER_HAT = 80.0 / 53.5


def write(tmp_path, text: str, name: str = "set.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


# ---------------------------------------------------------------------------------------------
# shipped sets
# ---------------------------------------------------------------------------------------------
def test_gh2010_equals_table_one_exactly():
    p = pr.load("gh2010")
    assert p.reflex == TABLE_I            # exact float equality, every key
    assert list(p.reflex) == list(TABLE_I) == list(pr.REFLEX_NAMES)
    np.testing.assert_array_equal(p.reflex_vector(), np.array(list(TABLE_I.values())))
    assert p.name == "gh2010"
    assert p.source.endswith("gh2010.toml")
    # the built-in Table I agrees with the file and with the Spec table
    assert pr.table1().reflex == TABLE_I
    assert {k: s.value for k, s in pr.REFLEX.items()} == TABLE_I


def test_gh2010_options_are_the_documented_defaults():
    assert pr.load("gh2010").options == OPTION_DEFAULTS
    assert pr.table1().options == OPTION_DEFAULTS
    np.testing.assert_array_equal(pr.load("gh2010").option_vector(), pr.table1().option_vector())


def test_default_set_loads_and_validates():
    p = pr.load("default")
    assert p.name == "default"
    assert set(p.reflex) == set(pr.REFLEX_NAMES)
    assert set(p.options) == set(pr.OPTIONS)
    for k, v in p.reflex.items():
        spec = pr.REFLEX[k]
        assert spec.lo <= v <= spec.hi and math.isfinite(v), k
    assert p.reflex_vector().shape == (len(pr.REFLEX_NAMES),)
    assert p.option_vector().shape == (pr.N_OPTIONS,)
    assert {"default", "gh2010"} <= set(pr.shipped())


def test_partial_file_takes_table_one_and_default_options(tmp_path):
    p = pr.load(write(tmp_path, "[reflex]\nG_SOL = 1.5\n[options]\nk_lean_sign = -1\n"))
    assert p.reflex == {**TABLE_I, "G_SOL": 1.5}
    assert p.options == {**OPTION_DEFAULTS, "k_lean_sign": -1.0}
    assert p.name == "set"


# ---------------------------------------------------------------------------------------------
# round trip
# ---------------------------------------------------------------------------------------------
def test_to_toml_round_trip_keeps_values_and_options(tmp_path):
    changed = pr.load("default").with_values(
        G_SOL=1.2345678901234567, theta_ref=0.1 + 0.2 - 0.25, k_d=0.3, G_HAMHFL=7,
        hfl_length_rectified=True, trailing_leg_rule="touchdown_order",
        balance_gating="k_bw_load", k_lean_sign=-1, load_filter_ms=12.5,
        delay_init="first_sample", initial_trunk_pitch_deg=-3.25)
    text = changed.to_toml(header="round trip\nsecond header line")
    assert text.startswith("# round trip\n# second header line\n[reflex]\n")
    back = pr.load(write(tmp_path, text, "rt.toml"))
    assert back.reflex == changed.reflex
    assert back.options == changed.options
    np.testing.assert_array_equal(back.reflex_vector(), changed.reflex_vector())
    np.testing.assert_array_equal(back.option_vector(), changed.option_vector())
    for k in pr.REFLEX_NAMES:
        assert type(back.reflex[k]) is float
    # and the shipped set reproduces itself
    base = pr.load("gh2010")
    again = pr.load(write(tmp_path, base.to_toml(), "gh.toml"))
    assert again.reflex == base.reflex and again.options == base.options


# ---------------------------------------------------------------------------------------------
# bad inputs
# ---------------------------------------------------------------------------------------------
def test_missing_file_raises_config_error(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(ConfigError, match="not found") as err:
        pr.load(missing)
    assert "nope.toml" in str(err.value)
    with pytest.raises(ConfigError, match="no_such_set"):
        pr.load("no_such_set")
    assert issubclass(ConfigError, ValueError)


BAD_FILES = [
    ("malformed_toml", "[reflex\nG_SOL = 1.2\n", ["malformed TOML"]),
    ("malformed_value", "[reflex]\nG_SOL = = 1\n", ["malformed TOML"]),
    ("unknown_reflex", "[reflex]\nG_XYZ = 1.0\n", ["G_XYZ", "unknown reflex parameter"]),
    ("unknown_option", "[options]\nfoo_bar = true\n", ["foo_bar", "unknown option"]),
    ("nan", "[reflex]\nG_SOL = nan\n", ["G_SOL", "[0, 100]"]),
    ("inf", "[reflex]\nk_p = inf\n", ["k_p", "[0, 100]"]),
    ("nan_option", "[options]\nglu_kp_factor = nan\n", ["glu_kp_factor", "[0, 2]"]),
    ("out_of_range_high", "[reflex]\nphi_k_off = 3.5\n", ["phi_k_off", "[1.5, 3.2]"]),
    ("out_of_range_negative", "[reflex]\nG_VAS = -0.1\n", ["G_VAS", "[0, 100]"]),
    ("out_of_range_option", "[options]\nload_filter_ms = 500\n", ["load_filter_ms", "[0, 200]"]),
    ("string_for_number", "[reflex]\nG_SOL = \"1.2\"\n", ["G_SOL", "number", "[0, 100]"]),
    ("bool_for_number", "[reflex]\nk_d = true\n", ["k_d", "number", "[0, 10]"]),
    ("string_for_numeric_option", "[options]\ncontra_load_delay_ms = \"5\"\n",
     ["contra_load_delay_ms", "number", "[0, 50]"]),
    ("bad_enum", "[options]\ntrailing_leg_rule = \"random\"\n",
     ["trailing_leg_rule", "ankle_behind", "touchdown_order"]),
    ("int_for_bool", "[options]\nhfl_length_rectified = 1\n", ["hfl_length_rectified"]),
    ("string_for_bool", "[options]\ns0_bal_in_gate = \"true\"\n", ["s0_bal_in_gate"]),
    ("bad_k_lean_sign", "[options]\nk_lean_sign = 0.5\n", ["k_lean_sign", "-1 or 1"]),
    ("bool_k_lean_sign", "[options]\nk_lean_sign = true\n", ["k_lean_sign", "-1 or 1"]),
    ("unknown_table", "[reflexes]\nG_SOL = 1.2\n", ["reflexes", "unknown table"]),
    ("reflex_not_table", "reflex = 3\n", ["must be tables"]),
]


@pytest.mark.parametrize("text, fragments", [(t, f) for _, t, f in BAD_FILES],
                         ids=[c[0] for c in BAD_FILES])
def test_bad_file_raises_config_error_naming_the_field(tmp_path, text, fragments):
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as err:
        pr.load(path)
    msg = str(err.value)
    for fragment in fragments:
        assert fragment in msg, f"{fragment!r} missing from: {msg}"
    assert str(path) in msg  # which file


def test_with_values_validates():
    base = pr.table1()
    with pytest.raises(ConfigError, match="G_NOPE"):
        base.with_values(G_NOPE=1.0)
    with pytest.raises(ConfigError, match=r"G_SOL.*\[0, 100\]"):
        base.with_values(G_SOL=-1.0)
    with pytest.raises(ConfigError, match="delay_init"):
        base.with_values(delay_init="ones")
    assert base.with_values(G_SOL=2.0).reflex["G_SOL"] == 2.0
    assert base.reflex["G_SOL"] == 1.2  # the original is untouched


# ---------------------------------------------------------------------------------------------
# options (the UNCONFIRMED points)
# ---------------------------------------------------------------------------------------------
def test_every_option_is_compiled():
    assert pr.N_OPTIONS == len(pr.OPTIONS)
    assert len(pr.table1().option_vector()) == len(pr.OPTIONS)


def other_value(name: str):
    ch = pr.OPTIONS[name]
    if name == "k_lean_sign":
        return -ch.default
    if ch.numeric:
        lo, hi = ch.allowed
        mid = 0.5 * (lo + hi)
        return mid if mid != ch.default else hi
    return next(a for a in ch.allowed if a != ch.default)


@pytest.mark.parametrize("name", list(pr.OPTIONS))
def test_option_is_documented_and_changes_the_option_vector(name):
    ch = pr.OPTIONS[name]
    assert isinstance(ch.doc, str) and len(ch.doc.strip()) > 10
    if ch.numeric:
        lo, hi = ch.allowed
        assert lo <= ch.default <= hi
    else:
        assert ch.default in ch.allowed and len(ch.allowed) >= 2
    base = pr.table1()
    changed = base.with_values(**{name: other_value(name)})
    v0, v1 = base.option_vector(), changed.option_vector()
    differs = np.flatnonzero(v0 != v1)
    assert differs.size == 1, f"{name} changed slots {differs}"
    # reflex values are not touched by an option
    np.testing.assert_array_equal(base.reflex_vector(), changed.reflex_vector())


# ---------------------------------------------------------------------------------------------
# options change the controller output
# ---------------------------------------------------------------------------------------------
def controller_output(params: pr.ReflexParams, obs: np.ndarray, steps: int = 60,
                      dt: float = 0.0005) -> np.ndarray:
    """Stimulations after ``steps`` steps of a constant observation (past every delay)."""
    rp, ro = params.reflex_vector(), params.option_vector()
    n, buf, gait = rf.new_state(dt, ro)
    stim = np.zeros(14)
    for k in range(steps):
        rf.reflex_step(obs, k * dt, dt, rp, ro, BW_OVER_HAT, BW, n, buf, gait, stim)
    return stim


def swing_obs(theta: float, l_hfl: float, l_ham: float) -> np.ndarray:
    """Right leg in swing (unloaded), left leg in stance (1 BW)."""
    obs = np.zeros(ob.SIZE)
    obs[ob.LOAD + 1] = 1.0
    obs[ob.GRF + 1] = 1.0
    obs[ob.THETA] = theta
    obs[ob.L + HFL] = l_hfl
    obs[ob.L + HAM] = l_ham
    return obs


def test_hfl_length_rectification_changes_swing_hfl_when_ham_is_short():
    t1 = TABLE_I
    obs = swing_obs(theta=t1["theta_ref"], l_hfl=0.8, l_ham=0.8)  # l_HAM < l_off_HAM
    plain = controller_output(pr.table1().with_values(hfl_length_rectified=False), obs)
    rect = controller_output(pr.table1().with_values(hfl_length_rectified=True), obs)
    hfl_term = t1["G_HFL"] * (0.8 - t1["l_off_HFL"])
    assert rect[HFL] == pytest.approx(0.01 + hfl_term, abs=1e-12)                 # 0.08
    assert plain[HFL] == pytest.approx(
        0.01 + hfl_term - t1["G_HAMHFL"] * (0.8 - t1["l_off_HAM"]), abs=1e-12)    # 0.28
    assert plain[HFL] > rect[HFL] + 0.1
    # with a long HAM both wirings inhibit alike (0.08 - 0.2 -> clipped at 0.01)
    obs_long = swing_obs(theta=t1["theta_ref"], l_hfl=0.8, l_ham=0.9)
    a = controller_output(pr.table1().with_values(hfl_length_rectified=False), obs_long)
    b = controller_output(pr.table1().with_values(hfl_length_rectified=True), obs_long)
    assert a[HFL] == b[HFL] == 0.01


def test_ham_hfl_rectified_rectifies_only_the_ham_term_of_swing_hfl():
    t1 = TABLE_I
    # a short HFL (l_HFL < l_off_HFL: negative length term) and a short HAM
    short_hfl = t1["l_off_HFL"] - 0.05
    obs = swing_obs(theta=t1["theta_ref"], l_hfl=short_hfl + 0.3, l_ham=0.8)
    ham_only = controller_output(pr.table1().with_values(ham_hfl_rectified=True), obs)
    hfl_term = t1["G_HFL"] * 0.25
    assert ham_only[HFL] == pytest.approx(0.01 + hfl_term, abs=1e-12)  # HAM term gone
    obs = swing_obs(theta=t1["theta_ref"] + 0.2, l_hfl=short_hfl, l_ham=0.8)
    ham_only = controller_output(pr.table1().with_values(ham_hfl_rectified=True), obs)
    both = controller_output(pr.table1().with_values(hfl_length_rectified=True), obs)
    lean = t1["k_lean"] * 0.2  # take-off lean (theta_TO latched from the initial stance)
    # the HFL length term stays unrectified (negative) with ham_hfl_rectified alone
    assert ham_only[HFL] == pytest.approx(0.01 + lean + t1["G_HFL"] * -0.05, abs=1e-12)
    assert both[HFL] == pytest.approx(0.01 + lean, abs=1e-12)  # both terms rectified


def test_k_lean_sign_flips_the_take_off_lean_term_of_swing_hfl():
    t1 = TABLE_I
    lean = 0.1
    obs = swing_obs(theta=t1["theta_ref"] + lean, l_hfl=1.0, l_ham=t1["l_off_HAM"])
    plus = controller_output(pr.table1().with_values(k_lean_sign=1), obs)
    minus = controller_output(pr.table1().with_values(k_lean_sign=-1), obs)
    base = 0.01 + t1["G_HFL"] * (1.0 - t1["l_off_HFL"])                         # 0.15
    assert plus[HFL] == pytest.approx(base + t1["k_lean"] * lean, abs=1e-12)     # 0.265
    assert minus[HFL] == pytest.approx(base - t1["k_lean"] * lean, abs=1e-12)    # 0.035
    # at theta_TO = theta_ref the sign does not matter
    obs0 = swing_obs(theta=t1["theta_ref"], l_hfl=1.0, l_ham=t1["l_off_HAM"])
    assert (controller_output(pr.table1().with_values(k_lean_sign=1), obs0)[HFL]
            == controller_output(pr.table1().with_values(k_lean_sign=-1), obs0)[HFL])


def test_balance_gating_options_change_stance_ham():
    """Left leg in stance at half body weight, trunk 0.1 rad ahead of theta_ref."""
    t1 = TABLE_I
    load, err = 0.5, 0.1
    obs = np.zeros(ob.SIZE)
    obs[ob.LOAD + 1] = load
    obs[ob.GRF + 1] = load
    obs[ob.THETA] = t1["theta_ref"] + err
    i = 7 + HAM
    pd = t1["k_p"] * err
    gate = min(load * BW_OVER_HAT, 1.0)
    out = controller_output(pr.table1(), obs)
    assert out[i] == pytest.approx(t1["S0_BAL"] + pd * gate, abs=1e-12)
    inside = controller_output(pr.table1().with_values(s0_bal_in_gate=True), obs)
    assert inside[i] == pytest.approx((t1["S0_BAL"] + pd) * gate, abs=1e-12)
    kbw = controller_output(pr.table1().with_values(balance_gating="k_bw_load"), obs)
    assert kbw[i] == pytest.approx(t1["S0_BAL"] + pd * t1["k_bw"] * load, abs=1e-12)
    assert len({out[i], inside[i], kbw[i]}) == 3


def test_swing_retraction_drive_adds_to_glu_of_a_retracting_swing_leg_only():
    """The option adds exactly its value to the swing leg's GLU while that hip extends (5 ms
    delayed), and changes nothing else; off (0, the default) it is GH2010."""
    drive = 0.1
    on_set = pr.table1().with_values(swing_retraction_drive=drive)
    obs = swing_obs(theta=TABLE_I["theta_ref"], l_hfl=0.8, l_ham=0.8)
    obs[ob.DPHI + 2] = 1.0   # right (swing) hip extending: retracting
    obs[ob.DPHI + 5] = 1.0   # left (stance) hip extending as well
    diff = controller_output(on_set, obs) - controller_output(pr.table1(), obs)
    expected = np.zeros(14)
    expected[GLU] = drive
    np.testing.assert_allclose(diff, expected, rtol=0, atol=1e-15)
    obs[ob.DPHI + 2] = -1.0  # swing hip flexing: no drive
    np.testing.assert_array_equal(controller_output(on_set, obs),
                                  controller_output(pr.table1(), obs))
    # the drive follows the hip rate 5 ms late, like the other hip signals
    dt = 0.0005
    rp, ro = on_set.reflex_vector(), on_set.option_vector()
    n, buf, gait = rf.new_state(dt, ro)
    stim = np.zeros(14)
    glu, k0 = [], 100
    for k in range(k0 + 30):
        obs[ob.DPHI + 2] = 1.0 if k >= k0 else -1.0
        rf.reflex_step(obs, k * dt, dt, rp, ro, BW_OVER_HAT, BW, n, buf, gait, stim)
        glu.append(stim[GLU])
    steps = int(round(0.005 / dt))
    assert glu[k0 + steps - 1] == glu[k0 - 1]
    assert glu[k0 + steps] == pytest.approx(glu[k0 - 1] + drive, abs=1e-15)


def test_lead_leg_hip_drive_adds_to_ham_and_glu_of_the_leading_leg_in_double_support_only():
    """In double support the leading leg's HAM and GLU get exactly the drive, nothing else
    changes; in single support (or off, the default 0) the controller is GH2010's."""
    drive = 0.25
    on_set = pr.table1().with_values(lead_leg_hip_drive=drive)
    obs = np.zeros(ob.SIZE)
    obs[ob.LOAD:ob.LOAD + 2] = 0.5          # both feet loaded: double support
    obs[ob.GRF:ob.GRF + 2] = 0.5
    obs[ob.THETA] = TABLE_I["theta_ref"]    # no balance error: HAM = GLU = S0_BAL
    obs[ob.ANKLE_X:ob.ANKLE_X + 2] = (-0.3, 0.3)  # right ankle behind: right trails
    off, on = controller_output(pr.table1(), obs), controller_output(on_set, obs)
    expected = np.zeros(14)
    expected[[7 + HAM, 7 + GLU]] = drive     # left (leading) leg
    np.testing.assert_allclose(on - off, expected, rtol=0, atol=1e-15)
    assert off[7 + HAM] == pytest.approx(TABLE_I["S0_BAL"], abs=1e-12)
    obs[ob.ANKLE_X:ob.ANKLE_X + 2] = (0.3, -0.3)  # now the left leg trails
    expected = np.zeros(14)
    expected[[HAM, GLU]] = drive
    np.testing.assert_allclose(controller_output(on_set, obs) - controller_output(
        pr.table1(), obs), expected, rtol=0, atol=1e-15)
    single = swing_obs(theta=TABLE_I["theta_ref"], l_hfl=0.8, l_ham=0.8)
    np.testing.assert_array_equal(controller_output(on_set, single),
                                  controller_output(pr.table1(), single))
