"""stribeck.identify: steady-state detection, the velocity sweep, friction fits, inverse dynamics.

Oracles: the simulated motor's true friction, closed forms, scipy.stats.linregress,
and the published EMPS / HSM150 figures when ../shared/data is beside the clone.
"""

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.stats
from hypothesis import example, given, settings
from hypothesis import strategies as st

import stribeck
from stribeck import identify, io, scenarios

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
TABLE1 = stribeck.paper_table1()
TC, B = TABLE1.friction.coulomb, TABLE1.friction.viscous
NOISY = stribeck.Sensor(counts_per_revolution=10000, velocity="difference", velocity_filter_cutoff=1000.0,
                        current_noise=0.01, seed=1)


def rel(a, b):
    return abs(a / b - 1.0)


# --- steady state ------------------------------------------------------------------------------


@pytest.mark.parametrize("tol", [1e-2, 1e-3])
def test_steady_state_of_an_exponential_is_found_once_the_drift_is_within_tolerance(tol):
    T, A, W, ts = 0.1, 3.0, 0.5, 1e-3
    t = np.arange(0, 3.0, ts)
    x = A * (1 - np.exp(-t / T))
    found = identify.find_steady_state(t, x, 2 * x, window=W, tolerance=tol)
    # the spread of the block means is about A exp(-s/T)(1 - exp(-7W/8T)); within tol*mean the
    # remaining distance to A is at most tol*A/(1 - exp(-7W/8T)), and it is found within a quarter window
    assert abs(found.speed - A) <= 1.05 * tol * A / (1 - math.exp(-7 * W / (8 * T)))
    assert found.torque == pytest.approx(2 * found.speed, rel=1e-12)
    assert found.start <= T * math.log(1 / tol) + W / 4 + 1e-9
    assert identify.find_steady_state(t, x, x, window=W, tolerance=tol, start=found.start + 0.3).start >= found.start


def test_noise_widens_the_bound_but_a_ramp_or_a_missed_reference_is_never_steady():
    rng = np.random.default_rng(7)
    t = np.arange(0, 4.0, 1e-3)
    level = 1.0 - np.exp(-t / 0.2)
    noisy = level + rng.normal(0, 0.05, t.size)
    found = identify.find_steady_state(t, noisy, noisy, window=1.0, tolerance=1e-3)
    n = 1000
    assert abs(found.torque - 1.0) < 4 * 0.05 / math.sqrt(n) + 1e-3 + math.exp(-found.start / 0.2)
    assert found.torque_sem == pytest.approx(0.05 / math.sqrt(n), rel=0.3)
    assert identify.find_steady_state(t, t, t, window=0.5, tolerance=1e-3) is None
    assert identify.find_steady_state(t, level, level, window=0.5, tolerance=1e-3, reference=2.0) is None
    with pytest.raises(ValueError, match=r"window = 0\.01 is out of range: must hold at least 64 samples"):
        identify.find_steady_state(t, level, level, window=0.01)
    with pytest.raises(ValueError, match="one length"):
        identify.find_steady_state(t, level[:-1], level, window=1.0)


# --- velocity sweep (paper section IV, Fig. 2) --------------------------------------------------


def check_sweep(sweep, friction, bound):
    fit = sweep.fit()
    assert sweep.converged.all()
    for name in ("coulomb", "viscous", "coulomb_negative", "viscous_negative"):
        true = getattr(friction, name)
        true = getattr(friction, name.replace("_negative", "")) if true is None else true
        assert rel(fit[name], true) < bound, (name, fit[name], true)
    return fit


def test_sweep_recovers_table1_within_half_a_percent_with_ideal_sensors():
    sweep = identify.velocity_sweep(TABLE1, progress=False)
    assert sweep.reference.size == 2 * (15 + 6)  # +-100..1500 rpm and +-1, 2, 5, 10, 20, 50 rpm
    fit = check_sweep(sweep, TABLE1.friction, 0.005)
    # each point is the friction at the speed it held (the DOB as a torque sensor, eq. 9)
    np.testing.assert_allclose(sweep.torque, TABLE1.friction.torque(sweep.speed), rtol=1e-3)
    assert fit.r_squared > 0.9999


def test_sweep_within_three_percent_with_a_quantised_encoder_and_current_noise():
    check_sweep(identify.velocity_sweep(replace(TABLE1, sensor=NOISY), progress=False), TABLE1.friction, 0.03)


SPEEDS = np.array([-1500.0, -800.0, -400.0, -100.0, 100.0, 400.0, 800.0, 1500.0]) * stribeck.RPM


@settings(max_examples=12, deadline=None)
@given(
    tc=st.floats(1e-3, 2e-2), b=st.floats(1e-6, 1e-4),
    tc_n=st.floats(1e-3, 2e-2), b_n=st.floats(1e-6, 1e-4),
    inertia=st.floats(2e-5, 5e-4),
)
def test_sweep_recovers_drawn_asymmetric_friction(tc, b, tc_n, b_n, inertia):
    friction = stribeck.Friction(coulomb=tc, viscous=b, coulomb_negative=tc_n, viscous_negative=b_n)
    cfg = replace(TABLE1, motor=replace(TABLE1.motor, inertia=inertia), friction=friction, current_limit=None)
    check_sweep(identify.velocity_sweep(cfg, SPEEDS, progress=False), friction, 0.005)


def test_sweep_shows_a_stribeck_curve_and_the_stribeck_fit_recovers_it():
    friction = stribeck.Friction(coulomb=0.004, static=0.006, viscous=2e-5, stribeck_velocity=2.0)
    sweep = identify.velocity_sweep(replace(TABLE1, friction=friction), progress=False)
    slow = np.abs(sweep.speed) < 0.5
    assert np.all(np.abs(sweep.torque[slow]) > 0.0055)  # near the breakaway level at 1-2 rpm
    fit = sweep.fit("stribeck")
    for name, true in (("coulomb", 0.004), ("static", 0.006), ("viscous", 2e-5), ("stribeck_velocity", 2.0),
                       ("stribeck_exponent", 2.0), ("static_negative", 0.006)):
        assert rel(fit[name], true) < 0.01, name
    cfg = fit.to_config(TABLE1)
    assert cfg.friction_model.static == pytest.approx(fit["static"])
    assert cfg.friction_model.zero_speed_band == TABLE1.friction.zero_speed_band
    stribeck.validate(cfg)


def test_sweep_refuses_zero_speed_and_wrong_types():
    with pytest.raises(ValueError, match="non-zero speeds"):
        identify.velocity_sweep(TABLE1, [0.0, 1.0])
    with pytest.raises(ValueError, match=r"settle = -1 is out of range"):
        identify.velocity_sweep(TABLE1, [1.0], settle=-1)
    with pytest.raises(TypeError, match="pid must be a stribeck.Pid"):
        identify.velocity_sweep(TABLE1, [1.0], pid=0.1)
    with pytest.raises(TypeError, match="config must be a stribeck.Config"):
        identify.velocity_sweep(None)


# --- fit_friction ------------------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(
    tc=st.floats(1e-4, 1.0), b=st.floats(0.0, 1e-2), tc_n=st.floats(1e-4, 1.0), b_n=st.floats(0.0, 1e-2),
    ratio=st.floats(1.05, 3.0), ws=st.floats(0.5, 20.0), delta=st.floats(0.6, 3.5),
)
def test_exact_points_give_the_law_back(tc, b, tc_n, b_n, ratio, ws, delta):
    w = np.r_[-np.geomspace(0.1, 200.0, 25), np.geomspace(0.1, 200.0, 25)]
    f = stribeck.Friction(coulomb=tc, viscous=b, coulomb_negative=tc_n, viscous_negative=b_n)
    fit = identify.fit_friction(w, f.torque(w))
    np.testing.assert_allclose(fit.values, [tc, b, tc_n, b_n], rtol=1e-9, atol=1e-12)
    assert fit.r_squared == pytest.approx(1.0, abs=1e-12)
    s = stribeck.Friction(coulomb=tc, static=ratio * tc, viscous=b, stribeck_velocity=ws, stribeck_exponent=delta)
    fit = identify.fit_friction(w, s.torque(w), model="stribeck", asymmetric=False)
    np.testing.assert_allclose([fit["coulomb"], fit["static"], fit["stribeck_velocity"], fit["stribeck_exponent"]],
                               [tc, ratio * tc, ws, delta], rtol=1e-4)
    np.testing.assert_allclose(fit.predict(w), s.torque(w), rtol=1e-7, atol=1e-9 * tc)


def test_standard_errors_match_scipy_linregress():
    rng = np.random.default_rng(3)
    w = np.linspace(5.0, 150.0, 40)
    tau = 0.004 + 2e-5 * w + rng.normal(0, 2e-4, w.size)
    fit = identify.fit_friction(w, tau, asymmetric=False)  # one direction: tau = Tc + B w, a straight line
    ref = scipy.stats.linregress(w, tau)
    assert fit["coulomb"] == pytest.approx(ref.intercept, rel=1e-10)
    assert fit["viscous"] == pytest.approx(ref.slope, rel=1e-10)
    assert fit.error("coulomb") == pytest.approx(ref.intercept_stderr, rel=1e-8)
    assert fit.error("viscous") == pytest.approx(ref.stderr, rel=1e-8)
    assert fit.r_squared == pytest.approx(ref.rvalue**2, rel=1e-10)
    np.testing.assert_allclose(fit.residuals, tau - (ref.intercept + ref.slope * w), atol=1e-15)


def test_fit_friction_refusals():
    w = np.array([-2.0, -1.0, 1.0, 2.0])
    with pytest.raises(ValueError, match="model = 'lugre' is not known"):
        identify.fit_friction(w, w, model="lugre")
    with pytest.raises(ValueError, match="one length"):
        identify.fit_friction(w, w[:3])
    with pytest.raises(ValueError, match=r"1 distinct non-zero values for omega > 0: .* needs at least 2"):
        identify.fit_friction([-2.0, -1.0, 1.0, 0.0], [1.0, 1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="must be finite"):
        identify.fit_friction(w, [1.0, np.nan, 1.0, 1.0])
    with pytest.raises(TypeError, match="asymmetric must be a bool"):
        identify.fit_friction(w, w, asymmetric="yes")
    with pytest.raises(KeyError, match="'static' is not a parameter"):
        identify.fit_friction(w, w)["static"]


# --- inverse dynamics --------------------------------------------------------------------------


def excite(inertia, friction, duration=4.0):
    """A velocity loop tracking two sines on the simulated motor: position and current logs."""
    kt = TABLE1.motor.torque_constant
    kp = inertia * 80.0 / kt
    cfg = replace(TABLE1, motor=replace(TABLE1.motor, inertia=inertia), friction=friction, controller="velocity",
                  compensation="none", velocity_pid=stribeck.Pid(kp=kp, ki=10 * kp), current_limit=None)
    ref = (scenarios.sine(cfg, duration, amplitude=30, frequency=1.0)
           + scenarios.sine(cfg, duration, amplitude=15, frequency=3.7, phase=1.0))
    return stribeck.simulate(cfg, duration, omega_ref=ref)


def test_inverse_dynamics_is_exact_on_a_linear_motor():
    r = excite(9.1e-5, stribeck.Friction(viscous=2e-5))
    fit = identify.inverse_dynamics(r.t, r.theta, r.i_ref, gain=0.134, delay=0.5)
    assert fit["inertia"] == pytest.approx(9.1e-5, rel=1e-5)
    assert fit["viscous"] == pytest.approx(2e-5, rel=1e-3)
    assert abs(fit["coulomb"]) < 1e-7 and abs(fit["offset"]) < 1e-7
    assert fit.relative_error < 1e-4
    assert fit.decimation == 5 and fit.cutoff == pytest.approx(500.0)


@settings(max_examples=10, deadline=None)
@given(inertia=st.floats(3e-5, 3e-4), b=st.floats(1e-5, 1e-4), tc=st.floats(1e-3, 1e-2))
@example(inertia=3e-5, b=1e-5, tc=0.0098)  # viscous torque ~3 % of the friction: B is off by 0.58 %
def test_inverse_dynamics_recovers_drawn_parameters(inertia, b, tc):
    r = excite(inertia, stribeck.Friction(coulomb=tc, viscous=b))
    # where the rotor sticks at a reversal friction is not Tc sgn(v): leave out the slowest samples
    fit = identify.inverse_dynamics(r.t, r.theta, r.i_ref, gain=0.134, delay=0.5, min_speed=0.5)
    assert rel(fit["inertia"], inertia) < 1e-3
    assert rel(fit["coulomb"], tc) < 5e-3
    # B alone is ill-conditioned where B*v is a small part of the friction (small B, large Tc):
    # bound the error of the viscous torque at the rms speed against the friction there, and B loosely
    v_rms = float(np.sqrt(np.mean(r.omega**2)))
    assert abs(fit["viscous"] - b) * v_rms < 5e-4 * (tc + b * v_rms)
    assert rel(fit["viscous"], b) < 2e-2
    everything = identify.inverse_dynamics(r.t, r.theta, r.i_ref, gain=0.134, delay=0.5)
    assert len(everything.t) > len(fit.t)
    assert fit.validate(r.t, r.theta, r.i_ref) == pytest.approx(fit.relative_error, rel=1e-12)
    cfg = fit.to_config()
    assert cfg.motor.inertia == fit["inertia"] and cfg.motor.torque_constant == 0.134
    assert cfg.friction.coulomb == pytest.approx(fit["coulomb"] + fit["offset"])
    stribeck.validate(cfg)


def test_inverse_dynamics_refusals():
    t = np.arange(1000) * 1e-3
    q = np.sin(t)
    with pytest.raises(ValueError, match=r"cutoff_hz = 600(\.0)? is out of range: must be finite and > 0 and below Nyq"):
        identify.inverse_dynamics(t, q, q, cutoff_hz=600.0)
    with pytest.raises(ValueError, match=r"gain = 0 is out of range"):
        identify.inverse_dynamics(t, q, q, gain=0)
    with pytest.raises(ValueError, match=r"decimation = 0 is out of range"):
        identify.inverse_dynamics(t, q, q, decimation=0)
    with pytest.raises(ValueError, match=r"delay = -1 is out of range"):
        identify.inverse_dynamics(t, q, q, delay=-1)
    with pytest.raises(ValueError, match=r"min_speed = -1 is out of range"):
        identify.inverse_dynamics(t, q, q, min_speed=-1)
    with pytest.raises(ValueError, match="t and drive must have one length"):
        identify.inverse_dynamics(t, q, q[:-1])
    with pytest.raises(ValueError, match="not evenly sampled"):
        identify.inverse_dynamics(np.r_[t[:500], t[500:] + 0.5e-3], q, q)


# --- real data ---------------------------------------------------------------------------------


def emps(name):
    return io.load_log(DATA / "EMPS" / name, {"position": "qm", "drive": "vir", "gain": "gtau"})


@pytest.mark.skipif(not (DATA / "EMPS").is_dir(), reason="../shared/data is not beside the clone")
def test_emps_fit_is_plausible_precise_and_cross_validates():
    est, val = emps("DATA_EMPS.mat"), emps("DATA_EMPS_PULSES.mat")
    fit = identify.inverse_dynamics(est.t, est["position"], est["drive"], gain=est["gain"])
    # Janot, Gautier, Brunot (2019): M about 95 kg, Fv about 200 N s/m, Fc about 20 N, offset about -3 N
    assert 85 < fit["inertia"] < 105 and 150 < fit["viscous"] < 250
    assert 15 < fit["coulomb"] < 25 and -5 < fit["offset"] < -1
    assert np.all(fit.relative_stderr < 0.02)
    assert fit.condition_number < 10
    assert fit.relative_error < 0.1
    assert fit.validate(val.t, val["position"], val["drive"]) < 0.10
    # the identified machine replays through the core's observers: with its own friction law removed,
    # the RTOB sees little (the model's residual), against the drive force
    cfg = fit.to_config()
    _, v, _ = identify.differentiate(est.t, est["position"], cutoff=fit.cutoff)
    _, ext = stribeck.observe(cfg, v, est["drive"])
    force = est["gain"] * est["drive"]
    assert np.sqrt(np.mean(ext[100:-100] ** 2)) < 0.2 * np.sqrt(np.mean(force**2))


@pytest.mark.skipif(not (DATA / "HSM150").is_dir(), reason="../shared/data is not beside the clone")
def test_hsm150_steady_states_give_a_plausible_asymmetric_law():
    speed, torque = [], []
    for path in sorted((DATA / "HSM150" / "Identification").glob("idf_*.mat")):
        log = io.load_log(path, {"speed": "data:3", "torque": "data:5"}, time="data:0")
        for start, stop in ((0.0, 10.0), (10.0, 20.0)):  # before and after the torque step at 10 s
            found = identify.find_steady_state(log.t, log["speed"], log["torque"], window=2.0, tolerance=0.01,
                                               start=start, stop=stop)
            if found is not None:
                speed.append(found.speed)
                torque.append(found.torque)
    assert len(speed) >= 20
    fit = identify.fit_friction(speed, torque)
    # catalog B = 7.03e-5 N m s/rad; the characteristic is strongly asymmetric (PROVENANCE.md)
    assert 5e-5 < fit["viscous"] < 1e-4 and fit.error("viscous") < 0.2 * fit["viscous"]
    assert 0.02 < fit["coulomb"] < 0.06 and 0.02 < fit["coulomb_negative"] < 0.05
    assert fit["coulomb"] > fit["coulomb_negative"]
    assert fit.r_squared > 0.99
