"""The inputs of :func:`stribeck.simulate_batch`: each shared by the motors or one row per motor, and
the sensor noise, one sequence for every motor or one seed per motor."""

from __future__ import annotations

from typing import Dict, Mapping, Optional, Tuple

import numpy as np

from ._config import Config
from ._simulate import ArrayLike, _noise, _signal

#: How a batch's motors get their sensor noise (``simulate_batch(noise=...)``).
NOISE = ("shared", "independent")

SEED = "sensor.seed"  # the params key of the per-motor noise seeds
_KEY = f'params["{SEED}"]'  # as the core names a parameter in its messages


def batch_signal(name: str, value: object, motors: int, steps: int) -> ArrayLike:
    """A float, a ``(steps,)`` float64 array shared by every motor, or a ``(motors, steps)`` one
    (row ``m`` for motor ``m``), C-contiguous."""
    array = _signal(name, value, steps) if np.ndim(value) < 2 else np.asarray(value)  # type: ignore[arg-type]
    if isinstance(array, float):
        return array
    if array.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be a float or an array of real numbers, got dtype {array.dtype}")
    allowed = f"must be a float, a ({steps},) array shared by every motor or a ({motors}, {steps}) array, " \
              "one row per motor"
    if array.shape == (steps,) or array.shape == (motors, steps):
        return np.ascontiguousarray(array, dtype=np.float64)
    if array.ndim == 1:  # the message of the shared series, with the shapes allowed
        raise ValueError(f"{name} has {array.size} values, shape {array.shape}: {allowed}")
    raise ValueError(f"{name} has shape {array.shape}: {allowed}")


def per_motor(*values: ArrayLike) -> int:
    """How many of the inputs are ``(motors, steps)`` arrays."""
    return sum(isinstance(v, np.ndarray) and v.ndim == 2 for v in values)


def pop_seeds(params: Optional[Mapping[str, ArrayLike]]) -> Tuple[Optional[Mapping[str, ArrayLike]], Optional[np.ndarray]]:
    """``params`` without ``"sensor.seed"``, and those seeds as int64 (checked: integers >= 0, 0-D or 1-D)."""
    if not isinstance(params, Mapping) or SEED not in params:
        return params, None
    rest = {k: v for k, v in params.items() if k != SEED}
    seeds = np.asarray(params[SEED])
    if seeds.dtype.kind not in "iu":
        raise TypeError(f"{_KEY} must hold integers (a noise seed per motor), got dtype {seeds.dtype}")
    if seeds.ndim > 1:
        raise ValueError(f"{_KEY} must be 1-D (one seed per motor), got shape {seeds.shape}")
    negative = np.flatnonzero(seeds.ravel() < 0)
    if negative.size:
        k = int(negative[0])
        raise ValueError(f"{_KEY}[{k}] = {seeds.ravel()[k]} is out of range: must be >= 0 "
                         "(a seed of numpy's default generator)")
    return rest, seeds.astype(np.int64)


def independent_seeds(seed: int, motors: int) -> np.ndarray:
    """One noise seed per motor, derived from one: motor ``m``'s is the first 63 bits of
    ``numpy.random.SeedSequence(seed).spawn(motors)[m].generate_state(1, numpy.uint64)``.

    Motor ``m``'s seed depends on ``seed`` and ``m`` only (not on ``motors``), so a batch of
    ``motors`` motors and the first ``motors`` of a larger one get the same noise.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed = {seed!r} is out of range: independent noise needs an integer >= 0")
    children = np.random.SeedSequence(int(seed)).spawn(int(motors))
    return np.array([c.generate_state(1, np.uint64)[0] >> np.uint64(1) for c in children], dtype=np.int64)


def noise_seeds(config: Config, noise: Optional[str], given: Optional[np.ndarray], motors: int,
                ) -> Optional[np.ndarray]:
    """Each motor's noise seed, or None when every motor gets the config's sequence (``"shared"``)."""
    if noise is not None and noise not in NOISE:
        raise ValueError(f"noise = {noise!r} is not known: must be one of {NOISE} (or {_KEY})")
    if given is not None:
        if noise is not None:
            raise ValueError(f"noise = {noise!r} and {_KEY} both choose the noise: give one of them")
        if given.ndim == 1 and given.size != motors:
            raise ValueError(f"{_KEY} has {given.size} values: must have one per motor ({motors})")
        return np.broadcast_to(given, (motors,)).copy()
    if noise == "independent":
        return independent_seeds(config.sensor.seed, motors)
    return None


def noises(config: Config) -> int:
    """How many noise sequences the config draws (current and speed noise)."""
    return int(config.sensor.current_noise > 0) + int(config.sensor.velocity_noise > 0)


def noise_inputs(config: Config, seeds: Optional[np.ndarray], steps: int) -> Tuple[ArrayLike, ArrayLike]:
    """The current and speed noise: ``simulate``'s sequences of the config's seed (shared), or one row
    per seed, each exactly what ``simulate`` draws with that seed."""
    sensor = config.sensor
    out = []
    for stream, std in enumerate((sensor.current_noise, sensor.velocity_noise)):
        if seeds is None or std == 0.0:
            out.append(_noise(std, sensor.seed, stream, steps))
            continue
        rows = np.empty((seeds.size, steps))
        for row, seed in zip(rows, seeds):
            row[:] = _noise(std, int(seed), stream, steps)
        out.append(rows)
    return out[0], out[1]


def rows_of(value: ArrayLike, a: int, b: int) -> ArrayLike:
    """Motors ``a..b`` of an input (a shared one as it is)."""
    return value[a:b] if isinstance(value, np.ndarray) and value.ndim == 2 else value


def with_seeds(params: Dict[str, np.ndarray], seeds: Optional[np.ndarray]) -> Dict[str, np.ndarray]:
    """The params a result reports: the seeds too, when each motor has its own."""
    return params if seeds is None else {**params, SEED: seeds}
