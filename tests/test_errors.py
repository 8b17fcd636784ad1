"""Bad input gets a ValueError/TypeError that names the parameter and the range."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import stribeck


def check(config, match, error=ValueError):
    with pytest.raises(error, match=match):
        stribeck.simulate(config, 0.01)


@pytest.mark.parametrize(
    "where, field, value, match",
    [
        ("motor", "inertia", 0.0, r"motor\.inertia = 0 .*> 0"),
        ("motor", "inertia", -1.0, r"motor\.inertia = -1 .*> 0"),
        ("motor", "torque_constant", -0.1, r"motor\.torque_constant .*> 0"),
        ("motor", "inertia", math.nan, r"motor\.inertia = NaN .*finite"),
        ("motor", "torque_constant", math.inf, r"motor\.torque_constant = inf"),
        ("observer", "cutoff", 0.0, r"observer\.cutoff = 0 .*\[1e-6, 1\]"),
        ("observer", "cutoff", -5.0, r"observer\.cutoff"),
        ("observer", "cutoff", 2e4, r"observer\.cutoff = 20000 .*\[1e-6, 1\] for method \"zoh\""),
        ("observer", "reaction_cutoff", 1e5, r"observer\.reaction_cutoff"),
        ("observer", "nominal_inertia", -1.0, r"observer\.nominal_inertia"),
        ("friction", "coulomb", -1e-3, r"friction\.coulomb = -0\.001 .*>= 0"),
        ("friction", "static", 1e-3, r"friction\.static = 0\.001 .*>= the Coulomb"),
        ("friction", "viscous", math.nan, r"friction\.viscous"),
        ("friction", "stribeck_exponent", 9.0, r"friction\.stribeck_exponent = 9 .*\[0\.5, 4\]"),
        ("velocity_pid", "kp", -1.0, r"velocity_pid\.kp = -1"),
        ("velocity_pid", "kd", math.inf, r"velocity_pid\.kd"),
    ],
)
def test_out_of_range_parameters_are_named(table1, where, field, value, match):
    cfg = replace(table1, **{where: replace(getattr(table1, where), **{field: value})})
    check(cfg, match)


def test_method_range_depends_on_the_method(table1):
    # g*ts = 0.5 is fine for zoh, too coarse for backward Euler
    ok = replace(table1, observer=replace(table1.observer, cutoff=5000.0))
    stribeck.validate(ok)
    bad = replace(ok, observer=replace(ok.observer, method="backward_diff"))
    check(bad, r"observer\.cutoff = 5000 .*\[1e-6, 0\.2\] for method \"backward_diff\"")


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"ts": 0.0}, r"ts = 0"),
        ({"ts": -1e-3}, r"ts = -0\.001"),
        ({"ts": math.nan}, r"ts = nan"),
        ({"substeps": 0}, r"substeps = 0 .*\[1, 10000\]"),
        ({"current_limit": 0.0}, r"current_limit = 0 .*> 0 A"),
        ({"current_limit": math.nan}, r"current_limit = NaN"),
        ({"controller": "torque"}, r"controller = \"torque\" .*\"none\", \"velocity\", \"position\""),
        ({"compensation": "rtob"}, r"compensation = \"rtob\" .*\"dob_rtob\""),
    ],
)
def test_bad_config_values(table1, changes, match):
    check(replace(table1, **changes), match)


def test_unknown_method_and_electrical_model(table1):
    check(replace(table1, observer=replace(table1.observer, method="euler")), r"observer\.method = \"euler\"")
    check(replace(table1, motor=replace(table1.motor, electrical="pwm")), r"motor\.electrical = \"pwm\"")
    check(replace(table1, sensor=replace(table1.sensor, velocity="fancy")), r"sensor\.velocity = \"fancy\"")


def test_wrong_types_are_type_errors(table1):
    with pytest.raises(TypeError, match=r"motor\.inertia must be a real number, got str"):
        replace(table1.motor, inertia="heavy")
    with pytest.raises(TypeError, match=r"substeps must be an integer, got float"):
        replace(table1, substeps=2.5)
    with pytest.raises(TypeError, match=r"motor must be a Motor"):
        replace(table1, motor=None)
    with pytest.raises(TypeError, match=r"config must be a stribeck\.Config"):
        stribeck.simulate({"ts": 1e-4}, 1.0)
    with pytest.raises(TypeError, match=r"tau_ext must be a float or a 1-D array of real numbers, got dtype <U"):
        stribeck.simulate(table1, 0.01, tau_ext=np.array(["a"] * 100))
    with pytest.raises(TypeError, match=r"tau_ext .* got dtype complex"):
        stribeck.simulate(table1, 0.01, tau_ext=np.zeros(100, dtype=complex))


def test_input_arrays_are_checked(table1):
    steps = table1.steps(0.01)
    with pytest.raises(ValueError, match=rf"tau_ext has 99 values: .*one value per control step \({steps}\)"):
        stribeck.simulate(table1, 0.01, tau_ext=np.zeros(steps - 1))
    with pytest.raises(ValueError, match=r"omega_ref must be 1-D"):
        stribeck.simulate(table1, 0.01, omega_ref=np.zeros((steps, 2)))
    bad = np.zeros(steps)
    bad[7] = np.nan
    with pytest.raises(ValueError, match=r"theta_ref\[7\] = NaN must be finite"):
        stribeck.simulate(table1, 0.01, theta_ref=bad)
    with pytest.raises(ValueError, match=r"tau_ext = inf must be finite"):
        stribeck.simulate(table1, 0.01, tau_ext=math.inf)
    with pytest.raises(ValueError, match=r"duration = -1 .*> 0 s"):
        stribeck.simulate(table1, -1)
    with pytest.raises(ValueError, match=r'precision = "f16" is not known: must be one of "f64", "f32", "q"'):
        stribeck.simulate(table1, 0.01, precision="f16")
    # int arrays and float32 arrays are converted safely
    r = stribeck.simulate(table1, 0.01, tau_ext=np.zeros(steps, dtype=np.int64))
    assert r.omega.dtype == np.float64 and len(r.omega) == steps


def test_observe_checks_its_arrays(table1):
    with pytest.raises(ValueError, match=r"i_ref has 3 values: must have as many as omega \(4\)"):
        stribeck.observe(table1, np.zeros(4), np.zeros(3))
    with pytest.raises(ValueError, match=r"omega\[1\] = inf must be finite"):
        stribeck.observe(table1, np.array([0.0, np.inf]), np.zeros(2))


finite_or_not = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, -1e300, 1e300]),
)


@settings(max_examples=60, deadline=None)
@given(
    inertia=finite_or_not,
    cutoff=finite_or_not,
    ts=st.one_of(finite_or_not, st.floats(1e-6, 1e-2)),
    coulomb=finite_or_not,
    limit=st.one_of(st.none(), finite_or_not),
)
def test_no_input_provokes_a_panic(inertia, cutoff, ts, coulomb, limit):
    """Whatever the numbers, the answer is a result or a ValueError, never a
    PanicException and never a NaN."""
    base = stribeck.paper_table1()
    cfg = replace(
        base,
        motor=replace(base.motor, inertia=inertia),
        observer=replace(base.observer, cutoff=cutoff),
        friction=replace(base.friction, coulomb=coulomb),
        ts=ts,
        current_limit=limit,
    )
    try:
        steps = cfg.steps(0.002)
    except ValueError:
        return
    if steps > 20000:
        return
    try:
        r = stribeck.simulate(cfg, 0.002, tau_ext=0.01)
    except ValueError as e:
        assert " = " in str(e) and "must be" in str(e)
        return
    assert np.all(np.isfinite(r.omega)) and np.all(np.isfinite(r.i_ref))


def _lugre(table1, **friction):
    fields = {"model": "lugre", "bristle_stiffness": 65.0, "bristle_damping": 0.08, **friction}
    return replace(table1, friction=replace(table1.friction, **fields))


@pytest.mark.parametrize(
    "friction, match",
    [
        ({"bristle_stiffness": 0.0}, r"friction\.bristle_stiffness = 0 is out of range: must be finite and > 0 N\*m/rad"),
        ({"bristle_stiffness": -5.0}, r"friction\.bristle_stiffness = -5 .*> 0"),
        ({"bristle_stiffness": math.inf}, r"friction\.bristle_stiffness = inf .*finite"),
        ({"bristle_stiffness": math.nan}, r"friction\.bristle_stiffness = NaN .*finite"),
        ({"bristle_stiffness": None}, r"friction\.bristle_stiffness = None .*must be given"),
        ({"bristle_damping": -1e-3}, r"friction\.bristle_damping = -0\.001 .*>= 0 N\*m\*s/rad"),
        ({"bristle_damping": math.nan}, r"friction\.bristle_damping = NaN .*finite"),
        ({"bristle_damping": None}, r"friction\.bristle_damping = None .*must be given"),
        ({"model": "dahl"}, r"friction\.model = \"dahl\" is not known: must be one of \"static\", \"lugre\""),
        ({"coulomb": 0.0}, r"friction\.coulomb = 0 .*> 0 N\*m for model=\"lugre\""),
        ({"coulomb_negative": 0.0}, r"friction\.coulomb_negative = 0 .*> 0 N\*m for model=\"lugre\""),
    ],
)
def test_lugre_parameters_are_named(table1, friction, match):
    check(_lugre(table1, **friction), match)


def test_lugre_model_parameters_are_named(table1):
    model = replace(table1.friction, model="lugre", bristle_stiffness=-1.0, bristle_damping=0.0)
    check(replace(table1, friction_model=model), r"friction_model\.bristle_stiffness = -1 .*> 0")


def test_lugre_needs_a_current_source(table1):
    cfg = _lugre(table1)
    cfg = replace(cfg, motor=replace(cfg.motor, electrical="voltage"))
    check(cfg, r"friction\.model = \"lugre\" is not supported with motor\.electrical = \"voltage\"")
    stribeck.validate(replace(cfg, motor=replace(cfg.motor, electrical="lag")))
