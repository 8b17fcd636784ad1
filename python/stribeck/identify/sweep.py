"""Constant-velocity sweep (paper section IV): friction against speed with the DOB as a torque sensor."""

from __future__ import annotations

import sys
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np
import numpy.typing as npt

from .._config import Config, Pid
from .._simulate import _check_config, simulate
from ..io import _positive, check_signal
from ..presets import RPM
from .friction_fit import FrictionFit, fit_friction
from .steady_state import _window, find_steady_state


def default_speeds() -> np.ndarray:
    """The sweep's default speeds, rad/s: -1500 ... +1500 rpm in 100 rpm steps (0 left out),
    plus +-1, 2, 5, 10, 20, 50 rpm so that a Stribeck curve shows."""
    coarse = np.arange(100.0, 1501.0, 100.0)
    fine = np.array([1.0, 2.0, 5.0, 10.0, 20.0, 50.0])
    rpm = np.concatenate([fine, coarse])
    return np.asarray(np.concatenate([-rpm[::-1], rpm]) * RPM, dtype=np.float64)


@dataclass(frozen=True, eq=False)
class SweepResult:
    """One friction point per speed of :func:`velocity_sweep` (1-D arrays, one entry per speed).

    Attributes
    ----------
    reference : ndarray, shape (speeds,)
        Speed held, rad/s.
    speed : ndarray, shape (speeds,)
        Mean measured speed over the averaging window, rad/s.
    torque : ndarray, shape (speeds,)
        Mean DOB estimate over the window, N*m (the friction torque).
    torque_sem : ndarray, shape (speeds,)
        Its standard error, N*m.
    settle_time : ndarray, shape (speeds,)
        When the averaging window starts, s from the start of the run.
    converged : ndarray of bool, shape (speeds,)
        Whether a steady window was found (if not, the last window is used).
    config : Config
        The configuration that was run at each speed (``omega_ref`` aside).
    """

    reference: np.ndarray
    speed: np.ndarray
    torque: np.ndarray
    torque_sem: np.ndarray
    settle_time: np.ndarray
    converged: np.ndarray
    config: Config

    def __len__(self) -> int:
        """Number of speeds (converged or not)."""
        return len(self.reference)

    def fit(self, model: str = "coulomb_viscous", *, asymmetric: bool = True) -> "FrictionFit":
        """:func:`fit_friction` on the converged points."""
        keep = self.converged
        return fit_friction(self.speed[keep], self.torque[keep], model=model, asymmetric=asymmetric)


class _Progress:
    """A one-line progress bar on stderr (no dependency)."""

    def __init__(self, total: int, label: str, enabled: Optional[bool]) -> None:
        self.total, self.label = total, label
        self.enabled = sys.stderr.isatty() if enabled is None else bool(enabled)

    def __call__(self, done: int) -> None:
        if not self.enabled:
            return
        filled = int(30 * done / self.total)
        end = "\n" if done == self.total else ""
        sys.stderr.write(f"\r{self.label} [{'#' * filled}{'.' * (30 - filled)}] {done}/{self.total}{end}")
        sys.stderr.flush()


def velocity_sweep(
    config: Config,
    speeds: Optional["npt.ArrayLike"] = None,
    *,
    settle: float = 2.0,
    window: float = 0.5,
    tolerance: float = 1e-3,
    bandwidth: float = 50.0,
    pid: Optional[Pid] = None,
    progress: Optional[bool] = False,
) -> SweepResult:
    """Measure friction against speed with the DOB as a torque sensor (paper section IV, Fig. 2).

    At each speed the motor starts from rest under
    ``replace(config, controller="velocity", compensation="dob", velocity_pid=pid)``
    (no external torque), the first steady window is found with
    :func:`find_steady_state` (speed at the reference, DOB estimate settled)
    and the DOB estimate is averaged over it. At constant speed the DOB sees
    ``F(omega)`` alone (eq. 9 of the paper), up to ``Ktn != Kt``.

    Parameters
    ----------
    config : Config
        Motor, true friction, sensor, observer, ``ts``; its controller and
        compensation are replaced as above.
    speeds : array_like or None
        Speeds to hold, rad/s (non-zero); ``None``: :func:`default_speeds`.
    settle : float
        Longest time allowed to reach steady state, s (> 0).
    window : float
        Averaging window, s (> 0).
    tolerance : float
        Relative steadiness tolerance of :func:`find_steady_state`.
    bandwidth : float
        Velocity-loop bandwidth ``wc``, rad/s, when ``pid`` is None: the DOB
        makes the plant look like ``Jn s``, so ``kp = Jn*wc/Ktn`` (A per
        rad/s) gives a first-order loop of bandwidth ``wc`` (no integral
        part: the DOB removes constant disturbances). Keep it well below the
        observer cutoff.
    pid : Pid or None
        Velocity-loop gains to use instead.
    progress : bool or None
        Progress bar on stderr (off by default, as everywhere in stribeck);
        ``None``: when stderr is a terminal.

    Returns
    -------
    SweepResult
    """
    from ..analysis import tune_velocity_pid

    config = _check_config(config)
    speeds = default_speeds() if speeds is None else check_signal("speeds", np.atleast_1d(speeds))
    if speeds.size == 0 or np.any(speeds == 0):
        raise ValueError("speeds must be a non-empty array of non-zero speeds, rad/s")
    settle = _positive("settle", settle)
    window = _positive("window", window)
    if pid is None:
        pid = tune_velocity_pid(config, bandwidth=bandwidth)
    elif not isinstance(pid, Pid):
        raise TypeError(f"pid must be a stribeck.Pid, got {type(pid).__name__}")
    run = replace(config, controller="velocity", compensation="dob", velocity_pid=pid)
    duration = settle + window
    n = len(speeds)
    out = {k: np.empty(n) for k in ("speed", "torque", "torque_sem", "settle_time")}
    converged = np.zeros(n, dtype=bool)
    bar = _Progress(n, "friction sweep", progress)
    for k, w in enumerate(speeds):
        r = simulate(run, duration, omega_ref=float(w))
        found = find_steady_state(r.t, r.omega_meas, r.tau_dis_hat, window=window, tolerance=tolerance, reference=w)
        converged[k] = found is not None
        if found is None:  # report the last window, flagged
            width = int(round(window / run.ts))
            found = _window(r.t, r.omega_meas, r.tau_dis_hat, len(r.t) - width, width)
        out["speed"][k], out["torque"][k] = found.speed, found.torque
        out["torque_sem"][k], out["settle_time"][k] = found.torque_sem, found.start
        bar(k + 1)
    return SweepResult(reference=speeds.copy(), converged=converged, config=run, **out)
