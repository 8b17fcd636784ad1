"""What recording costs, against NumPy writing the same bytes (shared by benches/simulate.py and batch.py).

The runs are interleaved (one of each per round, ``repeat`` rounds) so that
a machine whose load changes over the minute shifts every column alike, and
medians are quoted:

- ``none``: the loop with nothing recorded (``signals=[]`` for
  ``simulate``, ``record="metrics"`` for ``simulate_batch``);
- ``four`` and ``all``: the same loop recording :data:`FOUR` or every signal
  (``result.loop_seconds``: the Rust loop, whose first touch of the fresh
  ``numpy.empty`` arrays is inside it);
- ``copyto four`` / ``copyto all``: ``np.copyto`` from one pre-made array
  into as many fresh ``np.empty`` arrays of the same shape, allocation
  included: the time NumPy needs to write the same number of bytes.

The ratio ``(recording - none) / copyto`` is what recording adds beyond the
loop, in units of that memory time (target: at most 1.5). It is formed in
each round from that round's own runs and the median over rounds is the
figure: on a shared machine whose speed jumps between rounds (the loop alone
was measured at 52 and at 90 ns a step within one run), a ratio of medians
taken from different rounds moves by a factor of several, a paired one far
less. The ratio of the medians is printed too.
"""

from __future__ import annotations

import statistics
import time
from typing import Callable, Dict, List, Sequence, Tuple

import numpy as np

import stribeck

#: The four signals of the "four" runs: speed, command and both observers.
FOUR = ("omega", "i_ref", "tau_dis_hat", "tau_ext_hat")
TARGET = 1.5


def _copyto(shape: Tuple[int, ...], count: int, source: np.ndarray) -> float:
    """Seconds to fill ``count`` fresh arrays of ``shape`` from ``source`` (freed after the clock stops)."""
    t0 = time.perf_counter()
    arrays = [np.empty(shape) for _ in range(count)]
    for a in arrays:
        np.copyto(a, source)
    seconds = time.perf_counter() - t0
    del arrays
    return seconds


def measure(run: Callable[[Sequence[str]], float], shape: Tuple[int, ...], repeat: int) -> Dict[str, List[float]]:
    """Seconds of each kind of run (see the module docs), ``repeat`` interleaved rounds after a warm-up.

    ``run(signals)`` runs the loop recording ``signals`` (``()``: nothing) and
    returns its loop seconds, its result already freed.
    """
    every = stribeck.batch.SIGNALS
    source = np.random.default_rng(0).standard_normal(shape)
    kinds = {
        "none": lambda: run(()),
        "four": lambda: run(FOUR),
        "all": lambda: run(every),
        "copyto four": lambda: _copyto(shape, len(FOUR), source),
        "copyto all": lambda: _copyto(shape, len(every), source),
    }
    for fn in kinds.values():
        fn()
    times: Dict[str, List[float]] = {k: [] for k in kinds}
    for _ in range(repeat):
        for k, fn in kinds.items():
            times[k].append(fn())
    return times


def report(times: Dict[str, List[float]], work: int, unit: str, none_label: str) -> Dict[str, float]:
    """Prints the table of medians (ns per ``unit``) and the ratios; returns the ratios."""
    med = {k: statistics.median(v) for k, v in times.items()}
    ns = {k: v / work * 1e9 for k, v in med.items()}
    count = {"four": len(FOUR), "all": len(stribeck.batch.SIGNALS)}
    print(f"| run | ns / {unit} (median of {len(times['none'])}) | all runs (ns / {unit}) |")
    print("|---|---:|---|")
    labels = {"none": none_label, "four": f"recording {count['four']} signals ({', '.join(FOUR)})",
              "all": f"recording all {count['all']} signals",
              "copyto four": f"np.copyto of the same bytes ({count['four']} arrays)",
              "copyto all": f"np.copyto of the same bytes ({count['all']} arrays)"}
    for k, label in labels.items():
        runs = ", ".join(f"{t / work * 1e9:.1f}" for t in times[k])
        print(f"| {label} | {ns[k]:.2f} | {runs} |")
    print()
    ratios = {}
    for k in ("four", "all"):
        added = ns[k] - ns["none"]
        paired = sorted((r - n) / c for r, n, c in zip(times[k], times["none"], times[f"copyto {k}"]))
        ratios[k] = statistics.median(paired)
        quartiles = statistics.quantiles(paired, n=4) if len(paired) > 1 else [paired[0]] * 3
        verdict = "meets" if ratios[k] <= TARGET else "misses"
        print(f"- {count[k]} signals: ratio {ratios[k]:.2f} (median over rounds of (recording - loop) / "
              f"np.copyto, each round its own; quartiles {quartiles[0]:.2f} ... {quartiles[2]:.2f}; "
              f"{verdict} the target <= {TARGET}); from the medians: recording adds {added:.2f} ns / {unit}, "
              f"np.copyto takes {ns[f'copyto {k}']:.2f}, ratio {added / ns[f'copyto {k}']:.2f}")
    return ratios
