"""Inverse dynamic model identification (IDIM-LS, IDIM-IV) from one or several motion logs.

Zero-phase low-pass of the position before differentiating, the same filter
on every regressor column, decimation, linear least squares on the
parameters the data determine (Gautier and Janot); several runs share the
physical parameters, each may have its own offset.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, List, Mapping, Optional, Tuple, Union

import numpy as np

from .._config import Config, Friction, Motor, Observer
from ..io import _positive
from .closed_loop import iv_refine
from .cutoff import CutoffChoice, CutoffSensitivity, choose_cutoff, sensitivity as cutoff_sensitivity
from .identifiability import CONDITION_LIMIT, Combination, IdentifiabilityWarning, Solution
from .pooled import OFFSETS, Options, levels, relative_error, solve_runs, stack
from .regression import Columns, as_runs, check_excited, differentiate

__all__ = ["InverseDynamicsFit", "CutoffSensitivity", "differentiate", "inverse_dynamics"]

_METHODS = ("ls", "iv")


@dataclass(frozen=True, eq=False)
class InverseDynamicsFit:
    """Fit of ``J a = gain*u - B v - Tc sgn(v) - offset`` (IDIM-LS or IDIM-IV), on one run or several.

    Attributes
    ----------
    names : tuple of str
        ``("inertia", "viscous", "coulomb", "offset")``, with
        ``"viscous_negative"`` after ``"viscous"`` when asymmetric and
        ``offset_0``, ``offset_1``, ... for a per-run offset.
    values, stderr : ndarray
        Estimates and standard errors: inertia in kg*m^2 (kg), viscous in
        N*m*s/rad (N*s/m), Coulomb and offset in N*m (N). NaN for a
        parameter the data do not determine (see ``reasons``).
    reasons : mapping of str to str
        Why each NaN parameter is not determined.
    combinations : tuple of Combination
        What the data determine instead (e.g. ``coulomb + offset`` for
        runs in one direction), with standard errors.
    levels : mapping of str to (float, float)
        ``coulomb_positive`` and ``coulomb_negative``: the Coulomb level
        per direction (``coulomb +- offset`` for a shared offset), value and
        standard error, NaN when not determined.
    condition_number : float
        Of the regression matrix with its columns scaled to unit norm (so it
        does not depend on units), all columns; ``inf`` when rank deficient.
    kept_condition_number : float
        The same for the columns actually solved: the unit-scaled matrix
        whose SVD gives the fit, so it is the same in any
        units.
    relative_error : float
        ``||y - W theta|| / ||y||`` on the filtered, decimated regression.
    cross_validation : tuple of float
        Per run, the relative error on it of a least-squares fit to the
        other runs (a per-run offset refitted to it; NaN where the others do
        not determine it); empty for one run.
    sensitivity : CutoffSensitivity or None
    cutoff_choice : CutoffChoice or None
        With ``cutoff="auto"``: the candidates and their held-out errors.
    t, torque, fitted : ndarray
        Decimated time (s), filtered ``gain*u`` and the model's torque, the
        runs one after another; ``run`` says which run each sample is from.
    run : ndarray of int
    run_names : tuple of str
    cutoff : float
        Low-pass cutoff, Hz.
    decimation, order : int
        ``decimation`` of the first run (others follow their rate).
    gain : float
        Drive gain (torque per drive unit) of the first run; ``gains`` of each.
    delay : float
        Samples the drive was shifted by.
    min_speed : float
        Samples slower than this were left out, position units/s.
    ts : float
        Sample period of the first run, s.
    asymmetric : bool
    offset : {"shared", "per_run"}
    method : {"ls", "iv"}
    directions : tuple of int
        The directions of motion in the data (+1, -1).
    iterations : int
        IV iterations (0 for least squares).
    """

    names: Tuple[str, ...]
    values: np.ndarray
    stderr: np.ndarray
    reasons: Mapping[str, str]
    combinations: Tuple[Combination, ...]
    levels: Mapping[str, Tuple[float, float]]
    condition_number: float
    kept_condition_number: float
    relative_error: float
    cross_validation: Tuple[float, ...]
    sensitivity: Optional[CutoffSensitivity]
    cutoff_choice: Optional[CutoffChoice]
    t: np.ndarray
    torque: np.ndarray
    fitted: np.ndarray
    run: np.ndarray
    run_names: Tuple[str, ...]
    cutoff: float
    decimation: int
    order: int
    gain: float
    gains: Tuple[float, ...]
    delay: float
    min_speed: float
    ts: float
    asymmetric: bool
    offset: str
    method: str
    directions: Tuple[int, ...]
    iterations: int
    _theta: np.ndarray

    def __getitem__(self, name: str) -> float:
        if name in self.names:
            return float(self.values[self.names.index(name)])
        for c in self.combinations:
            if c.name == name:
                return c.value
        if name in self.levels:
            return self.levels[name][0]
        raise KeyError(f"{name!r} is not a parameter of this fit: it has {self.names}, combinations "
                       f"{tuple(c.name for c in self.combinations)} and levels {tuple(self.levels)}")

    @property
    def relative_stderr(self) -> np.ndarray:
        """``stderr / |values|`` (NaN where not determined)."""
        out: np.ndarray = self.stderr / np.abs(self.values)
        return out

    @property
    def residuals(self) -> np.ndarray:
        """``torque - fitted``."""
        out: np.ndarray = self.torque - self.fitted
        return out

    @property
    def identified(self) -> Tuple[str, ...]:
        """The parameters the data determine."""
        return tuple(n for n in self.names if n not in self.reasons)

    @property
    def friction(self) -> Friction:
        """The friction law, per direction: the Coulomb levels of :attr:`levels` (clipped at zero).

        Raises ``ValueError`` when the data do not determine a direction's level or viscous coefficient.
        """
        up, down = self.levels["coulomb_positive"][0], self.levels["coulomb_negative"][0]
        b = self["viscous"]
        bn = self["viscous_negative"] if self.asymmetric else None
        missing = [n for n, x in (("coulomb_positive", up), ("coulomb_negative", down), ("viscous", b),
                                  ("viscous_negative", bn)) if x is not None and not math.isfinite(x)]
        if missing:
            raise ValueError(f"the data do not determine {', '.join(missing)}: no friction law for both "
                             f"directions (see table())")
        return Friction(coulomb=max(up, 0.0), viscous=b, coulomb_negative=max(down, 0.0), viscous_negative=bn)

    def table(self) -> str:
        """A Markdown table: each parameter, combination and Coulomb level, its standard error, and
        whether the data determine it (and why not)."""
        rows = ["| quantity | value | std. error | rel. std. error | identifiable |", "|---|---|---|---|---|"]

        def row(name: str, value: float, sd: float, status: str) -> str:
            rel = f"{100 * sd / abs(value):.3g} %" if math.isfinite(value) and value != 0 else "NaN"
            return f"| {name} | {value:.6g} | {sd:.3g} | {rel} | {status} |"

        for n, v, s in zip(self.names, self.values, self.stderr):
            rows.append(row(n, v, s, "yes" if n not in self.reasons else f"no: {self.reasons[n]}"))
        for c in self.combinations:
            rows.append(row(c.name, c.value, c.stderr, "yes (combination)"))
        for n, (v, s) in self.levels.items():
            rows.append(row(n, v, s, "yes (derived)" if math.isfinite(v) else "no: not determined by this data"))
        return "\n".join(rows)

    def validate(self, t: Any, position: Any = None, drive: Any = None, *, velocity: Any = None,
                 gain: Optional[float] = None) -> float:
        """Relative error ``||y - W theta|| / ||y||`` on another run, same filter and decimation.

        Takes what :func:`inverse_dynamics` takes for one run (arrays, a log);
        ``gain`` defaults to the fit's. A per-run offset is refitted to it.
        """
        runs = as_runs(t, position, drive, velocity, self.gain if gain is None else gain)
        errors = []
        for r in runs:
            same_rate = math.isclose(r.ts, self.ts, rel_tol=1e-6)
            opt = Options(self.cutoff, self.decimation if same_rate else None, self.order, self.asymmetric,
                           self.delay, self.min_speed, self.offset)
            errors.append(relative_error(opt.columns(r), self._theta, self.names, self.directions,
                                         refit_offset="offset" not in self.names))
        return float(np.mean(errors))

    def to_config(self, *, ts: Optional[float] = None) -> Config:
        """A :class:`Config` for replaying the observers on logs of this machine.

        Identified inertia, ``gain`` as torque constant, the identified
        friction law (as the true and the model law), and an observer cutoff
        ``g = 2*pi*cutoff`` (the band the data were trusted to), capped at
        ``1/ts``; torque mode, no compensation.

        Parameters
        ----------
        ts : float or None
            Control period, s; ``None``: the log's.
        """
        ts = self.ts if ts is None else _positive("ts", ts)
        g = min(2 * math.pi * self.cutoff, 1.0 / ts)
        return Config(
            motor=Motor(inertia=self["inertia"], torque_constant=self.gain),
            friction=self.friction,
            observer=Observer(cutoff=g),
            ts=ts,
        )


def _check_options(cutoff: Any, decimation: Any, order: Any, asymmetric: Any, delay: Any, min_speed: Any,
                   offset: Any, method: Any) -> None:
    """Raise for an option out of range (the user's values, checked at run time)."""
    if decimation is not None and (isinstance(decimation, bool) or not isinstance(decimation, (int, np.integer))
                                   or decimation < 1):
        raise ValueError(f"decimation = {decimation!r} is out of range: must be an integer >= 1")
    if not isinstance(asymmetric, (bool, np.bool_)):
        raise TypeError(f"asymmetric must be a bool, got {type(asymmetric).__name__}")
    if isinstance(delay, bool) or not isinstance(delay, (int, float)) or not 0.0 <= delay <= 10.0:
        raise ValueError(f"delay = {delay!r} is out of range: must be a number of samples in [0, 10]")
    if isinstance(min_speed, bool) or not isinstance(min_speed, (int, float)) or not (
        math.isfinite(min_speed) and min_speed >= 0
    ):
        raise ValueError(f"min_speed = {min_speed!r} is out of range: must be finite and >= 0")
    if offset not in OFFSETS:
        raise ValueError(f"offset = {offset!r} is not known: must be one of {OFFSETS}")
    if method not in _METHODS:
        raise ValueError(f"method = {method!r} is not known: must be one of {_METHODS}")


def _warn(solution: Solution) -> None:
    if solution.reasons:
        lines = "; ".join(f"{n}: {r}" for n, r in solution.reasons.items())
        warnings.warn(f"the data do not determine every parameter ({lines})", IdentifiabilityWarning, stacklevel=3)
    if solution.kept_condition_number > CONDITION_LIMIT:
        warnings.warn(f"the regression is poorly conditioned (condition number {solution.kept_condition_number:.3g} "
                      f"> {CONDITION_LIMIT:g}): standard errors are large", IdentifiabilityWarning, stacklevel=3)


def _renamed_cutoff(cutoff_hz: Union[None, float, str], cutoff: Union[None, float, str]) -> Union[None, float, str]:
    """``cutoff_hz``, or the old name ``cutoff`` with a DeprecationWarning (the unit is in the new name)."""
    if cutoff is None:
        return cutoff_hz
    if cutoff_hz is not None:
        raise TypeError("inverse_dynamics() got both cutoff_hz and its deprecated name cutoff: pass cutoff_hz only")
    warnings.warn("inverse_dynamics(cutoff=...) is deprecated: the same value, in Hz, is cutoff_hz=...",
                  DeprecationWarning, stacklevel=3)
    return cutoff


def inverse_dynamics(
    t: Any,
    position: Any = None,
    drive: Any = None,
    *,
    velocity: Any = None,
    gain: Optional[float] = None,
    cutoff_hz: Union[None, float, str] = None,
    decimation: Optional[int] = None,
    order: int = 4,
    asymmetric: bool = False,
    delay: float = 0.0,
    min_speed: float = 0.0,
    offset: str = "shared",
    method: str = "ls",
    reference: Any = None,
    controller: Any = None,
    sensitivity: bool = True,
    cutoff: Union[None, float, str] = None,
) -> InverseDynamicsFit:
    """Identify inertia, viscous and Coulomb friction and an offset from one or several motion logs.

    The inverse dynamic model ``gain*u = J a + B v + Tc sgn(v) + offset`` is
    fitted by linear least squares (IDIM-LS, as in Janot, Gautier and
    Brunot's EMPS benchmark): the position is low-passed without phase shift
    and differentiated (:func:`differentiate`), ``gain*u`` and every
    regressor column get the same zero-phase filter, and the regression is
    decimated. With ``asymmetric`` the viscous coefficient is split per
    direction; the Coulomb level per direction is ``Tc +- offset`` (a
    constant offset and per-direction Coulomb levels are the same columns
    away from zero speed, so only one pair is identifiable).

    Before solving, the parameters the data cannot separate are found: runs
    that move in one direction only (fewer than 1 % of the moving samples
    the other way; those samples are left out) make ``sgn(v)`` a constant,
    so only ``coulomb + offset`` (``- offset`` backward) is determined; a
    column (unit-scaled) that adds less than 1e-7 to the span of the ones
    before it is regrouped likewise. Those parameters get NaN with a reason
    (:attr:`InverseDynamicsFit.reasons`), the combinations their values, and
    an :class:`IdentifiabilityWarning` is issued (also for a condition
    number above 1e4).

    Parameters
    ----------
    t : array_like, Log, or list of runs
        Time, s, evenly spaced; or a :class:`stribeck.io.Log` (its
        ``position`` or ``velocity``, ``drive`` and ``gain``); or a list of
        logs, ``(t, position, drive)`` tuples or mappings (keys ``t``,
        ``drive``, ``position`` or ``velocity``, optional ``gain``,
        ``name``): runs of one machine, which share its parameters.
    position : array_like
        Angle (rad) or displacement (m).
    drive : array_like
        Torque, current or voltage; ``gain*drive`` is the torque (force).
    velocity : array_like
        Instead of ``position``: rad/s (m/s); the regression is written on
        it (the same filter, one derivative fewer).
    gain : float or None
        N*m (N) per drive unit, > 0 (``Kt`` for a current, ``1`` for a
        torque); ``None``: a log's ``gain`` scalar, else 1.
    cutoff_hz : float, "auto" or None
        Low-pass cutoff, Hz (not rad/s like the observers' cutoffs), below Nyquist; ``None``: a twentieth of the
        (slowest) sample rate (50 Hz at 1 kHz); ``"auto"``: chosen by
        cross-validation (:func:`stribeck.identify.choose_cutoff`).
    decimation : int or None
        Keep every ``decimation``-th sample of the filtered regression;
        ``None``: ``max(1, floor(rate/(4*cutoff)))`` per run.
    order : int
        Butterworth order, 1 to 10.
    asymmetric : bool
        Viscous coefficient per direction.
    delay : float
        Samples by which the drive acts after it is logged, in [0, 10]
        (linear interpolation). A drive held over each period and logged at
        its start, as :func:`stribeck.simulate` records ``i_ref``, is
        centred half a sample later: 0.5 (plus 1 with a computation delay).
    min_speed : float
        Leave out samples whose filtered speed is below this, position
        units/s (>= 0): where the motion sticks or reverses, friction is not
        ``Tc sgn(v)`` and biases the viscous estimate.
    offset : {"shared", "per_run"}
        One offset for all runs, or one per run (``offset_0``, ...: a sensor
        zero that differs between runs).
    method : {"ls", "iv"}
        Least squares, or IDIM-IV (:func:`stribeck.identify.iv_refine`):
        instruments from a closed-loop simulation of the identified model
        under ``reference`` and ``controller``.
    reference : array_like or list of array_like
        ``method="iv"``: each run's reference, sampled like its log.
    controller : callable
        ``method="iv"``: the loop's controller (see :mod:`.closed_loop`).
    sensitivity : bool
        Repeat the fit at 1/4, 1/2, 2 and 4 times the cutoff
        (:attr:`InverseDynamicsFit.sensitivity`).
    cutoff : float, "auto" or None
        Deprecated name of ``cutoff_hz`` (a ``DeprecationWarning``).

    Returns
    -------
    InverseDynamicsFit
    """
    cutoff = _renamed_cutoff(cutoff_hz, cutoff)
    runs = as_runs(t, position, drive, velocity, gain)
    check_excited(runs)
    _check_options(cutoff, decimation, order, asymmetric, delay, min_speed, offset, method)
    rate = min(1.0 / r.ts for r in runs)
    if isinstance(cutoff, str):
        if cutoff != "auto":
            raise ValueError(f"cutoff_hz = {cutoff!r} is not known: must be a number of Hz, 'auto' or None")
        choice = choose_cutoff(runs, order=order, asymmetric=bool(asymmetric), delay=float(delay),
                               min_speed=float(min_speed), offset=offset)
        cutoff = choice.cutoff
    else:
        choice = None
    nyquist = 0.5 * rate
    cutoff = 0.05 * rate if cutoff is None else _positive(
        "cutoff_hz", cutoff, upper=nyquist, text=f" and below Nyquist ({nyquist:g} Hz)")
    opt = Options(float(cutoff), None if decimation is None else int(decimation), order, bool(asymmetric),
                   float(delay), float(min_speed), offset)
    names = opt.names(len(runs))
    cols = [opt.columns(r) for r in runs]
    solution, dirs, masks = solve_runs(cols, names, opt)
    iterations = 0
    if method == "iv":
        solution, dirs, masks, iterations = iv_refine(runs, cols, names, opt, solution, reference, controller,
                                                      solve_runs)
    elif reference is not None or controller is not None:
        raise ValueError("reference and controller are for method = 'iv'")
    _warn(solution)
    used = [Columns(c.t[m], c.W[m], c.y[m], c.v[m]) for c, m in zip(cols, masks)]
    W, y = stack(used, names, cols[0].W.shape[1])
    fitted = W @ solution.theta
    cv: List[float] = []
    if len(runs) > 1:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IdentifiabilityWarning)
            for k in range(len(runs)):
                others = [c for j, c in enumerate(cols) if j != k]
                sub = names if offset == "shared" else opt.names(len(others))
                try:
                    s, d, _ = solve_runs(others, sub, opt)
                    theta = s.theta if offset == "shared" else s.theta[: cols[0].W.shape[1]]
                    cv.append(relative_error(cols[k], theta, sub, d, refit_offset=offset == "per_run"))
                except ValueError:
                    cv.append(float("nan"))
    sens = None
    if sensitivity:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IdentifiabilityWarning)
            sens = cutoff_sensitivity(runs, opt, names, solution)
    return InverseDynamicsFit(
        names=names, values=solution.values, stderr=solution.stderr, reasons=dict(solution.reasons),
        combinations=solution.combinations, levels=levels(solution, names),
        condition_number=solution.condition_number, kept_condition_number=solution.kept_condition_number,
        relative_error=float(np.linalg.norm(y - fitted) / np.linalg.norm(y)), cross_validation=tuple(cv),
        sensitivity=sens, cutoff_choice=choice, t=np.concatenate([c.t for c in used]), torque=y, fitted=fitted,
        run=np.concatenate([np.full(len(c.y), k) for k, c in enumerate(used)]),
        run_names=tuple(r.name for r in runs), cutoff=opt.cutoff, decimation=opt.decimation_for(runs[0]),
        order=int(order), gain=runs[0].gain, gains=tuple(r.gain for r in runs), delay=opt.delay,
        min_speed=opt.min_speed, ts=runs[0].ts, asymmetric=opt.asymmetric, offset=offset, method=method,
        directions=dirs, iterations=iterations, _theta=solution.theta,
    )
