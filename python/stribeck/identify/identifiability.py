"""Which parameters a regression can determine, and least squares on those alone.

A linear regression ``y = W theta`` determines ``c . theta`` for a vector
``c`` only when ``c`` lies in the row space of ``W``. When columns of ``W``
are (numerically) dependent, the individual parameters behind them are not
determined, but a combination is: Gautier's *base parameters*. Columns are
taken in the order given (the caller lists the physically most meaningful
first); a column that adds less than ``tol`` of its (unit-scaled) norm to the
span of those kept before it is *dependent*, expressed as ``W_d = W_kept R``,
and its parameter is regrouped into the kept ones: ``beta = theta_kept + R
theta_d``. The caller can also force a dependency it knows from physics
(one direction of motion: ``sgn(v)`` is the constant column there).

The fit is on the kept columns; a parameter gets a value and a standard error
only when it is determined, otherwise NaN and a reason. Any linear
functional (e.g. ``coulomb + offset``, a Coulomb level per direction) is
evaluated with its standard error when it is determined
(:meth:`Solution.functional`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from ._numerics import column_norms, scaled_solve

__all__ = ["IdentifiabilityWarning", "Combination", "Solution", "solve"]

#: Worst condition number of the unit-scaled kept regressor that is not warned about.
CONDITION_LIMIT = 1e4


class IdentifiabilityWarning(UserWarning):
    """The data cannot separate some parameters, or separate them only poorly."""


@dataclass(frozen=True)
class Combination:
    """A combination of parameters that the data determine though its terms are not.

    Attributes
    ----------
    name : str
        e.g. ``"coulomb + offset"``.
    coefficients : mapping of str to float
        ``value = sum(coefficients[n] * theta[n])``.
    value, stderr : float
        Estimate and standard error, in the unit of its first parameter.
    """

    name: str
    coefficients: Mapping[str, float]
    value: float
    stderr: float


@dataclass(frozen=True, eq=False)
class Solution:
    """Least squares (or instrumental variables) on the determined part of a regression.

    Attributes
    ----------
    names : tuple of str
    values, stderr : ndarray
        Per parameter; NaN where the data do not determine it.
    reasons : mapping of str to str
        Why each NaN parameter is not determined.
    combinations : tuple of Combination
        What is determined in place of the NaN ones.
    theta : ndarray
        A parameter vector that reproduces the fit (the dependent parameters
        at zero, the kept ones at their regrouped values): ``W @ theta`` is
        the fitted torque on data with the same dependencies.
    condition_number : float
        Of the unit-scaled regressor, all columns (``inf`` for a rank
        deficient one): what the raw data support.
    kept_condition_number : float
        Of the unit-scaled kept columns: what the fit solved.
    residuals : ndarray
    """

    names: Tuple[str, ...]
    values: np.ndarray
    stderr: np.ndarray
    reasons: Mapping[str, str]
    combinations: Tuple[Combination, ...]
    theta: np.ndarray
    condition_number: float
    kept_condition_number: float
    residuals: np.ndarray
    _transform: np.ndarray  # base parameters = _transform @ theta_full
    _covariance: np.ndarray  # of the base parameters

    def functional(self, coefficients: Mapping[str, float]) -> Tuple[float, float]:
        """``(value, stderr)`` of ``sum(c[n] * theta[n])``, or ``(nan, nan)`` when the data do not determine it."""
        c = np.zeros(len(self.names))
        for name, k in coefficients.items():
            c[self.names.index(name)] = k
        if not self._transform.size:
            return float("nan"), float("nan")
        g, *_ = np.linalg.lstsq(self._transform.T, c, rcond=None)
        if np.linalg.norm(self._transform.T @ g - c) > 1e-9 * max(float(np.linalg.norm(c)), 1.0):
            return float("nan"), float("nan")
        base = self._transform @ self.theta
        return float(g @ base), float(np.sqrt(max(float(g @ self._covariance @ g), 0.0)))


def _scaled_condition(W: np.ndarray) -> float:
    norms = column_norms(W)
    if W.shape[1] == 0:
        return 1.0
    if np.any(norms == 0):
        return float("inf")
    s = np.linalg.svd(W / norms, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


def _term(coefficient: float, name: str, first: bool) -> str:
    sign = "-" if coefficient < 0 else ("" if first else "+")
    size = abs(coefficient)
    body = name if abs(size - 1.0) < 1e-9 else f"{size:.4g}*{name}"
    return f"{sign}{body}" if first else f" {sign} {body}"


def solve(
    W: np.ndarray,
    y: np.ndarray,
    names: Sequence[str],
    *,
    forced: Optional[Mapping[str, Tuple[Mapping[str, float], str]]] = None,
    instruments: Optional[np.ndarray] = None,
    preference: Optional[Sequence[str]] = None,
    tol: float = 1e-7,
) -> Solution:
    """Fit ``y = W theta`` on the columns the data determine.

    Parameters
    ----------
    W : ndarray, shape (n, p)
    y : ndarray, shape (n,)
    names : sequence of str
        One per column, in order of preference: a later column dependent on
        earlier ones is the one regrouped.
    forced : mapping or None
        ``{dependent: ({kept: coefficient, ...}, reason)}``: treat column
        ``dependent`` as ``sum(coefficient * W[kept])`` whatever the data say.
    instruments : ndarray or None
        Same shape as ``W``: instrumental-variable estimate
        ``(Z' W)^-1 Z' y`` on the kept columns instead of least squares.
    preference : sequence of str or None
        The order in which columns are tried (default: ``names``).
    tol : float
        A column is dependent when its part orthogonal to the kept ones is
        below ``tol`` of its norm (unit-scaled columns).
    """
    names = tuple(names)
    n, p = W.shape
    forced = dict(forced or {})
    if not (np.all(np.isfinite(W)) and np.all(np.isfinite(y))):  # an SVD of inf/NaN may never return
        raise ValueError("the regression has non-finite entries: the signals are too large or the sample period "
                         "too small (rescale the units)")
    norms = column_norms(W)
    reasons: Dict[str, str] = {}
    kept: List[int] = []
    R: Dict[str, Dict[str, float]] = {}  # dependent -> {kept: coefficient}
    order = [names.index(n) for n in preference] if preference is not None else range(p)
    for j in order:
        name = names[j]
        if name in forced:
            R[name] = dict(forced[name][0])
            reasons[name] = forced[name][1]
            continue
        if norms[j] == 0.0:
            reasons[name] = "its column is zero in this data"
            R[name] = {}
            continue
        col = W[:, j] / norms[j]
        if kept:
            K = W[:, kept] / norms[kept]
            coef, *_ = np.linalg.lstsq(K, col, rcond=None)
            left = float(np.linalg.norm(col - K @ coef))
            if left < tol:
                # back to unscaled coefficients: W_d = sum_k W_k coef_k norm_d / norm_k
                scale = norms[j] / norms[kept]
                R[name] = {names[k]: float(c * s) for k, c, s in zip(kept, coef, scale) if abs(c) > 1e-6}
                others = ", ".join(R[name]) or "nothing"
                reasons[name] = f"collinear with {others} in this data (part left {left:.1e} of its norm)"
                continue
        kept.append(j)
    # the forced dependents refer to kept columns by name
    index = {name: k for k, name in enumerate(names)}
    for name, coefs in R.items():
        for other in coefs:
            if index[other] not in kept:
                raise ValueError(f"{name} is made dependent on {other}, which is not a kept column")
    kept.sort()
    Wk = W[:, kept]
    k = len(kept)
    if n <= k:
        raise ValueError(f"{n} samples cannot determine {k} parameters")
    # unit-scaled columns: lstsq's cutoff on raw ones drops a column 1e14 times smaller than the others
    fit = scaled_solve(Wk, y, None if instruments is None else instruments[:, kept])
    beta, residuals, covariance = fit.beta, fit.residuals, fit.covariance
    transform = np.zeros((k, p))
    for row, j in enumerate(kept):
        transform[row, j] = 1.0
    for dep, coefs in R.items():
        for other, c in coefs.items():
            transform[kept.index(index[other]), index[dep]] = c
    theta = np.zeros(p)
    theta[kept] = beta
    values = np.full(p, np.nan)
    stderr = np.full(p, np.nan)
    combinations = []
    grouped = {names[j] for coefs in R.values() for j in (index[o] for o in coefs)}
    for row, j in enumerate(kept):
        sd = float(np.sqrt(max(covariance[row, row], 0.0)))
        if names[j] not in grouped:
            values[j], stderr[j] = beta[row], sd
            continue
        coefficients = {names[i]: float(transform[row, i]) for i in range(p) if transform[row, i] != 0.0}
        label = "".join(_term(c, nm, first=(m == 0)) for m, (nm, c) in enumerate(coefficients.items()))
        combinations.append(Combination(label, coefficients, float(beta[row]), sd))
        reasons.setdefault(names[j], f"only {label} is determined")
    for dep, coefs in R.items():
        if coefs and "determined" not in reasons[dep]:
            found = next((c.name for c in combinations if dep in c.coefficients), None)
            if found:
                reasons[dep] += f"; {found} is determined"
    return Solution(
        names=names, values=values, stderr=stderr, reasons=reasons, combinations=tuple(combinations), theta=theta,
        condition_number=_scaled_condition(W), kept_condition_number=fit.condition_number, residuals=residuals,
        _transform=transform, _covariance=covariance,
    )
