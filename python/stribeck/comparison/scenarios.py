"""The tasks a comparison runs, each with a loop tuned for it and the metrics it reports.

Every scenario takes a plant (a :class:`stribeck.Config`: motor, friction,
the controller's friction model, observer, sensor) and a
:class:`~stribeck.comparison.compensators.Compensator`, sets its own loop
and input, simulates, and returns :class:`Outcome`: metric values (SI
units, see :data:`METRICS`) and a decimated trace for the figures. Every
compensator runs under the same loop, so only the compensation differs.

The loops (Table I's PID is a 1.5 rad/s loop, far too slow to compare
anything): a velocity PI of 50 rad/s bandwidth with its zero at 12.5 rad/s
(:func:`stribeck.analysis.tune_velocity_pid` with ``integral=True``), and
for the position tasks a position PI of 10 rad/s with its zero at 2.5 rad/s
around it (:func:`stribeck.analysis.tune_position_pid`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable, Dict, Mapping, Tuple

import numpy as np

from .. import _native
from .. import scenarios as signals
from .._config import Config
from .._simulate import SimulationResult, simulate
from ..analysis.tuning import tune_position_pid, tune_velocity_pid
from . import metrics
from .compensators import Compensator

__all__ = ["Metric", "METRICS", "Outcome", "Scenario", "SCENARIOS"]

VELOCITY_BANDWIDTH = 50.0  # rad/s
POSITION_BANDWIDTH = 10.0  # rad/s
#: |omega| at or below this is stuck, above it moving, rad/s (the plant holds exactly 0 while stuck).
STUCK_SPEED = 1e-3
TRACE_POINTS = 1500


@dataclass(frozen=True)
class Metric:
    """What a number in the table means: ``unit`` and a precise ``definition``; lower is better."""

    name: str
    unit: str
    definition: str


METRICS: Dict[str, Metric] = {m.name: m for m in (
    Metric("rms_speed_error", "rad/s", "rms of omega_ref - omega over the whole run (metrics.rms)"),
    Metric("max_speed_error", "rad/s", "max |omega_ref - omega| over the whole run (metrics.peak)"),
    Metric("stuck_time_per_reversal", "s",
           f"time with |omega| <= {STUCK_SPEED} rad/s while omega_ref != 0, per sign change of omega_ref "
           "(metrics.stuck_time_per_reversal)"),
    Metric("rms_current", "A", "control effort: rms of the current command i_ref over the run (both axes pooled "
                               "in the circle test) (metrics.control_effort)"),
    Metric("coulomb_hat_error", "1", "adaptive compensators only: largest relative error of the adapted Coulomb "
                                     "friction (both directions) at the end of the run against the plant's"),
    Metric("max_position_error", "rad", "max |theta_ref - theta| over the hold window"),
    Metric("hunting_amplitude", "rad", "half the peak-to-peak position error over the hold window when the rotor "
                                       "hunts (two slips in one direction), else 0 (metrics.hunting)"),
    Metric("hunting_period", "s", "mean time between successive slips in one direction; None without hunting"),
    Metric("max_glitch", "rad", "largest quadrant glitch: max |e_r - median e_r| within 1/8 revolution after "
                                "an axis reversal, e_r the radial error (metrics.quadrant_glitches)"),
    Metric("glitch_heights", "rad", "the four glitches in reversal order: y at 0, x at 1/4, y at 1/2, x at 3/4 "
                                    "of the evaluated revolution"),
    Metric("rms_contour_error", "rad", "rms of the radial error over the evaluated revolution"),
    Metric("impulse_error", "1", "|1 - impulse_kept|: how far from a free inertia"),
    Metric("impulse_kept", "1", "J omega / impulse 0.2 s after the pulse (metrics.impulse_kept)"),
    Metric("coast_drift", "1", "|omega(end) - omega(0.2 s after the pulse)| / (impulse/J): speed lost or "
                               "gained while coasting"),
)}


@dataclass(frozen=True)
class Outcome:
    """One scenario run under one compensator: ``metrics`` (name to value, see :data:`METRICS`;
    lists for per-reversal values) and ``trace`` (decimated signals for the figures)."""

    metrics: Mapping[str, object]
    trace: Dict[str, np.ndarray]


@dataclass(frozen=True)
class Scenario:
    """A task: ``run(plant, compensator) -> Outcome``; the winner is the lowest ``primary`` metric
    and ``mechanism`` is the metric the report quotes to say why."""

    name: str
    description: str
    primary: str
    mechanism: str
    run: Callable[[Config, Compensator], Outcome]


def velocity_loop(plant: Config) -> Config:
    """``plant`` under the comparison's velocity PI (50 rad/s, zero at 12.5 rad/s)."""
    pid = tune_velocity_pid(plant, bandwidth=VELOCITY_BANDWIDTH, integral=True)
    return replace(plant, controller="velocity", velocity_pid=pid)


def position_loop(plant: Config) -> Config:
    """``plant`` under the position PI (10 rad/s, zero at 2.5 rad/s) around the velocity PI."""
    inner = velocity_loop(plant)
    return replace(inner, controller="position", position_pid=tune_position_pid(inner, bandwidth=POSITION_BANDWIDTH))


def _decimate(t: np.ndarray, **signals_: np.ndarray) -> Dict[str, np.ndarray]:
    step = max(1, t.size // TRACE_POINTS)
    return {"t": t[::step].copy(), **{k: np.asarray(v)[::step].copy() for k, v in signals_.items()}}


def _slow_sine(plant: Config, comp: Compensator) -> Outcome:
    cfg = comp.apply(velocity_loop(plant))
    duration = 20.0  # four periods, eight reversals
    ref = signals.sine(cfg, duration, amplitude=0.5, frequency=0.2)
    r = simulate(cfg, duration, omega_ref=ref)
    e = ref - r.omega
    out = {
        "rms_speed_error": metrics.rms(e),
        "max_speed_error": metrics.peak(e),
        "stuck_time_per_reversal": metrics.stuck_time_per_reversal(r.t, r.omega, ref, stuck_speed=STUCK_SPEED),
        "rms_current": metrics.control_effort(r.i_ref),
    }
    if cfg.adaptation is not None:
        resolved = _native.resolve(cfg)  # the plant's Coulomb torques, negative one defaulted by the core
        true = (resolved["friction.coulomb"], resolved["friction.coulomb_negative"])
        out["coulomb_hat_error"] = max(abs(r.coulomb_hat[-1] / true[0] - 1), abs(r.coulomb_hat_negative[-1] / true[1] - 1))
    return Outcome(out, _decimate(r.t, omega_ref=ref, omega=r.omega, i_ref=r.i_ref))


def _hunting(plant: Config, comp: Compensator) -> Outcome:
    cfg = comp.apply(position_loop(plant))
    # s: some limit cycles start only after the integrator has crept for several seconds
    # (dob on Table I: about 10 s), and the slowest have periods near 9 s
    duration, hold = 40.0, 10.0
    ref = signals.step(cfg, duration, amplitude=1.0, start=0.1)
    r = simulate(cfg, duration, theta_ref=ref)
    e = ref - r.theta
    k = int(round(hold / cfg.ts))
    # a slip must travel more than two counts of a 17-bit encoder: sensor noise makes twitches, not hunting
    h = metrics.hunting(r.t[k:], e[k:], r.omega[k:], moving_speed=STUCK_SPEED, min_travel=1e-4)
    return Outcome({
        "max_position_error": metrics.peak(e[k:]),
        "hunting_amplitude": h.amplitude,
        "hunting_period": h.period,
        "rms_current": metrics.control_effort(r.i_ref),
    }, _decimate(r.t[k:], error=e[k:], omega=r.omega[k:], i_ref=r.i_ref[k:]))  # the hold window


CIRCLE_RADIUS, CIRCLE_PERIOD = 1.0, 4.0  # rad, s: 1.57 rad/s peak axis speed


def _circle(plant: Config, comp: Compensator) -> Outcome:
    cfg = comp.apply(position_loop(plant))
    radius, period = CIRCLE_RADIUS, CIRCLE_PERIOD
    w = 2 * math.pi / period
    duration = 2 * period + period / 8  # a run-in revolution, the evaluated one, the last glitch window
    t = np.arange(cfg.steps(duration)) * cfg.ts
    # both axes start at rest at the origin; centre (0, radius); x reverses at 1/4 and 3/4 of a turn, y at 0, 1/2
    x = simulate(cfg, duration, theta_ref=radius * np.sin(w * t), omega_ref=radius * w * np.cos(w * t))
    y = simulate(cfg, duration, theta_ref=radius * (1 - np.cos(w * t)), omega_ref=radius * w * np.sin(w * t))
    k0, k1 = int(round(period / cfg.ts)), int(round(2 * period / cfg.ts))
    reversals = [period * (1 + q / 4) for q in range(4)]
    glitches = metrics.quadrant_glitches(t[k0:], x.theta[k0:], y.theta[k0:], center=(0.0, radius), radius=radius,
                                         reversals=reversals, window=period / 8)
    e_r = np.hypot(x.theta, y.theta - radius) - radius
    return Outcome({
        "max_glitch": float(glitches.max()),
        "glitch_heights": [float(g) for g in glitches],
        "rms_contour_error": metrics.rms(e_r[k0:k1]),
        "rms_current": metrics.control_effort(np.concatenate((x.i_ref, y.i_ref))),
    }, _decimate(t[k0:k1], x=x.theta[k0:k1], y=y.theta[k0:k1], radial_error=e_r[k0:k1]))


PULSE_AMPLITUDE, PULSE_START, PULSE_WIDTH = 0.01, 0.1, 0.1  # N*m, s, s (paper Figs. 10-11)


def _pulses(plant: Config, comp: Compensator) -> Outcome:
    cfg = comp.apply(replace(plant, controller="none"))
    duration = 3.0
    tau = signals.pulse(cfg, duration, amplitude=PULSE_AMPLITUDE, start=PULSE_START, width=PULSE_WIDTH)
    r: SimulationResult = simulate(cfg, duration, tau_ext=tau)
    free = PULSE_AMPLITUDE * PULSE_WIDTH / cfg.motor.inertia  # rad/s
    after = float(r.omega[int(round((PULSE_START + PULSE_WIDTH + 0.2) / cfg.ts))])
    kept = metrics.impulse_kept(after, cfg.motor.inertia, PULSE_AMPLITUDE * PULSE_WIDTH)
    return Outcome({
        "impulse_error": abs(1.0 - kept),
        "impulse_kept": kept,
        "coast_drift": abs(float(r.omega[-1]) - after) / free,
        "rms_current": metrics.control_effort(r.i_ref),
    }, _decimate(r.t, tau_ext=tau, omega=r.omega, i_ref=r.i_ref))


SCENARIOS: Tuple[Scenario, ...] = (
    Scenario("slow_sine", "velocity PI (50 rad/s), a 0.5 rad/s, 0.2 Hz speed sine through zero for 20 s",
             "rms_speed_error", "stuck_time_per_reversal", _slow_sine),
    Scenario("hunting", "position PI (10 rad/s) around the velocity PI, a 1 rad set-point at 0.1 s held to 40 s; "
             "hold window from 10 s", "max_position_error", "hunting_amplitude", _hunting),
    Scenario("circle", f"two axes (X-Y table, identical motors) under the position loop with speed feedforward, "
             f"a {CIRCLE_RADIUS:g} rad circle in {CIRCLE_PERIOD:g} s; the second revolution evaluated",
             "max_glitch", "max_glitch", _circle),
    Scenario("pulses", "torque mode (no speed loop), a 0.01 N*m, 0.1 s external pulse on the rotor at rest "
             "(paper Figs. 10-11)", "impulse_error", "impulse_kept", _pulses),
)
