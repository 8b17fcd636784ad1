"""Running the closed loop and replaying the observers over logs."""

from __future__ import annotations

import os
from dataclasses import dataclass, fields
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union, cast

import numpy as np
import numpy.typing as npt

from . import _native
from ._config import Config
from ._fidelity import warn_coarse_gains

__all__ = ["SimulationResult", "simulate", "observe", "validate", "lowpass_coefficients"]

ArrayLike = Union[float, np.ndarray]
#: A float64 array, the type of every signal of a result.
FloatArray = npt.NDArray[np.float64]

#: Number type of the controller: IEEE double, single, or Q7.24 fixed point.
Precision = Literal["f64", "f32", "q"]
#: The recorded signals, in recording order: the core's table
#: (``stribeck_core::Field``), the array attributes of :class:`SimulationResult`
#: besides ``t``, and what ``signals=`` of :func:`simulate` and
#: :func:`stribeck.simulate_batch` chooses from.
SIGNALS: Tuple[str, ...] = _native.SIGNALS


def _check_signals(signals: Optional[Sequence[str]]) -> Tuple[str, ...]:
    """``signals`` as a tuple of known names, each once, in the order given (None: all)."""
    if signals is None:
        return SIGNALS
    if isinstance(signals, (str, bytes)):
        raise TypeError(f"signals must be a sequence of signal names, got a {type(signals).__name__} "
                        f"({signals!r}); e.g. signals=[{signals!r}]")
    try:
        names = tuple(signals)
    except TypeError:
        raise TypeError(f"signals must be a sequence of signal names, got {type(signals).__name__}") from None
    for s in names:
        if not isinstance(s, str):
            raise TypeError(f"signals must hold signal names (str), got {s!r} ({type(s).__name__})")
        if s not in SIGNALS:
            raise ValueError(f"signals has an unknown signal {s!r}: must be among {', '.join(SIGNALS)}")
    return tuple(dict.fromkeys(names))


@dataclass(frozen=True, eq=False, repr=False)
class SimulationResult:
    """One run of :func:`simulate`: equal-length 1-D float64 arrays, one value per control period.

    Sample ``k`` holds the plant's state at ``t[k] = k*ts`` and what was
    applied over the period that starts there. A run with ``signals=[...]``
    holds only those (see :attr:`signals`); reading another raises an
    ``AttributeError`` that names it and how to record it.

    Attributes
    ----------
    t : ndarray, shape (steps,)
        Time, s.
    theta, omega : ndarray, shape (steps,)
        True angle (rad) and speed (rad/s).
    theta_meas, omega_meas : ndarray, shape (steps,)
        What the controller measured, rad and rad/s.
    i_ref : ndarray, shape (steps,)
        Current command after saturation, A.
    current : ndarray, shape (steps,)
        Armature current, A.
    tau_dis_hat : ndarray, shape (steps,)
        DOB estimate of the disturbance torque, N*m.
    tau_ext_hat : ndarray, shape (steps,)
        RTOB estimate of the external torque, N*m.
    tau_fric : ndarray, shape (steps,)
        True friction torque, N*m.
    tau_ext : ndarray, shape (steps,)
        Applied external torque, N*m.
    p, i, d : ndarray, shape (steps,)
        Velocity-PID parts of the command, A.
    compensation : ndarray, shape (steps,)
        Friction-compensation part of the command, A.
    omega_ref : ndarray, shape (steps,)
        Speed reference the velocity loop followed, rad/s.
    coulomb_hat, coulomb_hat_negative : ndarray, shape (steps,)
        The controller's Coulomb friction for ``omega > 0`` and ``omega < 0``
        (magnitude), N*m: adapted online when ``config.adaptation`` is set,
        else the friction model's constants.
    viscous_hat, viscous_hat_negative : ndarray, shape (steps,)
        The same for the viscous coefficient, N*m*s/rad.
    z : ndarray, shape (steps,)
        LuGre bristle deflection, rad (zero for ``Friction(model="static")``).
    config : Config
        The configuration that was run.
    precision : {"f64", "f32", "q"}
        Number type of the controller.
    loop_seconds : float
        Wall time of the loop in Rust, s.
    """

    t: FloatArray
    theta: FloatArray
    omega: FloatArray
    theta_meas: FloatArray
    omega_meas: FloatArray
    i_ref: FloatArray
    current: FloatArray
    tau_dis_hat: FloatArray
    tau_ext_hat: FloatArray
    tau_fric: FloatArray
    tau_ext: FloatArray
    p: FloatArray
    i: FloatArray
    d: FloatArray
    compensation: FloatArray
    omega_ref: FloatArray
    coulomb_hat: FloatArray
    coulomb_hat_negative: FloatArray
    viscous_hat: FloatArray
    viscous_hat_negative: FloatArray
    z: FloatArray
    config: Config
    precision: Precision
    loop_seconds: float

    def __len__(self) -> int:
        return len(self.t)

    @property
    def signals(self) -> Tuple[str, ...]:
        """The recorded signals, in the order of :data:`stribeck.batch.SIGNALS`."""
        return tuple(s for s in SIGNALS if s in self.__dict__)

    def __getattr__(self, name: str) -> Any:
        # Only reached for an attribute the instance lacks: a signal left out by signals=[...].
        if name in SIGNALS:
            raise AttributeError(
                f"{name!r} was not recorded: this run kept signals={list(self.signals)!r}; "
                f"record it with stribeck.simulate(..., signals=[..., {name!r}]) (or signals=None for all)"
            )
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def __repr__(self) -> str:
        shown = ", ".join(f"{f.name}={self.__dict__[f.name]!r}" for f in fields(self) if f.name in self.__dict__)
        return f"{type(self).__name__}({shown})"

    @classmethod
    def _recorded(cls, traces: Dict[str, FloatArray], **rest: Any) -> "SimulationResult":
        """A result holding only the signals in ``traces`` (the others raise on access)."""
        if set(traces) == set(SIGNALS):
            return cls(**{**traces, **rest})
        result = object.__new__(cls)
        for name, value in {**traces, **rest}.items():
            object.__setattr__(result, name, value)
        return result


def _check_config(config: object) -> Config:
    if not isinstance(config, Config):
        raise TypeError(f"config must be a stribeck.Config, got {type(config).__name__}")
    return config


def _check_precision(precision: object) -> Precision:
    """``precision`` checked before anything is allocated (the core's names and message)."""
    if not isinstance(precision, str):
        raise TypeError(f"precision must be a str, got {type(precision).__name__}")
    return cast(Precision, _native.check_precision(precision))


def _signal(name: str, value: object, steps: int) -> ArrayLike:
    """A float, or a C-contiguous float64 array of one value per control period."""
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be a float or a 1-D array of floats, got bool")
    if isinstance(value, (int, float, np.integer, np.floating)):
        return float(value)
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be a float or a 1-D array of real numbers, got dtype {array.dtype}")
    if array.ndim != 1:
        raise ValueError(f"{name} must be 1-D with one value per control step ({steps}), got shape {array.shape}")
    return np.ascontiguousarray(array, dtype=np.float64)


#: Environment variable that caps, in bytes (``"2e9"``, ``"512MiB"``), the
#: memory one call of :func:`simulate`, :func:`stribeck.simulate_batch` or
#: :func:`observe` may plan to allocate; without it the cap is the memory
#: the system reports available (Linux ``MemAvailable``).
MEMORY_LIMIT = "STRIBECK_MEMORY_LIMIT"

_UNITS = {"": 1, "B": 1, "KIB": 1 << 10, "MIB": 1 << 20, "GIB": 1 << 30, "TIB": 1 << 40,
          "KB": 10**3, "MB": 10**6, "GB": 10**9, "TB": 10**12}


def _available_memory() -> Optional[int]:
    """Bytes of memory available to a new allocation (Linux MemAvailable), or None."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):
        return None


def _memory_cap() -> Optional[float]:
    """``STRIBECK_MEMORY_LIMIT`` in bytes, or None when it is not set."""
    text = os.environ.get(MEMORY_LIMIT, "").strip()
    if not text:
        return None
    number = text.rstrip("KMGTiBb").strip()
    unit = text[len(number):].strip().upper()
    try:
        cap = float(number) * _UNITS[unit]
    except (ValueError, KeyError):
        cap = -1.0
    if not cap >= 0:
        raise ValueError(f"{MEMORY_LIMIT} = {text!r} is not a size: must be bytes, e.g. '2e9' or '512MiB'")
    return cap


def _size(n: float) -> str:
    for unit in ("bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"):
        if n < 1024 or unit == "EiB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.1f} {unit}"
        n /= 1024
    return ""  # pragma: no cover


def _check_memory(call: str, need: int, detail: str, advice: str) -> None:
    """A MemoryError, before anything is allocated, when ``need`` bytes exceed the limit.

    The one estimate of :func:`simulate`, :func:`stribeck.simulate_batch` and
    :func:`observe`: each passes what it will allocate, results and private
    copies of the inputs; the limit is :data:`MEMORY_LIMIT` if set, else the
    memory the system reports available.
    """
    limit, source = _memory_cap(), MEMORY_LIMIT
    available = _available_memory()
    if available is not None and (limit is None or available < limit):
        limit, source = available, "available"
    if limit is not None and need > limit:
        where = "of memory is available" if source == "available" else f"is allowed ({MEMORY_LIMIT})"
        raise MemoryError(f"{call} needs {_size(need)} ({detail}) but only {_size(limit)} {where}: {advice}")


def _series(*values: object) -> int:
    """How many of the inputs are arrays (each costs a copy per control period)."""
    return sum(not isinstance(v, (int, float, np.integer, np.floating)) for v in values)


def _noise(std: float, seed: int, stream: int, steps: int) -> ArrayLike:
    if std == 0.0:
        return 0.0
    return np.random.default_rng([seed, stream]).normal(0.0, std, steps)


def simulate(
    config: Config,
    duration: float,
    *,
    tau_ext: ArrayLike = 0.0,
    omega_ref: ArrayLike = 0.0,
    theta_ref: ArrayLike = 0.0,
    precision: Precision = "f64",
    signals: Optional[Sequence[str]] = None,
) -> SimulationResult:
    """Simulate the motor under its controller for ``duration`` seconds.

    The loop runs in Rust with the GIL released; nothing happens in Python
    per step.

    Parameters
    ----------
    config : Config
        Plant, sensor and controller.
    duration : float
        Simulated time, s; ``round(duration/ts)`` control periods.
    tau_ext : float or array
        External torque on the rotor, N*m, positive when it accelerates the
        rotor forward; a float or one value per control period.
    omega_ref : float or array
        Speed reference, rad/s (velocity mode; feedforward in position mode).
    theta_ref : float or array
        Angle reference, rad (position mode).
    precision : {"f64", "f32", "q"}
        Number type the controller runs in (the plant is always f64): IEEE
        double, single, or Q7.24 fixed point (i32, saturating) on per-unit
        signals scaled by ``config.ranges`` and ``config.current_limit``.
    signals : sequence of str, optional
        The signals to record (names of :data:`stribeck.batch.SIGNALS`); default all. The
        loop writes each one straight into its array, so memory and the cost
        of recording grow with the number asked for; ``signals=[]`` records
        nothing but the time grid. The others are absent from the result
        (reading one raises ``AttributeError``).

    Returns
    -------
    SimulationResult

    Raises
    ------
    ValueError
        A parameter out of range (named, with its range; the plant's
        physical range is in :class:`Motor`), more than 2**53 periods, or
        an unknown signal name (the message lists the known ones).
    TypeError
        ``signals`` is a str, or holds something other than names.
    MemoryError
        Before anything is allocated, when the run would need more memory
        than the system reports available, or than the environment variable
        ``STRIBECK_MEMORY_LIMIT`` allows (bytes, e.g. ``"2e9"`` or
        ``"512MiB"``); the message gives the sizes.
    FloatingPointError
        The plant's state left the finite range (an unstable loop, or a
        parameter outside its physical range); the message gives the step
        and its time. Checked once per chunk of steps, not per sample.
    KeyboardInterrupt
        Ctrl-C: the native loop stops within a few milliseconds.

    Inputs given as arrays are copied before the loop starts, so another
    thread writing into them meanwhile cannot change the run.

    Examples
    --------
    The paper's pulse: DOB + RTOB compensation leaves a frictionless inertia,
    which keeps about the speed ``impulse/J`` the pulse gave it.

    >>> import stribeck
    >>> from stribeck import scenarios
    >>> cfg = stribeck.paper_table1()
    >>> push = scenarios.pulse(cfg, 1.0, amplitude=0.01, start=0.1, width=0.1)
    >>> r = stribeck.simulate(cfg, 1.0, tau_ext=push)
    >>> len(r), round(0.01 * 0.1 / cfg.motor.inertia, 2), round(float(r.omega[-1]), 2)
    (10000, 10.99, 10.7)
    """
    config = _check_config(config)
    precision = _check_precision(precision)
    recorded = _check_signals(signals)
    warn_coarse_gains(config, precision)
    steps = config.steps(duration)
    sensor = config.sensor
    # Per step: the recorded signals and the time grid, and for each input
    # array (noise included) the conversion and the native copy.
    noises = (sensor.current_noise > 0) + (sensor.velocity_noise > 0)
    arrays = len(recorded) + 1 + 2 * (_series(tau_ext, omega_ref, theta_ref) + noises)
    _check_memory(
        "simulate", steps * arrays * 8, f"duration = {duration} s is {steps} steps x {arrays} arrays x 8 bytes",
        "shorten duration, record fewer signals (signals=[...]), or run stribeck.simulate_batch with "
        "record='metrics' (memory independent of steps but for the time grid)",
    )
    out = _native.simulate(
        config,
        steps,
        _signal("tau_ext", tau_ext, steps),
        _signal("omega_ref", omega_ref, steps),
        _signal("theta_ref", theta_ref, steps),
        _noise(sensor.current_noise, sensor.seed, 0, steps),
        _noise(sensor.velocity_noise, sensor.seed, 1, steps),
        precision,
        recorded,
    )
    loop_seconds = out.pop("loop_seconds")
    return SimulationResult._recorded(
        out,
        t=np.arange(steps, dtype=np.float64) * config.ts,
        config=config,
        precision=precision,
        loop_seconds=loop_seconds,
    )


def observe(
    config: Config, omega: npt.ArrayLike, i_ref: npt.ArrayLike, *, precision: Precision = "f64"
) -> Tuple[np.ndarray, np.ndarray]:
    """Replay the core's DOB and RTOB over logged arrays.

    ``i_ref[k]`` is the command applied from sample ``k`` to ``k+1`` and
    ``omega[k]`` the speed measured at sample ``k``, both at the config's
    period ``ts``. Any consistent units work (rotary or linear: kg for
    inertia, N for torque, N/V for the torque constant, ...).

    Returns
    -------
    tau_dis_hat, tau_ext_hat : ndarray
        DOB and RTOB estimates, in the config's torque unit.
    """
    config = _check_config(config)
    precision = _check_precision(precision)
    arrays: List[np.ndarray] = []
    for name, value in (("omega", omega), ("i_ref", i_ref)):
        array = np.asarray(value)
        if array.dtype.kind not in "iuf":
            raise TypeError(f"{name} must be a 1-D array of real numbers, got dtype {array.dtype}")
        if array.ndim != 1:
            raise ValueError(f"{name} must be 1-D, got shape {array.shape}")
        if not arrays:  # two estimates, a conversion and a native copy of each input
            n = array.size
            _check_memory("observe", n * 6 * 8, f"signals of {n} samples x 6 arrays x 8 bytes",
                          "replay the log in parts")
        arrays.append(np.ascontiguousarray(array, dtype=np.float64))
    return _native.observe(config, arrays[0], arrays[1], precision)


def validate(config: Config) -> Config:
    """Check every range of ``config`` (``ValueError`` naming the parameter); return it."""
    _native.validate(_check_config(config))
    return config


def lowpass_coefficients(cutoff: float, ts: float, method: str = "zoh") -> Tuple[np.ndarray, np.ndarray]:
    """The core's discretisation of ``g/(s+g)``, as scipy's ``(num, den)``.

    ``y[k] = a*y[k-1] + b0*u[k] + b1*u[k-1]`` gives ``num = [b0, b1]`` and
    ``den = [1, -a]``, the form :func:`scipy.signal.cont2discrete` returns
    for ``([cutoff], [1, cutoff])``.

    Parameters
    ----------
    cutoff : float
        ``g``, rad/s.
    ts : float
        Sample period, s.
    method : {"zoh", "bilinear", "backward_diff"}

    Examples
    --------
    >>> import numpy as np, scipy.signal
    >>> num, den = lowpass_coefficients(200.0, 1e-4)
    >>> ref_num, ref_den, _ = scipy.signal.cont2discrete(([200.0], [1.0, 200.0]), 1e-4, "zoh")
    >>> bool(np.allclose(num, ref_num.ravel()) and np.allclose(den, ref_den))
    True
    """
    a, b0, b1 = _native.lowpass_coefficients(float(cutoff), float(ts), str(method))
    return np.array([b0, b1]), np.array([1.0, -a])
