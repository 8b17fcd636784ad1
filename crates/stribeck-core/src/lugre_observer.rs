//! The LuGre observer-based friction compensator (Canudas de Wit, Olsson,
//! Astrom and Lischinsky, IEEE TAC 1995, section V), driven by a speed.
//!
//! The bristle state is observed from a speed `v` (the measured speed, or the
//! reference speed under [`crate::LowSpeed::Reference`]), with the model's
//! own `g_hat` and the bristle parameters of the controller's friction model:
//!
//! ```text
//! dz/dt = v - sigma0 |v| z / g_hat(v)            F_hat = sigma0 z + sigma1 dz/dt + B v
//! ```
//!
//! The state is kept as the bristle torque `w = sigma0 z` (N*m), so fixed
//! point holds it at the resolution of a torque. For `v` held over a period
//! the update is exact, `w` relaxing towards `g_hat(v) sgn(v)`:
//!
//! ```text
//! w[k]   = w[k-1] + (1 - rho(|v|)) (w_ss - w[k-1])    w_ss = g_hat(v) sgn(v),  rho = exp(-sigma0 ts |v| / g(v))
//! F_hat  = w[k] + sigma1/(sigma0 ts) * (w[k] - w[k-1]) + B v
//! ```
//!
//! so it is stable for any `sigma0` and `ts`, and needs neither `exp` nor a
//! division in the step: per direction `1 - rho = min(1, K|v| q(|v|))`
//! with `K = sigma0 ts/Ts` and `q(v) = (1 - rho(v))/(K v)` (smooth, 1 at
//! rest) tabulated over `|v|` when the config is built (129 points, linear
//! interpolation; [`LugreObserverConfig::decay_error`] is the largest error
//! of `rho`). Near rest `1 - rho = K |v|`: `w` moves by `sigma0` times the
//! displacement, the bristle spring. The paper's
//! observer gain on the tracking error (its `-k e` term) is zero here: the
//! observer is open loop, as its feedforward form.
//!
//! At rest (`v = 0`) `rho = 1` and `w` holds, so after a reversal the
//! compensation keeps the last direction's friction until the speed measures
//! a motion: on a plant with pre-sliding (LuGre) that motion arrives within
//! the bristle's compliance; on a plant that sticks rigidly it does not, which
//! is what [`crate::LowSpeed::Demand`] is for.

use crate::error::{coefficient, ConfigError};
use crate::friction::{
    split_gain, DirectionModel, FrictionModel, FrictionParams, Lugre, ModelView, StribeckShape,
};
use crate::interpolant::{LaneTables, Table};
use crate::lanes::{LaneMask, Lanes};
use crate::scalar::{Number, Scalar};
use crate::scaling::Scaling;

/// Points of each direction's decay table.
pub const DECAY_TABLE: usize = 129;

/// The decay is cut to zero where it falls below this.
const DECAY_TAIL: f64 = 1e-4;

/// The observer built for a control period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LugreObserverConfig<T: Scalar> {
    /// `q(|v|)` for `v >= 0` and `v < 0`, `|v|` in speed units.
    pub decay: [Table<T, DECAY_TABLE>; 2],
    /// `K` per direction in speed units, as two factors.
    pub rate: [[T; 2]; 2],
    /// `sigma1/(sigma0 ts)`, dimensionless.
    pub damping: T,
    /// What the tables sample, for [`Self::decay_error`] (checked on request:
    /// the check takes sixteen times the tables' points, more than the rest
    /// of a config's build).
    source: DecaySource,
}

/// The exact decay the tables of a [`LugreObserverConfig`] sample.
#[derive(Clone, Copy, Debug, PartialEq)]
struct DecaySource {
    params: FrictionParams,
    lugre: Lugre,
    /// Control period, s.
    ts: f64,
    /// The speed unit of the tables, rad/s.
    speed_unit: f64,
}

impl DecaySource {
    /// `rho(v) = exp(-sigma0 ts |v| / g(v))` of the direction `sign`, `v >= 0` in rad/s.
    fn rho(&self, sign: f64, v: f64) -> f64 {
        libm::exp(-self.lugre.relaxation_rate(&self.params, sign * v) * self.ts)
    }

    /// `K = sigma0 ts / Ts` of the direction `sign`, s/rad (at rest `g = Ts`).
    fn rate(&self, sign: f64) -> f64 {
        self.lugre.bristle_stiffness * self.ts / self.params.direction(sign).breakaway
    }

    /// The table's extent, rad/s: `g >= Tc`, so `rho <= exp(-sigma0 ts v / Ts)`,
    /// below the tail beyond it.
    fn v_end(&self, sign: f64) -> f64 {
        let d = self.params.direction(sign);
        -libm::log(DECAY_TAIL) * d.breakaway.max(d.coulomb)
            / (self.lugre.bristle_stiffness * self.ts)
    }
}

/// The observer's memory.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LugreObserverState<T> {
    /// Bristle torque `sigma0 z_hat`, torque units.
    pub bristle_torque: T,
}

impl<T: Scalar> LugreObserverConfig<T> {
    /// Builds the observer from the controller's friction model `params`
    /// (which must have `lugre` set) at control period `ts` (s).
    pub fn new(params: &FrictionParams, ts: f64, scaling: &Scaling) -> Result<Self, ConfigError> {
        let lugre = params.lugre.ok_or(ConfigError::choice(
            "compensation",
            "lugre",
            "used with a controller friction model of model=\"lugre\" \
             (friction_model.model, or friction.model when friction_model is None)",
        ))?;
        let source = DecaySource {
            params: *params,
            lugre,
            ts,
            speed_unit: scaling.omega,
        };
        let direction = |sign: f64| -> Result<_, ConfigError> {
            let k = source.rate(sign);
            let q = |v: f64| {
                if v > 0.0 {
                    (1.0 - source.rho(sign, v)) / (k * v)
                } else {
                    1.0
                }
            };
            let rate = split_gain::<T>(k * scaling.omega).ok_or(ConfigError::new(
                "friction_model.bristle_stiffness",
                lugre.bristle_stiffness,
                "small enough that sigma0*ts*(speed unit)/Ts fits the number type",
            ))?;
            let decay =
                Table::sample(q, source.v_end(sign), scaling.omega, None)
                    .ok_or(ConfigError::new(
                    "friction_model.bristle_stiffness",
                    lugre.bristle_stiffness,
                    "such that the decay table's extent, ln(1/tail)*Ts/(sigma0*ts), is a finite \
                     non-zero number of speed units in this number type",
                ))?;
            Ok((decay, rate))
        };
        let (positive, rate_pos) = direction(1.0)?;
        let (negative, rate_neg) = direction(-1.0)?;
        let damping = coefficient::<T>(
            "friction_model.bristle_damping",
            lugre.bristle_damping / (lugre.bristle_stiffness * ts),
            "such that bristle_damping/(bristle_stiffness*ts) is within the number type's range",
        )?;
        Ok(Self {
            decay: [positive, negative],
            rate: [rate_pos, rate_neg],
            damping,
            source,
        })
    }

    /// Largest error of the decay interpolant `rho` (dimensionless, of 1):
    /// each direction's `1 - rho` from the table against the exact `rho`, on
    /// 16 points per interval over 1.2 times its extent, computed on each
    /// call.
    pub fn decay_error(&self) -> f64 {
        let source = &self.source;
        let mut error: f64 = 0.0;
        for (side, sign) in [1.0, -1.0].into_iter().enumerate() {
            let (Some(table), Some(rate)) = (self.decay.get(side), self.rate.get(side)) else {
                continue;
            };
            let v_end = source.v_end(sign);
            for j in 0..=16 * DECAY_TABLE {
                let v = 1.2 * v_end * j as f64 / (16 * DECAY_TABLE) as f64;
                let vt = T::from_f64(v / source.speed_unit);
                let approx = 1.0 - self.decay_complement(table, *rate, vt).to_f64();
                error = error.max(libm::fabs(approx - source.rho(sign, v)));
            }
        }
        error
    }

    /// One period: the friction estimate `F_hat` (torque units) from the speed
    /// `v` with the magnitudes `dirs` of the model `model` ([`observe`]).
    #[inline]
    pub fn step(
        &self,
        state: &mut LugreObserverState<T>,
        model: &FrictionModel<T>,
        dirs: [&DirectionModel<T>; 2],
        v: T,
    ) -> T {
        observe(self, &model.view(dirs), &mut state.bristle_torque, v)
    }

    /// `1 - rho(speed) = min(1, K speed q(speed))` for `speed >= 0`.
    #[inline(always)]
    fn decay_complement(&self, table: &Table<T, DECAY_TABLE>, [r0, r1]: [T; 2], speed: T) -> T {
        complement(table.at(speed), r0, r1, speed)
    }
}

/// `min(1, (speed r0) r1 q)`, saturated once: `1 - rho` from the tabulated
/// `q(speed)` and the rate `K` as two factors, in any [`Number`].
#[inline(always)]
fn complement<T: Number>(q: T, r0: T, r1: T, speed: T) -> T {
    let scaled = T::settle((speed * r0).mul_acc(r1));
    T::clamp_acc_to(scaled.mul_acc(q), T::ZERO, T::ONE)
}

/// An observer's coefficients: a scalar config's own
/// ([`LugreObserverConfig`]) or one set per lane ([`LugreObserverLanes`]).
pub trait Decay<T: Number> {
    /// `1 - rho(|v|)` of the direction `forward` (`v >= 0`) of `v`.
    fn complement(&self, forward: T::Mask, v: T) -> T;
    /// `sigma1/(sigma0 ts)`, dimensionless.
    fn damping(&self) -> T;
}

impl<T: Scalar> Decay<T> for LugreObserverConfig<T> {
    #[inline(always)]
    fn complement(&self, forward: bool, v: T) -> T {
        let side = usize::from(!forward);
        match (self.decay.get(side), self.rate.get(side)) {
            (Some(table), Some(rate)) => self.decay_complement(table, *rate, v.abs_val()),
            _ => T::ZERO,
        }
    }

    #[inline(always)]
    fn damping(&self) -> T {
        self.damping
    }
}

/// The observers of `N` motors side by side, lane `l` that of `each[l]`:
/// each lane reads its own decay tables.
#[derive(Clone, Copy, Debug)]
pub struct LugreObserverLanes<'a, const N: usize> {
    decay: [LaneTables<'a, N, DECAY_TABLE>; 2],
    rate: [[Lanes<N>; 2]; 2],
    damping: Lanes<N>,
}

impl<'a, const N: usize> LugreObserverLanes<'a, N> {
    /// Lane `l` is `each[l]`.
    pub fn new(each: &[&'a LugreObserverConfig<f64>; N]) -> Self {
        let [positive, negative] = [each.map(|c| &c.decay[0]), each.map(|c| &c.decay[1])];
        Self {
            decay: [LaneTables::new(positive), LaneTables::new(negative)],
            rate: [
                [
                    Lanes::gather(each, |c| c.rate[0][0]),
                    Lanes::gather(each, |c| c.rate[0][1]),
                ],
                [
                    Lanes::gather(each, |c| c.rate[1][0]),
                    Lanes::gather(each, |c| c.rate[1][1]),
                ],
            ],
            damping: Lanes::gather(each, |c| c.damping),
        }
    }
}

impl<const N: usize> Decay<Lanes<N>> for LugreObserverLanes<'_, N> {
    /// Both directions' tables are read and each lane takes its own side's
    /// (the scalar reads only that one): the same bits.
    #[inline(always)]
    fn complement(&self, forward: LaneMask<N>, v: Lanes<N>) -> Lanes<N> {
        let speed = v.abs();
        let [positive, negative] = &self.decay;
        let q = Lanes::select(forward, positive.at(speed), negative.at(speed));
        let [[p0, p1], [n0, n1]] = self.rate;
        let (r0, r1) = (
            Lanes::select(forward, p0, n0),
            Lanes::select(forward, p1, n1),
        );
        complement(q, r0, r1, speed)
    }

    #[inline(always)]
    fn damping(&self) -> Lanes<N> {
        self.damping
    }
}

/// The observer's step, written once for scalars and lanes: `F_hat`
/// (torque units) from the speed `v`, the model `model` (with the
/// magnitudes it carries) and the bristle torque `bristle` (updated): its
/// decay towards `g_hat(v) sgn(v)` and the damping term (see the module docs).
#[inline(always)]
pub fn observe<T: Number, D: Decay<T>, S: StribeckShape<T>>(
    observer: &D,
    model: &ModelView<'_, T, S>,
    bristle: &mut T,
    v: T,
) -> T {
    let forward = v.cmp_ge(T::ZERO);
    let d = model.direction(v);
    let magnitude = model.magnitude(&d, v);
    let steady = T::select(forward, magnitude, -magnitude);
    let complement = observer.complement(forward, v);
    let previous = *bristle;
    let next = T::settle(previous.acc() + complement.mul_acc(steady - previous));
    *bristle = next;
    T::settle(next.acc() + observer.damping().mul_acc(next - previous) + d.viscous.mul_acc(v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::friction::{DirectionFriction, Lugre};

    fn params() -> FrictionParams {
        FrictionParams {
            lugre: Some(Lugre {
                bristle_stiffness: 65.0,
                bristle_damping: 0.15,
            }),
            positive: DirectionFriction {
                coulomb: 0.0043,
                breakaway: 0.0065,
                viscous: 2e-5,
            },
            ..FrictionParams::coulomb_viscous(0.004, 2e-5)
        }
    }

    /// At constant speed the observer is exact: w follows the closed form of
    /// dw/dt = sigma0 v - sigma0 |v| w / g(v), and settles on the static law.
    #[test]
    fn constant_speed_matches_the_closed_form_and_settles_on_the_static_law() {
        let p = params();
        let ts = 1e-4;
        let obs = LugreObserverConfig::<f64>::new(&p, ts, &Scaling::SI).unwrap();
        let model = FrictionModel::<f64>::new(&p, 0.1).unwrap();
        let dirs = model.directions();
        assert!(obs.decay_error() < 2e-3, "{}", obs.decay_error());
        for &v in &[0.002, 0.05, -0.3, 2.0] {
            let mut st = LugreObserverState::default();
            let g = model.view(dirs).magnitude(model.direction(v), v);
            let steady = if v > 0.0 { g } else { -g };
            // exp(-sigma0 ts |v| / g) with the exact exponential
            let rho = libm::exp(-65.0 * ts * libm::fabs(v) / g);
            let mut f = 0.0;
            let mut worst: f64 = 0.0;
            for k in 1..=50_000 {
                f = obs.step(&mut st, &model, dirs, v);
                let exact = steady * (1.0 - libm::pow(rho, k as f64));
                let e = (st.bristle_torque - exact).abs() / g;
                assert!(
                    e < 5e-3,
                    "v={v} k={k}: {} vs {exact} (g {g})",
                    st.bristle_torque
                );
                worst = worst.max(e);
            }
            assert!(worst < 5e-3, "v={v}: worst relative error {worst}");
            assert!((f - (steady + 2e-5 * v)).abs() < 1e-9 * g, "v={v}: {f}");
        }
    }

    /// `decay_error()` (computed on request, from what the config keeps) is
    /// the tables' true largest error: a scan 50 times as dense over both
    /// directions, against the exact `rho`.
    #[test]
    fn the_reported_decay_error_is_the_true_one() {
        let p = params();
        let ts = 1e-4;
        let obs = LugreObserverConfig::<f64>::new(&p, ts, &Scaling::SI).unwrap();
        let lugre = p.lugre.unwrap();
        let mut true_max: f64 = 0.0;
        for sign in [1.0, -1.0] {
            let d = p.direction(sign);
            let v_end = -libm::log(DECAY_TAIL) * d.breakaway.max(d.coulomb)
                / (lugre.bristle_stiffness * ts);
            let n = 50 * 16 * DECAY_TABLE;
            for j in 0..=n {
                let v = sign * 1.2 * v_end * j as f64 / n as f64;
                let rho = libm::exp(-lugre.relaxation_rate(&p, v) * ts);
                let approx = 1.0 - Decay::complement(&obs, sign > 0.0, v);
                true_max = true_max.max((approx - rho).abs());
            }
        }
        let reported = obs.decay_error();
        assert!(true_max > 1e-6, "{true_max:e}");
        assert!(
            reported <= true_max * (1.0 + 1e-12) && reported >= 0.95 * true_max,
            "{reported:e} vs {true_max:e}"
        );
    }

    #[test]
    fn needs_a_lugre_model() {
        let p = FrictionParams::coulomb_viscous(0.004, 0.0);
        let e = LugreObserverConfig::<f64>::new(&p, 1e-4, &Scaling::SI).unwrap_err();
        assert_eq!(e.parameter, "compensation");
    }
}
