"""Many motors in one call: :func:`simulate_batch` and :class:`BatchResult`.

The loops run in Rust (crate ``stribeck-batch``) with the GIL released,
spread over a pool of threads built for the call. Motor ``m``'s traces are
bit-identical to ``stribeck.simulate`` of its own config, whatever the number
of threads or chunks. With ``precision="f64"``, sixteen motors at a time run
as lanes of packed AVX-512 or AVX2 arithmetic (the widest the CPU has,
detected at run time; ``simd=`` limits it) that performs the core's own
floating-point operations in the core's order: every controller mode,
friction law, plant, sensor model and low-speed extension, online adaptation
too. Scaled units, f32, Q7.24 and a group of sixteen whose configs differ in
structure run the core's step itself, motor by motor, with the same bits and
several times slower; ``BatchResult.lane_parallel_motors`` and
``BatchResult.simd`` tell which path a run took.
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass
from typing import Any, Dict, List, Literal, Mapping, Optional, Sequence, Tuple

import numpy as np

from . import _batch_inputs as _inputs
from . import _native
from ._batch_inputs import independent_seeds
from ._config import Config, real_number
from ._simulate import SIGNALS as _SIGNALS
from ._simulate import (
    ArrayLike, FloatArray, Precision, SimulationResult, _check_config, _check_memory, _check_precision,
    _check_signals, _size,
)

__all__ = ["BatchResult", "simulate_batch", "independent_seeds", "PARAMETERS", "SIGNALS", "METRICS"]

#: Signals ``record="full"`` can keep (those of :class:`stribeck.SimulationResult`,
#: from the core's table: ``stribeck._native.SIGNALS``).
SIGNALS = _SIGNALS

#: Per-motor metrics, computed online (see :func:`simulate_batch`); the core's names.
METRICS: Tuple[str, ...] = tuple(_native.METRICS)

#: Names accepted in ``params``: dotted paths of :class:`stribeck.Config` fields (the core's names).
PARAMETERS: Tuple[str, ...] = tuple(_native.PARAMETERS)

_GROUP_SIZE = _native.GROUP_SIZE  # motors per group of a Rust worker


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
        if not isinstance(name, str):
            raise TypeError(f"params names must be str, got {type(name).__name__}")
        array = np.asarray(value)
        if array.dtype.kind not in "iuf" or array.dtype == np.bool_:
            raise TypeError(f'params["{name}"] must hold real numbers, got dtype {array.dtype}')
        if array.ndim > 1:
            raise ValueError(f'params["{name}"] must be 1-D (one value per motor), got shape {array.shape}')
        arrays[name] = np.array(array, dtype=np.float64)  # a copy: the result keeps it
    lengths = {name: a.size for name, a in arrays.items() if a.ndim == 1}
    sizes = set(lengths.values())
    if motors is None:
        if not sizes:
            raise ValueError("give motors= or at least one 1-D array in params (one value per motor)")
        if len(sizes) > 1:
            raise ValueError(f"params arrays differ in length: {lengths}; each needs one value per motor")
        motors = sizes.pop()
    if motors < 1:
        raise ValueError("motors must be >= 1: params arrays are empty")
    for name, a in arrays.items():
        if np.isnan(a).any():
            k = int(np.flatnonzero(np.isnan(a))[0]) if a.ndim else 0
            raise ValueError(f'params["{name}"][{k}] is NaN')
    return arrays, motors


def _broadcast(arrays: Dict[str, np.ndarray], motors: int) -> Dict[str, np.ndarray]:
    """Each float of ``params`` as one value per motor (after the memory check)."""
    return {name: np.full(motors, float(a)) if a.ndim == 0 else a for name, a in arrays.items()}


_MAX_THREADS = 1024
_NOISE_BYTES = 256 << 20  # per-motor noise (and its native copy) drawn at once


def _check_batch_memory(motors: int, steps: int, signals: Sequence[str], params: int, series: int,
                        rows: int = 0) -> None:
    """The shared estimate (see ``_simulate._check_memory``) for a batch: the traces, the
    per-motor metrics and parameters (and their copies), the time grid and the input arrays:
    ``series`` shared ones of ``steps`` values, ``rows`` rows of ``steps`` values of per-motor
    inputs and noise held at once (each with its native copy)."""
    traces = motors * steps * len(signals) * 8
    per_motor = len(METRICS) + 2 * params
    inputs = rows * steps * 2 * 8
    rest = motors * per_motor * 8 + steps * (1 + 2 * series) * 8 + inputs
    per_motor_inputs = f", and {rows} rows x {steps} steps x 2 copies x 8 bytes of per-motor inputs and noise" \
        if rows else ""
    if signals:
        _check_memory(
            "record='full'", traces + rest,
            f"{motors} motors x {steps} steps x {len(signals)} signals x 8 bytes) and {_size(rest)} "
            f"(per-motor metrics and parameters, the time grid and the inputs{per_motor_inputs}",
            "record fewer signals (signals=[...]), fewer motors or steps, or use record='metrics' "
            "(memory independent of steps but for the time grid)",
        )
    else:
        _check_memory(
            "record='metrics'", rest,
            f"motors = {motors}: {motors} motors x {per_motor} values x 8 bytes for the metrics and "
            f"parameters, and {steps} steps x {1 + 2 * series} arrays x 8 bytes for the time grid and inputs"
            f"{per_motor_inputs}",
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
        The per-motor parameters as given (SI units), and each motor's noise
        seed (``"sensor.seed"``, int64) when each has its own.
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
    lane_parallel_motors : int
        Motors that ran in the lane-parallel SIMD kernel (see
        ``stribeck._native.SIMD_KERNEL``); the others ran in the scalar group
        loop, several times slower, with the same bits. A mode the kernel does
        not cover yet shows here as 0.
    simd : str
        The instruction set the kernel ran: ``"avx512"`` (eight motors per
        register), ``"avx2"`` (four), or ``"scalar"`` when no motor took it.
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
    lane_parallel_motors: int = 0
    simd: str = "scalar"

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
    noise: Optional[Literal["shared", "independent"]] = None,
    record: str = "full",
    signals: Optional[Sequence[str]] = None,
    at: Optional[float] = None,
    settling_band: float = 0.02,
    precision: Precision = "f64",
    threads: Optional[int] = None,
    progress: bool = False,
    on_divergence: Literal["raise", "nan"] = "raise",
    simd: str = "auto",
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
        ``"sensor.seed"`` takes integers >= 0, one noise seed per motor (see ``noise``).
    motors : int, optional
        Number of motors; needed only when neither ``params`` nor
        ``params["sensor.seed"]`` has an array and no input is a
        ``(motors, steps)`` array.
    tau_ext, omega_ref, theta_ref : float or array
        Inputs, as for :func:`stribeck.simulate` (N*m, rad/s, rad): a float or
        a ``(steps,)`` array (one value per control period), shared by every
        motor, or a ``(motors, steps)`` array, row ``m`` for motor ``m``
        (whose run is then that of :func:`stribeck.simulate` with row ``m``;
        the speed metrics follow each motor's own reference).
    noise : {"shared", "independent"}, optional
        Sensor noise, if the config has any. ``"shared"`` (the default):
        every motor gets the same sequences, those of ``config.sensor.seed``.
        ``"independent"``: motor ``m`` gets those of seed
        ``independent_seeds(config.sensor.seed, motors)[m]`` (see
        :func:`independent_seeds`; the result's ``params["sensor.seed"]``
        holds them). ``params={"sensor.seed": seeds}`` gives each motor its
        own seed instead (``noise`` left unset). Either way motor ``m`` is
        bit-identical to :func:`stribeck.simulate` with ``sensor.seed`` set to
        its seed. Noise per motor is drawn in NumPy, ``steps`` values per motor
        and noise (it can take longer than the batch itself), in chunks of
        motors whose noise stays within 256 MiB.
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
    simd : {"auto", "avx512", "avx2", "scalar"}
        The widest instructions the lane-parallel kernel may use: ``"auto"``
        (the default) the widest this CPU has, or a level of
        ``stribeck._native.SIMD_LEVELS`` (those this CPU has). The results
        are the same bits at every level; a narrower one is for comparing
        speeds (``BatchResult.simd`` tells the level that ran).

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
        ones), arrays of the wrong length or shape (the message gives the
        shapes allowed), a motor whose parameters are out of range (the
        message names the motor and the parameter).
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
    other_params, given_seeds = _inputs.pop_seeds(params)
    if motors is None and given_seeds is not None and given_seeds.ndim == 1:
        motors = given_seeds.size
    if motors is None and not (isinstance(other_params, Mapping)
                               and any(np.ndim(v) == 1 for v in other_params.values())):
        # no per-motor parameter: a (motors, steps) input tells the count
        counts = {np.shape(v)[0] for v in (tau_ext, omega_ref, theta_ref) if np.ndim(v) == 2}
        if len(counts) == 1:
            motors = counts.pop()
    arrays, motors = _check_params(other_params, motors)
    seeds = _inputs.noise_seeds(config, noise, given_seeds, motors)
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
    # the core names an unknown parameter; its defaults tell which parameters vary
    per_motor = sum(isinstance(v, np.ndarray) for v in _native.resolve(
        config, arrays, motors if any(a.ndim for a in arrays.values()) else None).values())
    chunk = motors
    if progress:
        chunk = max(_GROUP_SIZE * (threads or os.cpu_count() or 1), -(-motors // 50))
    noises = _inputs.noises(config)
    own_noise = noises if seeds is not None else 0
    if own_noise:  # drawn chunk by chunk, within a budget
        chunk = min(chunk, max(_GROUP_SIZE, _NOISE_BYTES // (own_noise * steps * 16) // _GROUP_SIZE * _GROUP_SIZE))
    given = (tau_ext, omega_ref, theta_ref)
    rows = sum(np.ndim(v) == 2 for v in given) * motors + own_noise * min(chunk, motors)
    series = sum(np.ndim(v) == 1 for v in given) + noises - own_noise
    _check_batch_memory(motors, steps, signals, per_motor, series, rows)
    arrays = _broadcast(arrays, motors)
    inputs = (
        _inputs.batch_signal("tau_ext", tau_ext, motors, steps),
        _inputs.batch_signal("omega_ref", omega_ref, motors, steps),
        _inputs.batch_signal("theta_ref", theta_ref, motors, steps),
    )
    shared_noise = _inputs.noise_inputs(config, None, steps) if seeds is None else None
    traces = {s: np.empty((motors, steps)) for s in signals}

    bar = _Progress(motors) if progress else None
    columns: Dict[str, List[np.ndarray]] = {name: [] for name in METRICS}
    loop_seconds, used_threads, lane_parallel, level = 0.0, 0, 0, "scalar"
    for a in range(0, motors, chunk):
        b = min(motors, a + chunk)
        current, velocity = shared_noise or _inputs.noise_inputs(
            config, None if seeds is None else seeds[a:b], steps)
        tau, ref, angle = (_inputs.rows_of(v, a, b) for v in inputs)
        out = _native.simulate_batch(
            config, steps, b - a, {k: v[a:b] for k, v in arrays.items()}, tau, ref, angle, current, velocity,
            {s: traces[s][a:b] for s in signals},
            at=at_index, settling_band=float(settling_band), threads=threads or 0, precision=precision,
            on_divergence=on_divergence, simd=simd,
        )
        loop_seconds += out.pop("loop_seconds")
        used_threads = out.pop("threads")
        lane_parallel += out.pop("lane_parallel_motors")
        ran = out.pop("simd")
        level = ran if ran != "scalar" else level
        for name in METRICS:
            columns[name].append(out[name])
        if bar is not None:
            bar.update(b)
    metrics = {name: np.concatenate(parts) for name, parts in columns.items()}
    return BatchResult(
        t=np.arange(steps, dtype=np.float64) * config.ts,
        params=_inputs.with_seeds(arrays, seeds),
        traces=traces,
        metrics=metrics,
        config=config,
        precision=precision,
        record=record,
        threads=used_threads,
        loop_seconds=loop_seconds,
        lane_parallel_motors=lane_parallel,
        simd=level if lane_parallel else "scalar",
    )
