"""A longer fuzz of ``io.load_log`` and ``stribeck identify`` over mutated real logs.

Usage::

    python benches/fuzz_io.py [--examples N] [--seed S]

Runs the properties of ``tests/test_fuzz_io.py`` (the same strategies and
checks; CI runs them with 60/60/12 derandomized examples) with ``N`` examples
each for the two load_log properties and ``N/4`` for the command line
(default 2000), from fresh random seeds unless ``--seed`` is given. Needs
``../shared/data`` beside the clone. Prints the executions per outcome (a
checked log, a ValueError naming the file; exit 0 with a fit.json, exit 2 with
one line naming the log), the kinds of error met, and pytest's verdict: a
counterexample, shrunk by hypothesis, is a failure found.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", type=int, default=2000, help="examples per load_log property")
    parser.add_argument("--seed", type=int, default=None, help="hypothesis seed (default: random)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        report = Path(tmp) / "report.json"
        env = {**os.environ, "STRIBECK_FUZZ_EXAMPLES": str(args.examples), "STRIBECK_FUZZ_RANDOM": "1",
               "STRIBECK_FUZZ_REPORT": str(report)}
        command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(ROOT / "tests/test_fuzz_io.py"),
                   "-W", "ignore::DeprecationWarning"]  # hypothesis' own reporting warns on some setups
        if args.seed is not None:
            command += [f"--hypothesis-seed={args.seed}"]
        started = time.perf_counter()
        done = subprocess.run(command, cwd=ROOT, env=env)
        seconds = time.perf_counter() - started
        found = json.loads(report.read_text()) if report.exists() else {"outcomes": {}, "errors": {}}
    print(f"\nfuzz_io: {seconds:.0f} s, pytest exit {done.returncode} "
          f"({'no failure found' if done.returncode == 0 else 'FAILURE FOUND: see the counterexample above'})")
    for outcome, count in found["outcomes"].items():
        print(f"  {count:7d}  {outcome}")
    print(f"  {len(found['errors'])} kinds of error; the most common:")
    for kind, count in list(found["errors"].items())[:15]:
        print(f"  {count:7d}  {kind}")
    return done.returncode


if __name__ == "__main__":
    sys.exit(main())
