"""The loop the core runs as one linear system: :func:`linearize`, :func:`open_loop`, :func:`transfer`.

Plant, sensor, velocity/position PID, DOB, RTOB and compensation, each as
exact blocks of :mod:`.blocks` (``crates/stribeck-core``), in discrete time
at the control period or in continuous time.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Any, List, Optional, Tuple

import numpy as np

from .. import _native
from .._config import Config, Motor, Pid
from .._simulate import _check_config, lowpass_coefficients
from .blocks import _Block, _connect, _first_order, _static, _sum

if TYPE_CHECKING:  # python-control has no type information: these are Any to mypy, names to readers
    from control import StateSpace, TransferFunction


def _control() -> Any:
    """The python-control module (untyped), with a clear error when it is missing."""
    try:
        import control
    except ImportError as e:  # pragma: no cover - python-control is a dependency of stribeck
        raise ImportError("stribeck.analysis needs python-control, a dependency of stribeck missing here: "
                          "pip install 'control>=0.10.1,<0.11'") from e
    return control


Coefficients = Tuple[float, float, float, float]


def _nominal(config: Config) -> Tuple[float, float]:
    """``(Jn, Ktn)`` the observers use (the core's defaults: the motor's when left ``None``)."""
    r = _native.resolve(config)
    return r["observer.nominal_inertia"], r["observer.nominal_torque_constant"]


def _lowpass(g: float, ts: float, method: str, continuous: bool) -> Tuple[List[float], List[float]]:
    """num, den of g/(s+g) or of scipy's discretisation (the sensor filter's, with its delay)."""
    if continuous:
        return [0.0, g], [1.0, g]
    num, den = lowpass_coefficients(g, ts, method)
    return [float(x) for x in num], [float(x) for x in den]


def _observer_filter(g: float, core: Coefficients, continuous: bool) -> Tuple[List[float], List[float]]:
    """num, den of an observer's low-pass: g/(s+g), or the core's ``(a, b_now, b_prev)``."""
    if continuous:
        return [0.0, g], [1.0, g]
    a, b_now, b_prev, _ = core
    return [b_now, b_prev], [1.0, -a]


def _observer(name: str, g: float, jn: float, ktn: float, friction_slope: float, sign: float,
              core: Coefficients, continuous: bool) -> _Block:
    """``sign*(F(Ktn i_prev + (c - B_hat) omega) - c omega)`` (crates/stribeck-core/src/dob.rs), with the
    core's discrete coefficients ``core = (a, b_now, b_prev, c)`` (continuous: ``c = Jn*g``)."""
    c = jn * g if continuous else core[3]
    num, den = _observer_filter(g, core, continuous)
    return _first_order(num, den, ["i_prev", "omega_meas"], name,
                        mix=[ktn, c - friction_slope], feedthrough=[0.0, -c], sign=sign)


def _pid(
    prefix: str, pid: Pid, error: str, measured: str, output: str, ts: float, continuous: bool
) -> List[_Block]:
    """kp e + integral + derivative on the measurement (pid.rs, whose coefficients it asks for);
    zero gains leave their state out."""
    _, ki_ts, alpha, beta = _native.pid_coefficients(pid.kp, pid.ki, pid.kd, pid.derivative_filter, ts)
    blocks = [_static(pid.kp, [error], [f"{prefix}_p"])]
    if pid.ki > 0:  # Ki ts z/(z-1), continuous Ki/s
        num, den = ([0.0, pid.ki], [1.0, 0.0]) if continuous else ([ki_ts, 0.0], [1.0, -1.0])
        blocks.append(_first_order(num, den, [error], f"{prefix}_i"))
    if pid.kd > 0:  # -beta (z-1)/(z-alpha) on y, continuous -Kd s/(tau s + 1)
        tau = pid.derivative_filter
        if continuous:
            if tau <= 0:
                raise ValueError(f"{prefix}.derivative_filter = 0 with kd > 0 is improper in continuous time")
            num, den = [-pid.kd, 0.0], [tau, 1.0]
        else:  # alpha = tau/(tau + ts), beta = Kd/(tau + ts)
            num, den = [-beta, beta], [1.0, -alpha]
        blocks.append(_first_order(num, den, [measured], f"{prefix}_d"))
    blocks.append(_sum([b.outputs[0] for b in blocks], output))
    return blocks


def _plant(config: Config, *, continuous: bool, theta: bool, difference: bool) -> _Block:
    """Motor (motor.rs; + angle, + mean speed over the last period) driven by i_plant, tau_ext, t_dis."""
    return _plant_cached(config.motor, config.friction.viscous, config.ts, continuous, theta, difference)


@functools.lru_cache(maxsize=64)  # a root locus over controller gains rebuilds the same plant
def _plant_cached(m: Motor, B: float, ts: float, continuous: bool, theta: bool, difference: bool) -> _Block:
    import scipy.linalg

    J, Kt = m.inertia, m.torque_constant
    if m.electrical == "ideal":
        A = np.array([[-B / J]])
        Bu = np.array([[Kt / J, 1 / J, -1 / J]])
    elif m.electrical == "lag":
        tc = m.current_time_constant
        A = np.array([[-B / J, Kt / J], [0.0, -1 / tc]])
        Bu = np.array([[0.0, 1 / J, -1 / J], [1 / tc, 0.0, 0.0]])
    elif m.electrical == "voltage":
        L, R, wc = m.inductance, m.resistance, m.current_loop_bandwidth
        ke = Kt if m.back_emf_constant is None else m.back_emf_constant
        kp, ki = L * wc, R * wc
        A = np.array([[-B / J, Kt / J, 0.0], [-ke / L, -(kp + R) / L, ki / L], [0.0, -1.0, 0.0]])
        Bu = np.array([[0.0, 1 / J, -1 / J], [kp / L, 0.0, 0.0], [1.0, 0.0, 0.0]])
    else:
        raise ValueError(f"motor.electrical = {m.electrical!r} is not known: must be 'ideal', 'lag' or 'voltage'")
    n = A.shape[0]
    inputs = ("i_plant", "tau_ext", "t_dis")
    Aa = np.block([[A, np.zeros((n, 1))], [np.eye(1, n), np.zeros((1, 1))]])  # [x; theta]
    Ba = np.vstack([Bu, np.zeros((1, 3))])
    k = n + 1 if theta else n
    outputs = ("omega",) + (("theta",) if theta else ())
    if continuous:
        C = np.eye(k)[[0] + ([n] if theta else [])]
        return _Block(Aa[:k, :k], Ba[:k], C, np.zeros((len(C), 3)), inputs, outputs)
    # exact zoh of [x; theta] over one period; x does not depend on theta
    Mx = scipy.linalg.expm(np.block([[Aa, Ba], [np.zeros((3, n + 4))]]) * ts)
    Phi, Gam = Mx[: n + 1, : n + 1], Mx[: n + 1, n + 1 :]
    Ad, Bd = Phi[:k, :k], Gam[:k]
    C = np.eye(k)[[0] + ([n] if theta else [])]
    if difference:
        # m[k+1] = (theta[k+1] - theta[k])/ts = (Phi[theta, x] x[k] + Gam[theta] u[k])/ts
        row = np.zeros((1, k + 1))
        row[0, :n] = Phi[n, :n] / ts
        Ad = np.block([[Ad, np.zeros((k, 1))], [row]])
        Bd = np.vstack([Bd, Gam[n : n + 1] / ts])
        C = np.vstack([np.hstack([C, np.zeros((len(C), 1))]), np.eye(1, k + 1, k)])
        outputs += ("omega_diff",)
    return _Block(Ad, Bd, C, np.zeros((len(C), 3)), inputs, outputs)


def _blocks(config: Config, continuous: bool, delay: bool) -> Tuple[List[_Block], List[str], str]:
    """Every block of the loop but the wire to the plant's input, the references, and what feeds that wire."""
    ts = config.ts
    r = _native.resolve(config)  # the core's defaults: Jn, Ktn, the RTOB's cutoff, the model
    sensor = config.sensor
    position = config.controller == "position"
    difference = sensor.velocity == "difference" and not continuous
    blocks = [_plant(config, continuous=continuous, theta=position, difference=difference)]

    raw = "omega_diff" if difference else "omega"
    if sensor.velocity_filter_cutoff:  # sensor.rs: zoh low-pass with its one-sample delay
        num, den = _lowpass(sensor.velocity_filter_cutoff, ts, "zoh", continuous)
        blocks.append(_first_order(num, den, [raw], "omega_meas"))
    else:
        blocks.append(_static(1.0, [raw], ["omega_meas"]))

    # the observers get the last command (controller.rs): i_prev = i_ref one period late
    if continuous:
        blocks.append(_static(1.0, ["i_ref"], ["i_prev"]))
    else:
        blocks.append(_first_order([0.0, 1.0], [1.0, 0.0], ["i_ref"], "i_prev"))
    jn, ktn = r["observer.nominal_inertia"], r["observer.nominal_torque_constant"]
    g, g_r = r["observer.cutoff"], r["observer.reaction_cutoff"]
    b_hat = r["friction_model.viscous"]
    # the core's discrete coefficients (any cutoff: the analysis may go beyond what the core builds)
    dob = _native.observer_coefficients(jn, g, ts, config.observer.method)
    rtob = _native.observer_coefficients(jn, g_r, ts, config.observer.method)
    blocks.append(_observer("tau_dis_hat", g, jn, ktn, 0.0, 1.0, dob, continuous))
    reference_rule = config.low_speed == "reference" or config.friction_from_reference
    if config.compensation == "dob_rtob" and reference_rule:
        # the RTOB removes F_hat(omega_r): -(Q(Ktn i + c omega) - c omega) + Q(B_hat omega_r)
        blocks.append(_observer("tau_ext_meas", g_r, jn, ktn, 0.0, -1.0, rtob, continuous))
        num, den = _observer_filter(g_r, rtob, continuous)
        blocks.append(_first_order(num, den, ["omega_r"], "tau_ext_ref", mix=[b_hat]))
        blocks.append(_sum(["tau_ext_meas", "tau_ext_ref"], "tau_ext_hat"))
    else:
        blocks.append(_observer("tau_ext_hat", g_r, jn, ktn, b_hat, -1.0, rtob, continuous))

    terms: List[str] = []
    if position:
        blocks.append(_sum(["theta_ref", "-theta"], "theta_error"))
        blocks += _pid("position_pid", config.position_pid, "theta_error", "theta", "omega_pid", ts, continuous)
        blocks.append(_sum(["omega_ref", "omega_pid"], "omega_r"))
    else:
        blocks.append(_static(1.0, ["omega_ref"], ["omega_r"]))
    if config.controller in ("velocity", "position"):
        blocks.append(_sum(["omega_r", "-omega_meas"], "omega_error"))
        blocks += _pid("velocity_pid", config.velocity_pid, "omega_error", "omega_meas", "i_pid", ts, continuous)
        terms.append("i_pid")
    elif config.controller not in _native.CONTROLLERS:  # no controller is built here to refuse it
        raise ValueError(f"controller = {config.controller!r} is not known: must be one of {_native.CONTROLLERS}")

    comp = config.compensation
    if comp in ("model", "lugre"):
        # About steady sliding the LuGre observer's bristle torque sits at
        # g(v) sgn(v) and its small-signal slope is B_hat (g' = 0 beyond omega_s).
        at = "omega_r" if reference_rule else "omega_meas"
        blocks.append(_static(b_hat / ktn, [at], ["i_comp"]))
    elif comp == "dob":
        blocks.append(_static(1.0 / ktn, ["tau_dis_hat"], ["i_comp"]))
    elif comp == "dob_rtob":
        blocks.append(_static([[1.0 / ktn, 1.0 / ktn]], ["tau_dis_hat", "tau_ext_hat"], ["i_comp"]))
    elif comp not in _native.COMPENSATIONS:
        raise ValueError(f"compensation = {comp!r} is not known: must be one of {_native.COMPENSATIONS}")
    if comp != "none":
        terms.append("i_comp")
    blocks.append(_sum(terms, "i_ref") if terms else _static(0.0, ["omega_meas"], ["i_ref"]))
    return blocks, ["omega_ref"] + (["theta_ref"] if position else []), "i_prev" if delay else "i_ref"


def _delay(config: Config, continuous: bool, delay: Optional[bool]) -> bool:
    if delay is None:
        return bool(config.sensor.computation_delay) and not continuous
    if not isinstance(delay, (bool, np.bool_)):
        raise TypeError(f"delay must be a bool or None, got {type(delay).__name__}")
    if delay and continuous:
        raise ValueError("delay = True is only modelled in discrete time (continuous = False)")
    return bool(delay)


def linearize(config: Config, *, continuous: bool = False, delay: Optional[bool] = None) -> StateSpace:
    """The closed loop of ``config`` as a ``control.StateSpace`` with named signals.

    The loop is linearised about steady sliding away from zero speed: the
    friction model enters through its viscous slope ``B_hat`` (Coulomb and
    Stribeck terms are constant there), so ``low_speed="demand"`` is the
    ``"ramp"`` loop, ``"lugre"`` compensation is model feedforward of slope
    ``B_hat`` (the bristle state sits at ``g(v) sgn(v)``), and adaptation is
    frozen at the model's values. ``low_speed="reference"`` moves the model
    term to the reference speed, for ``"model"`` and in the RTOB of
    ``"dob_rtob"``.

    Parameters
    ----------
    config : Config
        Plant, sensor, controller, observers, compensation, ``ts``.
    continuous : bool
        Continuous time (ideal sensor, continuous PID and observers) instead
        of the discrete loop at ``config.ts``.
    delay : bool or None
        One-sample computation delay (discrete only); ``None``: as
        ``config.sensor.computation_delay`` (continuous: none).

    Returns
    -------
    control.StateSpace
        Inputs ``omega_ref`` (rad/s), [``theta_ref`` (rad)], ``tau_ext``
        (N*m), ``t_dis`` (N*m); outputs ``omega`` (rad/s), ``i_ref`` (A),
        ``tau_dis_hat``, ``tau_ext_hat`` (N*m), [``theta`` (rad)].
    """
    ct = _control()
    config = _check_config(config)
    delay = _delay(config, continuous, delay)
    blocks, refs, feed = _blocks(config, continuous, delay)
    blocks.append(_static(1.0, [feed], ["i_plant"]))
    inputs = refs + ["tau_ext", "t_dis"]
    outputs = ["omega", "i_ref", "tau_dis_hat", "tau_ext_hat"] + (["theta"] if "theta_ref" in refs else [])
    A, B, C, D = _connect(blocks, inputs, outputs)
    return ct.ss(A, B, C, D, 0 if continuous else config.ts, inputs=inputs, outputs=outputs, name="loop")


def open_loop(config: Config, *, continuous: bool = False, delay: Optional[bool] = None) -> StateSpace:
    """Loop transfer ``L`` broken at the plant's current input, a SISO ``control.StateSpace``.

    ``L = -(current the controller sends) / (current the plant receives)``,
    the usual negative-feedback sign; the observers' own loop through the
    last command stays closed, the other inputs are zero. Kept in state
    space: at 10 kHz with poles near ``z = 1`` a transfer-function form
    loses most of its digits.
    """
    ct = _control()
    config = _check_config(config)
    delay = _delay(config, continuous, delay)
    blocks, _, feed = _blocks(config, continuous, delay)
    A, B, C, D = _connect(blocks, ["i_plant"], [feed])
    return ct.ss(A, B, -C, -D, 0 if continuous else config.ts, inputs=["i_plant"], outputs=["i_loop"], name="L")


def transfer(
    config: Config, input: str, output: str, *, continuous: bool = False, delay: Optional[bool] = None
) -> TransferFunction:
    """One channel of :func:`linearize` as a minimal ``control.TransferFunction``, e.g. eq. 13's
    ``transfer(config, "t_dis", "omega", continuous=True)``.

    For display and continuous time. A discrete loop at 10 kHz has poles
    within 1e-4 of ``z = 1``, where polynomial coefficients lose digits: for
    numerics keep the state space, ``linearize(config)[output, input]``.
    """
    ct = _control()
    sys = linearize(config, continuous=continuous, delay=delay)
    if input not in sys.input_labels:
        raise ValueError(f"input = {input!r} is not known: must be one of {sys.input_labels}")
    if output not in sys.output_labels:
        raise ValueError(f"output = {output!r} is not known: must be one of {sys.output_labels}")
    return ct.minreal(ct.tf(sys[output, input]), verbose=False)
