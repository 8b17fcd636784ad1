"""f32 against f64, and determinism."""

from dataclasses import replace

import numpy as np
import pytest

import stribeck
from stribeck import scenarios

# Stated bounds: on the paper's scenarios an f32 controller keeps the speed
# within 1e-4 of the f64 run's peak speed (measured: 6e-6), and the current
# command within 1e-3 of its peak (measured: 2e-4, at the instant the rotor
# sticks after the second pulse, whose timing f32 rounding shifts slightly).
SPEED_BOUND = 1e-4
CURRENT_BOUND = 1e-3


def paper_runs(config):
    single = scenarios.pulse(config, 3.0)
    two_way = scenarios.pulse_train(config, 4.0, period=2.0)
    return [(3.0, single), (4.0, two_way)]


def test_f32_controller_tracks_f64(table1):
    for cfg in (table1, replace(table1, controller="velocity", velocity_pid=stribeck.Pid(kp=0.05, ki=0.5))):
        for duration, tau in paper_runs(cfg):
            a = stribeck.simulate(cfg, duration, tau_ext=tau, precision="f64")
            b = stribeck.simulate(cfg, duration, tau_ext=tau, precision="f32")
            peak = np.max(np.abs(a.omega))
            assert np.max(np.abs(a.omega - b.omega)) <= SPEED_BOUND * peak
            assert np.max(np.abs(a.i_ref - b.i_ref)) <= CURRENT_BOUND * np.max(np.abs(a.i_ref))
            assert not np.array_equal(a.i_ref, b.i_ref), "f32 must really run in f32"


def test_reruns_are_bit_identical(table1):
    cfg = replace(
        table1,
        sensor=stribeck.Sensor(counts_per_revolution=4096, velocity="difference", current_noise=1e-3, seed=7),
    )
    tau = scenarios.pulse(cfg, 1.0)
    for precision in ("f64", "f32"):
        a = stribeck.simulate(cfg, 1.0, tau_ext=tau, precision=precision)
        b = stribeck.simulate(cfg, 1.0, tau_ext=tau, precision=precision)
        for name in ("omega", "theta", "i_ref", "tau_dis_hat", "tau_ext_hat", "tau_fric"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name
    c = stribeck.simulate(replace(cfg, sensor=replace(cfg.sensor, seed=8)), 1.0, tau_ext=tau)
    assert not np.array_equal(a.omega, c.omega), "the seed must matter"


def test_noise_has_the_requested_spread(table1):
    cfg = replace(table1, compensation="none", friction=stribeck.Friction(),
                  sensor=stribeck.Sensor(velocity_noise=0.5, seed=3))
    r = stribeck.simulate(cfg, 2.0)
    # the rotor does not move (no torque): the measured speed is the noise
    assert np.std(r.omega_meas) == np.float64(np.std(r.omega_meas))
    assert abs(np.std(r.omega_meas) - 0.5) < 0.02
    assert np.all(r.omega == 0.0)


# Stated bound for the Q7.24 controller: speed within 0.5 % of the f64 run's
# peak on the paper's scenarios (measured: 1.4e-4 on the single pulse).
Q_SPEED_BOUND = 5e-3


def test_fixed_point_controller_tracks_f64(table1):
    for duration, tau in paper_runs(table1):
        a = stribeck.simulate(table1, duration, tau_ext=tau)
        q = stribeck.simulate(table1, duration, tau_ext=tau, precision="q")
        peak = np.max(np.abs(a.omega))
        assert np.max(np.abs(a.omega - q.omega)) <= Q_SPEED_BOUND * peak
        # Q7.24 values: the command is a whole multiple of the current resolution
        lsb = table1.current_limit * 2.0**-24
        steps = q.i_ref / lsb
        np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)


def test_fixed_point_needs_a_current_limit_and_fitting_ranges(table1):
    with pytest.raises(ValueError, match=r"current_limit = inf .*fixed point needs a current limit"):
        stribeck.simulate(replace(table1, current_limit=None), 0.01, precision="q")
    with pytest.raises(ValueError, match=r"ranges\.speed = -1"):
        stribeck.simulate(replace(table1, ranges=stribeck.Ranges(speed=-1.0)), 0.01, precision="q")
    # a speed range so large that the zero-speed band or Jn*g*speed/torque overflow Q7.24
    wide = replace(table1, ranges=stribeck.Ranges(speed=1e5))
    with pytest.raises(ValueError, match=r"friction_model\.zero_speed_band = 0\.1 .*ranges\.speed / 4096"):
        stribeck.simulate(wide, 0.01, precision="q")
    wide = replace(wide, friction=replace(wide.friction, zero_speed_band=100.0))
    with pytest.raises(ValueError, match=r"observer\.cutoff = .*fits the number type"):
        stribeck.simulate(wide, 0.01, precision="q")
    # f64 ignores the ranges
    stribeck.simulate(replace(table1, ranges=stribeck.Ranges(speed=1e5)), 0.01)


def test_fixed_point_controller_steps_like_the_simulation(table1):
    tau = scenarios.pulse(table1, 0.3)
    r = stribeck.simulate(table1, 0.3, tau_ext=tau, precision="q")
    c = stribeck.Controller(table1, precision="q")
    current = [c.step(w).current for w in r.omega_meas]
    assert np.array_equal(np.array(current), r.i_ref)
    dis, ext = stribeck.observe(table1, r.omega_meas, r.i_ref, precision="q")
    assert np.array_equal(dis, r.tau_dis_hat) and np.array_equal(ext, r.tau_ext_hat)
