"""Divergence is an error, not a NaN trajectory (issue 11, finding 9).

Plants far outside their physical range fail when the config is built,
naming the parameter and its range; an unstable loop stops with a
FloatingPointError that gives the step and its time.
"""

from __future__ import annotations

import math
import re
from dataclasses import replace

import numpy as np
import pytest

import stribeck

LIMIT = 1e30  # the plant's finite range, |theta|, |omega|, |current| (stribeck_batch::guard::STATE_LIMIT)


def motor(cfg, **changes):
    return replace(cfg, motor=replace(cfg.motor, **changes))


# Each value of the issue gave an all-NaN trajectory and no error.
@pytest.mark.parametrize(
    "change, name",
    [
        (lambda c: motor(c, inertia=1e-30), "motor.inertia = 1e-30"),
        (lambda c: replace(c, friction=replace(c.friction, viscous=1e22)), "friction.viscous = 1e22"),
        (lambda c: motor(c, electrical="voltage", resistance=1e22), "motor.resistance = 1e22"),
        (lambda c: motor(c, electrical="voltage", inductance=1e-25), "motor.inductance = 1e-25"),
        (lambda c: motor(c, electrical="voltage", back_emf_constant=1e21), "motor.back_emf_constant = 1e21"),
        (lambda c: motor(c, electrical="lag", current_time_constant=1e-26), "motor.current_time_constant = 1e-26"),
    ],
)
def test_parameters_far_outside_their_physical_range_are_refused(table1, change, name):
    cfg = change(table1)
    with pytest.raises(ValueError, match=re.escape(name) + r" is out of range: must be .*ts/substeps"):
        stribeck.validate(cfg)
    with pytest.raises(ValueError, match=re.escape(name)):
        stribeck.simulate(cfg, 0.01)


def test_the_physical_range_is_relative_to_the_substep(table1):
    """B*h/J <= 1e6 with h = ts/substeps: a stiffer plant needs a finer substep, not a new unit."""
    h = table1.ts / table1.substeps
    viscous = 2e6 * table1.motor.inertia / h
    stiff = replace(table1, friction=replace(table1.friction, viscous=viscous))
    with pytest.raises(ValueError, match=r"friction\.viscous = .* must be <= 1e6\*inertia/\(ts/substeps\)"):
        stribeck.validate(stiff)
    finer = replace(stiff, substeps=4 * table1.substeps)
    stribeck.validate(finer)
    # and the run is the closed form of a stiff viscous rotor: J domega/dt = tau - Tc - B omega
    r = stribeck.simulate(replace(finer, compensation="none"), 0.01, tau_ext=0.05)
    assert r.omega[-1] == pytest.approx((0.05 - table1.friction.coulomb) / viscous, rel=1e-9)


def unstable(cfg):
    """A proportional velocity loop far beyond its stability limit, with no current limit."""
    return replace(cfg, controller="velocity", compensation="none", velocity_pid=stribeck.Pid(kp=1e3),
                   current_limit=None)


def test_an_unstable_loop_raises_with_its_step_and_time(table1):
    cfg = unstable(table1)
    # The loop's closed form: omega[k+1] = (1 - kp*Kt*ts/J) omega[k] + kp*Kt*ts/J * omega_ref
    # (an ideal current source, no friction in motion, a period far shorter than J/B).
    pole = 1 - cfg.velocity_pid.kp * cfg.motor.torque_constant * cfg.ts / cfg.motor.inertia
    short = stribeck.simulate(cfg, 6 * cfg.ts, omega_ref=1.0)
    ratios = short.omega[3:] / short.omega[2:-1]
    np.testing.assert_allclose(ratios, pole, rtol=1e-2)
    # |omega| passes 1e30 at the first k with |omega[1]| |pole|**(k-1) > 1e30
    first = 1 + math.ceil(math.log(LIMIT / abs(short.omega[1])) / math.log(abs(pole)))
    with pytest.raises(FloatingPointError) as info:
        stribeck.simulate(cfg, 1.0, omega_ref=1.0)
    message = str(info.value)
    assert f"at step {first} (t = {first * cfg.ts:.7g} s)" in message
    assert "unstable loop" in message and "with no current_limit" in message
    assert "parameter outside its physical range" in message
    # One step fewer ends at sample first-1, still in range: it runs.
    assert np.isfinite(stribeck.simulate(cfg, (first - 1) * cfg.ts, omega_ref=1.0).omega).all()


@pytest.mark.parametrize("electrical", ["ideal", "lag"])  # the lane kernel, the scalar group loop
def test_a_batch_names_the_diverging_motor(table1, electrical):
    cfg = motor(replace(unstable(table1), velocity_pid=stribeck.Pid(kp=0.01)), electrical=electrical)
    kp = np.full(40, 0.01)
    kp[[21, 33]] = 1e3
    with pytest.raises(FloatingPointError) as single:
        stribeck.simulate(replace(cfg, velocity_pid=stribeck.Pid(kp=1e3)), 1.0, omega_ref=1.0)
    step = str(single.value).split("at step ")[1].split(" ")[0]
    for threads in (1, 2):
        with pytest.raises(FloatingPointError, match=rf"^motor 21 of 40: .* at step {step} "):
            stribeck.simulate_batch(cfg, 1.0, params={"velocity_pid.kp": kp}, omega_ref=1.0, record="metrics",
                                    threads=threads)


def test_stable_batches_are_untouched(table1):
    """The checks only look: metrics of a stable batch equal single runs, bit for bit."""
    inertia = table1.motor.inertia * np.linspace(0.8, 1.2, 20)
    push = stribeck.scenarios.pulse(table1, 0.5, amplitude=0.01, start=0.1, width=0.1)
    b = stribeck.simulate_batch(table1, 0.5, params={"motor.inertia": inertia}, tau_ext=push, signals=["omega"])
    for m in (0, 7, 19):
        one = stribeck.simulate(motor(table1, inertia=inertia[m]), 0.5, tau_ext=push)
        assert np.array_equal(b.omega[m], one.omega)
