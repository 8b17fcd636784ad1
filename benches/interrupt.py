"""Delay from Ctrl-C (SIGINT) to ``KeyboardInterrupt`` in long native runs.

Usage::

    python benches/interrupt.py [--repeat R] [--wait S]

Design goal: 0.2 s (issue 11). Each case runs ``R`` times in a fresh child
process: the child starts a run that would last a minute or more and says
so on stdout; the parent waits ``S`` seconds (default 1), writes
``time.monotonic()`` (one clock for every process on the machine) to a file
and sends SIGINT; the child, in ``except KeyboardInterrupt``, reads that
time and prints its delay. Cases: ``simulate`` (a current lag, 10000 plant substeps per
period), ``simulate_batch`` through the lane kernel (1000 motors, metrics,
one thread), and ``simulate_batch`` through the scalar group loop (a
current lag, 16 motors, one recorded signal, two threads), each cold (the
first native call of the process) and warm. tests/test_interrupt.py runs
the same children (imported from it) and asserts only a delay under 1 s.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

# The children and the way they are timed are the test's, so the figure and
# the test measure the same thing.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_interrupt import RUNS, interrupt  # noqa: E402


def delay(run: str, warm: bool, wait: float) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        return interrupt(run, warm, Path(tmp), wait)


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
