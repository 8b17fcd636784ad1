"""Fitting a friction law, Coulomb + viscous or Stribeck, per direction, to (speed, torque) points."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Dict, List, Tuple

import numpy as np
import numpy.typing as npt

from .._config import Config, Friction
from .._simulate import _check_config
from ..io import check_signal
from ._named import NamedParameters
from ._numerics import check_magnitude, inverse_gram, scaled_solve


_MODELS = ("coulomb_viscous", "stribeck")


@dataclass(frozen=True, eq=False)
class FrictionFit(NamedParameters):
    """A friction law fitted to (speed, torque) points.

    Attributes
    ----------
    model : {"coulomb_viscous", "stribeck"}
    asymmetric : bool
        One set of parameters per direction.
    names : tuple of str
        Parameter names, as the fields of :class:`stribeck.Friction`
        (magnitudes; ``*_negative`` for ``omega < 0``).
    values, stderr : ndarray
        Estimates and standard errors, in the units of the data (N*m,
        N*m*s/rad, rad/s for ``stribeck_velocity``; exponent dimensionless).
    speed, torque, residuals : ndarray
        The points used and ``torque - F(speed)``.
    r_squared : float
        Coefficient of determination.
    friction : Friction
        The fitted law, ready for ``Config.friction_model``.
    """

    model: str
    asymmetric: bool
    names: Tuple[str, ...]
    values: np.ndarray
    stderr: np.ndarray
    speed: np.ndarray
    torque: np.ndarray
    residuals: np.ndarray
    r_squared: float
    friction: Friction

    def predict(self, speed: "npt.ArrayLike") -> np.ndarray:
        """The fitted ``F(speed)``."""
        return self.friction.torque(speed)

    def to_config(self, config: Config) -> Config:
        """``config`` with this law as the controller's friction model (zero-speed band kept)."""
        config = _check_config(config)
        return replace(config, friction_model=replace(self.friction, zero_speed_band=config.model.zero_speed_band))


def _stribeck(w: np.ndarray, groups: List[np.ndarray], theta: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """The Stribeck law and its Jacobian in (Tc, Ts, B) per group, then (omega_s, delta)."""
    ws, delta = theta[-2], theta[-1]
    f = np.zeros_like(w)
    J = np.zeros((len(w), len(theta)))
    for i, g in enumerate(groups):
        tc, ts, b = theta[3 * i : 3 * i + 3]
        x = np.abs(w[g] / ws)
        xd = x**delta
        e = np.exp(-xd)
        sgn = np.sign(w[g])
        f[g] = sgn * (tc + (ts - tc) * e) + b * w[g]
        J[g, 3 * i : 3 * i + 3] = np.column_stack([sgn * (1 - e), sgn * e, w[g]])
        J[g, -2] = sgn * (ts - tc) * e * delta * xd / ws
        with np.errstate(divide="ignore", invalid="ignore"):
            J[g, -1] = np.where(x > 0, -sgn * (ts - tc) * e * xd * np.log(x), 0.0)
    return f, J


def _fit_stribeck(
    w: np.ndarray, tau: np.ndarray, asymmetric: bool
) -> Tuple[Tuple[str, ...], np.ndarray, np.ndarray, np.ndarray]:
    """Nonlinear least squares in (Tc, Ts - Tc >= 0, B) per side, log omega_s, delta in [0.5, 4]."""
    import scipy.optimize

    groups = [w > 0, w < 0] if asymmetric else [np.ones(w.shape, dtype=bool)]
    m = len(groups)
    fast = np.abs(w) >= np.median(np.abs(w))
    start = fit_friction(w[fast], tau[fast], asymmetric=asymmetric)
    slow = np.abs(w) <= np.quantile(np.abs(w), 0.25)
    p0: List[float] = []
    for g, side in zip(groups, ("", "_negative")):
        tc, b = start[f"coulomb{side}"], start[f"viscous{side}"]
        bump = np.abs(tau[g & slow] - b * w[g & slow]) - tc if np.any(g & slow) else np.zeros(1)
        p0 += [max(tc, 1e-12), max(float(bump.max()), 1e-3 * max(tc, 1e-12)), b]
    p0 += [math.log(float(np.quantile(np.abs(w), 0.1))), 2.0]

    def natural(p: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """(Tc, Ts, B, ..., omega_s, delta) and d(natural)/dp."""
        theta, D = np.array(p, dtype=float), np.eye(len(p))
        for i in range(m):
            theta[3 * i + 1] = p[3 * i] + p[3 * i + 1]
            D[3 * i + 1, 3 * i] = 1.0
        theta[-2] = D[-2, -2] = math.exp(p[-2])
        return theta, D

    def residual(p: np.ndarray) -> np.ndarray:
        out: np.ndarray = _stribeck(w, groups, natural(p)[0])[0] - tau
        return out

    def jacobian(p: np.ndarray) -> np.ndarray:
        theta, D = natural(p)
        out: np.ndarray = _stribeck(w, groups, theta)[1] @ D
        return out

    lower = [0.0, 0.0, -np.inf] * m + [-np.inf, 0.5]
    upper = [np.inf] * (3 * m + 1) + [4.0]
    sol = scipy.optimize.least_squares(residual, np.clip(p0, lower, upper), jac=jacobian, bounds=(lower, upper),
                                       x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=2000)
    values = natural(sol.x)[0]
    predicted, jac = _stribeck(w, groups, values)
    names = [f"{n}{side}" for side in ("", "_negative")[:m] for n in ("coulomb", "static", "viscous")]
    return tuple(names + ["stribeck_velocity", "stribeck_exponent"]), values, jac, predicted


def fit_friction(
    speed: "npt.ArrayLike",
    torque: "npt.ArrayLike",
    *,
    model: str = "coulomb_viscous",
    asymmetric: bool = True,
) -> FrictionFit:
    """Fit a friction law to measured or simulated (speed, torque) points.

    ``"coulomb_viscous"``: ``F = Tc sgn(omega) + B omega`` by linear least
    squares. ``"stribeck"``: ``F = (Tc + (Ts - Tc) exp(-|omega/omega_s|^delta))
    sgn(omega) + B omega`` by nonlinear least squares (``Ts >= Tc``,
    ``delta`` in [0.5, 4], shared by both directions), started from a
    Coulomb + viscous fit of the faster half of the points. Standard errors
    are ``sqrt(diag(s^2 (J^T J)^-1))`` with ``s^2`` the residual variance.
    Points at zero speed are left out (the sign is undefined there).

    Parameters
    ----------
    speed : array_like
        Speeds, rad/s (or any unit).
    torque : array_like
        Friction torque at each speed, N*m (or any unit).
    model : {"coulomb_viscous", "stribeck"}
    asymmetric : bool
        Separate parameters for ``omega > 0`` and ``omega < 0``.

    Returns
    -------
    FrictionFit
    """
    w = check_magnitude("speed", check_signal("speed", speed))
    tau = check_magnitude("torque", check_signal("torque", torque))
    if len(w) != len(tau):
        raise ValueError(f"speed and torque must have one length, got {len(w)} and {len(tau)}")
    if model not in _MODELS:
        raise ValueError(f"model = {model!r} is not known: must be one of {_MODELS}")
    if not isinstance(asymmetric, (bool, np.bool_)):
        raise TypeError(f"asymmetric must be a bool, got {type(asymmetric).__name__}")
    w, tau = w[w != 0], tau[w != 0]
    pos, neg = w > 0, w < 0
    need = 2 if model == "coulomb_viscous" else 3
    for side, label in zip([pos, neg] if asymmetric else [pos | neg], ("omega > 0", "omega < 0", "all")):
        if np.unique(w[side]).size < need:
            raise ValueError(
                f"speed has {np.unique(w[side]).size} distinct non-zero values for {label}: model = {model!r}"
                f"{' with asymmetric = True' if asymmetric else ''} needs at least {need}"
            )
    if model == "stribeck":
        names, values, jac, predicted = _fit_stribeck(w, tau, bool(asymmetric))
    else:
        if asymmetric:
            names = ("coulomb", "viscous", "coulomb_negative", "viscous_negative")
            jac = np.column_stack([pos * 1.0, w * pos, -1.0 * neg, w * neg])
        else:
            names, jac = ("coulomb", "viscous"), np.column_stack([np.sign(w), w])
        values = scaled_solve(jac, tau).beta  # unit-scaled columns: speeds of 1e8 beside a unit sgn column
        predicted = jac @ values
    residuals = tau - predicted
    s2 = float(residuals @ residuals) / max(len(tau) - len(values), 1)
    stderr = np.sqrt(np.clip(np.diag(s2 * inverse_gram(jac)), 0.0, None))
    total = float(np.sum((tau - tau.mean()) ** 2))
    r2 = 1.0 - float(residuals @ residuals) / total if total > 0 else 1.0
    params: Dict[str, Any] = dict(zip(names, (float(v) for v in values)))
    for key in ("coulomb", "coulomb_negative", "static", "static_negative"):
        if key in params:
            params[key] = max(params[key], 0.0)  # a negative level is not a friction law
    return FrictionFit(model, bool(asymmetric), names, values, stderr, w, tau, residuals, r2, Friction(**params))
