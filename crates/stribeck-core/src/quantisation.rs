//! Which gains a number type holds too coarsely: the config-time fidelity check.
//!
//! Building a config rounds every coefficient to the step's number type. In
//! floats that is harmless; in Q7.24 a coefficient of `1e-7` per-unit (a slow
//! loop at a fast rate, a tiny friction law) keeps one or two significant
//! bits, or none, and the controller silently does something else than its
//! parameters say. [`coarse_gains`] lists every coefficient that rounds to
//! zero or moves by more than [`MAX_RELATIVE_ERROR`], named by the parameter
//! it comes from; the Python binding turns each into a `RuntimeWarning`.
//! The integrator gain `Ki*ts` is held with extra fraction bits
//! ([`Number::IntegralGain`](crate::Number::IntegralGain)), so it is rarely listed.

use crate::controller::{
    ControlMode, ControllerConfig, ControllerParams, POSITION_NAMES, VELOCITY_NAMES,
};
use crate::error::ConfigError;
use crate::pid::PidConfig;
use crate::scalar::Scalar;
use crate::scaling::Scaling;

/// A coefficient moves by more than this fraction before it is listed.
pub const MAX_RELATIVE_ERROR: f64 = 0.01;

/// A coefficient the number type holds too coarsely.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoarseGain {
    /// The parameter it is computed from, as the Python API spells it.
    pub parameter: &'static str,
    /// The coefficient in `f64`, in the controller's units.
    pub exact: f64,
    /// The value the number type holds instead.
    pub held: f64,
}

impl CoarseGain {
    /// `|held - exact| / |exact|` (1 when it rounds to zero).
    pub fn relative_error(&self) -> f64 {
        libm::fabs(self.held - self.exact) / libm::fabs(self.exact)
    }

    /// Whether the coefficient is held as 0.
    pub fn rounds_to_zero(&self) -> bool {
        self.held == 0.0
    }
}

/// How many coefficients are compared.
const COMPARED: usize = 28;

/// The coefficients of `params` (control period `ts` s, signals in the units
/// of `scaling`) that `T` holds as zero or more than [`MAX_RELATIVE_ERROR`]
/// off; the errors of building the config otherwise.
pub fn coarse_gains<T: Scalar>(
    params: &ControllerParams,
    ts: f64,
    scaling: Scaling,
) -> Result<impl Iterator<Item = CoarseGain>, ConfigError> {
    let exact = ControllerConfig::<f64>::new_scaled(params, ts, scaling)?;
    let held = ControllerConfig::<T>::new_scaled(params, ts, scaling)?;
    let s = &scaling;
    let (position_exact, position_held) = (
        PidConfig::<f64>::new_scaled(&params.position_pid, ts, &POSITION_NAMES, s.theta, s.omega)?,
        PidConfig::<T>::new_scaled(&params.position_pid, ts, &POSITION_NAMES, s.theta, s.omega)?,
    );
    let mut pairs: [Option<(&'static str, f64, f64)>; COMPARED] = [None; COMPARED];
    let mut slots = pairs.iter_mut();
    let mut add = |parameter, exact: f64, held: f64| {
        if let Some(slot) = slots.next() {
            *slot = Some((parameter, exact, held));
        }
    };
    let pids = [
        (
            exact.velocity_pid(),
            held.velocity_pid(),
            &VELOCITY_NAMES,
            true,
        ),
        (
            &position_exact,
            &position_held,
            &POSITION_NAMES,
            params.mode == ControlMode::Position,
        ),
    ];
    let mut integral_gains = [None, None];
    for ((e, h, names, used), gain) in pids.into_iter().zip(&mut integral_gains) {
        if used {
            add(names.kp, e.kp, h.kp.to_f64());
            add(names.kd, e.beta, h.beta.to_f64());
            add(names.derivative_filter, e.alpha, h.alpha.to_f64());
            *gain = Some((names.ki, e.ki_ts, T::integral_gain_to_f64(h.ki_ts)));
        }
    }
    let observers = [
        Some((exact.dob(), held.dob(), "observer.cutoff")),
        (!exact.rtob_shares_dob_filter()).then(|| {
            (
                &exact.rtob().observer,
                &held.rtob().observer,
                "observer.reaction_cutoff",
            )
        }),
    ];
    for (e, h, cutoff) in observers.into_iter().flatten() {
        add(cutoff, e.a, h.a.to_f64());
        add(cutoff, e.b_now, h.b_now.to_f64());
        add(cutoff, e.b_prev, h.b_prev.to_f64());
        add(cutoff, e.pseudo_gain, h.pseudo_gain.to_f64());
        add(
            "observer.nominal_torque_constant",
            e.torque_constant,
            h.torque_constant.to_f64(),
        );
    }
    add(
        "observer.nominal_torque_constant",
        exact.inv_torque_constant(),
        held.inv_torque_constant().to_f64(),
    );
    let (fe, fh) = (exact.friction_model(), held.friction_model());
    for (e, h, suffix) in [
        (&fe.positive, &fh.positive, 0),
        (&fe.negative, &fh.negative, 1),
    ] {
        let name = |positive, negative| if suffix == 0 { positive } else { negative };
        add(
            name("friction_model.coulomb", "friction_model.coulomb_negative"),
            e.coulomb,
            h.coulomb.to_f64(),
        );
        add(
            name("friction_model.viscous", "friction_model.viscous_negative"),
            e.viscous,
            h.viscous.to_f64(),
        );
        add(
            name("friction_model.static", "friction_model.static_negative"),
            e.stribeck_excess,
            h.stribeck_excess.to_f64(),
        );
    }
    // The ramp's gain is split into two factors only to fit the range: their
    // product is the coefficient.
    let [e0, e1] = fe.ramp.gain;
    let [h0, h1] = fh.ramp.gain;
    add(
        "friction_model.zero_speed_band",
        e0 * e1,
        h0.to_f64() * h1.to_f64(),
    );
    Ok(pairs
        .into_iter()
        .chain(integral_gains)
        .flatten()
        .map(|(parameter, exact, held)| CoarseGain {
            parameter,
            exact,
            held,
        })
        .filter(|g| {
            g.exact != 0.0 && (g.rounds_to_zero() || g.relative_error() > MAX_RELATIVE_ERROR)
        }))
}
