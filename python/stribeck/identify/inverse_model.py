"""Inverse dynamic model identification (IDIM-LS) from a log of position and drive signal.

Zero-phase low-pass of the position before differentiating, the same filter
on every regressor column, decimation, linear least squares (Gautier and
Janot).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from .._config import Config, Friction, Motor, Observer
from ..io import _positive, check_signal, check_time


def _butter(cutoff: float, ts: float, order: int):
    import scipy.signal

    nyquist = 0.5 / ts
    cutoff = _positive("cutoff", cutoff, upper=nyquist, text=f" and below Nyquist ({nyquist:g} Hz)")
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not 1 <= order <= 10:
        raise ValueError(f"order = {order!r} is out of range: must be an integer in [1, 10]")
    return scipy.signal.butter(int(order), cutoff, fs=1.0 / ts, output="sos")


def differentiate(
    t: "np.ArrayLike", position: "np.ArrayLike", *, cutoff: float, order: int = 4
) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Zero-phase low-pass of a position log, then its first and second derivatives.

    Butterworth of ``order`` at ``cutoff`` Hz run forwards and backwards
    (:func:`scipy.signal.sosfiltfilt`), then central differences.

    Returns
    -------
    position, velocity, acceleration : ndarray
        Filtered position (log units), velocity (units/s), acceleration (units/s^2).
    """
    import scipy.signal

    t = check_time(t)
    q = check_signal("position", position)
    if len(q) != len(t):
        raise ValueError(f"t and position must have one length, got {len(t)} and {len(q)}")
    ts = (t[-1] - t[0]) / (len(t) - 1)
    sos = _butter(cutoff, ts, order)
    if len(t) <= 3 * 2 * len(sos) * 3:
        raise ValueError(f"position has {len(t)} samples: too few for a zero-phase filter of order {order}")
    qf = scipy.signal.sosfiltfilt(sos, q)
    qd = np.gradient(qf, ts)
    return qf, qd, np.gradient(qd, ts)


@dataclass(frozen=True, eq=False)
class InverseDynamicsFit:
    """Least-squares fit of ``J a = gain*u - B v - Tc sgn(v) - offset`` (IDIM-LS).

    Attributes
    ----------
    names : tuple of str
        ``("inertia", "viscous", "coulomb", "offset")``, with
        ``"viscous_negative"`` after ``"viscous"`` when asymmetric.
    values, stderr : ndarray
        Estimates and standard errors: inertia in kg*m^2 (kg), viscous in
        N*m*s/rad (N*s/m), Coulomb and offset in N*m (N).
    condition_number : float
        Of the regression matrix with its columns scaled to unit norm (so it
        does not depend on units).
    relative_error : float
        ``||y - W theta|| / ||y||`` on the filtered, decimated regression.
    t, torque, fitted : ndarray
        Decimated time (s), filtered ``gain*u`` and the model's torque.
    cutoff : float
        Low-pass cutoff, Hz.
    decimation, order : int
    gain : float
        Drive gain (torque per drive unit).
    delay : float
        Samples the drive was shifted by.
    min_speed : float
        Samples slower than this were left out, position units/s.
    ts : float
        Sample period of the log, s.
    asymmetric : bool
    """

    names: Tuple[str, ...]
    values: np.ndarray
    stderr: np.ndarray
    condition_number: float
    relative_error: float
    t: np.ndarray
    torque: np.ndarray
    fitted: np.ndarray
    cutoff: float
    decimation: int
    order: int
    gain: float
    delay: float
    min_speed: float
    ts: float
    asymmetric: bool

    def __getitem__(self, name: str) -> float:
        if name not in self.names:
            raise KeyError(f"{name!r} is not a parameter of this fit: it has {self.names}")
        return float(self.values[self.names.index(name)])

    @property
    def relative_stderr(self) -> np.ndarray:
        """``stderr / |values|``."""
        return self.stderr / np.abs(self.values)

    @property
    def residuals(self) -> np.ndarray:
        """``torque - fitted``."""
        return self.torque - self.fitted

    @property
    def friction(self) -> Friction:
        """The friction law, per direction: the offset folds into the Coulomb levels
        (``Tc + offset`` forward, ``Tc - offset`` backward, clipped at zero)."""
        tc, off = self["coulomb"], self["offset"]
        b = self["viscous"]
        bn = self["viscous_negative"] if self.asymmetric else None
        return Friction(coulomb=max(tc + off, 0.0), viscous=b, coulomb_negative=max(tc - off, 0.0), viscous_negative=bn)

    def validate(self, t: "np.ArrayLike", position: "np.ArrayLike", drive: "np.ArrayLike") -> float:
        """Relative error ``||y - W theta|| / ||y||`` on another run, same filter and decimation."""
        _, W, y = _regression(t, position, drive, self.gain, self.cutoff, self.decimation, self.order,
                              self.asymmetric, self.delay, self.min_speed)
        return float(np.linalg.norm(y - W @ self.values) / np.linalg.norm(y))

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


def _regression(t, position, drive, gain, cutoff, decimation, order, asymmetric, delay, min_speed):
    """Decimated time, regressors W and torque y; every term low-passed once by the same filter."""
    import scipy.signal

    t = check_time(t)
    u = check_signal("drive", drive)
    if len(u) != len(t):
        raise ValueError(f"t and drive must have one length, got {len(t)} and {len(u)}")
    ts = (t[-1] - t[0]) / (len(t) - 1)
    if delay:  # the drive acts delay samples after it is logged: u(t - delay*ts), linear interpolation
        grid = np.arange(len(u), dtype=np.float64)
        u = np.interp(grid - delay, grid, u)
    _, v, a = differentiate(t, position, cutoff=cutoff, order=order)  # H applied to the position
    sos = _butter(cutoff, ts, order)
    sgn = scipy.signal.sosfiltfilt(sos, np.sign(v))  # ... and to sgn(v) and to the torque
    y = scipy.signal.sosfiltfilt(sos, gain * u)
    columns = [a, v] if not asymmetric else [a, np.maximum(v, 0.0), np.minimum(v, 0.0)]
    W = np.column_stack(columns + [sgn, np.ones_like(v)])
    # drop the filter's edge transients (5 periods of the cutoff at each end), then decimate
    edge = min(int(math.ceil(5.0 / (cutoff * ts))), len(t) // 4)
    keep = np.arange(edge, len(t) - edge, decimation)
    keep = keep[np.abs(v[keep]) >= min_speed]  # sticking and reversals: the friction law does not hold there
    return t[keep], W[keep], y[keep]


def inverse_dynamics(
    t: "np.ArrayLike",
    position: "np.ArrayLike",
    drive: "np.ArrayLike",
    *,
    gain: float = 1.0,
    cutoff: Optional[float] = None,
    decimation: Optional[int] = None,
    order: int = 4,
    asymmetric: bool = False,
    delay: float = 0.0,
    min_speed: float = 0.0,
) -> InverseDynamicsFit:
    """Identify inertia, viscous and Coulomb friction and an offset from a motion log.

    The inverse dynamic model ``gain*u = J a + B v + Tc sgn(v) + offset`` is
    fitted by linear least squares (IDIM-LS, as in Janot, Gautier and
    Brunot's EMPS benchmark): the position is low-passed without phase shift
    and differentiated (:func:`differentiate`), ``gain*u`` and every
    regressor column get the same zero-phase filter, and the regression is
    decimated. With ``asymmetric`` the viscous coefficient is split per
    direction; the Coulomb level per direction is ``Tc +- offset`` (a
    constant offset and per-direction Coulomb levels are the same columns
    away from zero speed, so only one pair is identifiable).

    Parameters
    ----------
    t : array_like
        Time, s, evenly spaced.
    position : array_like
        Angle (rad) or displacement (m).
    drive : array_like
        Torque, current or voltage; ``gain*drive`` is the torque (force).
    gain : float
        N*m (N) per drive unit, > 0 (``Kt`` for a current, ``1`` for a torque).
    cutoff : float or None
        Low-pass cutoff, Hz, below Nyquist; ``None``: a twentieth of the
        sample rate (50 Hz at 1 kHz).
    decimation : int or None
        Keep every ``decimation``-th sample of the filtered regression;
        ``None``: ``max(1, floor(rate/(4*cutoff)))``.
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

    Returns
    -------
    InverseDynamicsFit
    """
    t = check_time(t)
    ts = float((t[-1] - t[0]) / (len(t) - 1))
    gain = _positive("gain", gain)
    cutoff = 0.05 / ts if cutoff is None else cutoff
    if decimation is None:
        decimation = max(1, int(1.0 / (4.0 * ts * _positive("cutoff", cutoff))))
    if isinstance(decimation, bool) or not isinstance(decimation, (int, np.integer)) or decimation < 1:
        raise ValueError(f"decimation = {decimation!r} is out of range: must be an integer >= 1")
    if not isinstance(asymmetric, (bool, np.bool_)):
        raise TypeError(f"asymmetric must be a bool, got {type(asymmetric).__name__}")
    if isinstance(delay, bool) or not isinstance(delay, (int, float)) or not 0.0 <= delay <= 10.0:
        raise ValueError(f"delay = {delay!r} is out of range: must be a number of samples in [0, 10]")
    if isinstance(min_speed, bool) or not isinstance(min_speed, (int, float)) or not (
        math.isfinite(min_speed) and min_speed >= 0
    ):
        raise ValueError(f"min_speed = {min_speed!r} is out of range: must be finite and >= 0")
    td, W, y = _regression(t, position, drive, gain, cutoff, int(decimation), order, bool(asymmetric), float(delay),
                           float(min_speed))
    names = ("inertia", "viscous") + (("viscous_negative",) if asymmetric else ()) + ("coulomb", "offset")
    if len(y) <= 2 * len(names):
        raise ValueError(f"only {len(y)} samples after decimation = {decimation}: too few for {len(names)} parameters")
    values = np.linalg.lstsq(W, y, rcond=None)[0]
    fitted = W @ values
    r = y - fitted
    s2 = float(r @ r) / (len(y) - len(names))
    stderr = np.sqrt(np.diag(s2 * np.linalg.pinv(W.T @ W)))
    scaled = W / np.linalg.norm(W, axis=0)
    return InverseDynamicsFit(
        names=names,
        values=values,
        stderr=stderr,
        condition_number=float(np.linalg.cond(scaled)),
        relative_error=float(np.linalg.norm(r) / np.linalg.norm(y)),
        t=td,
        torque=y,
        fitted=fitted,
        cutoff=float(cutoff),
        decimation=int(decimation),
        order=int(order),
        gain=gain,
        delay=float(delay),
        min_speed=float(min_speed),
        ts=ts,
        asymmetric=bool(asymmetric),
    )
