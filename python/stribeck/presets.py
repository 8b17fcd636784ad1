"""Ready-made configurations."""

from __future__ import annotations

import math

from ._config import Config, Friction, Motor, Observer, Pid, Ranges, Sensor

__all__ = ["paper_table1", "hardware_realistic", "lugre_table1", "RPM"]

#: One revolution per minute in rad/s.
RPM = 2 * math.pi / 60.0


def paper_table1() -> Config:
    """The paper's Table I, in SI units.

    From the table:

    - ``J = Jn = 9.1e-5 kg*m^2``, ``Kt = Ktn = 0.134 N*m/A``;
    - viscous friction ``B = 2.1e-6 N*m/rpm = 2.0054e-5 N*m*s/rad``;
    - static friction ``0.0043119 N*m``, used as the Coulomb level ``Tc``
      (the paper's Fig. 2 shows no Stribeck peak, so ``Ts = Tc``);
    - velocity PID ``Kp = 0.001 A/(rad/s)``, ``Ki = 0.0001 A/rad``,
      ``Kd = 0.00001 A*s/rad`` (the table's "rad/s" units read as the
      gains of a loop from speed in rad/s to current in A);
    - observer cutoff 200: the table says Hz, the text says angular cutoff
      frequency; this preset uses ``g = 200 rad/s`` for the DOB and the RTOB.

    Assumed, since the paper does not give them:

    - control period ``ts = 1e-4 s`` (10 kHz) with 10 plant substeps;
    - an ideal current source (the paper's model); for
      ``Motor(electrical="voltage")`` the armature is ``R = 1.9 ohm``,
      ``L = 0.6 mH``, ``Ke = Kt = 0.134 V*s/rad`` with a 1 kHz current loop;
    - current limit 2 A (about 0.27 N*m, 60 times the friction);
    - derivative filter 1 ms, zero-speed band of the friction model 0.1 rad/s,
      observers discretised by ``"zoh"``;
    - controller ``"none"`` (torque mode) and compensation ``"dob_rtob"``:
      the paper's free-inertia experiments (Figs. 10-13).

    The Rust twin is ``stribeck_core::presets`` (``table1_controller`` and
    friends): the two must agree. Its viscous coefficient is this ``B``
    rounded to ``2.0054e-5``.
    """
    friction = Friction(coulomb=0.0043119, viscous=2.1e-6 / RPM, zero_speed_band=0.1)
    return Config(
        motor=Motor(
            inertia=9.1e-5,
            torque_constant=0.134,
            electrical="ideal",
            resistance=1.9,
            inductance=0.6e-3,
            back_emf_constant=0.134,
            current_loop_bandwidth=2 * math.pi * 1000.0,
        ),
        friction=friction,
        friction_model=None,
        observer=Observer(cutoff=200.0, method="zoh"),  # reaction_cutoff None: the DOB's, one filter
        velocity_pid=Pid(kp=0.001, ki=0.0001, kd=0.00001, derivative_filter=1e-3),
        position_pid=Pid(kp=10.0),
        ts=1e-4,
        substeps=10,
        controller="none",
        compensation="dob_rtob",
        current_limit=2.0,
    )


def lugre_table1() -> Config:
    """:func:`paper_table1` with LuGre dynamic friction in the plant and the model.

    The friction law (``Friction(model="lugre")``, alike in both directions):

    - Coulomb ``Tc = 0.0043119 N*m`` (Table I's friction) and viscous
      ``B = 2.1e-6 N*m/rpm`` from the table;
    - a Stribeck peak, ASSUMED (the paper shows none): static
      ``Ts = 6.5 mN*m`` (50 % above ``Tc``), ``omega_s = 1 rad/s``,
      ``delta = 2``;
    - bristle stiffness ``sigma0 = Ts/theta_b = 65 N*m/rad`` from an ASSUMED
      pre-sliding displacement at breakaway ``theta_b = 1e-4 rad``. Ball
      bearings and brushes show pre-sliding ("pre-rolling") travel of a
      fraction of a micrometre at their contacts; on the few-millimetre
      radius of a small motor's bearings, without a gearbox to add backlash
      or compliance, that is of the order of 1e-4 rad (0.006 degrees, about
      two counts of a 17-bit encoder);
    - bristle damping ``sigma1 = 2*zeta*sqrt(sigma0*J) = 0.0769 N*m*s/rad``
      for an ASSUMED damping ratio ``zeta = 0.5`` of the bristle mode
      ``sqrt(sigma0/J) = 845 rad/s`` (134 Hz), the ratio of the 1995
      paper's parameter set (``sigma1 = sqrt(sigma0*m)``).

    The controller's ``friction_model`` is the same law (``model="lugre"``,
    with Table I's zero-speed band 0.1 rad/s), so a LuGre compensation can
    use it. Everything else (ideal current source, ``ts = 1e-4 s`` with 10
    substeps, which resolve the bristle mode at 0.0085 rad per substep,
    controller ``"none"``, compensation ``"dob_rtob"``) is
    :func:`paper_table1`. The Rust twin is
    ``stribeck_core::presets::lugre_table1_friction`` (and ``_motor``,
    ``_controller``); a test checks the two agree.
    """
    from dataclasses import replace

    base = paper_table1()
    ts_, theta_b, zeta = 6.5e-3, 1e-4, 0.5
    sigma0 = ts_ / theta_b
    friction = replace(
        base.friction,
        static=ts_,
        stribeck_velocity=1.0,
        stribeck_exponent=2.0,
        model="lugre",
        bristle_stiffness=sigma0,
        bristle_damping=2.0 * zeta * math.sqrt(sigma0 * base.motor.inertia),
    )
    return replace(base, friction=friction, friction_model=friction)


def hardware_realistic(config: Config | None = None) -> Config:
    """``config`` (default :func:`paper_table1`) on a plant and sensors like a real bench.

    The paper's Fig. 14 was measured on hardware; this profile is the
    simulated equivalent, with documented defaults:

    - armature ``R = 1.9 ohm``, ``L = 0.6 mH``, ``Ke = Kt`` under a PI current
      loop of 1 kHz bandwidth whose output saturates at a 24 V supply;
    - a 17-bit encoder (131072 counts/rev), speed from the difference of the
      counts, low-passed at 2000 rad/s;
    - one sample of computation delay (the command computed at ``k`` is
      applied at ``k+1``);
    - white current noise of 5 mA rms on the current the motor receives,
      seeded (``seed=1``);
    - fixed-point ranges of 3000 rpm and 100 revolutions.

    Everything else (controller, observer, friction, ``ts``) is kept.
    """
    from dataclasses import replace

    base = paper_table1() if config is None else config
    return replace(
        base,
        motor=replace(
            base.motor,
            electrical="voltage",
            resistance=1.9,
            inductance=0.6e-3,
            back_emf_constant=base.motor.torque_constant,
            current_loop_bandwidth=2 * math.pi * 1000.0,
            supply_voltage=24.0,
        ),
        sensor=Sensor(
            counts_per_revolution=2**17,
            velocity="difference",
            velocity_filter_cutoff=2000.0,
            computation_delay=True,
            current_noise=5e-3,
            seed=1,
        ),
        ranges=Ranges(speed=3000 * RPM, position=2 * math.pi * 100),
    )
