"""The core against independent oracles: scipy's discretisations and python-control loops.

Every oracle here is built from the documented difference equations (the
module docs of dob.rs, pid.rs, controller.rs, motor.rs and closed_loop.rs)
with scipy / python-control primitives; nothing from stribeck but the config
values and the function under test is used.
"""

from __future__ import annotations

import dataclasses

import control as ct
import numpy as np
import pytest
import scipy.signal
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import stribeck

METHODS = ("zoh", "bilinear", "backward_diff")
MAX_GTS = {"zoh": 1.0, "bilinear": 1.0, "backward_diff": 0.2}


def rel_err(actual, expected):
    """max |actual - expected| / max |expected|."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    return np.abs(actual - expected).max() / np.abs(expected).max()


# --- 1. low-pass coefficients vs scipy.signal.cont2discrete -------------------


def assert_matches_scipy(g, ts, method):
    num, den = stribeck.lowpass_coefficients(g, ts, method)
    s_num, s_den, _ = scipy.signal.cont2discrete(([g], [1.0, g]), ts, method=method)
    # atol: scipy goes through ss2tf, whose cancellation leaves a few eps
    # *absolute* error (1e-10 relative on b at g*ts = 1e-6; the core is exact there).
    np.testing.assert_allclose(num, np.ravel(s_num), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(den, s_den, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("g, ts", [(200.0, 1e-4), (1.0, 1e-6), (2000.0, 1e-4), (50.0, 1e-3), (0.2, 1.0), (1e4, 1e-5)])
def test_lowpass_matches_scipy(method, g, ts):
    if g * ts > MAX_GTS[method]:
        pytest.skip("outside the method's range")
    assert_matches_scipy(g, ts, method)


@settings(max_examples=300, deadline=None)
@given(
    method=st.sampled_from(METHODS),
    log_gts=st.floats(-6.0, 0.0),
    log_ts=st.floats(-6.0, 0.0),
)
def test_lowpass_matches_scipy_property(method, log_gts, log_ts):
    ts = 10.0**log_ts
    g = 10.0**log_gts / ts
    assume(1e-6 <= g * ts <= MAX_GTS[method])
    assert_matches_scipy(g, ts, method)


# --- 2. the closed loop vs a python-control interconnection -------------------

FAST = stribeck.Pid(kp=0.05, ki=0.5, kd=1e-5, derivative_filter=1e-3)
PAPER = stribeck.paper_table1().velocity_pid
VISCOUS = 2.1e-6 / stribeck.RPM  # Table I, N*m*s/rad


def linear_config(gains, compensation, viscous=0.0):
    return dataclasses.replace(
        stribeck.paper_table1(),
        friction=stribeck.Friction(viscous=viscous),
        friction_model=stribeck.Friction(),
        current_limit=None,
        controller="velocity",
        compensation=compensation,
        velocity_pid=gains,
    )


def loop_oracle(cfg):
    """The discrete loop of the docs, inputs (omega_ref, tau_ext), outputs (omega, i)."""
    ts, J, Kt = cfg.ts, cfg.motor.inertia, cfg.motor.torque_constant
    B = cfg.friction.viscous
    obs, pid = cfg.observer, cfg.velocity_pid
    Jn = J if obs.nominal_inertia is None else obs.nominal_inertia
    Ktn = Kt if obs.nominal_torque_constant is None else obs.nominal_torque_constant
    g = obs.cutoff
    assert obs.method == "zoh"
    z = ct.tf([1.0, 0.0], [1.0], ts)

    # ideal current source, J domega/dt = Kt i + tau - B omega, exact ZOH
    plant = ct.c2d(ct.ss([[-B / J]], [[Kt / J, 1.0 / J]], [[1.0]], [[0.0, 0.0]]), ts, "zoh")
    plant = ct.ss(plant, inputs=["i", "tau"], outputs=["omega"], name="plant")

    # PID: Kp e + Ki ts z/(z-1) e  and  d = alpha d[-1] - beta (y - y[-1]) on the measurement
    tau_d = pid.derivative_filter
    alpha, beta = tau_d / (tau_d + ts), pid.kd / (tau_d + ts)
    parts = [
        plant,
        ct.summing_junction(["r", "-omega"], "e"),
        ct.tf(pid.kp + pid.ki * ts * z / (z - 1), inputs="e", outputs="u_e"),
        ct.tf(-beta * (z - 1) / (z - alpha), inputs="omega", outputs="u_d"),
    ]
    terms = ["u_e", "u_d"]
    if cfg.compensation == "dob":
        # u = Ktn i[k-1] + c omega[k], y = a y[-1] + (1-a) u, tau_hat = y - c omega; current tau_hat/Ktn
        a, c = np.exp(-g * ts), Jn * np.expm1(g * ts) / ts
        F = (1 - a) * z / (z - a)
        parts += [
            ct.tf(F / z, inputs="i", outputs="c_i"),  # Ktn F z^-1 i / Ktn
            ct.tf(c * (F - 1) / Ktn, inputs="omega", outputs="c_w"),
        ]
        terms += ["c_i", "c_w"]
    else:
        assert cfg.compensation == "none"
    parts.append(ct.summing_junction(terms, "i"))
    return ct.interconnect(parts, inplist=["r", "tau"], outlist=["omega", "i"])


def run_both(cfg, steps, case, k0=50):
    r, tau = np.zeros(steps), np.zeros(steps)
    if case == "reference":
        r[k0:] = 10.0  # rad/s
    else:
        tau[k0:] = 0.01  # N*m
    sys = loop_oracle(cfg)
    assert np.abs(sys.poles()).max() < 1.0, "oracle loop unstable"
    resp = ct.forced_response(sys, np.arange(steps) * cfg.ts, np.vstack([r, tau]))
    res = stribeck.simulate(cfg, steps * cfg.ts, omega_ref=r, tau_ext=tau)
    return res, resp.outputs[0], resp.outputs[1]


LOOP_CASES = [
    pytest.param(FAST, "none", "reference", 0.0, 5000, id="fast-none-reference"),
    pytest.param(FAST, "none", "torque", 0.0, 5000, id="fast-none-torque"),
    pytest.param(FAST, "dob", "reference", 0.0, 5000, id="fast-dob-reference"),
    pytest.param(FAST, "dob", "torque", 0.0, 5000, id="fast-dob-torque"),
    pytest.param(FAST, "none", "reference", VISCOUS, 5000, id="fast-none-reference-viscous"),
    pytest.param(FAST, "dob", "reference", VISCOUS, 5000, id="fast-dob-reference-viscous"),
    pytest.param(PAPER, "none", "reference", 0.0, 20000, id="paper-none-reference"),
    pytest.param(PAPER, "none", "torque", 0.0, 20000, id="paper-none-torque"),
    pytest.param(PAPER, "dob", "reference", 0.0, 20000, id="paper-dob-reference"),
    pytest.param(PAPER, "dob", "torque", 0.0, 20000, id="paper-dob-torque"),
]


@pytest.mark.parametrize("gains, compensation, case, viscous, steps", LOOP_CASES)
def test_closed_loop_matches_python_control(gains, compensation, case, viscous, steps):
    cfg = linear_config(gains, compensation, viscous)
    res, omega, i = run_both(cfg, steps, case)
    assert rel_err(res.omega, omega) < 1e-6
    assert rel_err(res.i_ref, i) < 1e-6


def observer_oracle(g, ts, method, Jn, Ktn, i_prev, omega):
    """tau_dis_hat from (i[k-1], omega[k]): F (Ktn i[k-1] + c omega) - c omega."""
    z = ct.tf([1.0, 0.0], [1.0], ts)
    F = ct.sample_system(ct.tf([g], [1.0, g]), ts, method=method)
    if method == "zoh":
        F, c = F * z, Jn * np.expm1(g * ts) / ts  # b_now = 1 - a, b_prev = 0
    else:
        c = Jn * g
    sys = ct.interconnect(
        [
            ct.tf(Ktn * F, inputs="i_prev", outputs="y_i"),
            ct.tf(c * (F - 1), inputs="omega", outputs="y_w"),
            ct.summing_junction(["y_i", "y_w"], "tau_hat"),
        ],
        inplist=["i_prev", "omega"],
        outlist=["tau_hat"],
    )
    T = np.arange(len(omega)) * ts
    return ct.forced_response(sys, T, np.vstack([i_prev, omega])).outputs


@pytest.mark.parametrize("method", METHODS)
def test_observers_match_python_control(method):
    rng = np.random.default_rng(12345)
    n, g, g_r = 3000, 300.0, 700.0
    omega = np.cumsum(rng.normal(0.0, 0.5, n)) + rng.normal(0.0, 0.2, n)
    i_ref = rng.normal(0.0, 0.5, n)
    Jn, Ktn = 1.2e-4, 0.12  # differ from the motor's J, Kt: the nominal ones must be used
    obs = stribeck.Observer(cutoff=g, reaction_cutoff=g, method=method, nominal_inertia=Jn, nominal_torque_constant=Ktn)
    cfg = dataclasses.replace(stribeck.paper_table1(), observer=obs, friction_model=stribeck.Friction())
    i_prev = np.r_[0.0, i_ref[:-1]]  # zero before the log starts

    dis, ext = stribeck.observe(cfg, omega, i_ref)
    expected = observer_oracle(g, cfg.ts, method, Jn, Ktn, i_prev, omega)
    assert rel_err(dis, expected) < 1e-9
    # RTOB with a zero friction model and the same cutoff: minus the DOB
    assert rel_err(-ext, dis) < 1e-14

    # with its own cutoff, the RTOB is minus the DOB of that cutoff
    cfg_r = dataclasses.replace(cfg, observer=dataclasses.replace(obs, reaction_cutoff=g_r))
    _, ext_r = stribeck.observe(cfg_r, omega, i_ref)
    assert rel_err(-ext_r, observer_oracle(g_r, cfg.ts, method, Jn, Ktn, i_prev, omega)) < 1e-9
