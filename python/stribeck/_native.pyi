"""Type stubs of the Rust extension (hand-written; keep in step with crates/stribeck-py)."""

from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union, final

from typing_extensions import Self

import numpy as np
import numpy.typing as npt

_Precision = Literal["f64", "f32", "q"]
_Signal = Union[float, npt.NDArray[np.float64]]

__all__ = [
    "__version__",
    "build_profile",
    "GROUP_SIZE",
    "SIGNALS",
    "simulate",
    "observe",
    "simulate_batch",
    "validate",
    "lowpass_coefficients",
    "lugre_table1_friction",
    "table1_differences",
    "coarse_gains",
    "Controller",
]

__version__: str
build_profile: Literal["debug", "release"]
GROUP_SIZE: int
"""Motors per group of a batch worker (the lane-parallel kernel's width)."""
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
) -> Dict[str, Any]:
    """Run `motors` closed loops of `steps` periods (GIL released, `threads` workers, 0: one per core).

    `params` maps resolved parameter names to one value per motor; `out` maps
    signal names to C-contiguous (motors, steps) arrays filled with the traces.
    Returns one float64 array per metric plus "loop_seconds" and "threads".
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
