"""The parameters of a simulated or real motor and its controller, in SI units.

Every class is a frozen dataclass: build it once, derive variants with
:func:`dataclasses.replace`. Types are checked here (``TypeError``); ranges
are checked by the Rust core when a run starts or :func:`validate` is called
(``ValueError`` naming the parameter and its allowed range).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, Optional

import numpy as np
import numpy.typing as npt

__all__ = ["Motor", "Friction", "Observer", "Pid", "Sensor", "Ranges", "Adaptation", "Config"]

#: Most control periods one run may have: 2**53, the last integer a float64
#: holds exactly (so each sample's time ``k*ts`` is exact).
MAX_STEPS = 2**53


def real_number(name: str, value: object) -> float:
    """``value`` as a float if it is a real number (bool excluded), else a TypeError naming ``name``
    (a ValueError for an int beyond the float range, such as ``10**400``)."""
    if type(value) is float:  # the common case, first: Controller.step calls this per period
        return value
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}")
    try:
        return float(value)
    except OverflowError:
        digits = len(str(abs(int(value))))
        raise ValueError(
            f"{name} (an integer of {digits} digits) is out of range: must be within the float range, "
            f"|{name}| <= {np.finfo(np.float64).max:.4g}"
        ) from None


def _check_types(obj: object, group: str) -> None:
    """Coerce ints to floats and refuse anything that is not the declared kind."""
    for f in fields(obj):  # type: ignore[arg-type]  # every caller passes a dataclass instance (self)
        value = getattr(obj, f.name)
        kind = f.metadata.get("kind")
        name = f"{group}.{f.name}" if group else f.name
        if value is None and f.metadata.get("optional"):
            continue
        if kind == "float":
            object.__setattr__(obj, f.name, real_number(name, value))
        elif kind == "int":
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise TypeError(f"{name} must be an integer, got {type(value).__name__}")
            if value < 0:
                raise ValueError(f"{name} = {value} is out of range: must be >= 0")
            object.__setattr__(obj, f.name, int(value))
        elif kind == "bool":
            if not isinstance(value, (bool, np.bool_)):
                raise TypeError(f"{name} must be a bool, got {type(value).__name__}")
            object.__setattr__(obj, f.name, bool(value))
        elif kind == "str":
            if not isinstance(value, str):
                raise TypeError(f"{name} must be a str, got {type(value).__name__}")
        elif isinstance(kind, type):
            if not isinstance(value, kind):
                raise TypeError(f"{name} must be a {kind.__name__}, got {type(value).__name__}")


# Each helper returns a dataclass field; its value's type is the class annotation it is
# assigned to (``Optional[float]`` for ``_real(None, optional=True)``), hence ``Any``.
def _real(default: Optional[float], *, optional: bool = False) -> Any:
    return field(default=default, metadata={"kind": "float", "optional": optional})


def _int(default: int) -> Any:
    return field(default=default, metadata={"kind": "int"})


def _bool(default: bool) -> Any:
    return field(default=default, metadata={"kind": "bool"})


def _str(default: str) -> Any:
    return field(default=default, metadata={"kind": "str"})


@dataclass(frozen=True)
class Motor:
    """A DC motor (or, in consistent units, any drive with inertia and a gain).

    Parameters
    ----------
    inertia : float
        Rotor inertia ``J``, kg*m^2 (> 0).
    torque_constant : float
        Torque constant ``Kt``, N*m/A (> 0).
    electrical : {"ideal", "lag", "voltage"}
        ``"ideal"``: the current equals its reference (the paper's
        assumption). ``"lag"``: first-order current loop with
        ``current_time_constant``. ``"voltage"``: armature ``L di/dt = v - R i
        - Ke omega`` under a PI current loop of bandwidth
        ``current_loop_bandwidth``.
    current_time_constant : float
        Current-loop time constant, s (``"lag"`` only).
    resistance, inductance : float
        Armature ``R`` (ohm) and ``L`` (H) (``"voltage"`` only).
    back_emf_constant : float or None
        ``Ke``, V*s/rad; ``None`` means ``Ke = Kt`` (true in SI units).
    current_loop_bandwidth : float
        Bandwidth of the PI current loop, rad/s (``"voltage"`` only).
    supply_voltage : float or None
        The PI current loop's output saturates at this voltage, V, and its
        integrator holds meanwhile (``"voltage"`` only); ``None``: no limit.

    Notes
    -----
    Physical range: every rate of the plant times a substep ``h = ts/substeps``
    must be at most 1e6, i.e. ``B/J`` (each direction's viscous friction),
    ``1/current_time_constant``, and for ``"voltage"`` ``R/L``,
    ``current_loop_bandwidth`` and ``sqrt(Kt*Ke/(J*L))``. Real drives stay
    below about 1e3; beyond 1e6 the exact discretisation loses digits, and
    far beyond (``inertia = 1e-30``, ``inductance = 1e-25``) it would give NaN.
    A config outside the range is refused with a ``ValueError`` that names
    the parameter farthest from 1 in SI units (see "Physical range" in the
    conventions page of the docs).
    """

    inertia: float = _real(9.1e-5)
    torque_constant: float = _real(0.134)
    electrical: str = _str("ideal")
    current_time_constant: float = _real(1e-4)
    resistance: float = _real(1.0)
    inductance: float = _real(1e-3)
    back_emf_constant: Optional[float] = _real(None, optional=True)
    current_loop_bandwidth: float = _real(2 * math.pi * 1000.0)
    supply_voltage: Optional[float] = _real(None, optional=True)

    def __post_init__(self) -> None:
        _check_types(self, "motor")


@dataclass(frozen=True)
class Friction:
    """A friction law ``F(omega)``, per direction.

    ``F = (Tc + (Ts - Tc) exp(-|omega/omega_s|^delta)) sgn(omega) + B omega``.
    As the plant's friction, ``sgn`` is replaced by a stick state (the rotor
    stays stuck while the net torque is below ``static``); as the
    controller's model, by the ramp ``sat(omega/zero_speed_band)``.

    Parameters
    ----------
    coulomb : float
        Coulomb friction ``Tc`` for ``omega > 0``, N*m (>= 0).
    viscous : float
        Viscous coefficient ``B`` for ``omega > 0``, N*m*s/rad (>= 0).
    static : float or None
        Breakaway friction ``Ts >= Tc``, N*m; ``None``: equal to ``coulomb``
        (no Stribeck effect).
    stribeck_velocity : float
        ``omega_s``, rad/s (> 0).
    stribeck_exponent : float
        ``delta``, in [0.5, 4].
    coulomb_negative, viscous_negative, static_negative : float or None
        The same for ``omega < 0`` (magnitudes); ``None``: as for ``omega > 0``.
    zero_speed_band : float
        ``omega_eps``, rad/s (> 0): width of the ramp that replaces the sign
        when the controller evaluates this law; below it the Coulomb term fades
        in linearly.
    model : {"static", "lugre"}
        ``"static"``: the law above (the default). ``"lugre"``: LuGre dynamic
        friction (Canudas de Wit, Olsson, Astrom, Lischinsky, IEEE TAC 1995)
        with a bristle state ``z`` (rad):
        ``dz/dt = omega - sigma0 |omega| z / g(omega)``,
        ``g(omega) = Tc + (Ts - Tc) exp(-|omega/omega_s|^delta)``,
        ``F = sigma0 z + sigma1 dz/dt + B omega``; in steady sliding it is
        the static law. As the controller's model it enables
        ``compensation="lugre"``. In the plant it needs
        ``Motor(electrical="ideal")`` or ``"lag"`` (a voltage-driven motor is
        refused); ``SimulationResult.z`` records ``z``.
    bristle_stiffness : float or None
        ``sigma0``, N*m/rad (> 0), required for ``model="lugre"``. The
        pre-sliding displacement before breakaway is about ``Ts/sigma0``.
    bristle_damping : float or None
        ``sigma1``, N*m*s/rad (>= 0), required for ``model="lugre"``.
    """

    coulomb: float = _real(0.0)
    viscous: float = _real(0.0)
    static: Optional[float] = _real(None, optional=True)
    stribeck_velocity: float = _real(1.0)
    stribeck_exponent: float = _real(2.0)
    coulomb_negative: Optional[float] = _real(None, optional=True)
    viscous_negative: Optional[float] = _real(None, optional=True)
    static_negative: Optional[float] = _real(None, optional=True)
    zero_speed_band: float = _real(0.1)
    model: str = _str("static")
    bristle_stiffness: Optional[float] = _real(None, optional=True)
    bristle_damping: Optional[float] = _real(None, optional=True)

    def __post_init__(self) -> None:
        _check_types(self, "friction")

    def torque(self, omega: "npt.ArrayLike") -> np.ndarray:
        """``F(omega)`` in N*m with ``sgn(0) = 0`` (the law, no ramp, no stick).

        Examples
        --------
        >>> f = Friction(coulomb=0.004, viscous=1e-5)
        >>> [round(float(x), 6) for x in f.torque([-10.0, 0.0, 10.0])]
        [-0.0041, 0.0, 0.0041]
        """
        w = np.asarray(omega, dtype=np.float64)
        pos = w >= 0
        tc = np.where(pos, self.coulomb, _or(self.coulomb_negative, self.coulomb))
        ts_pos = _or(self.static, self.coulomb)
        ts_neg = _or(self.static_negative, _or(self.static, _or(self.coulomb_negative, self.coulomb)))
        ts = np.where(pos, ts_pos, ts_neg)
        b = np.where(pos, self.viscous, _or(self.viscous_negative, self.viscous))
        shape = np.exp(-np.abs(w / self.stribeck_velocity) ** self.stribeck_exponent)
        out: np.ndarray = (tc + (ts - tc) * shape) * np.sign(w) + b * w
        return out


def _or(value: Optional[float], default: float) -> float:
    return default if value is None else value


@dataclass(frozen=True)
class Observer:
    """The disturbance observer (DOB) and reaction torque observer (RTOB).

    Parameters
    ----------
    cutoff : float
        DOB cutoff ``g``, rad/s (> 0; ``g*ts`` in [1e-6, 1] for ``"zoh"`` and
        ``"bilinear"``, in [1e-6, 0.2] for ``"backward_diff"``).
    reaction_cutoff : float or None
        RTOB cutoff, rad/s; ``None``: equal to ``cutoff``, and the RTOB is then
        evaluated through the DOB's own filter (one low-pass fewer). A value,
        even one equal to ``cutoff``, gives the RTOB a filter of its own: the
        same equation, rounded differently.
    method : {"zoh", "bilinear", "backward_diff"}
        Discretisation (scipy's method strings); ``"zoh"`` is exact.
    nominal_inertia : float or None
        ``Jn``, kg*m^2; ``None``: the motor's true inertia.
    nominal_torque_constant : float or None
        ``Ktn``, N*m/A; ``None``: the motor's true torque constant.
    """

    cutoff: float = _real(200.0)
    reaction_cutoff: Optional[float] = _real(None, optional=True)
    method: str = _str("zoh")
    nominal_inertia: Optional[float] = _real(None, optional=True)
    nominal_torque_constant: Optional[float] = _real(None, optional=True)

    def __post_init__(self) -> None:
        _check_types(self, "observer")


@dataclass(frozen=True)
class Pid:
    """PID gains; derivative on measurement, clamping anti-windup.

    For the velocity loop the input is rad/s and the output A (so ``kp`` is
    A/(rad/s)); for the position loop the input is rad and the output rad/s.

    Parameters
    ----------
    kp, ki, kd : float
        Proportional, integral (1/s) and derivative (s) gains, >= 0.
    derivative_filter : float
        Time constant of the derivative's first-order filter, s (>= 0; 0: none).
    integral_limit : float or None
        Bound on the integral part, output units; ``None``: only the output limit.
    """

    kp: float = _real(0.0)
    ki: float = _real(0.0)
    kd: float = _real(0.0)
    derivative_filter: float = _real(0.0)
    integral_limit: Optional[float] = _real(None, optional=True)

    def __post_init__(self) -> None:
        _check_types(self, "pid")


@dataclass(frozen=True)
class Sensor:
    """What the controller measures.

    Parameters
    ----------
    counts_per_revolution : int
        Encoder resolution, in [0, 2**32 - 1]; 0 means an exact angle.
    velocity : {"ideal", "difference"}
        The true speed, or the backward difference of the measured angle.
    velocity_filter_cutoff : float or None
        First-order low-pass on the measured speed, rad/s; ``None``: none.
    computation_delay : bool
        The command computed at sample ``k`` reaches the plant at ``k+1``.
    current_noise : float
        Standard deviation of white noise on the current the plant receives, A.
    velocity_noise : float
        Standard deviation of white noise on the measured speed, rad/s.
    seed : int
        Seed of the noise (numpy's default generator).
    """

    counts_per_revolution: int = _int(0)
    velocity: str = _str("ideal")
    velocity_filter_cutoff: Optional[float] = _real(None, optional=True)
    computation_delay: bool = _bool(False)
    current_noise: float = _real(0.0)
    velocity_noise: float = _real(0.0)
    seed: int = _int(0)

    def __post_init__(self) -> None:
        _check_types(self, "sensor")
        for name in ("current_noise", "velocity_noise"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"sensor.{name} = {v} is out of range: must be finite and >= 0")


@dataclass(frozen=True)
class Ranges:
    """The signal ranges a fixed-point (``precision="q"``) controller is scaled for.

    In Q7.24 each signal is stored in units of its range, so it may reach 128
    times the range before it saturates, with a resolution of 6e-8 of the
    range. Current is scaled by ``Config.current_limit`` and torque by the
    torque at that limit.

    Parameters
    ----------
    speed : float
        Largest speed, rad/s (> 0); resolution ``speed * 6e-8``.
    position : float
        Largest angle, rad (> 0); resolution ``position * 6e-8``.
    """

    speed: float = _real(2 * math.pi * 3000 / 60)
    position: float = _real(2 * math.pi * 100)

    def __post_init__(self) -> None:
        _check_types(self, "ranges")


@dataclass(frozen=True)
class Adaptation:
    """Online adaptation of the controller's Coulomb and viscous friction, per direction.

    While the rotor slides with ``band < |omega| <= 2*speed``, the friction
    line ``Tc + B|omega|`` of each direction is fitted to the DOB estimate by
    least squares with exponential forgetting, its regressors filtered by the
    DOB's own low-pass so the observer's lag biases nothing; the fit is
    solved by one gradient step on its normal equations per period (no
    division, so it runs in f32 and Q7.24 as well). The model's Stribeck
    excess ``Ts - Tc`` is kept. Nothing moves without excitation. An
    external torque or an error in ``Jn``/``Ktn`` biases the fit. The
    adapted values are ``SimulationResult.coulomb_hat`` (and ``_negative``),
    ``viscous_hat``, and ``Controller.coulomb_hat``/``viscous_hat``.

    Parameters
    ----------
    memory : float
        Memory of the fit, s (> 0, at least 100 control periods).
    speed : float
        Second speed of the fit's basis, rad/s (> band): samples are taken up
        to ``2*speed``, so set it near the speeds the motor runs at.
    band : float or None
        Samples are taken above this speed, rad/s (> 0); ``None``: the
        friction model's ``zero_speed_band``.
    """

    memory: float = _real(2.0)
    speed: float = _real(1.0)
    band: Optional[float] = _real(None, optional=True)

    def __post_init__(self) -> None:
        _check_types(self, "adaptation")


@dataclass(frozen=True)
class Config:
    """A motor, its friction, the controller and how to run them.

    Parameters
    ----------
    motor : Motor
        The plant.
    friction : Friction
        The plant's true friction.
    friction_model : Friction or None
        The controller's model ``F_hat`` (``"model"`` compensation and the
        RTOB); ``None``: the true friction (a perfect identification).
    observer : Observer
        DOB and RTOB.
    velocity_pid, position_pid : Pid
        The loops (``controller="velocity"`` uses the first, ``"position"`` both).
    sensor : Sensor
        Encoder, speed estimate, delay, noise.
    ts : float
        Control period, s (> 0).
    substeps : int
        Plant integration substeps per control period (1 to 10000).
    controller : {"none", "velocity", "position"}
        ``"none"`` is torque mode: the command is the compensation alone.
    compensation : {"none", "model", "dob", "dob_rtob", "lugre"}
        Friction compensation added to the command. With equal observer
        cutoffs ``"dob_rtob"`` is exactly ``g/(s+g) F_hat(omega)/Ktn``
        (low-pass-filtered model feedforward). ``"lugre"`` is the LuGre
        observer-based compensator (needs a friction model with
        ``model="lugre"``).
    current_limit : float or None
        Limit of the current command, A; ``None``: no limit.
    speed_limit : float or None
        Limit of the position loop's speed command, rad/s; ``None``: none.
    friction_from_reference : bool
        Evaluate the ``"model"`` feedforward at the reference speed: another
        way to say ``low_speed="reference"``.
    ranges : Ranges
        Signal ranges for the fixed-point controller (``precision="q"``).
    low_speed : {"ramp", "reference", "demand"}
        What the friction model's Coulomb/breakaway term does near zero
        speed, for ``"model"``, ``"dob_rtob"`` and ``"lugre"``: ``"ramp"``
        replaces the sign by ``sat(omega/zero_speed_band)`` at the measured
        speed; ``"reference"`` evaluates the model at the reference speed;
        ``"demand"`` (velocity or position loop only) takes, inside the
        zero-speed band, the sign of the loop's own demand (its ``p+i+d`` of
        the last period) through ``sat(demand/demand_band)``: Karnopp-style
        breakaway compensation.
    demand_band : float or None
        Width of the demand ramp of ``low_speed="demand"``, A (> 0);
        ``None``: 1 % of the breakaway current ``max(static)/Ktn``.
    adaptation : Adaptation or None
        Online adaptation of the model's Coulomb and viscous terms; ``None``: off.
    """

    motor: Motor = field(default_factory=Motor, metadata={"kind": Motor})
    friction: Friction = field(default_factory=Friction, metadata={"kind": Friction})
    friction_model: Optional[Friction] = field(
        default=None, metadata={"kind": Friction, "optional": True}
    )
    observer: Observer = field(default_factory=Observer, metadata={"kind": Observer})
    velocity_pid: Pid = field(default_factory=Pid, metadata={"kind": Pid})
    position_pid: Pid = field(default_factory=Pid, metadata={"kind": Pid})
    sensor: Sensor = field(default_factory=Sensor, metadata={"kind": Sensor})
    ts: float = _real(1e-4)
    substeps: int = _int(10)
    controller: str = _str("none")
    compensation: str = _str("none")
    current_limit: Optional[float] = _real(None, optional=True)
    speed_limit: Optional[float] = _real(None, optional=True)
    friction_from_reference: bool = _bool(False)
    ranges: Ranges = field(default_factory=Ranges, metadata={"kind": Ranges})
    low_speed: str = _str("ramp")
    demand_band: Optional[float] = _real(None, optional=True)
    adaptation: Optional[Adaptation] = field(
        default=None, metadata={"kind": Adaptation, "optional": True}
    )

    def __post_init__(self) -> None:
        _check_types(self, "")

    @property
    def model(self) -> Friction:
        """The friction law the controller uses (``friction_model`` or ``friction``)."""
        return self.friction if self.friction_model is None else self.friction_model

    def steps(self, duration: float) -> int:
        """Number of control periods in ``duration`` seconds (rounded to nearest)."""
        real_number("duration", duration)
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration = {duration} is out of range: must be finite and > 0 s")
        if not (math.isfinite(self.ts) and self.ts > 0):
            raise ValueError(f"ts = {self.ts} is out of range: must be finite and > 0 s")
        periods = duration / self.ts
        if not periods < MAX_STEPS:  # also inf, for a subnormal ts
            raise ValueError(
                f"duration = {duration} s at ts = {self.ts} s is out of range: {periods:.4g} control periods, "
                f"more than the 2**53 = {MAX_STEPS:.4g} a run can count (each time k*ts exact): "
                "shorten duration or lengthen ts"
            )
        n = int(round(periods))
        if n < 1:
            raise ValueError(f"duration = {duration} is out of range: must be at least one control period ({self.ts} s)")
        return n
