"""One vocabulary, owned by Rust: the names, defaults and discrete coefficients Python reads from ``_native``.

Oracles: the closed forms of the core's module docs (dob.rs, lowpass.rs, pid.rs), scipy's
discretisation, and the defaults as the Config docstrings state them.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.signal

import stribeck
from stribeck import _native, analysis, batch

TS = 1e-4


def test_names_are_the_cores():
    assert _native.PRECISIONS == ("f64", "f32", "q")
    assert _native.CONTROLLERS == ("none", "velocity", "position")
    assert _native.COMPENSATIONS == ("none", "model", "dob", "dob_rtob", "lugre")
    assert _native.LOW_SPEEDS == ("ramp", "reference", "demand")
    assert _native.METHODS == ("zoh", "bilinear", "backward_diff")
    assert batch.METRICS == _native.METRICS and batch.PARAMETERS == _native.PARAMETERS
    # every parameter path is a field of Config, and every name is one the core parses
    cfg = stribeck.Config()
    for path in _native.PARAMETERS:
        group, _, name = path.rpartition(".")
        owner = cfg.friction if group == "friction_model" else (getattr(cfg, group) if group else cfg)
        assert hasattr(owner, name), path
    for c in _native.CONTROLLERS:
        for comp in ("none", "dob"):
            _native.validate(replace(cfg, controller=c, compensation=comp))
    for m in _native.METHODS:
        _native.validate(replace(cfg, observer=replace(cfg.observer, method=m)))
    for p in _native.PRECISIONS:
        assert _native.check_precision(p) == p
    with pytest.raises(ValueError, match=r'precision = "f16" is not known: must be one of "f64", "f32", "q"'):
        _native.check_precision("f16")
    with pytest.raises(TypeError, match="precision must be a str"):
        stribeck.simulate(cfg, 0.001, precision=64)  # type: ignore[arg-type]


def test_defaults_follow_their_fields():
    motor = stribeck.Motor(inertia=2e-4, torque_constant=0.2, electrical="voltage")
    friction = stribeck.Friction(coulomb=0.01, viscous=1e-5, coulomb_negative=0.02, static=0.03)
    cfg = stribeck.Config(motor=motor, friction=friction, observer=stribeck.Observer(cutoff=150.0))
    r = _native.resolve(cfg)
    assert set(r) == set(_native.PARAMETERS)
    assert r["observer.nominal_inertia"] == 2e-4 and r["observer.nominal_torque_constant"] == 0.2
    assert r["observer.reaction_cutoff"] == 150.0  # the DOB's (and its filter)
    assert r["motor.back_emf_constant"] == 0.2 and r["motor.supply_voltage"] == math.inf
    assert r["friction.static"] == 0.03 and r["friction.coulomb_negative"] == 0.02
    assert r["friction.static_negative"] == 0.03  # the positive breakaway before the negative Coulomb
    assert r["friction.viscous_negative"] == 1e-5
    # no friction_model: the model is the true friction
    assert all(r[f"friction_model.{n}"] == r[f"friction.{n}"] for n in ("coulomb", "static_negative", "viscous"))
    assert r["current_limit"] == math.inf and r["velocity_pid.integral_limit"] == math.inf
    no_static = replace(cfg, friction=replace(friction, static=None))
    assert _native.resolve(no_static)["friction.static_negative"] == 0.02  # then the negative Coulomb


def test_per_motor_fields_carry_their_followers():
    cfg = stribeck.paper_table1()
    inertia = np.array([1e-4, 2e-4, 3e-4])
    r = _native.resolve(cfg, {"motor.inertia": inertia, "friction.coulomb": 0.01})
    np.testing.assert_array_equal(r["observer.nominal_inertia"], inertia)  # Jn follows J
    assert r["friction_model.coulomb"] == 0.01 and r["friction_model.static"] == 0.01  # floats stay floats
    assert isinstance(r["observer.cutoff"], float)
    pinned = replace(cfg, observer=replace(cfg.observer, nominal_inertia=9e-5))
    assert _native.resolve(pinned, {"motor.inertia": inertia})["observer.nominal_inertia"] == 9e-5
    g = np.array([100.0, 300.0])
    np.testing.assert_array_equal(_native.resolve(cfg, {"observer.cutoff": g})["observer.reaction_cutoff"], g)
    with pytest.raises(ValueError, match=r'params\["motor.inertia"\] has 3 values: must have one per motor \(2\)'):
        _native.resolve(cfg, {"motor.inertia": inertia}, 2)


def test_a_batch_motor_is_its_own_config_with_the_defaults_resolved():
    """simulate_batch hands the raw fields to Rust, which resolves each motor's defaults like simulate."""
    cfg = replace(stribeck.paper_table1(), controller="velocity", compensation="dob_rtob")
    inertia, cutoff = np.array([8e-5, 1.2e-4]), np.array([150.0, 400.0])
    out = stribeck.simulate_batch(cfg, 0.02, params={"motor.inertia": inertia, "observer.cutoff": cutoff},
                                  omega_ref=10.0, signals=["omega", "tau_ext_hat"])
    for m in range(2):
        one = replace(cfg, motor=replace(cfg.motor, inertia=inertia[m]),
                      observer=replace(cfg.observer, cutoff=cutoff[m]))
        ref = stribeck.simulate(one, 0.02, omega_ref=10.0)
        np.testing.assert_array_equal(out.omega[m], ref.omega)
        np.testing.assert_array_equal(out.tau_ext_hat[m], ref.tau_ext_hat)


@pytest.mark.parametrize("method", ["zoh", "bilinear", "backward_diff"])
@pytest.mark.parametrize("g", [200.0, 3000.0, 5e4])  # the last beyond what the controller accepts (g*ts <= 1)
def test_observer_coefficients_match_closed_forms(method, g):
    jn = 9.1e-5
    a, b_now, b_prev, c = _native.observer_coefficients(jn, g, TS, method)
    x = g * TS
    if method == "zoh":  # dob.rs: the filter without its delay, c = Jn (e^{g ts} - 1)/ts
        assert (a, b_now, b_prev) == (math.exp(-x), -math.expm1(-x), 0.0)
        assert c == pytest.approx(jn * (math.exp(x) - 1) / TS, rel=1e-14)
    else:  # scipy's discretisation of g/(s+g), c = Jn g
        num, den, _ = scipy.signal.cont2discrete(([g], [1.0, g]), TS, method=method)
        np.testing.assert_allclose([b_now, b_prev], np.ravel(num), rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(a, -den[1], rtol=1e-12)
        assert c == jn * g
    with pytest.raises(ValueError, match=r"cutoff = -1 is out of range: must be finite and > 0"):
        _native.observer_coefficients(jn, -1.0, TS, method)


def test_the_controller_runs_the_exported_observer():
    """The DOB replayed by the core equals the exported recursion, to the last bit's neighbourhood."""
    cfg = replace(stribeck.paper_table1(), compensation="dob")
    jn, ktn = cfg.motor.inertia, cfg.motor.torque_constant
    a, b_now, b_prev, c = _native.observer_coefficients(jn, cfg.observer.cutoff, cfg.ts, cfg.observer.method)
    rng = np.random.default_rng(1)
    omega, i_ref = rng.normal(size=200), rng.normal(size=200) * 0.1
    dis, _ = _native.observe(cfg, omega, i_ref)
    y = u_prev = 0.0
    expected = []
    for k in range(200):
        u = ktn * (i_ref[k - 1] if k else 0.0) + c * omega[k]
        y = a * y + b_now * u + b_prev * u_prev
        u_prev = u
        expected.append(y - c * omega[k])
    np.testing.assert_allclose(dis, expected, rtol=1e-12, atol=1e-15)


def test_pid_coefficients_match_closed_forms():
    kp, ki_ts, alpha, beta = _native.pid_coefficients(0.01, 2.0, 1e-5, 1e-3, TS)
    assert (kp, ki_ts) == (0.01, 2.0 * TS)
    assert alpha == 1e-3 / (1e-3 + TS) and beta == 1e-5 / (1e-3 + TS)
    with pytest.raises(ValueError, match=r"kd = -1 is out of range: must be finite and >= 0"):
        _native.pid_coefficients(0.0, 0.0, -1.0, 0.0, TS)


def test_the_analysis_goes_beyond_the_cores_range():
    """linearize builds the loop for any cutoff from the core's formulas (max_stable_cutoff's upper)."""
    cfg = replace(stribeck.paper_table1(), controller="velocity", compensation="dob_rtob")
    fast = replace(cfg, observer=replace(cfg.observer, cutoff=3.0 / cfg.ts))
    with pytest.raises(ValueError, match="observer.cutoff"):
        _native.validate(fast)
    sys = analysis.linearize(fast)
    assert sys.nstates > 0 and np.all(np.isfinite(sys.A))
