#!/usr/bin/env python3
"""The soak of issue 11: 1e9 Q7.24 controller steps and 1e8 closed-loop steps.

Builds the release example ``soak`` (benches/examples/soak.rs) and runs each
workload twice with the same seed. The example checks every step against a
wide-integer reference (command within its limit, the PID sum and the
compensation as ``i64``/``i128`` sums that cannot wrap, no NaN or infinity in
the closed loop) and hashes every output's bits; here the two runs must agree
bit for bit and report no violation.

    python3 benches/soak.py                       # the full soak (minutes)
    python3 benches/soak.py --controller-steps 1e7 --loop-steps 1e6   # a quick one

Exit status 0 when every check passes; the summary is printed as JSON too.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def build() -> Path:
    env = {**os.environ, "CARGO_BUILD_JOBS": os.environ.get("CARGO_BUILD_JOBS", "2")}
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "-p", "stribeck-benches", "--example", "soak"],
        cwd=ROOT,
        check=True,
        env=env,
    )
    return ROOT / "target" / "release" / "examples" / "soak"


def children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run(binary: Path, workload: str, steps: int, seed: int) -> dict:
    done = subprocess.run(
        [str(binary), workload, str(steps), str(seed)], capture_output=True, text=True
    )
    if not done.stdout.strip():
        raise SystemExit(f"soak {workload}: no report (exit {done.returncode}): {done.stderr}")
    report = json.loads(done.stdout.strip().splitlines()[-1])
    report["exit"] = done.returncode
    return report


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controller-steps", type=float, default=1e9)
    parser.add_argument("--loop-steps", type=float, default=1e8)
    parser.add_argument("--seed", type=int, default=11)
    parser.add_argument(
        "--parallel", action="store_true", help="run the two runs of a workload at once (2 cores)"
    )
    args = parser.parse_args()
    binary = build()
    start = time.perf_counter()
    results = {}
    for workload, steps in (("controller", args.controller_steps), ("loop", args.loop_steps)):
        jobs = [(binary, workload, int(steps), args.seed)] * 2
        cpu = children_cpu()
        if args.parallel:
            with ThreadPoolExecutor(2) as pool:
                first, rerun = pool.map(lambda job: run(*job), jobs)
        else:
            first, rerun = (run(*job) for job in jobs)
        # CPU time, not wall time, per step: a shared machine stretches the latter
        cpu = (children_cpu() - cpu) / 2
        results[workload] = {
            "steps": first["steps"],
            "violations": [first["violations"], rerun["violations"]],
            "hash": first["hash"],
            "bit_identical_rerun": first["hash"] == rerun["hash"],
            "seconds": [first["seconds"], rerun["seconds"]],
            "cpu_seconds_per_run": cpu,
            "cpu_ns_per_step": 1e9 * cpu / max(first["steps"], 1),
        }
        r = results[workload]
        print(
            f"{workload:10s} {r['steps']:.3g} steps: violations {r['violations']}, "
            f"hash {r['hash']} ({'identical' if r['bit_identical_rerun'] else 'DIFFERENT'} "
            f"on rerun), {r['seconds'][0]:.1f} s + {r['seconds'][1]:.1f} s wall, "
            f"{r['cpu_seconds_per_run']:.1f} s CPU a run ({r['cpu_ns_per_step']:.1f} ns/step)"
        )
    ok = all(r["bit_identical_rerun"] and r["violations"] == [0, 0] for r in results.values())
    summary = {"ok": ok, "seed": args.seed, "wall_seconds": time.perf_counter() - start, **results}
    print(json.dumps(summary))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
