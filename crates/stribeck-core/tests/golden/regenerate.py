#!/usr/bin/env python3
"""Regenerates the golden vectors of the controller: the ONLY writer of this folder.

    python3 crates/stribeck-core/tests/golden/regenerate.py

Writes, beside this script (the paper's controller) and in one folder per
further case of ``CASES`` (the low-speed extensions):

- ``inputs.txt``: the controller's parameters (``key = value``, SI units) and
  one input row per control period, ``omega omega_ref`` in rad/s;
- ``q24.txt``: the Q7.24 controller's outputs, raw ``i32`` bits;
- ``f32.txt``: the f32 controller's outputs, ``f32`` bit patterns in hex.

Both output files have the columns ``current i d tau_dis_hat tau_ext_hat`` of
``ControllerOutput``: every part with a state of its own and the command. The
memoryless parts are left out to keep the files small: ``p = Kp*(omega_ref -
omega)``, ``compensation = (tau_dis_hat + tau_ext_hat)/Ktn`` (both enter
``current``, which is checked) and ``omega_ref`` (the input, in velocity mode).

The outputs are computed by ``stribeck.Controller(config, precision=...)``
with the config read back from the parameter lines just written, so the
parameters in ``inputs.txt`` are the single source of truth:
``tests/golden.rs`` (cargo test) builds ``ControllerConfig::<Q24>::new_scaled``
and ``ControllerConfig::<f32>::new`` from them, ``tests/test_golden.py``
(pytest) builds a ``stribeck.Config`` with :func:`config_from_params`, and
both must reproduce every bit.

Regenerate only on purpose, when the controller's arithmetic is meant to
change (say so in the commit); a test that fails otherwise has found a change
of behaviour.
"""

from __future__ import annotations

import math
import struct
from dataclasses import replace
from pathlib import Path
from typing import Dict, List, Tuple

HERE = Path(__file__).resolve().parent
COLUMNS = ("current", "i", "d", "tau_dis_hat", "tau_ext_hat")
TS = 1e-4
STEPS = 3000


def golden_config():
    """Table I in velocity mode with a PID that saturates and clamps its integrator."""
    import stribeck

    return replace(
        stribeck.paper_table1(),
        controller="velocity",
        compensation="dob_rtob",
        # A stiffer loop than Table I's, so 2 A saturates at 200 rad/s of
        # error and the integrator reaches its 0.3 A clamp within 15 ms at
        # 20 rad/s; filtered derivative on the measurement.
        velocity_pid=stribeck.Pid(kp=0.01, ki=1.0, kd=1e-5, derivative_filter=1e-3, integral_limit=0.3),
        ts=TS,
    )


def low_speed_demand_config():
    """Velocity PID with dob_rtob under the "demand" rule, a Stribeck model and online adaptation."""
    import stribeck

    base = golden_config()
    model = stribeck.Friction(
        coulomb=0.0043119, static=0.0065, viscous=2e-5, coulomb_negative=0.0035, static_negative=0.006,
        stribeck_velocity=1.0, zero_speed_band=0.1,
    )
    return replace(
        base, friction_model=model, low_speed="demand", demand_band=0.002,
        # samples up to 200 rad/s, a memory of 500 periods: the 3000 steps adapt
        adaptation=stribeck.Adaptation(memory=0.05, speed=100.0, band=0.2),
    )


def low_speed_lugre_config():
    """Velocity PID with the LuGre observer under the "demand" rule."""
    import stribeck

    base = golden_config()
    model = stribeck.Friction(
        coulomb=0.0043119, static=0.0065, viscous=2e-5, stribeck_velocity=1.0, zero_speed_band=0.1,
        model="lugre", bristle_stiffness=65.0, bristle_damping=0.0769,
    )
    return replace(base, compensation="lugre", friction_model=model, low_speed="demand")


#: Folder (relative to this script) -> the config its vectors are made with.
CASES = {
    ".": golden_config,
    "low_speed_demand": low_speed_demand_config,
    "low_speed_lugre": low_speed_lugre_config,
}


def params_of(config) -> Dict[str, str]:
    """The parameter lines for ``config``: everything the controller is built from,
    with the defaults the core resolves (``stribeck._native.resolve``)."""
    import stribeck

    model = config.friction_model if config.friction_model is not None else config.friction
    observer = config.observer
    resolved = stribeck._native.resolve(config)

    def real(v, default=None) -> str:
        v = default if v is None else v
        return repr(float(v))

    def of(*paths: str) -> Dict[str, str]:
        return {p: real(resolved[p]) for p in paths}

    pid = ("kp", "ki", "kd", "derivative_filter", "integral_limit")
    friction = ("coulomb", "static", "viscous", "coulomb_negative", "static_negative", "viscous_negative",
                "stribeck_velocity", "stribeck_exponent", "zero_speed_band")
    out = {
        "ts": real(config.ts),
        "controller": config.controller,
        "compensation": config.compensation,
        **of(*(f"velocity_pid.{n}" for n in pid)),
        **of(*(f"position_pid.{n}" for n in pid)),
        **of("observer.nominal_inertia", "observer.nominal_torque_constant", "observer.cutoff"),
        # 0: None, the DOB's cutoff through the DOB's own filter (the C ABI's encoding)
        "observer.reaction_cutoff": real(observer.reaction_cutoff, 0.0),
        "observer.method": observer.method,
        **of(*(f"friction_model.{n}" for n in friction)),
        "friction_from_reference": "true" if config.friction_from_reference else "false",
        **of("current_limit", "speed_limit"),
        "ranges.speed": real(config.ranges.speed),
        "ranges.position": real(config.ranges.position),
    }
    # The low-speed extensions, written only when used (the paper's case keeps its lines).
    if config.low_speed != "ramp":
        out["low_speed"] = config.low_speed
    if config.demand_band is not None:
        out["demand_band"] = real(config.demand_band)
    if config.adaptation is not None:
        a = config.adaptation
        out["adaptation.memory"] = real(a.memory)
        out["adaptation.band"] = real(a.band, resolved["friction_model.zero_speed_band"])
        out["adaptation.speed"] = real(a.speed)
    if model.model != "static":
        out["friction_model.model"] = model.model
        out["friction_model.bristle_stiffness"] = real(model.bristle_stiffness)
        out["friction_model.bristle_damping"] = real(model.bristle_damping)
    return out


def config_from_params(params: Dict[str, str]):
    """The ``stribeck.Config`` the parameter lines describe (only its controller parts matter)."""
    import stribeck

    words = ("controller", "compensation", "observer.method", "friction_from_reference", "low_speed",
             "friction_model.model")
    f = {k: float(v) for k, v in params.items() if k not in words}

    def pid(prefix: str):
        return stribeck.Pid(
            kp=f[f"{prefix}.kp"],
            ki=f[f"{prefix}.ki"],
            kd=f[f"{prefix}.kd"],
            derivative_filter=f[f"{prefix}.derivative_filter"],
            integral_limit=f[f"{prefix}.integral_limit"],
        )

    model = stribeck.Friction(
        coulomb=f["friction_model.coulomb"],
        static=f["friction_model.static"],
        viscous=f["friction_model.viscous"],
        coulomb_negative=f["friction_model.coulomb_negative"],
        static_negative=f["friction_model.static_negative"],
        viscous_negative=f["friction_model.viscous_negative"],
        stribeck_velocity=f["friction_model.stribeck_velocity"],
        stribeck_exponent=f["friction_model.stribeck_exponent"],
        zero_speed_band=f["friction_model.zero_speed_band"],
        model=params.get("friction_model.model", "static"),
        bristle_stiffness=f.get("friction_model.bristle_stiffness"),
        bristle_damping=f.get("friction_model.bristle_damping"),
    )
    adaptation = None
    if "adaptation.memory" in f:
        adaptation = stribeck.Adaptation(
            memory=f["adaptation.memory"], band=f["adaptation.band"], speed=f["adaptation.speed"]
        )
    return stribeck.Config(
        motor=stribeck.Motor(
            inertia=f["observer.nominal_inertia"], torque_constant=f["observer.nominal_torque_constant"]
        ),
        friction=model,
        friction_model=model,
        observer=stribeck.Observer(
            cutoff=f["observer.cutoff"],
            reaction_cutoff=f["observer.reaction_cutoff"] or None,
            method=params["observer.method"],
            nominal_inertia=f["observer.nominal_inertia"],
            nominal_torque_constant=f["observer.nominal_torque_constant"],
        ),
        velocity_pid=pid("velocity_pid"),
        position_pid=pid("position_pid"),
        ts=f["ts"],
        controller=params["controller"],
        compensation=params["compensation"],
        current_limit=f["current_limit"],
        speed_limit=f["speed_limit"],
        friction_from_reference=params["friction_from_reference"] == "true",
        ranges=stribeck.Ranges(speed=f["ranges.speed"], position=f["ranges.position"]),
        low_speed=params.get("low_speed", "ramp"),
        demand_band=f.get("demand_band"),
        adaptation=adaptation,
    )


def units(params: Dict[str, str]) -> Tuple[float, ...]:
    """SI value of one Q7.24 unit per output column (``Scaling::from_ranges``)."""
    amps = float(params["current_limit"])
    torque = float(params["observer.nominal_torque_constant"]) * amps
    return (amps, amps, amps, torque, torque)


def inputs() -> List[Tuple[float, float]]:
    """``(omega, omega_ref)`` per control period, rad/s, rounded to 1e-3 rad/s.

    The speed is synthetic (no plant): a first-order lag of the reference
    plus a deterministic dither, so that every path of the step is reached:

    - 0-600: +250 rad/s reference far ahead of the speed: the current
      saturates at +2 A and anti-windup holds the integrator;
    - 600-1200: -200 rad/s: saturation the other way, the speed crosses zero;
    - 1200-1800: a 0.05 rad/s creep inside the 0.1 rad/s zero-speed band,
      both directions;
    - 1800-2400: 20 rad/s on a stalled rotor: the integrator runs into its
      0.3 A clamp without saturating the output;
    - 2400-3000: a sweep from -5 to +5 rad/s through zero.
    """
    rows = []
    omega = 0.0
    seed = 12345
    for k in range(STEPS):
        seed = (1103515245 * seed + 12345) % 2**31  # LCG: the same on every machine
        dither = (seed / 2**31 - 0.5) * 0.04
        t = k * TS
        if k < 600:
            ref, lag = 250.0, 0.002
        elif k < 1200:
            ref, lag = -200.0, 0.004
        elif k < 1800:
            ref, lag = 0.05 * math.sin(2 * math.pi * 50.0 * t), 0.05
        elif k < 2400:
            ref, lag = 20.0, 0.0
        else:
            ref, lag = -5.0 + 10.0 * (k - 2400) / 600, 0.05
        omega += lag * (ref - omega)
        measured = 0.0 if k in range(1800, 2400) else omega + dither
        rows.append((round(measured, 3), round(ref, 3)))
    return rows


def read_params_and_inputs(text: str) -> Tuple[Dict[str, str], List[Tuple[float, float]]]:
    """Parses ``inputs.txt``: ``#`` comments, ``key = value`` lines, the column line, rows."""
    params: Dict[str, str] = {}
    rows = []
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith("#") or line == "omega omega_ref":
            continue
        if "=" in line:
            key, value = (s.strip() for s in line.split("=", 1))
            params[key] = value
        else:
            omega, omega_ref = line.split()
            rows.append((float(omega), float(omega_ref)))
    return params, rows


def read_outputs(text: str, kind: str) -> List[Tuple[int, ...]]:
    """Parses ``q24.txt`` (``kind="q24"``: decimal i32) or ``f32.txt`` (hex u32 bit patterns)."""
    base = 10 if kind == "q24" else 16
    rows = []
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith("#") or line == " ".join(COLUMNS):
            continue
        rows.append(tuple(int(v, base) for v in line.split()))
    return rows


def q24_bits(step, unit: Tuple[float, ...]) -> Tuple[int, ...]:
    """Raw Q7.24 bits of a ``ControllerStep`` in SI units: ``round(value / unit * 2**24)`` (exact)."""
    return tuple(round(getattr(step, c) / u * 2**24) for c, u in zip(COLUMNS, unit))


def f32_bits(step) -> Tuple[int, ...]:
    """Bit patterns of a ``ControllerStep`` whose values are f32 (exact in f64)."""
    return tuple(struct.unpack("<I", struct.pack("<f", getattr(step, c)))[0] for c in COLUMNS)


def run(config, rows, precision: str, unit) -> List[Tuple[int, ...]]:
    """The controller over ``rows``; raw bits per step."""
    import stribeck

    ctl = stribeck.Controller(config, precision=precision)
    out = []
    for omega, omega_ref in rows:
        step = ctl.step(omega, omega_ref=omega_ref)
        out.append(q24_bits(step, unit) if precision == "q" else f32_bits(step))
    return out


PREAMBLE = """\
# Golden vectors of the stribeck controller{what}.
# Written by regenerate.py (beside this file), the only writer: do not edit.
# Checked bit for bit by tests/golden.rs (cargo test) and tests/test_golden.py (pytest).
"""


def write_case(folder: Path, config) -> None:
    """Writes inputs.txt, q24.txt and f32.txt of one case into ``folder``."""
    folder.mkdir(exist_ok=True)
    params = params_of(config)
    rows = inputs()
    text = PREAMBLE.format(what=": parameters and inputs")
    text += "# Parameters, SI units (the controller is built from these lines alone;\n"
    text += "# observer.reaction_cutoff = 0.0: the DOB's cutoff and filter, reaction_cutoff=None):\n"
    text += "".join(f"{k} = {v}\n" for k, v in params.items())
    text += (
        "# Inputs per control period, rad/s (theta = theta_ref = 0: velocity mode):\n"
        "omega omega_ref\n"
    )
    text += "".join(f"{omega!r} {ref!r}\n" for omega, ref in rows)
    (folder / "inputs.txt").write_text(text)

    # Read back what was written: the outputs follow from the file alone.
    params, rows = read_params_and_inputs((folder / "inputs.txt").read_text())
    config = config_from_params(params)
    unit = units(params)
    q = run(config, rows, "q", unit)
    f = run(config, rows, "f32", unit)
    q_text = PREAMBLE.format(what=": Q7.24 outputs for inputs.txt") + (
        "# Raw i32 bits (value = bits * 2^-24 units): current, i, d in units of\n"
        "# current_limit (A), tau_dis_hat and tau_ext_hat in units of\n"
        "# observer.nominal_torque_constant * current_limit (N*m); Scaling::from_ranges.\n"
    )
    q_text += " ".join(COLUMNS) + "\n" + "".join(" ".join(str(v) for v in r) + "\n" for r in q)
    f_text = PREAMBLE.format(what=": f32 outputs for inputs.txt") + (
        "# f32 bit patterns in hex (f32::to_bits), SI units: A and N*m.\n"
    )
    f_text += " ".join(COLUMNS) + "\n" + "".join(" ".join(f"{v:08x}" for v in r) + "\n" for r in f)
    (folder / "q24.txt").write_text(q_text)
    (folder / "f32.txt").write_text(f_text)
    for name in ("inputs.txt", "q24.txt", "f32.txt"):
        print(f"{folder.relative_to(HERE)}/{name}: {(folder / name).stat().st_size} bytes")


def main() -> None:
    for folder, config in CASES.items():
        write_case((HERE / folder).resolve(), config())


if __name__ == "__main__":
    main()
