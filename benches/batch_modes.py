"""ns per motor-step of ``stribeck.simulate_batch`` for every mode, against the common case.

Usage::

    python benches/batch_modes.py [--motors M] [--steps N] [--repeat R] [--only NAME ...] [--simd LEVEL ...]

The common case is the scenario of ``benches/batch.py``: ``paper_table1()``
as it comes (torque mode, ``"dob_rtob"``, ideal current source, Coulomb +
viscous friction, exact sensor), the inertia spread over +-20 % across ``M``
motors, a 0.01 N*m pulse, ``record="metrics"``, one thread. Each other row
changes one thing of it (a velocity or position loop follows a 10 rad/s
reference or its ramp), so the ratio to the common case is what that mode
costs. The rounds are interleaved (every mode once, then again), so a change
in the machine's load touches every row alike; the table gives the median of
``--repeat`` rounds of ``result.loop_seconds`` (config builds included).
Each mode runs at every SIMD level of the kernel this CPU has (``--simd``;
default: all of ``stribeck._native.SIMD_LEVELS`` but ``"scalar"``), each
level's ratios against its own common case, all in the same rounds.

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


def _target(name, precision, ns, common_ns, level):
    if name.startswith("common"):
        limit = {"avx512": 3.0, "avx2": 6.0}.get(level)
        if limit is None:
            return "(no target for the scalar loop)"
        return f"<= {limit:g} ns: {'met' if ns <= limit else 'missed'}"
    if precision == "f32":
        return f"<= 0.6x f64: {'met' if ns <= 0.6 * common_ns else 'missed'}"
    return f"<= 2x: {'met' if ns <= 2 * common_ns else 'missed'}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--motors", type=int, default=4000)
    ap.add_argument("--steps", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", nargs="*", help="rows whose name contains one of these words (the common case always runs)")
    kernel_levels = [level for level in stribeck._native.SIMD_LEVELS if level != "scalar"][::-1]
    ap.add_argument("--simd", nargs="*", default=kernel_levels or ["scalar"],
                    choices=stribeck._native.SIMD_LEVELS, help="the SIMD levels to run each mode at")
    args = ap.parse_args(argv)
    levels = args.simd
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

    def run(config, precision, kind, level):
        kw = {} if kind is None else {f"{kind}_ref": references[kind]}
        r = stribeck.simulate_batch(config, duration, params={"motor.inertia": inertia}, tau_ext=tau,
                                    record="metrics", threads=1, precision=precision, simd=level, **kw)
        return r.loop_seconds, (r.lane_parallel_motors, r.simd)

    for _, config, precision, kind in modes:  # warm-up, and a bad mode fails before any timing
        run(config, precision, kind, levels[0])
    seconds = {(name, level): [] for name, *_ in modes for level in levels}
    paths = {}
    for _ in range(repeat):
        for name, config, precision, kind in modes:
            for level in levels:
                s, paths[name, level] = run(config, precision, kind, level)
                seconds[name, level].append(s)

    work = motors * steps
    print(f"# simulate_batch per mode: {motors} motors x {steps} steps, record='metrics', 1 thread")
    print()
    print(f"- machine: {platform.machine()} / os.cpu_count() = {os.cpu_count()}, load average "
          f"{os.getloadavg()[0]:.1f}; stribeck {stribeck.__version__} ({stribeck.build_profile})")
    print(f"- median of {repeat} interleaved rounds after a warm-up; ns per motor-step = loop_seconds / (motors x steps)")
    print()
    print(f"- SIMD levels of this CPU: {', '.join(stribeck._native.SIMD_LEVELS)}; columns per level run")
    print()

    def ns(name, level):
        return statistics.median(seconds[name, level]) / work * 1e9

    common = {level: ns(modes[0][0], level) for level in levels}
    head = " | ".join(f"{level}: ns / motor-step | {level}: / common | {level}: target" for level in levels)
    print(f"| mode | precision | path | {head} |")
    print("|---|---|---|" + "---:|---:|---|" * len(levels))
    for name, _, precision, _ in modes:
        ran = {paths[name, level] for level in levels}
        path = ", ".join(sorted("scalar" if n == 0 else lvl if n == motors else f"{n} in {lvl}" for n, lvl in ran))
        cells = " | ".join(f"{ns(name, level):.2f} | {ns(name, level) / common[level]:.2f}x | "
                           f"{_target(name, precision, ns(name, level), common[level], level)}" for level in levels)
        print(f"| {name} | {precision} | {path} | {cells} |")
    if {"avx512", "avx2"} <= set(levels):
        print()
        print(f"- AVX-512 against AVX2, common case: {common['avx512'] / common['avx2']:.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
