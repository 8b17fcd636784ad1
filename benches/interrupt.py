"""Delay from Ctrl-C (SIGINT) to ``KeyboardInterrupt`` in long native runs.

Usage::

    python benches/interrupt.py [--repeat R] [--wait S]

Design goal: 0.2 s (issue 11). Each case runs ``R`` times in a fresh child
process: the child starts a run that would last a minute or more and says
so on stdout; the parent waits ``S`` seconds (default 1), writes
``time.monotonic()`` (one clock for every process on the machine) to a file
and sends SIGINT; the child, in ``except KeyboardInterrupt``, reads that
time and prints its delay. Cases: ``simulate`` (10000 plant substeps per
period), ``simulate_batch`` through the lane kernel (1000 motors, metrics,
one thread), and ``simulate_batch`` through the scalar group loop (a
current lag, 16 motors, one recorded signal, two threads), each cold (the
first native call of the process) and warm. tests/test_interrupt.py runs
the same children and asserts only a delay under 1 s.
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time

RUNS = {
    "simulate": "stribeck.simulate(replace(cfg, substeps=10000), 15.0)",
    "simulate_batch (kernel)": "stribeck.simulate_batch(cfg, 100.0, motors=1000, record='metrics', threads=1)",
    "simulate_batch (scalar, full)": (
        "stribeck.simulate_batch(replace(cfg, motor=replace(cfg.motor, electrical='lag'), substeps=10000), "
        "1.0, motors=16, signals=['omega'], threads=2)"
    ),
}

CHILD = """
import time
from dataclasses import replace
import stribeck
cfg = stribeck.paper_table1()
if {warm}:
    stribeck.simulate(cfg, 0.01)
    stribeck.simulate_batch(cfg, 0.01, motors=2, record="metrics")
print("start", flush=True)
try:
    {run}
    print("finished", flush=True)
except KeyboardInterrupt:
    caught = time.monotonic()
    with open({stamp!r}) as f:
        print(caught - float(f.read()), flush=True)
"""


def delay(run: str, warm: bool, wait: float) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        stamp = os.path.join(tmp, "sent")
        code = textwrap.dedent(CHILD).format(warm=warm, run=run, stamp=stamp)
        child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
        try:
            assert child.stdout is not None and child.stdout.readline().strip() == "start"
            time.sleep(wait)
            with open(stamp, "w") as f:
                f.write(repr(time.monotonic()))
            child.send_signal(signal.SIGINT)
            out, _ = child.communicate(timeout=120)
        finally:
            if child.poll() is None:
                child.kill()
        return float(out.split()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--wait", type=float, default=1.0)
    args = ap.parse_args()
    print(f"# SIGINT -> KeyboardInterrupt, {args.repeat} runs per case, signal {args.wait} s into the run\n")
    print("| run | process | median (ms) | max (ms) |")
    print("|---|---|---:|---:|")
    for name, run in RUNS.items():
        for warm in (False, True):
            ms = [1e3 * delay(run, warm, args.wait) for _ in range(args.repeat)]
            print(f"| {name} | {'warm' if warm else 'cold'} | {statistics.median(ms):.1f} | {max(ms):.1f} |",
                  flush=True)


if __name__ == "__main__":
    main()
