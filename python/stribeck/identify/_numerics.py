"""Guards and scaled least squares shared by the fits.

Least squares on raw columns goes wrong when the columns' sizes differ by
many orders (a position in 1e14 units beside a unit ``sgn(v)`` column):
``lstsq``'s singular-value cutoff is relative to the largest column, so the
small one is dropped without a word. Every fit here therefore solves the
problem with each column scaled to unit norm (and the target too), through
one SVD of that scaled matrix, and reports that matrix's condition number.
Norms are taken after dividing by the largest entry, so a column of 1e160
(an acceleration of a 1e150 log) does not overflow when squared.

Data a fit cannot use are refused before any of this, naming the signal:
non-finite values (checked where the signals are read), magnitudes beyond
:data:`MAGNITUDE_LIMIT` (their squares and products leave the float range)
and signals that never change.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

__all__ = ["MAGNITUDE_LIMIT", "check_magnitude", "check_varies", "is_constant", "column_norms", "inverse_gram",
           "ScaledSolve", "scaled_solve"]

#: Largest |value| of a signal a fit accepts: a square of it (1e300) still fits in a float64.
MAGNITUDE_LIMIT = 1e150


def check_magnitude(name: str, x: np.ndarray, where: str = "") -> np.ndarray:
    """``x`` (finite), or a ``ValueError`` naming ``name`` (of ``where``) when a sample exceeds
    :data:`MAGNITUDE_LIMIT`."""
    if x.size:
        k = int(np.argmax(np.abs(x)))
        if not abs(float(x[k])) <= MAGNITUDE_LIMIT:
            raise ValueError(f"{name}{where} is too large to fit: {name}[{k}] = {float(x[k]):.6g}, beyond "
                             f"{MAGNITUDE_LIMIT:g} in magnitude (rescale it to sensible units)")
    return x


def is_constant(x: np.ndarray) -> bool:
    """Every sample has one value, to rounding."""
    return x.size > 0 and bool(np.ptp(x) <= 8 * np.finfo(float).eps * np.max(np.abs(x)))


def check_varies(name: str, x: np.ndarray, why: str) -> np.ndarray:
    """``x``, or a ``ValueError`` naming ``name`` when every sample has one value (to rounding)."""
    if is_constant(x):
        raise ValueError(f"{name} is constant (every sample = {float(x[0]):.6g}): {why}")
    return x


def column_norms(W: np.ndarray) -> np.ndarray:
    """The 2-norm of each column without overflow or underflow in the squares."""
    big = np.max(np.abs(W), axis=0) if W.shape[0] else np.zeros(W.shape[1])
    safe = np.where(big > 0, big, 1.0)
    norms: np.ndarray = big * np.sqrt(np.sum((W / safe) ** 2, axis=0))
    return norms


@dataclass(frozen=True, eq=False)
class ScaledSolve:
    """Least squares on unit-scaled columns, in the original units.

    Attributes
    ----------
    beta : ndarray
        Coefficients of the original columns.
    residuals : ndarray
        ``y - W beta``.
    covariance : ndarray
        ``s^2 (W'W)^+`` (or the IV sandwich), ``s^2`` the residual variance.
    condition_number : float
        Of the unit-scaled regressor ``W D^-1`` the fit solves on (``inf`` if
        singular); for IV the same regressor, whose instruments only reweight it.
    """

    beta: np.ndarray
    residuals: np.ndarray
    covariance: np.ndarray
    condition_number: float


def _svd(A: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    if not np.all(np.isfinite(A)):  # LAPACK may spin forever on inf/NaN: never hand it any
        raise ValueError("the regression has non-finite entries after filtering and differentiation: the "
                         "signals are too large or the sample period too small (rescale the units)")
    try:
        U, s, Vt = np.linalg.svd(A, full_matrices=False)
    except np.linalg.LinAlgError as e:  # pragma: no cover - finite, unit-scaled input converges in practice
        raise ValueError(f"the regression's SVD did not converge ({e}): the data are degenerate") from None
    return U, s, Vt


def _inverse(s: np.ndarray, rows: int, cols: int) -> np.ndarray:
    """``1/s``, with singular values below lstsq's usual relative cutoff treated as zero."""
    cut = s[0] * max(rows, cols) * np.finfo(float).eps if s.size else 0.0
    out: np.ndarray = np.where(s > cut, 1.0 / np.where(s > cut, s, 1.0), 0.0)
    return out


def _condition(s: np.ndarray) -> float:
    if not s.size:
        return 1.0
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


def inverse_gram(W: np.ndarray) -> np.ndarray:
    """``(W'W)^+`` formed on unit-scaled columns: ``D^-1 (Ws'Ws)^+ D^-1``."""
    d = column_norms(W)
    d = np.where(d > 0, d, 1.0)
    _, s, Vt = _svd(W / d)
    inv = _inverse(s, *W.shape)
    out: np.ndarray = ((Vt.T * inv**2) @ Vt) / np.outer(d, d)
    return out


def scaled_solve(W: np.ndarray, y: np.ndarray, instruments: Optional[np.ndarray] = None) -> ScaledSolve:
    """``y = W beta`` by least squares (or IV with ``instruments``, same shape) on unit-scaled columns.

    With ``D`` the column norms and ``c = ||y||``, the scaled problem
    ``y/c = (W D^-1)(D beta / c)`` is solved through one SVD and mapped back;
    the covariance is formed in scaled units too, so nothing is squared at
    the data's own magnitude.
    """
    n, k = W.shape
    d = column_norms(W)
    d = np.where(d > 0, d, 1.0)
    c = float(column_norms(y[:, None])[0]) or 1.0
    Ws, ys = W / d, y / c
    if instruments is None:
        U, s, Vt = _svd(Ws)
        inv = _inverse(s, n, k)
        bs = Vt.T @ (inv * (U.T @ ys))
        rs = ys - Ws @ bs
        sandwich = (Vt.T * inv**2) @ Vt  # (Ws'Ws)^+ = V S^-2 V'

    else:
        Zd = column_norms(instruments)
        Zs = instruments / np.where(Zd > 0, Zd, 1.0)
        U, t, Vt = _svd(Zs.T @ Ws)
        A = (Vt.T * _inverse(t, k, k)) @ U.T
        s = np.linalg.svd(Ws, compute_uv=False)
        bs = A @ (Zs.T @ ys)
        rs = ys - Ws @ bs
        sandwich = A @ (Zs.T @ Zs) @ A.T
    s2 = float(rs @ rs) / max(n - k, 1)
    ratio = c / d  # back to the original units: beta = c * bs / d, cov = (c/d_i)(c/d_j) cov_s
    return ScaledSolve(beta=bs * ratio, residuals=rs * c, covariance=s2 * sandwich * np.outer(ratio, ratio),
                       condition_number=_condition(s))
