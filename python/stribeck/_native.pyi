"""Type stubs of the Rust extension (hand-written; keep in step with crates/stribeck-py)."""

from typing import Any, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union, final

from typing_extensions import Self

import numpy as np
import numpy.typing as npt

_Precision = Literal["f64", "f32", "q"]
_Signal = Union[float, npt.NDArray[np.float64]]

__all__ = [
    "__version__",
    "build_profile",
    "GROUP_SIZE",
    "SIMD_KERNEL",
    "SIMD_LEVELS",
    "SIGNALS",
    "simulate",
    "observe",
    "simulate_batch",
    "validate",
    "lowpass_coefficients",
    "lugre_table1_friction",
    "table1_differences",
    "coarse_gains",
    "observer_coefficients",
    "pid_coefficients",
    "resolve",
    "check_precision",
    "PRECISIONS",
    "CONTROLLERS",
    "COMPENSATIONS",
    "LOW_SPEEDS",
    "METHODS",
    "METRICS",
    "PARAMETERS",
    "Controller",
]

__version__: str
build_profile: Literal["debug", "release"]
GROUP_SIZE: int
"""Motors per group of a batch worker (the lane-parallel kernel's width)."""
SIMD_KERNEL: Optional[str]
SIMD_LEVELS: Tuple[str, ...]
"""The instruction set the lane-parallel batch kernel runs on with this CPU ("avx2"), or None (every group in the scalar loop)."""
PRECISIONS: Tuple[str, ...]
"""The `precision=` names, "f64", "f32", "q"."""
CONTROLLERS: Tuple[str, ...]
"""The `Config.controller` names."""
COMPENSATIONS: Tuple[str, ...]
"""The `Config.compensation` names."""
LOW_SPEEDS: Tuple[str, ...]
"""The `Config.low_speed` names."""
METHODS: Tuple[str, ...]
"""The `Observer.method` names (the core also reads "exact" and "tustin")."""
METRICS: Tuple[str, ...]
"""The per-motor metrics of `simulate_batch`, in its order."""
PARAMETERS: Tuple[str, ...]
"""The dotted `Config` paths `simulate_batch` takes in `params`."""

def resolve(
    config: Any,
    params: Optional[Mapping[str, Union[float, npt.NDArray[Any]]]] = None,
    motors: Optional[int] = None,
) -> Dict[str, Any]:
    """Every parameter of PARAMETERS as a run uses it: fields left None follow their defaults
    (Jn and Ktn the motor's, the negative direction the positive one, the RTOB's cutoff the DOB's, ...).
    With `params` (floats or one value per motor) replacing fields, what follows an array is an array."""

def observer_coefficients(
    nominal_inertia: float, cutoff: float, ts: float, method: str = "zoh"
) -> Tuple[float, float, float, float]:
    """(a, b_now, b_prev, c) of the core's DOB/RTOB: y[k] = a*y[k-1] + b_now*u[k] + b_prev*u[k-1] and the
    pseudo-differentiation gain c (any cutoff > 0, beyond the range the controller accepts)."""

def pid_coefficients(kp: float, ki: float, kd: float, derivative_filter: float, ts: float) -> Tuple[float, float, float, float]:
    """(kp, ki*ts, alpha, beta) of the core's PID (pid.rs)."""

def check_precision(precision: str) -> str:
    """`precision` if it is one of PRECISIONS, else ValueError."""

SIGNALS: Tuple[str, ...]
"""The recorded-signal table of the core (stribeck_core::Field::ALL): the names, in recording order."""

def simulate(
    config: Any,
    steps: int,
    tau_ext: _Signal,
    omega_ref: _Signal,
    theta_ref: _Signal,
    current_noise: _Signal,
    velocity_noise: _Signal,
    precision: _Precision = "f64",
    signals: Optional[Sequence[str]] = None,
) -> Dict[str, Any]:
    """Run `steps` control periods; a dict of float64 arrays, one per name of
    `signals` (default every one of SIGNALS, in its order) plus
    "loop_seconds". An unknown or repeated name raises ValueError. Input arrays are copied
    before the GIL is released; Ctrl-C raises KeyboardInterrupt within ms; a
    plant state that leaves the finite range raises FloatingPointError."""

def simulate_batch(
    config: Any,
    steps: int,
    motors: int,
    params: Dict[str, npt.NDArray[np.float64]],
    tau_ext: _Signal,
    omega_ref: _Signal,
    theta_ref: _Signal,
    current_noise: _Signal,
    velocity_noise: _Signal,
    out: Dict[str, npt.NDArray[np.float64]],
    at: Optional[int] = None,
    settling_band: float = 0.02,
    threads: int = 0,
    precision: _Precision = "f64",
    on_divergence: Literal["raise", "nan"] = "raise",
    simd: str = "auto",
) -> Dict[str, Any]:
    """Run `motors` closed loops of `steps` periods (GIL released, `threads` workers, 0: one per core).

    `params` maps config fields (PARAMETERS) to one value per motor, each motor's
    defaults resolved as `resolve` does; each input is a float, a (steps,)
    array shared by every motor or a C-contiguous (motors, steps) one, row m
    for motor m; `out` maps signal names to C-contiguous (motors, steps)
    arrays filled with the traces.
    Returns one float64 array per metric plus "loop_seconds", "threads",
    "lane_parallel_motors" and "simd" (the level the kernel ran at, "scalar"
    if no group took it); `simd` limits the kernel to a level of SIMD_LEVELS.
    Inputs and `params` are copied first; interruptible and divergence-checked
    like `simulate` (FloatingPointError naming the motor; with
    `on_divergence="nan"` that motor's metrics and samples are NaN instead).
    """

def observe(
    config: Any,
    omega: npt.NDArray[np.float64],
    i_ref: npt.NDArray[np.float64],
    precision: _Precision = "f64",
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """DOB and RTOB replayed over logs (copied first; interruptible): (tau_dis_hat, tau_ext_hat)."""

def lowpass_coefficients(cutoff: float, ts: float, method: str = "zoh") -> Tuple[float, float, float]:
    """(a, b0, b1) of g/(s+g): y[k] = a*y[k-1] + b0*u[k] + b1*u[k-1]."""

def lugre_table1_friction() -> Dict[str, float]:
    """The Rust twin of presets.lugre_table1()'s friction, by Friction field name."""

def table1_differences(config: Any) -> List[str]:
    """Where ``config`` differs from the core's Table I preset (one line per part); empty when equal."""

def validate(config: Any) -> None:
    """Raise ValueError if any parameter of `config` is out of range."""

def coarse_gains(config: Any) -> List[Tuple[str, float, float]]:
    """(parameter, exact, held) of each coefficient Q7.24 holds as 0 or more than 1 % off."""

# A pyo3 class: built by __new__ and not subclassable.
@final
class Controller:
    def __new__(cls, config: Any, precision: _Precision = "f64") -> Self: ...
    def configure(self, config: Any) -> None: ...
    def friction_estimate(self) -> Tuple[float, float, float, float]: ...
    def step(
        self, omega: float, theta: float, omega_ref: float, theta_ref: float
    ) -> Tuple[float, float, float, float, float, float, float, float, bool]: ...
    def reset(self) -> None: ...
