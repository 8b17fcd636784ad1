"""Controller tuning: a velocity loop on a DOB-compensated motor."""

from __future__ import annotations

from .._config import Config, Pid
from .._simulate import _check_config
from ..io import _positive
from .linear_model import _nominal


def tune_velocity_pid(config: Config, *, bandwidth: float = 50.0) -> Pid:
    """A proportional velocity loop of bandwidth ``bandwidth`` on a DOB-compensated motor.

    With DOB compensation the motor looks like the nominal inertia ``Jn s``
    up to about the observer cutoff, so ``kp = Jn*bandwidth/Ktn`` (A per
    rad/s) gives a first-order speed loop of that bandwidth; the DOB removes
    constant disturbances, so no integral part is needed. For Table I at
    50 rad/s: ``kp = 0.034 A*s/rad``.

    Parameters
    ----------
    config : Config
        Nominal inertia (kg*m^2) and torque constant (N*m/A) come from here.
    bandwidth : float
        Loop bandwidth, rad/s, > 0 (keep it below the observer cutoff).
    """
    config = _check_config(config)
    bandwidth = _positive("bandwidth", bandwidth, text=" rad/s")
    jn, ktn = _nominal(config)
    return Pid(kp=jn * bandwidth / ktn, derivative_filter=config.velocity_pid.derivative_filter)
