"""Figures: friction curves, root loci, traces, observer estimates, identification fits,
Monte Carlo histograms.

matplotlib (the ``plot`` extra) is imported inside each function, so
``import stribeck.plot`` costs nothing. Every function takes an optional
``ax`` (an Axes, or a sequence of Axes for multi-panel figures) and returns
``(figure, artists)``. Long traces are drawn at about 5000 points per line
(every k-th sample). Without ``ax`` a new figure is made: a pyplot figure
when pyplot is already imported (so ``plt.show()`` shows it), otherwise a
bare :class:`matplotlib.figure.Figure` (no global state; ``fig.savefig``).
"""

from __future__ import annotations

import sys
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native

__all__ = ["friction", "root_locus", "traces", "observers", "torque_fit", "identification", "histogram", "LABELS"]

#: Axis label (with unit) of each SimulationResult signal.
LABELS: Dict[str, str] = {
    "t": "time (s)",
    "theta": "angle (rad)",
    "theta_meas": "measured angle (rad)",
    "omega": "speed (rad/s)",
    "omega_meas": "measured speed (rad/s)",
    "omega_ref": "speed reference (rad/s)",
    "i_ref": "current command (A)",
    "current": "current (A)",
    "tau_dis_hat": "DOB estimate (N·m)",
    "tau_ext_hat": "RTOB estimate (N·m)",
    "tau_fric": "friction torque (N·m)",
    "tau_ext": "external torque (N·m)",
    "p": "P part (A)",
    "i": "I part (A)",
    "d": "D part (A)",
    "compensation": "compensation (A)",
}


def _axes(ax: Any, panels: int, figsize: Tuple[float, float], sharex: bool = True) -> Tuple[Any, List[Any]]:
    """The figure and ``panels`` axes: the caller's, or new ones stacked with a shared x axis."""
    if ax is not None:
        axes = list(ax) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
        if len(axes) != panels:
            raise ValueError(f"ax must be {'one Axes' if panels == 1 else f'a sequence of {panels} Axes'}, "
                             f"got {len(axes)}")
        return axes[0].figure, axes
    if "matplotlib.pyplot" in sys.modules:
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=figsize, layout="constrained")
    else:
        from matplotlib.figure import Figure

        fig = Figure(figsize=figsize, layout="constrained")
    return fig, list(fig.subplots(panels, 1, sharex=sharex, squeeze=False)[:, 0])


def _stride(n: int, points: int = 5000) -> int:
    """Draw at most about ``points`` samples of a long trace (every k-th)."""
    return max(1, n // points)


def friction(
    speed: Any,
    torque: Any = None,
    *,
    fit: Any = None,
    unit: str = "rpm",
    torque_unit: str = "N·m",
    label: str = "measured (DOB)",
    marker: str = "o",
    ax: Any = None,
) -> Tuple[Any, List[Any]]:
    """Friction torque against speed, with a fitted law (paper Fig. 2).

    Like every plot function it takes result objects: ``friction(sweep,
    fit=fit)`` for a :class:`~stribeck.identify.SweepResult` (its converged
    points), ``friction(fit)`` for a :class:`~stribeck.identify.FrictionFit`
    (the points it was fitted to, and its law); or two arrays.

    Parameters
    ----------
    speed : SweepResult, FrictionFit or array_like
        A result, or the speeds, rad/s (m/s for a linear axis).
    torque : array_like or None
        Measured friction torque, N*m (N), drawn in milli-units; ``None``
        (only) when ``speed`` is a result.
    fit : FrictionFit or None
        Drawn as a line per direction (from :func:`stribeck.identify.fit_friction`);
        by default the fit itself when ``speed`` is a FrictionFit.
    unit : {"rpm", "rad/s", "m/s"}
        Unit of the speed axis (rpm converts from rad/s).
    torque_unit : str
        Unit name of the torque, for the label ("N" for a linear axis).
    label, marker : str
        Legend entry and matplotlib marker of the points.
    ax : Axes or None
    """
    from .presets import RPM

    if unit not in ("rpm", "rad/s", "m/s"):
        raise ValueError(f"unit = {unit!r} is not known: must be 'rpm', 'rad/s' or 'm/s'")
    scale = 1.0 / RPM if unit == "rpm" else 1.0
    speed, torque, fit = _friction_points(speed, torque, fit)
    w, tau = np.asarray(speed, dtype=float), np.asarray(torque, dtype=float)
    fig, (a,) = _axes(ax, 1, (6.4, 4.2))
    artists = [a.plot(w * scale, tau * 1e3, marker, ms=4, ls="none", label=label)[0]]
    if fit is not None:
        line_label: Optional[str] = f"{fit.model.replace('_', ' + ')} fit"
        for sign in (1.0, -1.0):  # per direction, log-spaced so a Stribeck dip shows
            side = sign * w[sign * w > 0]
            if side.size:
                grid = sign * np.geomspace(side.min(), side.max(), 300)
                artists += a.plot(grid * scale, fit.predict(grid) * 1e3, "-", color="k", lw=1.0, label=line_label)
                line_label = None
    a.axhline(0.0, color="0.8", lw=0.8, zorder=0)
    a.axvline(0.0, color="0.8", lw=0.8, zorder=0)
    a.set_xlabel(f"speed ({unit})")
    a.set_ylabel(f"friction {'force' if torque_unit == 'N' else 'torque'} (m{torque_unit})")
    a.legend(loc="upper left")
    a.grid(True, alpha=0.3)
    return fig, artists


def _friction_points(speed: Any, torque: Any, fit: Any) -> Tuple[Any, Any, Any]:
    """(speed, torque, fit) from arrays, a SweepResult or a FrictionFit."""
    from .identify import FrictionFit, SweepResult

    if isinstance(speed, (SweepResult, FrictionFit)):
        if torque is not None:
            raise TypeError(f"torque must be None when the first argument is a {type(speed).__name__}")
        if isinstance(speed, SweepResult):
            return speed.speed[speed.converged], speed.torque[speed.converged], fit
        return speed.speed, speed.torque, speed if fit is None else fit
    if torque is None:
        raise TypeError("torque is required with an array of speeds (or pass a SweepResult or FrictionFit)")
    return speed, torque, fit


def root_locus(locus: Any, *, plane: str = "s", ax: Any = None) -> Tuple[Any, List[Any]]:
    """Closed-loop poles against a parameter (paper Fig. 9), coloured by its value.

    Parameters
    ----------
    locus : RootLocus
        From :func:`stribeck.analysis.root_locus`.
    plane : {"s", "z"}
        For a discrete locus: ``"z"`` draws the poles with the unit circle;
        ``"s"`` maps them to ``s = ln(z)/ts`` (rad/s), where the stability
        boundary is the imaginary axis and a 10 kHz loop is readable.
        A continuous locus is always in the s plane.
    ax : Axes or None
    """
    from matplotlib.colors import LogNorm, Normalize

    if plane not in ("s", "z"):
        raise ValueError(f"plane = {plane!r} is not known: must be 's' or 'z'")
    fig, (a,) = _axes(ax, 1, (6.4, 4.8))
    p = np.asarray(locus.poles, dtype=complex)
    v = np.repeat(np.asarray(locus.values, dtype=float)[:, None], p.shape[1], axis=1).ravel()
    p = p.ravel()
    discrete = not locus.continuous
    if discrete and plane == "s":
        with np.errstate(divide="ignore", invalid="ignore"):
            p = np.log(p) / locus.ts
        keep = np.isfinite(p)  # z = 0 (pure delays) has no s-plane image
        p, v = p[keep], v[keep]
    positive = bool(np.all(v > 0))
    norm = LogNorm(v.min(), v.max()) if positive and v.max() > v.min() else Normalize(v.min(), v.max())
    sc = a.scatter(p.real, p.imag, c=v, s=10, cmap="viridis", norm=norm)
    artists: List[Any] = [sc]
    name = ", ".join(locus.parameter)
    fig.colorbar(sc, ax=a, label=name)
    if discrete and plane == "z":
        th = np.linspace(0, 2 * np.pi, 400)
        artists += a.plot(np.cos(th), np.sin(th), color="0.6", lw=0.8)
        a.set_xlabel("Re z")
        a.set_ylabel("Im z")
        a.set_aspect("equal")
    else:
        a.axvline(0.0, color="0.6", lw=0.8)
        a.set_xscale("symlog", linthresh=1.0)
        a.set_xlabel("Re s (1/s)" + (" (z mapped by ln(z)/ts)" if discrete else ""))
        a.set_ylabel("Im s (rad/s)")
    a.grid(True, alpha=0.3)
    return fig, artists


def traces(
    results: Union[Any, Mapping[str, Any]],
    signals: Sequence[str] = ("tau_ext", "omega"),
    *,
    ax: Any = None,
    title: Optional[str] = None,
) -> Tuple[Any, List[Any]]:
    """Signals of one or more simulations against time, one panel per signal.

    The paper's Figs. 10-11 (``{"none": r0, "dob_rtob": r1}`` with
    ``("tau_ext", "omega")``), Figs. 12-13 (one run), or the four
    compensation modes on one scenario.

    Parameters
    ----------
    results : SimulationResult or mapping of str to SimulationResult
        One run, or label to run.
    signals : sequence of str
        Fields of :class:`stribeck.SimulationResult` (see :data:`LABELS`).
    ax : sequence of Axes or None
        One per signal.
    title : str or None
    """
    if hasattr(results, "t") and not isinstance(results, Mapping):  # one SimulationResult, unlabelled
        results = {"": results}
    if not results:
        raise ValueError("results must hold at least one SimulationResult")
    unknown = [s for s in signals if s not in LABELS or s == "t"]
    if unknown or not signals:
        raise ValueError(f"signals = {list(signals)!r}: each must be one of {sorted(set(LABELS) - {'t'})}")
    for r in results.values():
        _need(r, signals)
    fig, axes = _axes(ax, len(signals), (7.0, 2.4 * len(signals) + 0.6))
    artists: List[Any] = []
    for a, name in zip(axes, signals):
        for label, r in results.items():
            k = _stride(len(r.t))
            artists += a.plot(r.t[::k], getattr(r, name)[::k], label=label, lw=1.2)
        a.set_ylabel(LABELS[name])
        a.grid(True, alpha=0.3)
    axes[-1].set_xlabel(LABELS["t"])
    if len(results) > 1:
        axes[0].legend(loc="best")
    if title:
        axes[0].set_title(title)
    return fig, artists


def _need(result: Any, signals: Sequence[str]) -> None:
    """Reads each signal once, before any figure is made: a run that did not record one
    (``simulate(..., signals=[...])``) raises its ``AttributeError`` naming it and how to record it."""
    for name in signals:
        getattr(result, name)


def observers(result: Any, *, ax: Any = None) -> Tuple[Any, List[Any]]:
    """DOB and RTOB estimates against the truth of one simulation.

    Top: ``tau_dis_hat`` against ``T_dis = F(omega) - tau_ext + (J - Jn)
    domega/dt + (Ktn - Kt) i_ref``; bottom: ``tau_ext_hat`` against
    ``tau_ext``. Both in N*m.
    """
    _need(result, ("omega", "tau_fric", "tau_ext", "i_ref", "tau_dis_hat", "tau_ext_hat"))
    cfg = result.config
    motor, resolved = cfg.motor, _native.resolve(cfg)  # Jn and Ktn as the core defaults them
    jn, ktn = resolved["observer.nominal_inertia"], resolved["observer.nominal_torque_constant"]
    accel = np.gradient(result.omega, cfg.ts)
    truth = (result.tau_fric - result.tau_ext + (motor.inertia - jn) * accel
             + (ktn - motor.torque_constant) * result.i_ref)
    fig, axes = _axes(ax, 2, (7.0, 5.4))
    k = _stride(len(result.t))
    t = result.t[::k]
    artists = axes[0].plot(t, truth[::k], color="0.4", lw=2.5, alpha=0.6, label="true T_dis")
    artists += axes[0].plot(t, result.tau_dis_hat[::k], color="C0", lw=1.0, label="DOB estimate")
    artists += axes[1].plot(t, result.tau_ext[::k], color="0.4", lw=2.5, alpha=0.6, label="true tau_ext")
    artists += axes[1].plot(t, result.tau_ext_hat[::k], color="C3", lw=1.0, label="RTOB estimate")
    axes[0].set_ylabel("disturbance torque (N·m)")
    axes[1].set_ylabel("external torque (N·m)")
    axes[1].set_xlabel(LABELS["t"])
    for a in axes:
        a.legend(loc="best")
        a.grid(True, alpha=0.3)
    return fig, artists


def torque_fit(fit: Any, *, unit: str = "N·m", ax: Any = None) -> Tuple[Any, List[Any]]:
    """Measured against modelled torque of an inverse-dynamics fit, and the residual.

    Parameters
    ----------
    fit : InverseDynamicsFit
        From :func:`stribeck.identify.inverse_dynamics`.
    unit : str
        Torque unit for the labels ("N" for a linear axis).
    ax : sequence of two Axes or None
    """
    fig, axes = _axes(ax, 2, (7.0, 5.0))
    artists = _torque_and_residual(axes, fit.t, fit, unit)
    axes[1].set_xlabel(LABELS["t"])
    for a in axes:
        a.grid(True, alpha=0.3)
    return fig, artists


def _torque_and_residual(axes: Any, x: Any, fit: Any, unit: str) -> List[Any]:
    """Measured and modelled torque on ``axes[0]``, the residual on ``axes[1]``, against ``x``."""
    artists: List[Any] = axes[0].plot(x, fit.torque, color="0.3", lw=1.0, label="measured (filtered)")
    artists += axes[0].plot(x, fit.fitted, color="C1", lw=1.0,
                            label=f"model (relative error {fit.relative_error:.1%})")
    artists += axes[1].plot(x, fit.residuals, color="C3", lw=0.8)
    axes[0].set_ylabel(f"drive {'force' if unit == 'N' else 'torque'} ({unit})")
    axes[1].set_ylabel(f"residual ({unit})")
    axes[0].legend(loc="best")
    return artists


def identification(fit: Any, *, unit: str = "N·m", ax: Any = None) -> Tuple[Any, List[Any]]:
    """An inverse-dynamics fit: measured and modelled torque, the residual, and the cutoff sensitivity.

    The third panel draws each determined parameter (and combination) at the cutoffs of
    ``fit.sensitivity`` relative to its value at the fit's cutoff (a flat
    line at 1 is a parameter the filter does not move). Runs are drawn one
    after another against the sample index when there are several.

    Parameters
    ----------
    fit : InverseDynamicsFit
        From :func:`stribeck.identify.inverse_dynamics`.
    unit : str
        Torque unit for the labels ("N" for a linear axis).
    ax : sequence of three Axes or None
    """
    fig, axes = _axes(ax, 3, (7.0, 7.5), sharex=False)
    if ax is None:  # the two signal panels share time; the sensitivity has its own axis (cutoff)
        axes[1].sharex(axes[0])
    several = len(fit.run_names) > 1
    x = np.arange(len(fit.t)) if several else fit.t
    artists = _torque_and_residual(axes, x, fit, unit)
    if several:
        for start in np.flatnonzero(np.diff(fit.run) != 0) + 1:
            for a in axes[:2]:
                a.axvline(start, color="0.7", lw=0.6)
    axes[1].set_xlabel("sample (runs one after another)" if several else LABELS["t"])
    sens = fit.sensitivity
    if sens is not None:
        for name in fit.identified + tuple(c.name for c in fit.combinations):
            ratio = sens.quantities[name] / fit[name]
            artists += axes[2].semilogx(sens.cutoffs, ratio, marker="o", lw=1.0, label=name)
        axes[2].axvline(fit.cutoff, color="0.5", ls="--", lw=0.8)
        axes[2].legend(loc="best", fontsize="small")
    axes[2].set_xlabel("cutoff (Hz)")
    axes[2].set_ylabel(f"value / value at {fit.cutoff:.3g} Hz")
    for a in axes:
        a.grid(True, alpha=0.3)
    return fig, artists


#: The metric plotted by default for each scenario.
_DEFAULT_METRIC = {"pulse": "relative_speed_error", "step": "overshoot"}


def histogram(
    result: Any,
    metric: Optional[str] = None,
    *,
    ax: Any = None,
    bins: Any = 50,
    percentiles: bool = True,
    **hist_kwargs: Any,
) -> Tuple[Any, List[Any]]:
    """Histogram of one metric of a :class:`stribeck.RobustnessResult` over its draws.

    Parameters
    ----------
    result : RobustnessResult
        The study.
    metric : str, optional
        A key of ``result.metrics`` (default: ``"relative_speed_error"`` for
        the pulse scenario, ``"overshoot"`` for the step).
    ax : matplotlib.axes.Axes, optional
        Where to draw (default: a new figure).
    bins : int or sequence
        As for :meth:`matplotlib.axes.Axes.hist`.
    percentiles : bool
        Mark the mean (solid) and the 5th and 95th percentiles (dashed).
    **hist_kwargs
        Passed on to :meth:`~matplotlib.axes.Axes.hist`.

    Returns
    -------
    figure : matplotlib.figure.Figure
    artists : list
        The bars' patches, then the marker lines. Draws whose metric is NaN
        (e.g. never settled) are left out and counted in the title.
    """
    metrics = getattr(result, "metrics", None)
    if metrics is None:
        raise TypeError(f"result must be a stribeck.RobustnessResult, got {type(result).__name__}")
    if metric is None:
        metric = _DEFAULT_METRIC.get(result.scenario, next(iter(metrics)))
    if metric not in metrics:
        raise ValueError(f"metric = {metric!r} is not known: must be one of {', '.join(metrics)}")
    values = np.asarray(metrics[metric])
    finite = values[np.isfinite(values)]
    fig, (ax,) = _axes(ax, 1, (6.0, 4.0))
    artists: List[Any] = []
    if finite.size:
        _, _, patches = ax.hist(finite, bins=bins, **hist_kwargs)
        artists.extend(patches)
        if percentiles:
            stats = result.summary[metric]
            artists.append(ax.axvline(stats["mean"], color="k", label=f"mean {stats['mean']:.4g}"))
            for p in ("p5", "p95"):
                artists.append(ax.axvline(stats[p], color="k", linestyle="--", label=f"{p} {stats[p]:.4g}"))
            ax.legend()
    unit = result.units.get(metric, "")
    ax.set_xlabel(f"{metric} ({unit})" if unit and unit != "1" else metric)
    ax.set_ylabel("draws")
    dropped = values.size - finite.size
    title = f"{result.scenario}: {values.size} draws"
    ax.set_title(title + (f", {dropped} without a value" if dropped else ""))
    return fig, artists
