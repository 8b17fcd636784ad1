//! Per-motor inputs: series of `motors x steps` values that replace, for
//! each motor, a series [`Job::inputs`] shares.
//!
//! A batch's inputs are the shared [`Inputs`] of [`Job::inputs`] (a constant
//! or one value per step, the same for every motor) and, for any of the five
//! signals, a row-major `motors x steps` array in [`Job::per_motor`] (row `m`
//! is motor `m`'s series). Motor `m` then runs exactly the single run
//! `config.run(.., &job.inputs_of(m), ..)`, bit for bit: the per-motor row
//! simply takes the place of the shared signal.

use stribeck_core::{Inputs, Signal};

use crate::metrics::Reference;
use crate::Job;

/// Per-motor series, each `motors * steps` values, row-major (row `m` is
/// motor `m`'s); `None` leaves the signal of [`Job::inputs`], shared.
#[derive(Clone, Copy, Debug, Default)]
pub struct MotorInputs<'a> {
    /// External torque, N*m.
    pub tau_ext: Option<&'a [f64]>,
    /// Speed reference, rad/s.
    pub omega_ref: Option<&'a [f64]>,
    /// Angle reference, rad.
    pub theta_ref: Option<&'a [f64]>,
    /// Noise on the current the plant receives, A (e.g. one seed per motor).
    pub current_noise: Option<&'a [f64]>,
    /// Noise on the measured speed, rad/s.
    pub velocity_noise: Option<&'a [f64]>,
}

impl<'a> MotorInputs<'a> {
    /// Every signal with its name, in the order of [`Inputs`].
    fn named(&self) -> [(&'static str, Option<&'a [f64]>); 5] {
        [
            ("tau_ext", self.tau_ext),
            ("omega_ref", self.omega_ref),
            ("theta_ref", self.theta_ref),
            ("current_noise", self.current_noise),
            ("velocity_noise", self.velocity_noise),
        ]
    }

    /// Whether every signal is shared (the common case, and the fastest).
    pub fn is_empty(&self) -> bool {
        self.named().iter().all(|(_, rows)| rows.is_none())
    }

    /// The name of the first series that does not have `motors * steps` values.
    pub fn mismatch(&self, motors: usize, steps: usize) -> Option<&'static str> {
        let expected = motors.checked_mul(steps);
        self.named()
            .into_iter()
            .find(|(_, rows)| rows.is_some_and(|r| Some(r.len()) != expected))
            .map(|(name, _)| name)
    }

    /// The rows of motors `from..`, each still `steps` long.
    fn motors_from(&self, from: usize, steps: usize) -> Self {
        let skip = |rows: Option<&'a [f64]>| {
            rows.map(|r| r.get(from.saturating_mul(steps)..).unwrap_or_default())
        };
        Self {
            tau_ext: skip(self.tau_ext),
            omega_ref: skip(self.omega_ref),
            theta_ref: skip(self.theta_ref),
            current_noise: skip(self.current_noise),
            velocity_noise: skip(self.velocity_noise),
        }
    }
}

impl<'a> Job<'a> {
    /// Motor `m`'s inputs: its rows of [`Job::per_motor`] in place of the shared signals.
    pub fn inputs_of(&self, m: usize) -> Inputs<'a> {
        let steps = self.steps;
        let row = |rows: Option<&'a [f64]>, shared: Signal<'a>| match rows {
            Some(r) => Signal::Series(r.get(m * steps..(m + 1) * steps).unwrap_or_default()),
            None => shared,
        };
        let (p, s) = (&self.per_motor, &self.inputs);
        Inputs {
            tau_ext: row(p.tau_ext, s.tau_ext),
            omega_ref: row(p.omega_ref, s.omega_ref),
            theta_ref: row(p.theta_ref, s.theta_ref),
            current_noise: row(p.current_noise, s.current_noise),
            velocity_noise: row(p.velocity_noise, s.velocity_noise),
        }
    }

    /// The job of the motors `from..` (a group, or one motor of it): motor
    /// `m` of the result is motor `from + m` of this one.
    pub(crate) fn motors_from(&self, from: usize) -> Self {
        Self {
            motors: self.motors.saturating_sub(from),
            per_motor: self.per_motor.motors_from(from, self.steps),
            ..*self
        }
    }

    /// Motor `m`'s speed reference for the metrics: `shared` (read once per
    /// batch off the shared signal) unless the reference is per motor.
    pub fn reference_of(&self, m: usize, shared: Reference) -> Reference {
        if self.per_motor.omega_ref.is_some() {
            Reference::of(&self.inputs_of(m), self.steps)
        } else {
            shared
        }
    }
}
