"""ns per motor-step of ``stribeck.simulate_batch`` for every mode, against the common case.

Usage::

    python benches/batch_modes.py [--motors M] [--steps N] [--repeat R] [--only NAME ...]

The common case is the scenario of ``benches/batch.py``: ``paper_table1()``
as it comes (torque mode, ``"dob_rtob"``, ideal current source, Coulomb +
viscous friction, exact sensor), the inertia spread over +-20 % across ``M``
motors, a 0.01 N*m pulse, ``record="metrics"``, one thread. Each other row
changes one thing of it (a velocity or position loop follows a 10 rad/s
reference or its ramp), so the ratio to the common case is what that mode
costs. The rounds are interleaved (every mode once, then again), so a change
in the machine's load touches every row alike; the table gives the median of
``--repeat`` rounds of ``result.loop_seconds`` (config builds included).

Issue #13's targets, one core, 4000 motors x 1e4 steps: the common case at
most 6 ns (AVX2) or 3 ns (AVX-512); every other mode at most 2x the common
case; f32 lanes at most 0.6x the f64 time. The "target" column says whether
each row meets its own; "path" says whether the motors ran in the lane-parallel
kernel (``BatchResult.lane_parallel_motors``) or in the scalar group loop.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
from dataclasses import replace

import numpy as np

import stribeck
from stribeck import Friction, Sensor

REFERENCE_SPEED = 10.0  # rad/s, for the velocity and position loops


def _modes(base):
    """(name, config, precision, reference kind) for each row; the first is the common case."""
    f = base.friction
    lugre = replace(f, model="lugre", bristle_stiffness=50.0, bristle_damping=0.05)
    velocity = replace(base, controller="velocity", compensation="dob_rtob")
    return [
        ("common case (torque mode, dob_rtob)", base, "f64", None),
        ("velocity PID + dob_rtob", velocity, "f64", "omega"),
        ("position PID + dob_rtob", replace(base, controller="position"), "f64", "theta"),
        ("compensation dob", replace(base, compensation="dob"), "f64", None),
        ("compensation model", replace(base, compensation="model"), "f64", None),
        ("Stribeck friction (plant and model)", replace(base, friction=replace(f, static=1.5 * f.coulomb)), "f64",
         None),
        ("asymmetric friction", replace(base, friction=replace(f, coulomb_negative=0.8 * f.coulomb,
                                                                viscous_negative=1.2 * f.viscous)), "f64", None),
        ("LuGre plant", replace(base, friction=lugre), "f64", None),
        ("LuGre plant + lugre compensation", replace(base, friction=lugre, compensation="lugre"), "f64", None),
        ("velocity PID + lugre, demand rule", replace(velocity, friction=lugre, compensation="lugre",
                                                      low_speed="demand"), "f64", "omega"),
        ("velocity PID + model, demand rule", replace(velocity, compensation="model", low_speed="demand"), "f64",
         "omega"),
        ("velocity PID + dob_rtob, reference rule", replace(velocity, low_speed="reference"), "f64", "omega"),
        ("velocity PID + model, adaptation", replace(velocity, compensation="model",
                                                    adaptation=stribeck.Adaptation(memory=0.05, speed=5.0)),
         "f64", "omega"),
        ("current loop lag", replace(base, motor=replace(base.motor, electrical="lag")), "f64", None),
        ("voltage plant", replace(base, motor=replace(base.motor, electrical="voltage")), "f64", None),
        ("sensor noise", replace(base, sensor=Sensor(velocity_noise=1e-3, current_noise=1e-4)), "f64", None),
        ("encoder + speed difference", replace(base, sensor=Sensor(counts_per_revolution=4096,
                                                                 velocity="difference")), "f64", None),
        ("computation delay", replace(base, sensor=Sensor(computation_delay=True)), "f64", None),
        ("f32 (common case)", base, "f32", None),
        ("Q7.24 (common case)", base, "q", None),
    ]


def _target(name, precision, ns, common_ns):
    if name.startswith("common"):
        return "<= 6 (AVX2) / 3 (AVX-512) ns: " + ("met (AVX2)" if ns <= 6 else "missed")
    if precision == "f32":
        return f"<= 0.6x f64: {'met' if ns <= 0.6 * common_ns else 'missed'}"
    return f"<= 2x: {'met' if ns <= 2 * common_ns else 'missed'}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--motors", type=int, default=4000)
    ap.add_argument("--steps", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", nargs="*", help="rows whose name contains one of these words (the common case always runs)")
    args = ap.parse_args(argv)
    motors, steps, repeat = args.motors, args.steps, max(1, args.repeat)
    base = stribeck.paper_table1()
    duration = steps * base.ts
    inertia = base.motor.inertia * np.linspace(0.8, 1.2, motors)
    tau = stribeck.scenarios.pulse(base, duration)
    references = {
        "omega": stribeck.scenarios.step(base, duration, amplitude=REFERENCE_SPEED),
        "theta": stribeck.scenarios.ramp(base, duration, slope=REFERENCE_SPEED),
    }
    modes = _modes(base)
    if args.only:
        modes = modes[:1] + [m for m in modes[1:] if any(w.lower() in m[0].lower() for w in args.only)]

    def run(config, precision, kind):
        kw = {} if kind is None else {f"{kind}_ref": references[kind]}
        r = stribeck.simulate_batch(config, duration, params={"motor.inertia": inertia}, tau_ext=tau,
                                    record="metrics", threads=1, precision=precision, **kw)
        return r.loop_seconds, r.lane_parallel_motors

    for _, config, precision, kind in modes:  # warm-up, and a bad mode fails before any timing
        run(config, precision, kind)
    seconds = {name: [] for name, *_ in modes}
    lanes = {}
    for _ in range(repeat):
        for name, config, precision, kind in modes:
            s, lanes[name] = run(config, precision, kind)
            seconds[name].append(s)

    work = motors * steps
    print(f"# simulate_batch per mode: {motors} motors x {steps} steps, record='metrics', 1 thread")
    print()
    print(f"- machine: {platform.machine()} / os.cpu_count() = {os.cpu_count()}, load average "
          f"{os.getloadavg()[0]:.1f}; stribeck {stribeck.__version__} ({stribeck.build_profile})")
    print(f"- median of {repeat} interleaved rounds after a warm-up; ns per motor-step = loop_seconds / (motors x steps)")
    print()
    common = statistics.median(seconds[modes[0][0]]) / work * 1e9
    simd = stribeck._native.SIMD_KERNEL or "none"
    print(f"| mode | precision | path (lane-parallel kernel: {simd}) | ns / motor-step (median) | / common case "
          "| target |")
    print("|---|---|---|---:|---:|---|")
    for name, _, precision, _ in modes:
        ns = statistics.median(seconds[name]) / work * 1e9
        path = "kernel" if lanes[name] == motors else "scalar" if lanes[name] == 0 else f"{lanes[name]} in kernel"
        print(f"| {name} | {precision} | {path} | {ns:.2f} | {ns / common:.2f}x | {_target(name, precision, ns, common)} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
