//! Online adaptation of the friction model's Coulomb and viscous terms, per
//! direction, from the disturbance observer.
//!
//! While the rotor slides (`band < |omega| <= 2*speed`), the DOB estimate is
//! the friction seen through the observer's low-pass `Q = g/(s+g)`:
//! `tau_dis_hat = Q F(omega)` (no external torque, exact nominal plant). Per
//! direction the friction line `Tc + B|omega|` is written on a basis that
//! the data can separate, its values at two speeds:
//!
//! ```text
//! Tc + B|omega| = F1 (1 - x) + F2 x,      x = (|omega| - omega_1)/(omega_2 - omega_1)
//! omega_1 = band, omega_2 = speed;        B = (F2 - F1)/(omega_2 - omega_1),  Tc = F1 - B omega_1
//! ```
//!
//! and fitted by least squares with exponential forgetting over `memory`
//! seconds, the regressors filtered by the DOB's own `Q` so the observer's
//! lag biases nothing (`kappa` is the model's known Stribeck part
//! `sgn(omega) (Ts - Tc) phi(|omega|)`, all torques divided by `T_ref = max(Ts)`):
//!
//! ```text
//! phi_f = Q [sgn(omega)(1-x), sgn(omega) x]      r = tau_dis_hat/T_ref - Q kappa/T_ref
//! R_d  <- (1-eps) R_d + eps phi_f phi_f^T        b_d <- (1-eps) b_d + eps phi_f r      eps = ts/memory
//! th_d <- sat(th_d + mu (b_d - R_d th_d), [0, 4])                                     mu = 0.2
//! ```
//!
//! The last line is one gradient step on the normal equations `R th = b`
//! each period: recursive least squares without the division RLS needs per
//! update (the step must run in fixed point), converging to the batch
//! least-squares fit of the remembered data within milliseconds. A plain
//! normalised gradient on `[Tc, B]` was measured and rejected: at low speed
//! `B|omega|` is 0.2 % of `Tc`, the two regressors are nearly collinear and
//! after 10 s of the slow sine `B` was still 16 times off. Samples are taken
//! only after the speed has stayed on one side of the band for `7/(g ts)`
//! periods, so stiction seen in the band has left the filters.
//!
//! Without excitation nothing moves: no sample is taken below the band, and
//! at a constant speed `R` is singular along the direction the data cannot
//! see, where the gradient step does not move either. An external torque or
//! an inertia error enters `tau_dis_hat` and biases the fit.

use crate::dob::{DobConfig, DobState};
use crate::error::{coefficient, positive, ConfigError, COEFFICIENT_RANGE};
use crate::friction::{
    split_gain, split_product, DirectionModel, FrictionParams, ModelView, StribeckShape,
};
use crate::lanes::{LaneCounts, Lanes};
use crate::scalar::{Number, Scalar};
use crate::scaling::Scaling;

/// What the adaptation is built from, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptationParams {
    /// Memory of the least-squares fit, s (> 0, at least 100 periods).
    pub memory: f64,
    /// `omega_1`: samples are taken above this speed, rad/s (> 0).
    pub band: f64,
    /// `omega_2 > omega_1`, the second speed of the basis, rad/s; samples are
    /// taken up to `2*speed`.
    pub speed: f64,
}

/// Gradient step on the normal equations, per period.
const STEP: f64 = 0.2;
/// Upper bound of each normalised line value `F/T_ref` (projection).
const LINE_MAX: f64 = 4.0;

/// The adaptation's law, per control period, in any [`Number`]: one
/// controller's (a [`Scalar`]) or lanes of controllers', each lane its own
/// ([`AdaptationLaw::lanes`]). Every value is in the controller's units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptationLaw<T: Number> {
    /// `omega_1`, the band's edge, in speed units.
    band: T,
    cap: T,
    /// `x = (|omega| - band) * x_gain[0] * x_gain[1]`.
    x_gain: [T; 2],
    eps: T,
    keep: T,
    step: T,
    line_max: T,
    /// `1/T_ref` in torque units, as two factors.
    per_reference: [T; 2],
    /// `T_ref` in torque units.
    reference: T,
    /// `T_ref/(omega_2 - omega_1)` in viscous units of the controller.
    viscous_gain: T,
    settle_periods: T::Count,
    initial: [[T; 2]; 2],
}

/// The adaptation built for a controller: its [`AdaptationLaw`] and what
/// turns the fit back into SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptationConfig<T: Number> {
    law: AdaptationLaw<T>,
    /// SI: `T_ref` (N*m), `omega_1`, `omega_2` (rad/s).
    si: [f64; 3],
}

/// The adaptation's memory (of one controller, or per lane).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AdaptationState<T: Number> {
    /// `[F1, F2] / T_ref` per direction `[positive, negative]`.
    pub line: [[T; 2]; 2],
    /// `[R11, R12, R22]` per direction.
    pub information: [[T; 3]; 2],
    /// `b` per direction.
    pub moment: [[T; 2]; 2],
    /// `Q` of the two regressors and of `kappa`.
    pub filtered: [DobState<T>; 3],
    /// Periods on one side of the band (saturates).
    pub settled: T::Count,
    /// The side: set for forward.
    pub forward: T::Mask,
    /// Whether `line` holds values (false after a reset: it starts from the
    /// model; lanes are reset together).
    pub primed: bool,
}

/// Adapted friction in SI units, per direction `[positive, negative]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AdaptedFriction {
    /// `Tc`, N*m.
    pub coulomb: [f64; 2],
    /// `B`, N*m*s/rad.
    pub viscous: [f64; 2],
}

impl<T: Scalar> AdaptationConfig<T> {
    /// Builds the adaptation of the model `params` for a controller with DOB
    /// cutoff `g` (rad/s) at period `ts` (s) in units `scaling`.
    pub fn new(
        params: &AdaptationParams,
        model: &FrictionParams,
        cutoff: f64,
        ts: f64,
        scaling: &Scaling,
    ) -> Result<Self, ConfigError> {
        let memory = positive("adaptation.memory", params.memory, "finite and > 0 s")?;
        if memory < 100.0 * ts {
            return Err(ConfigError::new(
                "adaptation.memory",
                memory,
                ">= 100 control periods",
            ));
        }
        let band = positive("adaptation.band", params.band, "finite and > 0 rad/s")?;
        let speed = params.speed;
        if !(speed.is_finite() && speed > band) {
            return Err(ConfigError::new(
                "adaptation.speed",
                speed,
                "finite and > adaptation.band (rad/s)",
            ));
        }
        let reference = model.positive.breakaway.max(model.negative.breakaway);
        if reference.is_nan() || reference <= 0.0 {
            return Err(ConfigError::new(
                "friction_model.static",
                reference,
                "> 0 N*m for adaptation (the fit is normalised by the breakaway friction)",
            ));
        }
        let (w, t) = (scaling.omega, scaling.torque);
        let named = |name, value| coefficient::<T>(name, value, COEFFICIENT_RANGE);
        let x_gain = split_gain::<T>(w / (speed - band)).ok_or(ConfigError::new(
            "adaptation.speed",
            speed,
            "such that ranges.speed/(speed - band) fits the number type",
        ))?;
        let per_reference = split_gain::<T>(t / reference).ok_or(ConfigError::new(
            "friction_model.static",
            reference,
            "large enough in the controller's torque units",
        ))?;
        let line = |d: &crate::friction::DirectionFriction| {
            [
                T::from_f64((d.coulomb + d.viscous * band) / reference),
                T::from_f64((d.coulomb + d.viscous * speed) / reference),
            ]
        };
        let law = AdaptationLaw {
            band: named("adaptation.band", band / w)?,
            cap: named("adaptation.speed", 2.0 * speed / w)?,
            x_gain,
            eps: T::from_f64(ts / memory),
            keep: T::from_f64(1.0 - ts / memory),
            step: T::from_f64(STEP),
            line_max: T::from_f64(LINE_MAX),
            per_reference,
            reference: named("friction_model.static", reference / t)?,
            viscous_gain: named("adaptation.speed", reference / (speed - band) * w / t)?,
            settle_periods: {
                let periods = libm::ceil(7.0 / (cutoff * ts));
                if periods < 4.0e9 {
                    periods as u32
                } else {
                    u32::MAX
                }
            },
            initial: [line(&model.positive), line(&model.negative)],
        };
        Ok(Self {
            law,
            si: [reference, band, speed],
        })
    }

    /// The law the controller's step runs.
    #[inline(always)]
    pub fn law(&self) -> &AdaptationLaw<T> {
        &self.law
    }

    /// The adapted `Tc` and `B` in SI units.
    pub fn adapted(&self, state: &AdaptationState<T>) -> AdaptedFriction {
        self.adapted_line(if state.primed {
            &state.line
        } else {
            &self.law.initial
        })
    }

    /// `Tc` and `B` in SI units of the fitted `line` (`[F1, F2]/T_ref` per
    /// direction, [`AdaptationState::line`]).
    pub fn adapted_line(&self, line: &[[T; 2]; 2]) -> AdaptedFriction {
        let [reference, band, speed] = self.si;
        let mut out = AdaptedFriction::default();
        for (k, [f1, f2]) in line.iter().enumerate() {
            let (f1, f2) = (f1.to_f64() * reference, f2.to_f64() * reference);
            let viscous = (f2 - f1) / (speed - band);
            if let (Some(c), Some(v)) = (out.coulomb.get_mut(k), out.viscous.get_mut(k)) {
                *c = f1 - viscous * band;
                *v = viscous;
            }
        }
        out
    }
}

// The law, written once for a controller and for lanes of them.
impl<T: Number> AdaptationLaw<T> {
    /// The magnitudes the model uses now: the model's own (`[positive,
    /// negative]`, their Stribeck excess kept) with the adapted `Tc` and `B`
    /// (the model's own before the first step).
    #[inline]
    pub fn directions(
        &self,
        state: &mut AdaptationState<T>,
        own: [&DirectionModel<T>; 2],
    ) -> [DirectionModel<T>; 2] {
        if !state.primed {
            state.line = self.initial;
            state.primed = true;
        }
        let direction = |line: &[T; 2], d: &DirectionModel<T>| {
            let [f1, f2] = *line;
            let viscous = T::settle((f2 - f1).mul_acc(self.viscous_gain));
            let coulomb = T::settle(f1.mul_acc(self.reference) - viscous.mul_acc(self.band));
            DirectionModel {
                coulomb,
                stribeck_excess: d.stribeck_excess,
                viscous,
            }
        };
        let [lp, ln] = &state.line;
        let [positive, negative] = own;
        [direction(lp, positive), direction(ln, negative)]
    }

    /// One period: filters the regressors and, while the rotor slides
    /// outside the band, takes the sample `tau_dis_hat` (torque units) at the
    /// measured speed `omega` and moves the line of its direction one step
    /// towards the fit. `model` is the friction model, with its own
    /// magnitudes or the adapted ones ([`Self::directions`]): only its
    /// Stribeck part is read (the known `kappa`), which adaptation leaves as
    /// it is.
    #[inline]
    pub fn update<S: StribeckShape<T>>(
        &self,
        state: &mut AdaptationState<T>,
        dob: &DobConfig<T>,
        model: &ModelView<'_, T, S>,
        omega: T,
        tau_dis_hat: T,
    ) {
        let forward = omega.cmp_ge(T::ZERO);
        // `|omega|` as `Scalar::abs_val` takes it (-0 stays -0)
        let speed = T::select(omega.cmp_lt(T::ZERO), -omega, omega);
        let x = T::settle(split_product(speed - self.band, &self.x_gain));
        let one_minus_x = T::ONE - x;
        let r1 = T::select(forward, one_minus_x, -one_minus_x);
        let r2 = T::select(forward, x, -x);
        let bump = model.shape.bump();
        let known = if T::all(!bump) {
            T::ZERO
        } else {
            let d = model.direction(omega);
            let excess = T::settle(split_product(d.stribeck_excess, &self.per_reference));
            let k = T::settle(excess.mul_acc(model.shape.phi(omega)));
            T::select(bump, T::select(forward, k, -k), T::ZERO)
        };
        let [f1, f2, fk] = &mut state.filtered;
        let phi1 = dob.smooth(f1, r1);
        let phi2 = dob.smooth(f2, r2);
        let kappa = dob.smooth(fk, known);
        let sliding = speed.cmp_gt(self.band) & speed.cmp_le(self.cap);
        let same_side = (forward & state.forward) | (!forward & !state.forward);
        state.settled = T::count_while(state.settled, sliding & same_side);
        state.forward = forward;
        let take = sliding & T::count_above(state.settled, self.settle_periods);
        if !T::any(take) {
            return;
        }
        let target = T::settle(split_product(tau_dis_hat, &self.per_reference)) - kappa;
        let forget = |old: T, new: T| T::settle(self.keep.mul_acc(old) + self.eps.mul_acc(new));
        let [r11, r12, r22] = side(forward, &state.information);
        let r = [
            forget(r11, phi1 * phi1),
            forget(r12, phi1 * phi2),
            forget(r22, phi2 * phi2),
        ];
        let [b1, b2] = side(forward, &state.moment);
        let b = [forget(b1, phi1 * target), forget(b2, phi2 * target)];
        let [r11, r12, r22] = r;
        let [b1, b2] = b;
        let [t1, t2] = side(forward, &state.line);
        let g1 = T::settle(b1.acc() - r11.mul_acc(t1) - r12.mul_acc(t2));
        let g2 = T::settle(b2.acc() - r12.mul_acc(t1) - r22.mul_acc(t2));
        let th = [
            T::clamp_acc_to(t1.acc() + self.step.mul_acc(g1), T::ZERO, self.line_max),
            T::clamp_acc_to(t2.acc() + self.step.mul_acc(g2), T::ZERO, self.line_max),
        ];
        store(forward, take, r, &mut state.information);
        store(forward, take, b, &mut state.moment);
        store(forward, take, th, &mut state.line);
    }
}

/// The values of the side `forward` picks (`[positive, negative]`; lanes
/// each their own).
#[inline(always)]
fn side<T: Number, const K: usize>(forward: T::Mask, pair: &[[T; K]; 2]) -> [T; K] {
    let [positive, negative] = pair;
    let mut lanewise = *negative;
    for (v, p) in lanewise.iter_mut().zip(positive) {
        *v = T::select(forward, *p, *v);
    }
    T::pick(forward, positive, negative, lanewise)
}

/// `new` written over the side `forward` picks where `take` is set.
#[inline(always)]
fn store<T: Number, const K: usize>(
    forward: T::Mask,
    take: T::Mask,
    new: [T; K],
    pair: &mut [[T; K]; 2],
) {
    let [positive, negative] = pair;
    if T::SCALAR {
        // a scalar that comes here takes its sample: one side, one store
        *if T::all(forward) { positive } else { negative } = new;
    } else {
        for (to, into) in [(take & forward, positive), (take & !forward, negative)] {
            for (v, n) in into.iter_mut().zip(new) {
                *v = T::select(to, n, *v);
            }
        }
    }
}

impl<const N: usize> AdaptationLaw<Lanes<N>> {
    /// The laws of `N` controllers side by side, lane `l` that of `each[l]`.
    pub fn lanes(each: &[&AdaptationLaw<f64>; N]) -> Self {
        let v = |f: &dyn Fn(&AdaptationLaw<f64>) -> f64| Lanes::gather(each, f);
        let pair = |f: &dyn Fn(&AdaptationLaw<f64>) -> [f64; 2]| [v(&|c| f(c)[0]), v(&|c| f(c)[1])];
        Self {
            band: v(&|c| c.band),
            cap: v(&|c| c.cap),
            x_gain: pair(&|c| c.x_gain),
            eps: v(&|c| c.eps),
            keep: v(&|c| c.keep),
            step: v(&|c| c.step),
            line_max: v(&|c| c.line_max),
            per_reference: pair(&|c| c.per_reference),
            reference: v(&|c| c.reference),
            viscous_gain: v(&|c| c.viscous_gain),
            settle_periods: LaneCounts(each.map(|c| c.settle_periods)),
            initial: [pair(&|c| c.initial[0]), pair(&|c| c.initial[1])],
        }
    }
}

impl<const N: usize> AdaptationState<Lanes<N>> {
    /// Lane `l`'s fitted line, `[F1, F2]/T_ref` per direction (what
    /// [`AdaptationConfig::adapted_line`] converts; zeros beyond the lanes).
    pub fn line_of(&self, l: usize) -> [[f64; 2]; 2] {
        self.line
            .map(|d| d.map(|v| v.0.get(l).copied().unwrap_or(0.0)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dob::ObserverParams;
    use crate::friction::{DirectionFriction, FrictionModel};
    use crate::lowpass::Method;

    fn law(coulomb: f64, viscous: f64) -> FrictionParams {
        let d = DirectionFriction {
            coulomb,
            breakaway: coulomb + 0.0022,
            viscous,
        };
        FrictionParams {
            positive: d,
            negative: d,
            ..FrictionParams::coulomb_viscous(coulomb, viscous)
        }
    }

    /// Fed the exact `Q F(omega)` of a slow sine, the fit converges on the
    /// true line from a model 30 % off, in both directions.
    #[test]
    fn converges_on_exact_observer_data() {
        let ts = 1e-4;
        let truth = law(0.0043, 2e-5);
        let start = law(1.3 * 0.0043, 1.3 * 2e-5);
        let dob = DobConfig::<f64>::new_scaled(
            &ObserverParams {
                nominal_inertia: 9.1e-5,
                nominal_torque_constant: 0.134,
                cutoff: 200.0,
                method: Method::Zoh,
            },
            ts,
            "observer.cutoff",
            &Scaling::SI,
        )
        .unwrap();
        let params = AdaptationParams {
            memory: 2.0,
            band: 0.1,
            speed: 0.5,
        };
        let config =
            AdaptationConfig::<f64>::new(&params, &start, 200.0, ts, &Scaling::SI).unwrap();
        let model = FrictionModel::<f64>::new(&start, 0.1).unwrap();
        let mut state = AdaptationState::default();
        let mut q = DobState::default();
        let law = config.law();
        let own = model.directions();
        let _ = law.directions(&mut state, own);
        for k in 0..100_000 {
            let omega = 0.5 * libm::sin(core::f64::consts::TAU * 0.2 * k as f64 * ts);
            let observed = dob.smooth(&mut q, truth.torque(omega));
            law.update(&mut state, &dob, &model.view(own), omega, observed);
        }
        let fit = config.adapted(&state);
        for k in 0..2 {
            assert!((fit.coulomb[k] / 0.0043 - 1.0).abs() < 1e-3, "{fit:?}");
            assert!((fit.viscous[k] / 2e-5 - 1.0).abs() < 0.02, "{fit:?}");
        }
    }
}
