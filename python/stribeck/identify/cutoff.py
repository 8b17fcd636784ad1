"""The derivative filter's cutoff: its choice by cross-validation, and the fit's sensitivity to it.

The rule (``inverse_dynamics(..., cutoff="auto")``): candidates on a log grid
from rate/200 to rate/10 (5 to 100 Hz at 1 kHz); for each, the fit is made
with some data held out and judged on how well it predicts the held-out
drive torque, ``gain*u`` low-passed at the *highest* candidate (one target for
every candidate, so a low cutoff cannot win by smoothing its own target). The
data held out are each run in turn (several runs), or each fifth of a single
run. The candidate with the least held-out error wins.

Too low a cutoff smooths away the acceleration the inertia is seen through;
too high a one lets the differentiated position noise into the regressor,
which biases the inertia towards zero (errors in variables) and adds noise to
the prediction: the held-out error is large at both ends.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Mapping, Sequence, Tuple

import numpy as np

from ._numerics import column_norms
from .identifiability import Solution
from .pooled import Options, quantities, solve_runs
from .regression import Run, _butter, _lowpass, full_columns, kept_samples

__all__ = ["CutoffChoice", "CutoffSensitivity", "choose_cutoff", "sensitivity"]

#: Candidates per decade of the grid.
PER_DECADE = 6


@dataclass(frozen=True)
class CutoffChoice:
    """The cross-validated cutoff.

    Attributes
    ----------
    cutoff : float
        The choice, Hz.
    candidates, errors : ndarray
        The grid (Hz) and each candidate's held-out relative error.
    folds : int
        Runs (or fifths of one run) held out in turn.
    """

    cutoff: float
    candidates: np.ndarray
    errors: np.ndarray
    folds: int


def choose_cutoff(
    runs: Sequence[Run],
    *,
    order: int = 4,
    asymmetric: bool = False,
    delay: float = 0.0,
    min_speed: float = 0.0,
    offset: str = "shared",
) -> CutoffChoice:
    """Cross-validate the cutoff over rate/200 ... rate/10 (see the module docs).

    ``runs`` are :class:`stribeck.identify.regression.Run` (as
    :func:`~stribeck.identify.regression.as_runs` makes them); the other
    arguments are those of :func:`~stribeck.identify.inverse_dynamics`.
    """
    rate = min(1.0 / r.ts for r in runs)
    high = rate / 10.0
    decades = np.log10(20.0)
    candidates = high / np.logspace(decades, 0.0, int(round(PER_DECADE * decades)) + 1)
    # one set of samples for every candidate: the lowest cutoff's edges, the highest one's decimation
    keeps = []
    targets = []
    for r in runs:
        keep = kept_samples(len(r.t), candidates[0], r.ts, max(1, int(1.0 / (4.0 * r.ts * high))))
        keeps.append(keep)
        u = r.drive if not delay else np.interp(np.arange(len(r.drive)) - delay, np.arange(len(r.drive)), r.drive)
        targets.append(_lowpass(_butter(high, r.ts, order), r.gain * u, "drive", order)[keep])
    if len(runs) > 1:
        folds = [[k] for k in range(len(runs))]
    else:
        folds = [[k] for k in range(5)]
    errors = np.array([_held_out_error(runs, keeps, targets, c, order, asymmetric, delay, min_speed, offset,
                                       len(folds)) for c in candidates])
    best = int(np.nanargmin(errors)) if np.isfinite(errors).any() else len(candidates) // 2
    return CutoffChoice(cutoff=float(candidates[best]), candidates=candidates, errors=errors, folds=len(folds))


def _held_out_error(runs: Sequence[Run], keeps: Sequence[np.ndarray], targets: Sequence[np.ndarray], cutoff: float,
                    order: int, asymmetric: bool, delay: float, min_speed: float, offset: str,
                    n_folds: int) -> float:
    """Held-out relative error of one candidate.

    Each fold's fit is the minimum-norm least-squares solution of the other
    folds' normal equations (columns scaled to unit size first): where the
    training data cannot separate two parameters, every solution predicts the
    same on data of the same kind, so no regrouping is needed here. A
    per-run offset is removed by centring each run (the within estimator),
    which also refits it to a held-out run.
    """
    blocks: List[Tuple[int, np.ndarray, np.ndarray, np.ndarray]] = []  # (fold, W, y_fit, y_target)
    for k, (r, keep, target) in enumerate(zip(runs, keeps, targets)):
        full = full_columns(r, cutoff, order, asymmetric, delay)
        moving = np.abs(full.v[keep]) >= min_speed
        W, y, target = full.W[keep][moving], full.y[keep][moving], target[moving]
        if offset == "shared":
            W = np.column_stack([W, np.ones(len(y))])
        else:
            W, y, target = W - W.mean(axis=0), y - y.mean(), target - target.mean()
        if len(runs) > 1:
            blocks.append((k, W, y, target))
        else:
            for f, idx in enumerate(np.array_split(np.arange(len(y)), n_folds)):
                blocks.append((f, W[idx], y[idx], target[idx]))
    scale = column_norms(np.vstack([b[1] for b in blocks]))  # without squaring a 1e160 column
    scale[scale == 0] = 1.0
    grams = [((b[1] / scale).T @ (b[1] / scale), (b[1] / scale).T @ b[2]) for b in blocks]
    squared, total = 0.0, 0.0
    for f in range(n_folds):
        train = [g for b, g in zip(blocks, grams) if b[0] != f]
        if not train:
            continue
        G = sum(g[0] for g in train)
        h = sum(g[1] for g in train)
        theta = np.linalg.pinv(G, rcond=1e-10, hermitian=True) @ h
        for b in blocks:
            if b[0] == f:
                squared += float(np.sum((b[3] - (b[1] / scale) @ theta) ** 2))
                total += float(np.sum(b[3] ** 2))
    return float(np.sqrt(squared / total)) if total > 0 else float("nan")


@dataclass(frozen=True)
class CutoffSensitivity:
    """The fit repeated at other cutoffs, a factor of 4 either way (those below 0.9 Nyquist).

    Attributes
    ----------
    cutoffs : ndarray
        Hz, including the fit's own.
    values : ndarray, shape (len(cutoffs), len(names))
        Each parameter at each cutoff (NaN where not determined).
    quantities : mapping of str to ndarray
        Each parameter, determined combination and Coulomb level at each cutoff.
    spread : mapping of str to float
        Largest ``|value(c)/value(cutoff) - 1|`` over the cutoffs, per
        quantity (NaN where not determined).
    """

    cutoffs: np.ndarray
    values: np.ndarray
    quantities: Mapping[str, np.ndarray]
    spread: Mapping[str, float]


def sensitivity(runs: Sequence[Run], opt: Options, names: Tuple[str, ...], solution: Solution) -> CutoffSensitivity:
    """The pooled fit ``solution`` (made at ``opt.cutoff``) repeated at 1/4, 1/2, 2 and 4 times its cutoff."""
    nyquist = min(0.5 / r.ts for r in runs)
    cutoffs = [opt.cutoff * f for f in (0.25, 0.5, 1.0, 2.0, 4.0) if opt.cutoff * f < 0.9 * nyquist]
    own = quantities(solution, names)
    rows = []
    for c in cutoffs:
        if c == opt.cutoff:
            rows.append(own)
            continue
        o = Options(**{**opt.__dict__, "cutoff": c})
        try:
            rows.append(quantities(solve_runs([o.columns(r) for r in runs], names, o)[0], names))
        except ValueError:  # too few samples left at this cutoff
            rows.append({})
    table = {n: np.array([row.get(n, np.nan) for row in rows]) for n in own}
    spread = {}
    for n, series in table.items():
        with np.errstate(invalid="ignore", divide="ignore"):
            change = np.abs(series / own[n] - 1.0)
        spread[n] = float(np.nanmax(change)) if np.isfinite(change).any() else float("nan")
    values = np.column_stack([table[n] for n in names])
    return CutoffSensitivity(cutoffs=np.array(cutoffs), values=values, quantities=table, spread=spread)
