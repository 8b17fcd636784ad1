"""Ctrl-C stops long native runs with a KeyboardInterrupt, cold or warm (issue 11, findings 1 and 2).

Each case runs in a child process that starts a run lasting far longer than
the test's patience (tens of seconds of work), announces it on stdout, and
catches ``KeyboardInterrupt``. The parent waits for the announcement, lets the
run go on for a while, writes the time (``time.monotonic``, one clock for
every process on the machine) to a file and sends SIGINT. The child reads
that time when it catches the interrupt and prints its own delay. Before the
fix, simulate ignored SIGINT until the end of the run and the first
simulate_batch of a process turned it into a ``PanicException`` that no
``except`` catches. The design goal, 0.2 s, is measured by
``benches/interrupt.py``; here the delay only has to stay under 1 s so a
loaded machine cannot fail the test.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")

# The runs: a minute of work or more, far longer than the 30 s the parent
# waits, so only Ctrl-C ends them: simulate with 10000 plant substeps per
# period (a current lag: an ideal-current plant at rest takes each period
# in one step), a batch of 1000 motors on one thread through the lane kernel
# (metrics only), and one recording a trace through the scalar group loop
# (`simd="scalar"`; the LuGre plant's 10000 substeps make each period long).
RUNS = {
    "simulate": (
        "stribeck.simulate(replace(cfg, motor=replace(cfg.motor, electrical='lag'), substeps=10000), 15.0)"
    ),
    "simulate_batch": "stribeck.simulate_batch(cfg, 100.0, motors=1000, record='metrics', threads=1)",
    "batch_full": (
        "stribeck.simulate_batch(replace(cfg, friction=replace(cfg.friction, model='lugre', "
        "bristle_stiffness=50.0, bristle_damping=0.05), controller='velocity', compensation='model', "
        "adaptation=stribeck.Adaptation(memory=0.05, speed=5.0), substeps=10000), "
        "1.0, motors=16, signals=['omega'], threads=2, simd='scalar')"
    ),
}

# The child installs Python's own SIGINT handler first: a parent started in the
# background by a shell without job control (as .ci/run starts its Python lane)
# passes SIGINT on ignored, and Python then installs none of its own.
CHILD = """
import signal, sys, time
from dataclasses import replace
import stribeck
signal.signal(signal.SIGINT, signal.default_int_handler)
cfg = stribeck.paper_table1()
if {warm}:
    stribeck.simulate(cfg, 0.01)
    stribeck.simulate_batch(cfg, 0.01, motors=2, record="metrics")
print("start", flush=True)
try:
    {run}
    print("finished without interruption", flush=True)
except KeyboardInterrupt:
    caught = time.monotonic()
    with open({stamp!r}) as f:
        sent = float(f.read())
    print(f"caught KeyboardInterrupt after {{caught - sent:.3f}} s", flush=True)
"""


def interrupt(run: str, warm: bool, tmp_path, wait: float = 1.5) -> float:
    """The child's delay from SIGINT to its ``except KeyboardInterrupt``, s."""
    stamp = tmp_path / "sent"
    code = textwrap.dedent(CHILD).format(warm=warm, run=run, stamp=str(stamp))
    child = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    try:
        assert child.stdout is not None
        assert child.stdout.readline().strip() == "start"
        time.sleep(wait)  # well inside the native call
        stamp.write_text(repr(time.monotonic()))
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
            child.communicate()
    assert child.returncode == 0, err
    assert "PanicException" not in err
    lines = [line for line in out.splitlines() if line.startswith("caught KeyboardInterrupt")]
    assert lines, f"no KeyboardInterrupt caught: stdout {out!r}, stderr {err[-2000:]!r}"
    return float(lines[0].split()[-2])


@pytest.mark.parametrize("warm", [False, True], ids=["cold", "warm"])
@pytest.mark.parametrize("name", ["simulate", "simulate_batch"])
def test_sigint_interrupts_simulate_and_batch(tmp_path, name, warm):
    assert interrupt(RUNS[name], warm, tmp_path) < 1.0


def test_sigint_interrupts_a_recorded_batch_on_the_scalar_loop(tmp_path):
    assert interrupt(RUNS["batch_full"], True, tmp_path, wait=0.5) < 1.0


def test_an_interrupted_run_leaves_the_next_one_bit_identical():
    """After a KeyboardInterrupt the extension still works and gives the same bits."""
    code = textwrap.dedent("""
        import _thread, signal, threading, time
        import numpy as np
        import stribeck
        signal.signal(signal.SIGINT, signal.default_int_handler)  # see CHILD
        cfg = stribeck.paper_table1()
        clean = stribeck.simulate_batch(cfg, 0.5, motors=20, signals=["omega"], threads=2)
        threading.Timer(0.3, _thread.interrupt_main).start()
        try:
            stribeck.simulate_batch(cfg, 100.0, motors=1000, record="metrics", threads=1)
        except KeyboardInterrupt:
            again = stribeck.simulate_batch(cfg, 0.5, motors=20, signals=["omega"], threads=2)
            print(np.array_equal(clean.omega, again.omega))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "True", out.stderr
