"""Input signals on a config's control-step grid.

Every function returns a 1-D float64 array with one value per control period
of ``config`` over ``duration`` seconds; sample ``k`` is held over
``[k*ts, (k+1)*ts)``. Times are rounded to whole periods, so a pulse of
amplitude ``A`` and width ``w`` carries exactly ``A*round(w/ts)*ts``.
"""

from __future__ import annotations

import math

import numpy as np

from ._config import Config, real_number

__all__ = ["pulse", "pulse_train", "step", "ramp", "sine", "presliding_steps"]


def _grid(config: Config, duration: float) -> np.ndarray:
    if not isinstance(config, Config):
        raise TypeError(f"config must be a stribeck.Config, got {type(config).__name__}")
    return np.arange(config.steps(duration), dtype=np.float64) * config.ts


def _time(name: str, value: float, *, positive: bool = False) -> float:
    real_number(name, value)
    ok = math.isfinite(value) and (value > 0 if positive else value >= 0)
    if not ok:
        raise ValueError(f"{name} = {value} is out of range: must be finite and {'> 0' if positive else '>= 0'}")
    return float(value)


def _finite(name: str, value: float) -> float:
    real_number(name, value)
    if not math.isfinite(value):
        raise ValueError(f"{name} = {value} is out of range: must be finite")
    return float(value)


def _index(config: Config, time: float) -> int:
    return int(round(time / config.ts))


def pulse(
    config: Config, duration: float, *, amplitude: float = 0.01, start: float = 0.1, width: float = 0.1
) -> np.ndarray:
    """A rectangular pulse: ``amplitude`` from ``start`` for ``width`` seconds (paper Fig. 10).

    Examples
    --------
    >>> import stribeck
    >>> cfg = stribeck.paper_table1()                  # ts = 1e-4 s
    >>> push = pulse(cfg, 1.0, amplitude=0.01, start=0.1, width=0.1)
    >>> push.shape, round(float(push.sum() * cfg.ts), 12)  # the impulse, N*m*s
    ((10000,), 0.001)
    """
    t = _grid(config, duration)
    amplitude = _finite("amplitude", amplitude)
    k0 = _index(config, _time("start", start))
    k1 = k0 + max(1, _index(config, _time("width", width, positive=True)))
    out = np.zeros_like(t)
    out[k0:k1] = amplitude
    return out


def pulse_train(
    config: Config,
    duration: float,
    *,
    amplitude: float = 0.01,
    start: float = 0.1,
    width: float = 0.1,
    period: float = 3.0,
    count: int = 2,
    alternate: bool = True,
) -> np.ndarray:
    """``count`` pulses every ``period`` seconds; with ``alternate`` each has the
    opposite sign of the one before (the two-way pulses of paper Fig. 12)."""
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise ValueError(f"count = {count!r} is out of range: must be an integer >= 1")
    period = _time("period", period, positive=True)
    width = _time("width", width, positive=True)
    if width > period:
        raise ValueError(f"width = {width} is out of range: must be <= period ({period} s)")
    out = np.zeros_like(_grid(config, duration))
    for n in range(int(count)):
        sign = -1.0 if (alternate and n % 2) else 1.0
        out += pulse(config, duration, amplitude=sign * amplitude, start=start + n * period, width=width)
    return out


def step(config: Config, duration: float, *, amplitude: float = 1.0, start: float = 0.0) -> np.ndarray:
    """``amplitude`` from ``start`` on, zero before."""
    t = _grid(config, duration)
    out = np.zeros_like(t)
    out[_index(config, _time("start", start)) :] = _finite("amplitude", amplitude)
    return out


def ramp(
    config: Config, duration: float, *, slope: float = 1.0, start: float = 0.0, stop: float | None = None
) -> np.ndarray:
    """Zero until ``start``, then rising by ``slope`` per second, held from ``stop`` on."""
    t = _grid(config, duration)
    slope = _finite("slope", slope)
    t0 = _index(config, _time("start", start)) * config.ts
    t1 = math.inf if stop is None else _index(config, _time("stop", stop)) * config.ts
    if t1 < t0:
        raise ValueError(f"stop = {stop} is out of range: must be >= start ({start} s)")
    out: np.ndarray = slope * (np.clip(t, t0, t1) - t0)
    return out


def sine(
    config: Config,
    duration: float,
    *,
    amplitude: float = 1.0,
    frequency: float = 1.0,
    phase: float = 0.0,
    offset: float = 0.0,
) -> np.ndarray:
    """``offset + amplitude*sin(2*pi*frequency*t + phase)``; ``frequency`` in Hz, below Nyquist."""
    t = _grid(config, duration)
    frequency = _time("frequency", frequency, positive=True)
    if frequency >= 0.5 / config.ts:
        raise ValueError(f"frequency = {frequency} is out of range: must be below Nyquist ({0.5 / config.ts} Hz)")
    return np.asarray(_finite("offset", offset) + _finite("amplitude", amplitude) * np.sin(
        2 * math.pi * frequency * t + _finite("phase", phase)
    ), dtype=np.float64)


def presliding_steps(
    config: Config,
    duration: float,
    *,
    amplitude: float,
    levels: int = 3,
    hold: float = 0.05,
    start: float = 0.05,
) -> np.ndarray:
    """Torque steps below breakaway for :func:`stribeck.identify.presliding`, N*m.

    Zero until ``start``, then for ``k = 1 ... levels``: ``+a_k``, zero,
    ``-a_k``, zero, each for ``hold`` seconds, ``a_k = amplitude*k/levels``;
    the pattern repeats to the end of ``duration``. Each step rings the
    bristle mode down and settles at a displacement of about
    ``a_k/sigma0``; the steps of both signs and rising sizes separate the
    spring from the slip that grows towards breakaway.

    On a simulated motor run it in torque mode without compensation,
    ``simulate(replace(config, controller="none", compensation="none"),
    duration, tau_ext=...)``: ``tau_ext`` then stands for ``Kt*i`` of an
    open-loop current command (an ideal current source). On a real motor
    command the current ``steps/Kt`` with the position and speed loops
    open, and log the encoder and the measured current.

    Parameters
    ----------
    amplitude : float
        Largest step, N*m: > 0 and below the breakaway (the smaller
        direction's ``static``, else ``coulomb``) of ``config``'s friction
        model; a half of Coulomb friction or so keeps the slip small.
    levels : int
        Step sizes, >= 1.
    hold : float
        Seconds per step and per pause (> 0): several time constants of
        the bristle mode's ring-down, ``1/(zeta sqrt(sigma0/J))``.
    start : float
        Rest before the first step, s (>= 0).
    """
    t = _grid(config, duration)
    amplitude = _time("amplitude", amplitude, positive=True)
    model = config.model
    breakaway = float(min(np.abs(model.torque([1e-300, -1e-300]))))
    if amplitude >= breakaway:
        raise ValueError(f"amplitude = {amplitude} is out of range: must be below the friction model's breakaway "
                         f"({breakaway:.6g} N*m) for a pre-sliding experiment")
    if isinstance(levels, bool) or not isinstance(levels, (int, np.integer)) or levels < 1:
        raise ValueError(f"levels = {levels!r} is out of range: must be an integer >= 1")
    n_hold = max(1, _index(config, _time("hold", hold, positive=True)))
    k0 = _index(config, _time("start", start))
    sizes = amplitude * np.arange(1, int(levels) + 1) / int(levels)
    cycle = np.concatenate([np.repeat([a, 0.0, -a, 0.0], n_hold) for a in sizes])
    out = np.zeros_like(t)
    n = max(len(t) - k0, 0)
    out[k0:] = np.resize(cycle, n)
    return out
