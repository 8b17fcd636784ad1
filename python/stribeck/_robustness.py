"""Monte Carlo robustness: how the compensator degrades when the plant is not the model.

:func:`robustness` draws plants around a nominal config, runs them all with
:func:`stribeck.simulate_batch` (on this machine, or chunk by chunk on a Dask
cluster) and returns the metrics of every draw with summary statistics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Dict, Mapping, Optional, Tuple

import numpy as np
import numpy.typing as npt

from . import scenarios
from ._config import Config, real_number
from ._simulate import FloatArray, Precision, _check_config
from . import _native
from ._batch_inputs import NOISE, SEED, independent_seeds, noises
from .batch import PARAMETERS, simulate_batch

__all__ = ["RobustnessResult", "robustness", "SCENARIOS"]

#: Scenarios, their default duration (s) and amplitude (N*m for "pulse", rad/s for "step").
SCENARIOS = {"pulse": (0.5, 0.01), "step": (1.0, 10.0)}

_PULSE_START, _PULSE_WIDTH = 0.1, 0.1  # s
_TRUNCATE = 3.0  # normal draws are truncated at +-3 standard deviations
_PERCENTILES = (5.0, 50.0, 95.0)

#: Metrics of each scenario, with units.
METRIC_UNITS = {
    "pulse": {
        "speed_error": "rad/s", "relative_speed_error": "1", "rtob_rms": "N*m", "rtob_peak": "N*m",
        "peak_current": "A", "final_omega": "rad/s",
    },
    "step": {
        "overshoot": "%", "settling_time": "s", "tracking_error": "rad/s", "rtob_rms": "N*m",
        "rtob_peak": "N*m", "peak_current": "A", "final_omega": "rad/s",
    },
}


@dataclass(frozen=True, eq=False)
class RobustnessResult:
    """The draws of :func:`robustness` and what they did.

    Attributes
    ----------
    params : mapping of str to ndarray, shape (n,)
        The drawn value of each uncertain parameter, per draw (SI units).
    metrics : mapping of str to ndarray, shape (n,)
        Per-draw metrics (units in :attr:`units`).
    summary : mapping of str to mapping of str to float
        Per metric: ``count`` (finite draws), ``mean``, ``std`` (ddof=1),
        ``min``, ``p5``, ``p50``, ``p95``, ``max``, over the finite draws.
    nominal : mapping of str to float
        The nominal value of each uncertain parameter.
    units : mapping of str to str
        Unit of each metric.
    scenario : str
    duration, amplitude : float
        The scenario's length (s) and amplitude (N*m or rad/s).
    seed : int
        The seed the draws came from (pass it back to reproduce them).
    config : Config
        The nominal config, with the controller's model pinned (see :func:`robustness`).
    loop_seconds : float
        Wall time of the Rust loops, s (summed over chunks).
    diverged : ndarray of bool, shape (n,)
        The draws whose plant state left the finite range (an unstable loop):
        their metrics are NaN and the summary leaves them out.
    noise_seeds : ndarray of int64, shape (n,), or None
        With ``noise="independent"``, the ``sensor.seed`` of each draw (its
        noise is that of :func:`stribeck.simulate` with this seed); None with
        ``noise="shared"``.
    """

    params: Mapping[str, FloatArray]
    metrics: Mapping[str, FloatArray]
    summary: Mapping[str, Mapping[str, float]]
    nominal: Mapping[str, float]
    units: Mapping[str, str]
    scenario: str
    duration: float
    amplitude: float
    seed: int
    config: Config
    loop_seconds: float
    diverged: npt.NDArray[np.bool_]
    noise_seeds: Optional[npt.NDArray[np.int64]] = None

    @property
    def n(self) -> int:
        """Number of draws."""
        return len(next(iter(self.metrics.values())))

    def __len__(self) -> int:
        """Number of draws, :attr:`n`."""
        return self.n

    def table(self) -> str:
        """The summary as a markdown table."""
        cols = ("count", "mean", "std", "min", "p5", "p50", "p95", "max")
        lines = ["| metric | unit | " + " | ".join(cols) + " |", "|---|---|" + "---:|" * len(cols)]
        for name, stats in self.summary.items():
            cells = " | ".join(f"{stats[c]:.4g}" if c != "count" else f"{stats[c]:.0f}" for c in cols)
            lines.append(f"| {name} | {self.units[name]} | {cells} |")
        return "\n".join(lines)


def _summary(values: np.ndarray) -> Dict[str, float]:
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        stats = dict.fromkeys(("mean", "std", "min", "p5", "p50", "p95", "max"), math.nan)
        return {"count": 0.0, **stats}
    p5, p50, p95 = np.percentile(finite, _PERCENTILES)
    return {
        "count": float(finite.size),
        "mean": float(finite.mean()),
        "std": float(finite.std(ddof=1)) if finite.size > 1 else math.nan,
        "min": float(finite.min()),
        "p5": float(p5),
        "p50": float(p50),
        "p95": float(p95),
        "max": float(finite.max()),
    }


def _spec(name: str, spec: Any, distribution: str) -> Tuple[str, str, float, float]:
    """(kind, distribution, a, b): kind "relative"/"absolute" with spread a, or "bounds" [a, b]."""

    def real(value: Any, what: str) -> float:
        real_number(f"uncertainty[{name!r}] {what}", value)
        if not (math.isfinite(value) and value >= 0):
            raise ValueError(f"uncertainty[{name!r}] {what} = {value} is out of range: must be finite and >= 0")
        return float(value)

    if isinstance(spec, tuple):
        if len(spec) != 2:
            raise ValueError(f"uncertainty[{name!r}] = {spec!r}: a tuple must be (low, high)")
        low, high = (float(v) for v in spec)
        if not (math.isfinite(low) and math.isfinite(high) and low <= high):
            raise ValueError(f"uncertainty[{name!r}] = {spec!r}: must be finite with low <= high")
        return "bounds", "uniform", low, high
    if isinstance(spec, Mapping):
        keys = set(spec) - {"distribution"}
        if len(keys) != 1 or not keys <= {"relative", "absolute"}:
            raise ValueError(f"uncertainty[{name!r}] = {spec!r}: give exactly one of 'relative' or 'absolute' "
                             "(and optionally 'distribution')")
        kind = keys.pop()
        dist = spec.get("distribution", distribution)
        if dist not in ("normal", "uniform"):
            raise ValueError(f"uncertainty[{name!r}] distribution = {dist!r}: must be 'normal' or 'uniform'")
        return kind, dist, real(spec[kind], kind), 0.0
    return "relative", distribution, real(spec, "relative spread"), 0.0


def _draw(rng: np.random.Generator, n: int, dist: str) -> np.ndarray:
    """Standard draws: normal truncated at +-3 (resampled), or uniform on [-1, 1)."""
    if dist == "uniform":
        return rng.uniform(-1.0, 1.0, n)
    z = rng.standard_normal(n)
    bad = np.abs(z) > _TRUNCATE
    while bad.any():
        z[bad] = rng.standard_normal(int(bad.sum()))
        bad = np.abs(z) > _TRUNCATE
    return z


def _pinned(config: Config) -> Config:
    """``config`` with the controller's nominal model written out, so that
    varying the plant leaves the observers and the friction model nominal."""
    r = _native.resolve(config)
    observer = replace(
        config.observer,
        nominal_inertia=r["observer.nominal_inertia"],
        nominal_torque_constant=r["observer.nominal_torque_constant"],
    )
    return replace(config, observer=observer, friction_model=config.model)


def _run_chunk(
    config: Config, duration: float, params: Dict[str, np.ndarray], options: Dict[str, Any]
) -> Tuple[Dict[str, np.ndarray], float]:
    """One chunk of draws (a Dask task): metrics and loop time."""
    result = simulate_batch(config, duration, params=params, record="metrics", on_divergence="nan", **options)
    return dict(result.metrics), result.loop_seconds


def robustness(
    config: Config,
    uncertainty: Mapping[str, Any],
    *,
    n: int = 1000,
    scenario: str = "pulse",
    seed: Optional[int] = None,
    duration: Optional[float] = None,
    amplitude: Optional[float] = None,
    distribution: str = "normal",
    precision: Precision = "f64",
    threads: Optional[int] = None,
    client: Any = None,
    chunk_size: Optional[int] = None,
    progress: bool = False,
    noise: str = "independent",
) -> RobustnessResult:
    """Monte Carlo study of the closed loop over uncertain plant (or controller) parameters.

    The controller keeps its nominal model: before drawing, ``config`` gets
    its observer's ``nominal_inertia`` and ``nominal_torque_constant`` and
    its ``friction_model`` written out (from the
    defaults they resolve to), so a draw of ``"motor.inertia"`` changes the
    plant's ``J`` and not the observers' ``Jn``. Fields that follow another
    one in the plant still do (``friction.static`` and the negative direction
    follow ``friction.coulomb`` when unset, ``Ke`` follows ``Kt``).

    Parameters
    ----------
    config : Config
        The nominal config.
    uncertainty : dict of str to spread
        For each parameter (a name of :data:`stribeck.batch.PARAMETERS`):

        - a float ``s``: relative spread, ``x = x0 * (1 + s*z)``;
        - ``{"relative": s}`` the same, ``{"absolute": a}``: ``x = x0 + a*z``
          in the parameter's SI unit; either may add ``"distribution"``;
        - a tuple ``(low, high)``: uniform between absolute bounds.

        ``z`` is standard normal truncated at +-3 (``distribution="normal"``)
        or uniform on [-1, 1) (``"uniform"``). Draws are taken parameter by
        parameter in sorted order of the names, ``n`` at a time, from
        ``numpy.random.default_rng(seed)``. A draw out of a parameter's range
        (e.g. a negative inertia) raises ``ValueError`` naming the draw.
    n : int
        Number of draws.
    scenario : {"pulse", "step"}
        ``"pulse"`` (default): the paper's free-inertia test, an external
        torque pulse of ``amplitude`` N*m (default 0.01) from 0.1 s for 0.1 s,
        over ``duration`` s (default 0.5); metrics ``speed_error`` =
        final speed minus ``impulse/J`` of the drawn (true) inertia,
        ``relative_speed_error`` = that over ``impulse/J``. ``"step"``: a
        speed-reference step of ``amplitude`` rad/s (default 10) at t = 0 over
        ``duration`` s (default 1), needs ``config.controller = "velocity"``;
        metrics ``overshoot`` (%), ``settling_time`` (2 % band, s; NaN if not
        settled) and ``tracking_error`` (final speed minus reference). Both
        add ``rtob_rms``, ``rtob_peak`` (N*m), ``peak_current`` (A) and
        ``final_omega`` (rad/s).
    seed : int, optional
        Seed of the draws; ``None`` draws one (returned in the result).
    duration, amplitude : float, optional
        Override the scenario's defaults.
    distribution : {"normal", "uniform"}
        Default distribution of ``z``.
    precision : {"f64", "f32", "q"}
        The controller's number type.
    threads : int, optional
        Rust worker threads per call (locally: default one per core; on a
        cluster: default 1 per task, since Dask runs tasks in parallel).
    client : dask.distributed.Client, optional
        Run chunks of draws as tasks on this cluster (the workers need
        stribeck installed). The draws are made here, so the result is
        identical to a local run with the same seed.
    chunk_size : int, optional
        Draws per task with ``client`` (default: about four tasks per worker thread).
    progress : bool
        Progress bar on stderr (local runs).
    noise : {"independent", "shared"}
        Sensor noise of the draws, when the config has any. ``"independent"``
        (the default): each draw its own sequences, draw ``d`` those of
        ``sensor.seed = stribeck.batch.independent_seeds(seed, n)[d]``
        (:attr:`RobustnessResult.noise_seeds`), so the spread of the metrics
        includes the noise's and a rerun with the same ``seed`` is identical.
        ``"shared"``: every draw the sequences of ``config.sensor.seed``.

    Returns
    -------
    RobustnessResult
    """
    config = _check_config(config)
    if scenario not in SCENARIOS:
        raise ValueError(f"scenario = {scenario!r} is not known: must be one of {tuple(SCENARIOS)}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n = {n!r} is out of range: must be an integer >= 1")
    if not isinstance(uncertainty, Mapping) or not uncertainty:
        raise ValueError("uncertainty must be a non-empty dict {parameter name: spread}")
    if distribution not in ("normal", "uniform"):
        raise ValueError(f"distribution = {distribution!r} is not known: must be 'normal' or 'uniform'")
    if scenario == "step" and config.controller != "velocity":
        raise ValueError(f"scenario='step' needs config.controller = 'velocity', got {config.controller!r}")
    if noise not in NOISE:
        raise ValueError(f"noise = {noise!r} is not known: must be one of {NOISE}")
    if seed is None:
        entropy = np.random.SeedSequence().entropy
        assert isinstance(entropy, int)  # drawn from the OS, never a sequence
        seed = entropy % 2**63
    default_duration, default_amplitude = SCENARIOS[scenario]
    duration = default_duration if duration is None else duration
    amplitude = default_amplitude if amplitude is None else float(amplitude)

    nominal_config = _pinned(config)
    resolved = _native.resolve(nominal_config)
    rng = np.random.default_rng(seed)
    params: Dict[str, np.ndarray] = {}
    nominal: Dict[str, float] = {}
    for name in sorted(uncertainty):
        if name not in PARAMETERS:
            raise ValueError(f"uncertainty has an unknown parameter {name!r}: must be one of {', '.join(PARAMETERS)}")
        kind, dist, a, b = _spec(name, uncertainty[name], distribution)
        x0 = resolved[name]
        if x0 is None or not math.isfinite(x0):
            raise ValueError(f"uncertainty[{name!r}]: the nominal value is {x0}; set it in config first")
        nominal[name] = float(x0)
        if kind == "bounds":
            params[name] = rng.uniform(a, b, int(n))
        else:
            z = _draw(rng, int(n), dist)
            params[name] = x0 * (1.0 + a * z) if kind == "relative" else x0 + a * z

    if scenario == "pulse":
        inputs = {"tau_ext": scenarios.pulse(nominal_config, duration, amplitude=amplitude,
                                             start=_PULSE_START, width=_PULSE_WIDTH)}
    else:
        inputs = {"omega_ref": scenarios.step(nominal_config, duration, amplitude=amplitude)}
    options: Dict[str, Any] = {"precision": precision, **inputs}
    noise_seeds = independent_seeds(seed, int(n)) if noise == "independent" else None
    # per-draw seeds travel with the draws (a chunk on a cluster takes its own)
    runs = params if noise_seeds is None or not noises(nominal_config) else {**params, SEED: noise_seeds}

    if client is None:
        raw, loop_seconds = _run_chunk(nominal_config, duration, runs,
                                       {**options, "threads": threads, "progress": progress})
    else:
        total_threads = sum(client.nthreads().values()) or 1
        size = chunk_size or max(1, -(-int(n) // (4 * total_threads)))
        if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 1:
            raise ValueError(f"chunk_size = {chunk_size!r} is out of range: must be an integer >= 1")
        task_options = {**options, "threads": threads or 1}
        futures = [
            client.submit(_run_chunk, nominal_config, duration, {k: v[a:a + size] for k, v in runs.items()},
                          task_options, pure=False)
            for a in range(0, int(n), size)
        ]
        parts = client.gather(futures)
        raw = {k: np.concatenate([p[0][k] for p in parts]) for k in parts[0][0]}
        loop_seconds = float(sum(p[1] for p in parts))

    metrics = _metrics(scenario, raw, params, amplitude, nominal_config)
    return RobustnessResult(
        params=params,
        metrics=metrics,
        summary={k: _summary(v) for k, v in metrics.items()},
        nominal=nominal,
        units=dict(METRIC_UNITS[scenario]),
        scenario=scenario,
        duration=float(duration),
        amplitude=amplitude,
        seed=int(seed),
        config=nominal_config,
        loop_seconds=loop_seconds,
        # A diverged motor's metrics are all NaN; a finished run's final speed never is.
        diverged=np.isnan(raw["final_omega"]),
        noise_seeds=noise_seeds,
    )


def _metrics(
    scenario: str, raw: Mapping[str, np.ndarray], params: Mapping[str, np.ndarray], amplitude: float, config: Config
) -> Dict[str, np.ndarray]:
    out: Dict[str, np.ndarray] = {}
    if scenario == "pulse":
        width = max(1, int(round(_PULSE_WIDTH / config.ts)))
        impulse = amplitude * width * config.ts  # N*m*s, as scenarios.pulse applies it
        inertia = params.get("motor.inertia", np.full(len(raw["final_omega"]), config.motor.inertia))
        expected = impulse / inertia
        out["speed_error"] = raw["final_omega"] - expected
        out["relative_speed_error"] = out["speed_error"] / expected
    else:
        out["overshoot"] = raw["overshoot"]
        out["settling_time"] = raw["settling_time"]
        out["tracking_error"] = raw["final_omega"] - amplitude
    for name in ("rtob_rms", "rtob_peak", "peak_current", "final_omega"):
        out[name] = raw[name]
    return out
