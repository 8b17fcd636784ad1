//! The plant's physical range: how fast its modes may be, relative to a substep.
//!
//! The linear part is discretised exactly over a substep `h = ts/substeps`
//! (a matrix exponential, see `motor/linear.rs`). That is accurate for any
//! stiffness a real drive has, but not for arbitrary ones: with a mode more
//! than about 1e8 times faster than a substep the exponential loses digits
//! (a voltage-driven armature with `R*h/L = 1e10` is already several
//! percent off), and beyond about 1e20 it overflows into a NaN trajectory.
//! No motor is anywhere near: electrical time constants `L/R` and current
//! lags are microseconds to milliseconds, mechanical ones `J/B` milliseconds
//! to minutes, so against a microsecond substep their rates times `h` are
//! at most about 1e3. The plant is refused when a rate times `h` exceeds
//! [`MAX_RATE_TIMES_SUBSTEP`] = 1e6, three orders of magnitude beyond any
//! real drive and well inside the range where the discretisation is exact
//! to rounding. The rates checked:
//!
//! - mechanical: `B/J` (each direction's viscous coefficient);
//! - current lag: `1/tau_c`;
//! - voltage-driven armature: `R/L`, the current loop's bandwidth `wc`, and
//!   the electromechanical coupling `sqrt(Kt*Ke/(J*L))`.
//!
//! A rate involves two or more parameters; the error names the one whose
//! value, in SI units, lies farthest from 1 (the likeliest typo, such as
//! `inertia = 1e-30`), and states the limit in words.

use super::{Electrical, MotorParams};
use crate::error::ConfigError;

/// Largest rate of the plant times a substep `h = ts/substeps` (dimensionless).
pub const MAX_RATE_TIMES_SUBSTEP: f64 = 1e6;

/// How far `x > 0` is from 1, as a ratio (`x = 1e-30` and `1e30` are as far).
fn off_unity(x: f64) -> f64 {
    if x >= 1.0 {
        x
    } else {
        1.0 / x
    }
}

/// `Err` naming the parameter farthest from 1 among `names` (with `values`),
/// whose `allowed` text is the matching entry.
fn refuse<const N: usize>(
    names: [&'static str; N],
    values: [f64; N],
    allowed: [&'static str; N],
) -> ConfigError {
    let mut worst = 0;
    for (i, v) in values.iter().enumerate() {
        if values
            .get(worst)
            .is_some_and(|w| off_unity(*v) > off_unity(*w))
        {
            worst = i;
        }
    }
    match (names.get(worst), values.get(worst), allowed.get(worst)) {
        (Some(n), Some(v), Some(a)) => ConfigError::new(n, *v, a),
        _ => ConfigError::new("motor", f64::NAN, "within its physical range"),
    }
}

/// Checks every rate of `params` against [`MAX_RATE_TIMES_SUBSTEP`] for a
/// substep of `h` seconds (`params` already checked finite and positive).
pub fn check(params: &MotorParams, h: f64) -> Result<(), ConfigError> {
    let k = MAX_RATE_TIMES_SUBSTEP;
    let j = params.inertia;
    let f = &params.friction;
    for (name, b) in [
        ("friction.viscous", f.positive.viscous),
        ("friction.viscous_negative", f.negative.viscous),
    ] {
        if b * h > k * j {
            return Err(refuse(
                [name, "motor.inertia"],
                [b, j],
                [
                    "<= 1e6*inertia/(ts/substeps) N*m*s/rad: the mechanical time constant \
                     J/B at least 1e-6 of a plant substep",
                    ">= 1e-6*viscous*(ts/substeps) kg*m^2: the mechanical time constant \
                     J/B at least 1e-6 of a plant substep",
                ],
            ));
        }
    }
    match params.electrical {
        Electrical::IdealCurrent => Ok(()),
        Electrical::CurrentLag { time_constant } => {
            if h > k * time_constant {
                return Err(ConfigError::new(
                    "motor.current_time_constant",
                    time_constant,
                    ">= 1e-6*ts/substeps s: at least 1e-6 of a plant substep",
                ));
            }
            Ok(())
        }
        Electrical::Voltage {
            resistance: r,
            inductance: l,
            back_emf_constant: ke,
            current_loop_bandwidth: wc,
            ..
        } => {
            if r * h > k * l {
                return Err(refuse(
                    ["motor.resistance", "motor.inductance"],
                    [r, l],
                    [
                        "<= 1e6*inductance/(ts/substeps) ohm: the electrical time constant \
                         L/R at least 1e-6 of a plant substep",
                        ">= 1e-6*resistance*(ts/substeps) H: the electrical time constant \
                         L/R at least 1e-6 of a plant substep",
                    ],
                ));
            }
            if wc * h > k {
                return Err(ConfigError::new(
                    "motor.current_loop_bandwidth",
                    wc,
                    "<= 1e6/(ts/substeps) rad/s: the current loop at most 1e6 times faster \
                     than a plant substep",
                ));
            }
            let kt = params.torque_constant;
            // sqrt(Kt*Ke/(J*L))*h <= k, squared (no sqrt in no_std), each
            // factor divided through so nothing overflows.
            if (kt / j) * (ke / l) * h * h > k * k {
                let small = "small enough that the electromechanical rate \
                             sqrt(Kt*Ke/(J*L)) is at most 1e6/(ts/substeps) rad/s";
                let large = "large enough that the electromechanical rate \
                             sqrt(Kt*Ke/(J*L)) is at most 1e6/(ts/substeps) rad/s";
                return Err(refuse(
                    [
                        "motor.back_emf_constant",
                        "motor.torque_constant",
                        "motor.inertia",
                        "motor.inductance",
                    ],
                    [ke, kt, j, l],
                    [small, small, large, large],
                ));
            }
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::{hardware_realistic_motor, table1_motor};
    use crate::MotorConfig;

    const TS: f64 = 1e-4;

    fn refused(params: MotorParams) -> &'static str {
        match MotorConfig::new(params, TS, 10) {
            Err(e) => e.parameter,
            Ok(_) => "accepted",
        }
    }

    fn voltage(change: impl Fn(&mut f64, &mut f64, &mut f64, &mut f64)) -> MotorParams {
        let mut p = hardware_realistic_motor();
        if let Electrical::Voltage {
            resistance,
            inductance,
            back_emf_constant,
            current_loop_bandwidth,
            ..
        } = &mut p.electrical
        {
            change(
                resistance,
                inductance,
                back_emf_constant,
                current_loop_bandwidth,
            );
        }
        p
    }

    #[test]
    fn real_drives_pass_and_the_findings_of_issue_11_are_named() {
        assert_eq!(refused(table1_motor()), "accepted");
        assert_eq!(refused(hardware_realistic_motor()), "accepted");
        let mut tiny = table1_motor();
        tiny.inertia = 1e-30;
        assert_eq!(refused(tiny), "motor.inertia");
        let mut sticky = table1_motor();
        sticky.friction.positive.viscous = 1e22;
        assert_eq!(refused(sticky), "friction.viscous");
        let mut lag = table1_motor();
        lag.electrical = Electrical::CurrentLag {
            time_constant: 1e-26,
        };
        assert_eq!(refused(lag), "motor.current_time_constant");
        assert_eq!(refused(voltage(|r, _, _, _| *r = 1e22)), "motor.resistance");
        assert_eq!(
            refused(voltage(|_, l, _, _| *l = 1e-25)),
            "motor.inductance"
        );
        assert_eq!(
            refused(voltage(|_, _, ke, _| *ke = 1e21)),
            "motor.back_emf_constant"
        );
        assert_eq!(
            refused(voltage(|_, _, _, wc| *wc = 1e21)),
            "motor.current_loop_bandwidth"
        );
    }

    #[test]
    fn the_limit_is_a_rate_times_the_substep() {
        // B*h/J just below 1e6 (h = 1e-5 s) passes, twice that does not.
        let h = TS / 10.0;
        let mut p = table1_motor();
        p.friction.positive.viscous = 0.999 * MAX_RATE_TIMES_SUBSTEP * p.inertia / h;
        p.friction.negative.viscous = p.friction.positive.viscous;
        assert!(check(&p, h).is_ok());
        p.friction.negative.viscous *= 2.0;
        assert_eq!(
            check(&p, h).map_err(|e| e.parameter),
            Err("friction.viscous_negative")
        );
        // Faster substeps admit a faster mode.
        assert!(check(&p, h / 2.0).is_ok());
    }
}
