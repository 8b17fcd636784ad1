"""Many motors in one call: :func:`simulate_batch` and :class:`BatchResult`.

The loops run in Rust (crate ``stribeck-batch``) with the GIL released,
spread over a pool of threads built for the call. Motor ``m``'s traces are
bit-identical to ``stribeck.simulate`` of its own config, whatever the number
of threads or chunks: in the common case (ideal current source, Coulomb and
viscous friction, exact sensor, ``controller="none"`` or ``"velocity"``,
``precision="f64"``) sixteen motors at a time run as lanes of packed AVX2
arithmetic that performs the core's own floating-point operations in the
core's order (a motor whose plant step needs the plant's substep logic takes
that step through the core); every other config runs the core's step itself.
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass
from typing import Any, Dict, List, Literal, Mapping, Optional, Sequence, Tuple

import numpy as np

from . import _native
from ._config import Config, real_number
from ._simulate import SIGNALS as _SIGNALS
from ._simulate import (
    ArrayLike, FloatArray, Precision, SimulationResult, _check_config, _check_memory, _check_precision,
    _check_signals, _noise, _series, _signal, _size,
)

__all__ = ["BatchResult", "simulate_batch", "PARAMETERS", "SIGNALS", "METRICS"]

#: Signals ``record="full"`` can keep (those of :class:`stribeck.SimulationResult`,
#: from the core's table: ``stribeck._native.SIGNALS``).
SIGNALS = _SIGNALS

#: Per-motor metrics, computed online (see :func:`simulate_batch`).
METRICS = (
    "final_omega", "final_theta", "peak_omega", "omega_at", "rtob_rms", "rtob_peak",
    "peak_current", "overshoot", "settling_time",
)

_MOTOR = (
    "inertia", "torque_constant", "current_time_constant", "resistance", "inductance",
    "back_emf_constant", "current_loop_bandwidth", "supply_voltage",
)
_FRICTION = (
    "coulomb", "viscous", "static", "stribeck_velocity", "stribeck_exponent", "coulomb_negative",
    "viscous_negative", "static_negative", "zero_speed_band",
)
_OBSERVER = ("cutoff", "reaction_cutoff", "nominal_inertia", "nominal_torque_constant")
_PID = ("kp", "ki", "kd", "derivative_filter", "integral_limit")

#: Names accepted in ``params``: dotted paths of :class:`stribeck.Config` fields.
PARAMETERS = (
    tuple(f"motor.{n}" for n in _MOTOR)
    + tuple(f"friction.{n}" for n in _FRICTION)
    + tuple(f"friction_model.{n}" for n in _FRICTION)
    + tuple(f"observer.{n}" for n in _OBSERVER)
    + tuple(f"velocity_pid.{n}" for n in _PID)
    + tuple(f"position_pid.{n}" for n in _PID)
    + ("current_limit", "speed_limit")
)

_GROUP_SIZE = _native.GROUP_SIZE  # motors per group of a Rust worker


def _first(*values: Any) -> Any:
    for v in values:
        if v is not None:
            return v
    return None


def _resolved(config: Config, params: Mapping[str, Any]) -> Dict[str, Any]:
    """The value each parameter takes in a run, as the binding's config reader
    resolves defaults (``None`` fields follow another field), with ``params``
    replacing config fields. Returns every resolved parameter of the Rust side."""

    def v(path: str) -> Any:
        if path in params:
            return params[path]
        group, _, name = path.rpartition(".")
        if group == "friction_model" and config.friction_model is None:
            return v(f"friction.{name}")  # the model is the true friction
        return getattr(getattr(config, group) if group else config, name)

    inf = math.inf
    out: Dict[str, Any] = {f"motor.{n}": v(f"motor.{n}") for n in _MOTOR}
    out["motor.back_emf_constant"] = _first(v("motor.back_emf_constant"), v("motor.torque_constant"))
    out["motor.supply_voltage"] = _first(v("motor.supply_voltage"), inf)
    for g in ("friction", "friction_model"):
        tc = v(f"{g}.coulomb")
        tc_neg = _first(v(f"{g}.coulomb_negative"), tc)
        out[f"{g}.coulomb"] = tc
        out[f"{g}.static"] = _first(v(f"{g}.static"), tc)
        out[f"{g}.viscous"] = v(f"{g}.viscous")
        out[f"{g}.coulomb_negative"] = tc_neg
        out[f"{g}.static_negative"] = _first(v(f"{g}.static_negative"), v(f"{g}.static"), tc_neg)
        out[f"{g}.viscous_negative"] = _first(v(f"{g}.viscous_negative"), v(f"{g}.viscous"))
        out[f"{g}.stribeck_velocity"] = v(f"{g}.stribeck_velocity")
        out[f"{g}.stribeck_exponent"] = v(f"{g}.stribeck_exponent")
    out["friction_model.zero_speed_band"] = v("friction_model.zero_speed_band")
    out["observer.cutoff"] = v("observer.cutoff")
    out["observer.reaction_cutoff"] = _first(v("observer.reaction_cutoff"), v("observer.cutoff"))
    out["observer.nominal_inertia"] = _first(v("observer.nominal_inertia"), v("motor.inertia"))
    out["observer.nominal_torque_constant"] = _first(
        v("observer.nominal_torque_constant"), v("motor.torque_constant")
    )
    for loop in ("velocity_pid", "position_pid"):
        for n in _PID:
            out[f"{loop}.{n}"] = v(f"{loop}.{n}")
        out[f"{loop}.integral_limit"] = _first(v(f"{loop}.integral_limit"), inf)
    out["current_limit"] = _first(v("current_limit"), inf)
    out["speed_limit"] = _first(v("speed_limit"), inf)
    return out


def _check_params(params: Optional[Mapping[str, Any]], motors: Optional[int]) -> Tuple[Dict[str, np.ndarray], int]:
    """``params`` as C-contiguous float64 arrays of one length, and that length."""
    if params is None:
        params = {}
    if not isinstance(params, Mapping):
        raise TypeError(f"params must be a dict {{name: array}}, got {type(params).__name__}")
    if motors is not None:
        if isinstance(motors, bool) or not isinstance(motors, (int, np.integer)) or motors < 1:
            raise ValueError(f"motors = {motors!r} is out of range: must be an integer >= 1")
        motors = int(motors)
    arrays: Dict[str, np.ndarray] = {}
    for name, value in params.items():
        if name not in PARAMETERS:
            raise ValueError(f"params has an unknown parameter {name!r}: must be one of {', '.join(PARAMETERS)}")
        array = np.asarray(value)
        if array.dtype.kind not in "iuf" or array.dtype == np.bool_:
            raise TypeError(f"params[{name!r}] must hold real numbers, got dtype {array.dtype}")
        if array.ndim > 1:
            raise ValueError(f"params[{name!r}] must be 1-D (one value per motor), got shape {array.shape}")
        arrays[name] = np.array(array, dtype=np.float64)  # a copy: the result keeps it
    lengths = {name: a.size for name, a in arrays.items() if a.ndim == 1}
    sizes = set(lengths.values())
    if motors is None:
        if not sizes:
            raise ValueError("give motors= or at least one 1-D array in params (one value per motor)")
        if len(sizes) > 1:
            raise ValueError(f"params arrays differ in length: {lengths}; each needs one value per motor")
        motors = sizes.pop()
    for name, n in lengths.items():
        if n != motors:
            raise ValueError(f"params[{name!r}] has {n} values: must have one per motor ({motors})")
    if motors < 1:
        raise ValueError("motors must be >= 1: params arrays are empty")
    for name, a in arrays.items():
        if np.isnan(a).any():
            k = int(np.flatnonzero(np.isnan(a))[0]) if a.ndim else 0
            raise ValueError(f"params[{name!r}][{k}] is NaN")
    return arrays, motors


def _broadcast(arrays: Dict[str, np.ndarray], motors: int) -> Dict[str, np.ndarray]:
    """Each float of ``params`` as one value per motor (after the memory check)."""
    return {name: np.full(motors, float(a)) if a.ndim == 0 else a for name, a in arrays.items()}


_MAX_THREADS = 1024


def _check_batch_memory(motors: int, steps: int, signals: Sequence[str], params: int, series: int) -> None:
    """The shared estimate (see ``_simulate._check_memory``) for a batch: the traces, the
    per-motor metrics and parameters (and their copies), the time grid and the input arrays."""
    traces = motors * steps * len(signals) * 8
    per_motor = len(METRICS) + 2 * params
    rest = motors * per_motor * 8 + steps * (1 + 2 * series) * 8
    if signals:
        _check_memory(
            "record='full'", traces + rest,
            f"{motors} motors x {steps} steps x {len(signals)} signals x 8 bytes) and {_size(rest)} "
            "(per-motor metrics and parameters, the time grid and the inputs",
            "record fewer signals (signals=[...]), fewer motors or steps, or use record='metrics' "
            "(memory independent of steps but for the time grid)",
        )
    else:
        _check_memory(
            "record='metrics'", rest,
            f"motors = {motors}: {motors} motors x {per_motor} values x 8 bytes for the metrics and "
            f"parameters, and {steps} steps x {1 + 2 * series} arrays x 8 bytes for the time grid and inputs",
            "use fewer motors (in several calls) or fewer steps",
        )


class _Progress:
    """A one-line progress bar on stderr."""

    def __init__(self, total: int) -> None:
        self.total, self.start = total, time.perf_counter()

    def update(self, done: int) -> None:
        elapsed = time.perf_counter() - self.start
        frac = done / self.total
        bar = "#" * int(30 * frac)
        eta = f", ~{elapsed * (1 / frac - 1):.1f} s left" if 0 < frac < 1 else ""
        sys.stderr.write(f"\rsimulate_batch [{bar:<30}] {100 * frac:5.1f} % "
                         f"({done}/{self.total} motors) {elapsed:.1f} s{eta}")
        if done >= self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Many runs of :func:`simulate_batch`, one per motor, on one time grid.

    Attributes
    ----------
    t : ndarray, shape (steps,)
        Time of each sample, s.
    params : mapping of str to ndarray, shape (motors,)
        The per-motor parameters as given (SI units).
    traces : mapping of str to ndarray, shape (motors, steps)
        ``record="full"``: each recorded signal, row ``m`` for motor ``m``
        (names and units of :class:`stribeck.SimulationResult`); empty for
        ``record="metrics"``. Also readable as attributes (``result.omega``).
    metrics : mapping of str to ndarray, shape (motors,)
        Per-motor metrics (see :func:`simulate_batch`), also as attributes.
    config : Config
        The nominal configuration.
    precision, record : str
        As passed.
    threads : int
        Worker threads the Rust pool ran.
    loop_seconds : float
        Wall time of the Rust loops, s (summed over chunks).
    """

    t: FloatArray
    params: Mapping[str, FloatArray]
    traces: Mapping[str, FloatArray]
    metrics: Mapping[str, FloatArray]
    config: Config
    precision: Precision
    record: str
    threads: int
    loop_seconds: float

    @property
    def motors(self) -> int:
        """Number of motors."""
        return len(self.metrics["final_omega"])

    def __len__(self) -> int:
        return self.motors

    def __getattr__(self, name: str) -> np.ndarray:
        for group in ("traces", "metrics"):
            values: Mapping[str, np.ndarray] = self.__dict__.get(group, {})
            if name in values:
                return values[name]
        if name in SIGNALS:
            raise AttributeError(f"{name!r} was not recorded: pass record='full' and include it in signals")
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def motor(self, m: int) -> SimulationResult:
        """Motor ``m``'s traces as a :class:`stribeck.SimulationResult` (needs every signal recorded)."""
        missing = [s for s in SIGNALS if s not in self.traces]
        if missing:
            raise ValueError(f"motor() needs record='full' with every signal; missing {missing}")
        if not -self.motors <= m < self.motors:
            raise IndexError(f"motor {m} is out of range for {self.motors} motors")
        return SimulationResult(
            t=self.t, config=self.config, precision=self.precision, loop_seconds=float("nan"),
            **{s: self.traces[s][m] for s in SIGNALS},
        )


def simulate_batch(
    config: Config,
    duration: float,
    *,
    params: Optional[Mapping[str, ArrayLike]] = None,
    motors: Optional[int] = None,
    tau_ext: ArrayLike = 0.0,
    omega_ref: ArrayLike = 0.0,
    theta_ref: ArrayLike = 0.0,
    record: str = "full",
    signals: Optional[Sequence[str]] = None,
    at: Optional[float] = None,
    settling_band: float = 0.02,
    precision: Precision = "f64",
    threads: Optional[int] = None,
    progress: bool = False,
    on_divergence: Literal["raise", "nan"] = "raise",
) -> BatchResult:
    """Simulate many motors, each with its own parameters, in one call.

    Motor ``m`` is ``config`` with every field named in ``params`` replaced
    by ``params[name][m]``, exactly as :func:`dataclasses.replace` would do
    it; its run is bit-identical to :func:`stribeck.simulate` of that config
    with the same inputs. Fields left ``None`` in ``config`` still follow the
    field they default to: without ``observer.nominal_inertia`` the observers
    use each motor's own inertia, without ``friction_model`` the model is each
    motor's own friction, ``friction.static`` follows ``friction.coulomb``.
    Set those fields in ``config`` to keep the controller nominal (as
    :func:`stribeck.robustness` does).

    Parameters
    ----------
    config : Config
        The nominal plant, sensor and controller.
    duration : float
        Simulated time, s; ``round(duration/ts)`` control periods per motor.
    params : dict of str to array, optional
        Per-motor values, one 1-D array (or a float, broadcast) per name; the
        names are dotted paths of :class:`Config` fields, in its SI units
        (see :data:`PARAMETERS`: ``"motor.inertia"``, ``"motor.torque_constant"``,
        ``"friction.coulomb"``, ``"friction.viscous"``, ``"friction.static"``,
        ``"friction_model.coulomb"``, ``"observer.cutoff"``,
        ``"observer.nominal_inertia"``, ``"velocity_pid.kp"``,
        ``"current_limit"``, ...). With ``config.friction_model = None``,
        ``"friction_model.*"`` names replace fields of a copy of the motor's
        own friction (after its ``"friction.*"`` replacements).
    motors : int, optional
        Number of motors; needed only when ``params`` has no array.
    tau_ext, omega_ref, theta_ref : float or array
        Inputs shared by every motor, as for :func:`stribeck.simulate`
        (N*m, rad/s, rad; a float or one value per control period). Sensor
        noise, if configured, is the same sequence for every motor (the
        config's seed).
    record : {"full", "metrics"}
        ``"full"``: keep ``signals`` as ``(motors, steps)`` arrays and the
        metrics; ``"metrics"``: the metrics only, memory independent of the
        number of steps.
    signals : sequence of str, optional
        The signals ``"full"`` keeps (default all of :data:`SIGNALS`).
    at : float, optional
        Time, s, of the sample reported as metric ``omega_at``.
    settling_band : float
        Relative half-width of the settling band, default 0.02 (2 %).
    precision : {"f64", "f32", "q"}
        Number type of the controllers, as for :func:`stribeck.simulate`.
    threads : int, optional
        Worker threads (default: one per core).
    progress : bool
        Draw a progress bar on stderr (the batch then runs in chunks of motors;
        results do not depend on it).
    on_divergence : {"raise", "nan"}
        What a motor whose plant state leaves the finite range does:
        ``"raise"`` stops the batch with a :class:`FloatingPointError`;
        ``"nan"`` gives that motor NaN metrics (and NaN samples from the
        first out-of-range one on) and runs the others to the end, exactly as
        they would run without it (a Monte-Carlo study counts its unstable draws).

    Returns
    -------
    BatchResult
        With per-motor ``metrics``, computed online from the samples
        ``k = 0..steps-1``, ``e = tau_ext_hat - tau_ext`` and ``r`` the final
        value of ``omega_ref``, measured from the first sample ``k0`` of its
        final constant stretch:

        - ``final_omega`` (rad/s), ``final_theta`` (rad): the last sample;
        - ``peak_omega``: ``max |omega|``, rad/s; ``omega_at``: ``omega`` at ``at``
          (NaN without ``at``);
        - ``rtob_rms``, ``rtob_peak``: RMS and peak of ``|e|``, N*m (the RTOB's error);
        - ``peak_current``: ``max |i_ref|``, A;
        - ``overshoot``: ``100 * max(0, max_{k>=k0} (omega - r)/r)``, %;
        - ``settling_time``: time from ``k0`` until ``omega`` stays within
          ``settling_band*|r|`` of ``r``, s (NaN if not settled by the end);
          both NaN when ``r = 0``.

    Raises
    ------
    ValueError
        An unknown parameter or signal name (the message lists the allowed
        ones), arrays of the wrong length, a motor whose parameters are out of
        range (the message names the motor and the parameter).
    MemoryError
        Before anything is allocated, when the run would need more memory
        than is available or than ``STRIBECK_MEMORY_LIMIT`` allows (the
        message gives the sizes; see :func:`stribeck.simulate`).
    FloatingPointError
        With ``on_divergence="raise"``, a motor's plant state left the finite range (an unstable loop, or a
        parameter outside its physical range): the message names the motor,
        the step and its time. Checked once per chunk of steps, so it costs
        nothing measurable.
    KeyboardInterrupt
        Ctrl-C, within a few milliseconds, whether or not ``progress`` is set.
    """
    config = _check_config(config)
    precision = _check_precision(precision)
    steps = config.steps(duration)
    arrays, motors = _check_params(params, motors)
    if on_divergence not in ("raise", "nan"):
        raise ValueError(f"on_divergence = {on_divergence!r} is not known: must be 'raise' or 'nan'")
    if record not in ("full", "metrics"):
        raise ValueError(f"record = {record!r} is not known: must be 'full' or 'metrics'")
    if signals is None:
        signals = SIGNALS if record == "full" else ()
    else:
        signals = _check_signals(signals)
        if record == "metrics" and signals:
            raise ValueError("signals is only used with record='full'")
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, (int, np.integer))
                                or not 1 <= threads <= _MAX_THREADS):
        raise ValueError(f"threads = {threads!r} is out of range: must be an integer in [1, {_MAX_THREADS}] "
                         "(or None: one per core)")
    at_index = None
    if at is not None:
        real_number("at (s)", at)
        at_index = int(round(at / config.ts)) if math.isfinite(at) else -1
        if not 0 <= at_index < steps:
            raise ValueError(f"at = {at} is out of range: must be in [0, {(steps - 1) * config.ts}] s")
    if not (isinstance(settling_band, (int, float, np.integer, np.floating)) and settling_band > 0
            and math.isfinite(settling_band)):
        raise ValueError(f"settling_band = {settling_band!r} is out of range: must be finite and > 0")
    per_motor = sum(isinstance(v, np.ndarray) for v in _resolved(config, arrays).values())
    noises = (config.sensor.current_noise > 0) + (config.sensor.velocity_noise > 0)
    _check_batch_memory(motors, steps, signals, per_motor, _series(tau_ext, omega_ref, theta_ref) + noises)
    arrays = _broadcast(arrays, motors)
    resolved = {k: v for k, v in _resolved(config, arrays).items() if isinstance(v, np.ndarray)}
    inputs = (
        _signal("tau_ext", tau_ext, steps),
        _signal("omega_ref", omega_ref, steps),
        _signal("theta_ref", theta_ref, steps),
        _noise(config.sensor.current_noise, config.sensor.seed, 0, steps),
        _noise(config.sensor.velocity_noise, config.sensor.seed, 1, steps),
    )
    traces = {s: np.empty((motors, steps)) for s in signals}

    chunk = motors
    bar = None
    if progress:
        bar = _Progress(motors)
        chunk = max(_GROUP_SIZE * (threads or os.cpu_count() or 1), -(-motors // 50))
    columns: Dict[str, List[np.ndarray]] = {name: [] for name in METRICS}
    loop_seconds, used_threads = 0.0, 0
    for a in range(0, motors, chunk):
        b = min(motors, a + chunk)
        out = _native.simulate_batch(
            config, steps, b - a, {k: v[a:b] for k, v in resolved.items()}, *inputs,
            {s: traces[s][a:b] for s in signals},
            at=at_index, settling_band=float(settling_band), threads=threads or 0, precision=precision,
            on_divergence=on_divergence,
        )
        loop_seconds += out.pop("loop_seconds")
        used_threads = out.pop("threads")
        for name in METRICS:
            columns[name].append(out[name])
        if bar is not None:
            bar.update(b)
    metrics = {name: np.concatenate(parts) for name, parts in columns.items()}
    return BatchResult(
        t=np.arange(steps, dtype=np.float64) * config.ts,
        params=arrays,
        traces=traces,
        metrics=metrics,
        config=config,
        precision=precision,
        record=record,
        threads=used_threads,
        loop_seconds=loop_seconds,
    )
