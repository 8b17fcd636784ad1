"""The core's controller, one step at a time, for hardware-in-the-loop use."""

from __future__ import annotations

from typing import NamedTuple, Tuple

from . import _native
from ._config import Config, real_number
from ._fidelity import warn_coarse_gains
from ._simulate import Precision, _check_config, _check_precision

__all__ = ["Controller", "ControllerStep"]


class ControllerStep(NamedTuple):
    """The command of one control period and its parts."""

    #: Current command after saturation, A.
    current: float
    #: Velocity-PID parts, A.
    p: float
    i: float
    d: float
    #: Friction compensation, A.
    compensation: float
    #: DOB estimate, N*m.
    tau_dis_hat: float
    #: RTOB estimate, N*m.
    tau_ext_hat: float
    #: Speed reference the velocity loop followed, rad/s.
    omega_ref: float
    #: An input was NaN: the period was skipped, ``current`` is the last
    #: command and the other parts are 0.
    held: bool = False


class Controller:
    """The same controller :func:`stribeck.simulate` runs, stepped from Python.

    Call :meth:`step` once per control period ``config.ts`` with the
    measurements; send the returned ``current`` to the drive. The observers
    are fed the command of the previous call, as in the simulation.

    Infinite or huge inputs are saturated (``f32``: at 2**32), so they cannot
    leave a NaN in the state. A NaN input (in position mode also a NaN angle)
    skips the period: the last command is returned with ``held`` set and
    :attr:`held_steps` counts it. With ``precision="q"`` a coefficient that
    Q7.24 holds as zero or more than 1 % off raises a ``RuntimeWarning``.

    Parameters
    ----------
    config : Config
        Only the controller's parts are used (observer, PIDs, friction model,
        modes, limits, ``ts``).
    precision : {"f64", "f32", "q"}
        Number type of the controller (``"q"``: Q7.24 fixed point scaled by
        ``config.ranges``; inputs and outputs stay in SI units).

    Examples
    --------
    A proportional velocity loop at rest asked for 10 rad/s commands
    ``kp * 10`` A (the observers have seen no motion yet):

    >>> from dataclasses import replace
    >>> import stribeck
    >>> cfg = replace(stribeck.paper_table1(), controller="velocity", velocity_pid=stribeck.Pid(kp=0.002))
    >>> ctl = Controller(cfg)
    >>> round(ctl.step(0.0, omega_ref=10.0).current, 9)
    0.02
    """

    def __init__(self, config: Config, *, precision: Precision = "f64") -> None:
        self._config = _check_config(config)
        self._precision = _check_precision(precision)
        self._native = _native.Controller(config, precision)
        self._held_steps = 0
        warn_coarse_gains(config, self._precision)

    @property
    def config(self) -> Config:
        return self._config

    @property
    def precision(self) -> Precision:
        return self._precision

    @property
    def held_steps(self) -> int:
        """How many steps held the last command because an input was NaN."""
        return self._held_steps

    def step(
        self, omega: float, *, theta: float = 0.0, omega_ref: float = 0.0, theta_ref: float = 0.0
    ) -> ControllerStep:
        """One control period: measured ``omega`` (rad/s) and ``theta`` (rad), references.

        Each argument must be a real number (``TypeError`` naming it
        otherwise: a str such as ``"1"`` or ``None`` is refused, not
        converted; ``ValueError`` for an int beyond the float range).
        """
        out = ControllerStep(*self._native.step(
            real_number("omega", omega), real_number("theta", theta),
            real_number("omega_ref", omega_ref), real_number("theta_ref", theta_ref),
        ))
        if out.held:
            self._held_steps += 1
        return out

    @property
    def coulomb_hat(self) -> Tuple[float, float]:
        """The controller's Coulomb friction ``(omega > 0, omega < 0)``, N*m: adapted online
        when ``config.adaptation`` is set, else the friction model's."""
        c, cn, _, _ = self._native.friction_estimate()
        return (c, cn)

    @property
    def viscous_hat(self) -> Tuple[float, float]:
        """The controller's viscous coefficient ``(omega > 0, omega < 0)``, N*m*s/rad."""
        _, _, v, vn = self._native.friction_estimate()
        return (v, vn)

    def configure(self, config: Config) -> None:
        """Swap in a new config between steps; the state is kept, so the output does not jump."""
        self._native.configure(_check_config(config))
        self._config = config
        warn_coarse_gains(config, self._precision)

    def reset(self) -> None:
        """Back to rest: observers, integrators and the last command are zeroed."""
        self._native.reset()
