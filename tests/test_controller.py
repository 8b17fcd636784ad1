"""The stateful Controller is the very controller simulate() runs."""

from dataclasses import replace

import numpy as np
import pytest

import stribeck
from stribeck import scenarios


def velocity_config(table1):
    return replace(
        table1,
        controller="velocity",
        compensation="dob_rtob",
        velocity_pid=stribeck.Pid(kp=0.05, ki=0.5, kd=1e-5, derivative_filter=1e-3),
    )


@pytest.mark.parametrize("precision", ["f64", "f32"])
def test_stepping_reproduces_the_simulation(table1, precision):
    cfg = velocity_config(table1)
    duration = 0.5
    ref = scenarios.step(cfg, duration, amplitude=20.0, start=0.05)
    tau = scenarios.pulse(cfg, duration, amplitude=-0.005, start=0.2, width=0.1)
    r = stribeck.simulate(cfg, duration, omega_ref=ref, tau_ext=tau, precision=precision)
    c = stribeck.Controller(cfg, precision=precision)
    out = [c.step(w, theta=th, omega_ref=wr) for w, th, wr in zip(r.omega_meas, r.theta_meas, ref)]
    current = np.array([o.current for o in out])
    assert np.array_equal(current, r.i_ref)
    assert np.array_equal(np.array([o.tau_dis_hat for o in out]), r.tau_dis_hat)
    parts = np.array([[o.p, o.i, o.d, o.compensation] for o in out])
    np.testing.assert_allclose(parts.sum(axis=1), current, atol=1e-6 if precision == "f32" else 1e-12)


def test_reset_returns_to_rest(table1):
    cfg = velocity_config(table1)
    c = stribeck.Controller(cfg)
    first = c.step(1.0, omega_ref=2.0)
    for _ in range(100):
        c.step(1.5, omega_ref=2.0)
    c.reset()
    assert c.step(1.0, omega_ref=2.0) == first


def test_configure_swaps_gains_without_a_bump(table1):
    cfg = velocity_config(table1)
    c = stribeck.Controller(cfg)
    for _ in range(2000):
        before = c.step(5.0, omega_ref=5.0)  # at the setpoint: p = 0
    c.configure(replace(cfg, velocity_pid=replace(cfg.velocity_pid, kp=0.2)))
    after = c.step(5.0, omega_ref=5.0)
    assert after.current == pytest.approx(before.current, abs=1e-9)
    assert c.config.velocity_pid.kp == 0.2


def test_observe_replays_the_simulated_observers(table1):
    cfg = velocity_config(table1)
    ref = scenarios.sine(cfg, 0.3, amplitude=10.0, frequency=5.0)
    r = stribeck.simulate(cfg, 0.3, omega_ref=ref)
    dis, ext = stribeck.observe(cfg, r.omega_meas, r.i_ref)
    assert np.array_equal(dis, r.tau_dis_hat)
    assert np.array_equal(ext, r.tau_ext_hat)
