"""The IDIM regression of one run: runs from logs or arrays, the differentiating filter, the columns.

Every term of ``gain*u = J a + B v + Tc sgn(v) + offset`` is low-passed once
by the same zero-phase Butterworth (Gautier and Janot's rule: the same
filter on both sides keeps the equation true), the filter's edge transients
are dropped and the rest decimated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, List, Mapping, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

from ..io import Log, _positive, check_signal, check_time
from ._numerics import check_magnitude, check_varies, is_constant

__all__ = ["Run", "Columns", "as_runs", "check_excited", "differentiate", "columns", "full_columns",
           "kept_samples"]


def _butter(cutoff: float, ts: float, order: int) -> np.ndarray:
    """Second-order sections of a Butterworth low-pass at ``cutoff`` Hz."""
    import scipy.signal

    nyquist = 0.5 / ts
    cutoff = _positive("cutoff", cutoff, upper=nyquist, text=f" and below Nyquist ({nyquist:g} Hz)")
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not 1 <= order <= 10:
        raise ValueError(f"order = {order!r} is out of range: must be an integer in [1, 10]")
    sos: np.ndarray = scipy.signal.butter(int(order), cutoff, fs=1.0 / ts, output="sos")
    return sos


def _lowpass(sos: np.ndarray, x: np.ndarray, name: str, order: int) -> np.ndarray:
    import scipy.signal

    if len(x) <= 3 * 2 * len(sos) * 3:
        raise ValueError(f"{name} has {len(x)} samples: too few for a zero-phase filter of order {order}")
    out: np.ndarray = scipy.signal.sosfiltfilt(sos, x)
    return out


def differentiate(
    t: "npt.ArrayLike", position: "npt.ArrayLike", *, cutoff: float, order: int = 4
) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Zero-phase low-pass of a position log, then its first and second derivatives.

    Butterworth of ``order`` at ``cutoff`` Hz run forwards and backwards
    (:func:`scipy.signal.sosfiltfilt`), then central differences.

    Returns
    -------
    position, velocity, acceleration : ndarray
        Filtered position (log units), velocity (units/s), acceleration (units/s^2).
    """
    t = check_time(t)
    q = check_signal("position", position)
    if len(q) != len(t):
        raise ValueError(f"t and position must have one length, got {len(t)} and {len(q)}")
    ts = (t[-1] - t[0]) / (len(t) - 1)
    qf = _lowpass(_butter(cutoff, ts, order), q, "position", order)
    qd = np.gradient(qf, ts)
    return qf, qd, np.gradient(qd, ts)


@dataclass(frozen=True, eq=False)
class Run:
    """One log for the regression: time, position or velocity, drive, gain.

    ``kind`` is ``"position"`` or ``"velocity"``: which one ``signal`` holds.
    """

    t: np.ndarray
    signal: np.ndarray
    kind: str
    drive: np.ndarray
    gain: float
    name: str

    @property
    def ts(self) -> float:
        return float((self.t[-1] - self.t[0]) / (len(self.t) - 1))


def _run(t: Any, position: Any, velocity: Any, drive: Any, gain: Any, name: str) -> Run:
    t = check_time(t)
    if (position is None) == (velocity is None):
        raise ValueError(f"run {name}: give exactly one of position and velocity")
    kind = "position" if position is not None else "velocity"
    signal = check_signal(kind, position if position is not None else velocity)
    u = check_signal("drive", drive)
    for label, x in ((kind, signal), ("drive", u)):
        if len(x) != len(t):
            raise ValueError(f"t and {label} must have one length, got {len(t)} and {len(x)}")
    g = _positive("gain", gain)
    where = f" of {name}" if name != "run 0" else ""
    check_magnitude("time", t, where)
    check_magnitude(kind, signal, where)
    check_magnitude("gain*drive", g * u, where)
    return Run(t=t, signal=signal, kind=kind, drive=u, gain=g, name=name)


def check_excited(runs: Sequence[Run]) -> None:
    """Refuse a run that never moves, or runs whose drive never changes: there is nothing to fit (before,
    garbage or an SVD failure).

    A constant drive ``c`` makes ``J a + B v + Tc sgn(v) + offset = c`` hold for the true parameters and
    for ``(0, 0, 0, c)`` alike, so it is refused only when every run's drive is constant: one such run
    among others that vary still adds information.
    """
    def where(r: Run) -> str:  # a lone run of arrays has no name worth giving
        return f" of {r.name}" if len(runs) > 1 or r.name != "run 0" else ""

    for r in runs:
        check_varies(f"{r.kind}{where(r)}", r.signal, "the log does not move, so no friction or inertia can be "
                     "identified")
    if all(is_constant(r.drive) for r in runs):
        r = runs[0]
        check_varies(f"drive{where(r)}", r.drive,
                     f"{'in every run ' if len(runs) > 1 else ''}with no change of input the parameters are not "
                     f"determined (the fit could be all offset)")


def _is_runs(t: Any) -> bool:
    if isinstance(t, Log):
        return True
    if isinstance(t, (list, tuple)) and t:
        return all(isinstance(x, (Log, Mapping)) or (isinstance(x, (list, tuple)) and len(x) == 3) for x in t)
    return False


def as_runs(t: Any, position: Any, drive: Any, velocity: Any, gain: Optional[float]) -> List[Run]:
    """The runs of an :func:`~stribeck.identify.inverse_dynamics` call.

    ``t`` is a time array (with ``position`` or ``velocity``, and ``drive``),
    a :class:`~stribeck.io.Log`, or a list of logs, ``(t, position, drive)``
    tuples and mappings with keys ``t``, ``drive``, ``position`` or
    ``velocity`` and optionally ``gain`` and ``name``. A log gives its
    ``"position"`` signal (else ``"velocity"``), ``"drive"``, and its
    ``"gain"`` scalar unless ``gain`` is given.
    """
    if not _is_runs(t):
        if drive is None:
            raise ValueError("drive is missing: give t, position (or velocity=) and drive")
        return [_run(t, position, velocity, drive, 1.0 if gain is None else gain, "run 0")]
    if position is not None or drive is not None or velocity is not None:
        raise ValueError("with logs (or a list of runs) as the first argument, position, drive and velocity go in them")
    items: Sequence[Any] = [t] if isinstance(t, Log) else t
    runs = []
    for k, item in enumerate(items):
        if isinstance(item, Log):
            sig = item.signals
            if "drive" not in sig or not ({"position", "velocity"} & set(sig)):
                raise ValueError(f"run {k} ({item.path.name}) must have a 'drive' and a 'position' or 'velocity' "
                                 f"signal; it has {sorted(sig)}")
            g = gain if gain is not None else item.scalars.get("gain", 1.0)
            runs.append(_run(item.t, sig.get("position"), None if "position" in sig else sig["velocity"],
                             sig["drive"], g, item.path.name))
        elif isinstance(item, Mapping):
            unknown = set(item) - {"t", "position", "velocity", "drive", "gain", "name"}
            if unknown or "t" not in item or "drive" not in item:
                raise ValueError(f"run {k} must have keys t, drive and position or velocity (optionally gain, "
                                 f"name); it has {sorted(item)}")
            g = gain if gain is not None else item.get("gain", 1.0)
            runs.append(_run(item["t"], item.get("position"), item.get("velocity"), item["drive"], g,
                             str(item.get("name", f"run {k}"))))
        else:
            runs.append(_run(item[0], item[1], None, item[2], 1.0 if gain is None else gain, f"run {k}"))
    return runs


@dataclass(frozen=True, eq=False)
class Columns:
    """One run's filtered, decimated regression before the offset columns."""

    t: np.ndarray
    W: np.ndarray  # a, v (or v+, v-), sgn(v)
    y: np.ndarray
    v: np.ndarray


def full_columns(run: Run, cutoff: float, order: int, asymmetric: bool, delay: float,
                 signal: Optional[np.ndarray] = None) -> Columns:
    """The filtered regression of one run at every sample; ``signal`` replaces the run's position/velocity."""
    ts = run.ts
    u = run.drive
    if delay:  # the drive acts delay samples after it is logged: u(t - delay*ts), linear interpolation
        grid = np.arange(len(u), dtype=np.float64)
        u = np.interp(grid - delay, grid, u)
    sos = _butter(cutoff, ts, order)
    x = run.signal if signal is None else signal
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused below, by name
        if run.kind == "position":
            v = np.gradient(_lowpass(sos, x, "position", order), ts)
        else:  # the regression written on velocity: the same filter, one derivative fewer
            v = _lowpass(sos, x, "velocity", order)
        a = np.gradient(v, ts)
    for label, z in (("velocity", v), ("acceleration", a)):
        if not np.all(np.isfinite(z)):
            raise ValueError(f"the {label} of {run.name} leaves the float range (the {run.kind} over a sample "
                             f"period of {ts:.3g} s): rescale the {run.kind} or time units")
    sgn = _lowpass(sos, np.sign(v), "position", order)
    y = _lowpass(sos, run.gain * u, "drive", order)
    cols = [a, v] if not asymmetric else [a, np.maximum(v, 0.0), np.minimum(v, 0.0)]
    return Columns(t=run.t, W=np.column_stack(cols + [sgn]), y=y, v=v)


def kept_samples(n: int, cutoff: float, ts: float, decimation: int) -> np.ndarray:
    """Indices left after the filter's edge transients (5 periods of the cutoff at each end) and decimation."""
    edge = min(int(math.ceil(5.0 / (cutoff * ts))), n // 4)
    return np.arange(edge, n - edge, decimation)


def columns(run: Run, cutoff: float, decimation: int, order: int, asymmetric: bool, delay: float,
            min_speed: float, signal: Optional[np.ndarray] = None) -> Columns:
    """The filtered, decimated regression of one run (see :func:`full_columns`)."""
    full = full_columns(run, cutoff, order, asymmetric, delay, signal)
    keep = kept_samples(len(run.t), cutoff, run.ts, decimation)
    keep = keep[np.abs(full.v[keep]) >= min_speed]  # sticking and reversals: the friction law does not hold there
    return Columns(t=full.t[keep], W=full.W[keep], y=full.y[keep], v=full.v[keep])
