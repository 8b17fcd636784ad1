//! Friction laws: the plant's true friction and the controller's model of it.
//!
//! Per direction `d` (the sign of `omega`), with magnitudes `Tc_d` (Coulomb),
//! `Ts_d` (static / breakaway, `>= Tc_d`) and `B_d` (viscous):
//!
//! ```text
//! F(omega) = (Tc_d + (Ts_d - Tc_d) * exp(-|omega/omega_s|^delta)) * sgn(omega) + B_d*omega
//! ```
//!
//! With `Ts_d = Tc_d` this is Coulomb + viscous. The plant ([`FrictionParams::kinetic`],
//! f64 with the exact exponential) replaces `sgn` by a stick state (see
//! [`crate::motor`]). The controller's model ([`FrictionModel`]) must not call
//! `exp`, so it replaces `sgn(omega)` by the ramp `sat(omega/omega_eps)` and
//! the Stribeck bump by a piecewise-linear interpolant built when the config
//! is built; [`FrictionModel::stribeck_error`] reports its largest error.
//! Its torque is written once for every [`Number`]: [`FrictionModel::torque`]
//! (scalars), [`CoulombViscous::torque`] (no bump) and
//! [`StribeckModel::torque`] (lanes, one table per lane: [`LaneShapes`])
//! share `F_hat` and `g_hat`.

use crate::error::{coefficient, non_negative, positive, ConfigError, COEFFICIENT_RANGE};
use crate::interpolant::{LaneTables, Table};
use crate::lanes::{LaneMask, Lanes};
use crate::real::Real;
use crate::scalar::{Number, Scalar};
use crate::scaling::Scaling;

/// Friction magnitudes in one direction of motion (all `>= 0`), in `f64`
/// or (for the plant in lanes, [`StaticLaw`]) any [`Real`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionFriction<T = f64> {
    /// Coulomb (kinetic) friction `Tc`, N*m.
    pub coulomb: T,
    /// Static (breakaway) friction `Ts >= Tc`, N*m; the peak of the Stribeck curve.
    pub breakaway: T,
    /// Viscous coefficient `B`, N*m*s/rad.
    pub viscous: T,
}

/// The bristle parameters of LuGre dynamic friction (Canudas de Wit, Olsson,
/// Astrom and Lischinsky, IEEE TAC 1995), added to the static law:
///
/// ```text
/// dz/dt = omega - sigma0*|omega|*z/g(omega),   g(omega) = Tc + (Ts - Tc)*exp(-|omega/omega_s|^delta)
/// F     = sigma0*z + sigma1*dz/dt + B*omega
/// ```
///
/// In steady sliding `F = g(omega)*sgn(omega) + B*omega`, the static curve.
/// In `f64`, or (for the plant in lanes, [`crate::motor::lugre`]) any [`Real`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lugre<T = f64> {
    /// Bristle stiffness `sigma0`, N*m/rad (> 0).
    pub bristle_stiffness: T,
    /// Bristle damping `sigma1`, N*m*s/rad (>= 0).
    pub bristle_damping: T,
}

impl<T: Real> Lugre<T> {
    /// `a(omega) = sigma0*|omega|/g(omega)`, 1/s: the rate at which the
    /// bristle state relaxes towards its steady deflection
    /// `g(omega)*sgn(omega)/sigma0` while sliding (0 at rest), with `g` the
    /// magnitude of `law`'s [`StaticLaw::kinetic`] (`> 0` once validated).
    #[inline(always)]
    pub fn relaxation_rate_in(&self, law: &StaticLaw<T>, omega: T) -> T {
        (self.bristle_stiffness * omega.abs()).div(law.kinetic(omega).abs())
    }

    /// `dz/dt = omega - a(omega)*z`, rad/s, with `law` giving `g`.
    #[inline(always)]
    pub fn bristle_rate_in(&self, law: &StaticLaw<T>, omega: T, z: T) -> T {
        omega - self.relaxation_rate_in(law, omega) * z
    }

    /// `F = sigma0*z + sigma1*dz/dt + B_d*omega`, N*m (opposing motion when
    /// positive), with `law` giving `g` and `B_d`.
    #[inline(always)]
    pub fn torque_in(&self, law: &StaticLaw<T>, omega: T, z: T) -> T {
        self.bristle_stiffness * z
            + self.bristle_damping * self.bristle_rate_in(law, omega, z)
            + law.direction(omega).viscous * omega
    }
}

impl Lugre<f64> {
    /// [`Lugre::relaxation_rate_in`] of `friction`'s static law, 1/s.
    #[inline]
    pub fn relaxation_rate(&self, friction: &FrictionParams, omega: f64) -> f64 {
        self.relaxation_rate_in(&friction.law(), omega)
    }

    /// [`Lugre::bristle_rate_in`] of `friction`'s static law, rad/s.
    #[inline]
    pub fn bristle_rate(&self, friction: &FrictionParams, omega: f64, z: f64) -> f64 {
        self.bristle_rate_in(&friction.law(), omega, z)
    }

    /// [`Lugre::torque_in`] of `friction`'s static law, N*m.
    #[inline]
    pub fn torque(&self, friction: &FrictionParams, omega: f64, z: f64) -> f64 {
        self.torque_in(&friction.law(), omega, z)
    }
}

impl<const N: usize> Lugre<Lanes<N>> {
    /// The bristles of `N` plants side by side, lane `l` that of `each[l]`.
    pub fn lanes(each: &[&Lugre<f64>; N]) -> Self {
        Self {
            bristle_stiffness: Lanes::gather(each, |b| b.bristle_stiffness),
            bristle_damping: Lanes::gather(each, |b| b.bristle_damping),
        }
    }
}

/// The physical friction law, in SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrictionParams {
    /// Magnitudes for `omega > 0`.
    pub positive: DirectionFriction,
    /// Magnitudes for `omega < 0` (given as positive numbers).
    pub negative: DirectionFriction,
    /// Stribeck velocity `omega_s`, rad/s (> 0).
    pub stribeck_velocity: f64,
    /// Stribeck exponent `delta` (in [0.5, 4]).
    pub stribeck_exponent: f64,
    /// LuGre bristle dynamics; `None`: the static law.
    pub lugre: Option<Lugre>,
}

impl FrictionParams {
    /// Coulomb + viscous, the same in both directions.
    pub fn coulomb_viscous(coulomb: f64, viscous: f64) -> Self {
        let d = DirectionFriction {
            coulomb,
            breakaway: coulomb,
            viscous,
        };
        Self {
            positive: d,
            negative: d,
            stribeck_velocity: 1.0,
            stribeck_exponent: 2.0,
            lugre: None,
        }
    }

    /// No friction at all.
    pub fn frictionless() -> Self {
        Self::coulomb_viscous(0.0, 0.0)
    }

    /// Checks every field; `which` names the parameter group in messages.
    pub fn validate(&self, which: FrictionRole) -> Result<(), ConfigError> {
        let names = which.names();
        for (d, [tc, ts, b]) in [(&self.positive, names.pos), (&self.negative, names.neg)] {
            non_negative(tc, d.coulomb, "finite and >= 0 N*m")?;
            non_negative(b, d.viscous, "finite and >= 0 N*m*s/rad")?;
            non_negative(ts, d.breakaway, "finite and >= 0 N*m")?;
            if d.breakaway < d.coulomb {
                return Err(ConfigError::new(
                    ts,
                    d.breakaway,
                    ">= the Coulomb friction of the same direction (N*m)",
                ));
            }
        }
        positive(
            names.stribeck_velocity,
            self.stribeck_velocity,
            "finite and > 0 rad/s",
        )?;
        let e = self.stribeck_exponent;
        if !(0.5..=4.0).contains(&e) {
            return Err(ConfigError::new(names.stribeck_exponent, e, "in [0.5, 4]"));
        }
        if let Some(lugre) = &self.lugre {
            positive(
                names.bristle_stiffness,
                lugre.bristle_stiffness,
                "finite and > 0 N*m/rad",
            )?;
            non_negative(
                names.bristle_damping,
                lugre.bristle_damping,
                "finite and >= 0 N*m*s/rad",
            )?;
            // g(omega) >= Tc divides the bristle relaxation rate.
            for (d, [tc, ..]) in [(&self.positive, names.pos), (&self.negative, names.neg)] {
                positive(
                    tc,
                    d.coulomb,
                    "> 0 N*m for model=\"lugre\" (g(omega) must not vanish)",
                )?;
            }
        }
        Ok(())
    }

    /// The magnitudes for the direction of `sign` (`>= 0` is positive).
    #[inline]
    pub fn direction(&self, sign: f64) -> &DirectionFriction {
        if sign >= 0.0 {
            &self.positive
        } else {
            &self.negative
        }
    }

    /// The static law alone, as the plant's substeps evaluate it (in `f64`,
    /// or gathered into lanes with [`StaticLaw::lanes`]).
    #[inline(always)]
    pub fn law(&self) -> StaticLaw<f64> {
        StaticLaw {
            positive: self.positive,
            negative: self.negative,
            stribeck_velocity: self.stribeck_velocity,
            stribeck_exponent: self.stribeck_exponent,
        }
    }

    /// `exp(-|omega/omega_s|^delta)`, the Stribeck shape in [0, 1].
    #[inline]
    pub fn stribeck_shape(&self, omega: f64) -> f64 {
        self.law().shape(omega)
    }

    /// Whether any direction has a Stribeck bump (`Ts > Tc`).
    pub fn has_stribeck(&self) -> bool {
        self.positive.breakaway > self.positive.coulomb
            || self.negative.breakaway > self.negative.coulomb
    }

    /// `g(omega) = Tc_d + (Ts_d - Tc_d)*exp(-|omega/omega_s|^delta)`, N*m: the
    /// Stribeck magnitude of the direction of `omega` (the positive one at 0).
    #[inline]
    pub fn stribeck_magnitude(&self, omega: f64) -> f64 {
        libm::fabs(self.kinetic(omega))
    }

    /// Friction without its viscous part while sliding at `omega != 0`
    /// (exact exponential; the plant's law). Opposes motion: same sign as `omega`.
    #[inline]
    pub fn kinetic(&self, omega: f64) -> f64 {
        self.law().kinetic(omega)
    }

    /// The whole law `F(omega)` with `sgn(0) = 0`, for reference and tests.
    pub fn torque(&self, omega: f64) -> f64 {
        if omega == 0.0 {
            0.0
        } else {
            self.kinetic(omega) + self.direction(omega).viscous * omega
        }
    }
}

/// The plant's static law `F(omega)` without its stick state, in any
/// [`Real`]: written once for the `f64` plant ([`FrictionParams::law`]) and
/// for lanes of motors ([`StaticLaw::lanes`]), each lane with its own
/// parameters and the `f64` law's bits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticLaw<T> {
    /// Magnitudes for `omega >= 0`.
    pub positive: DirectionFriction<T>,
    /// Magnitudes for `omega < 0`.
    pub negative: DirectionFriction<T>,
    /// `omega_s`, rad/s.
    pub stribeck_velocity: T,
    /// `delta`.
    pub stribeck_exponent: T,
}

impl<T: Real> StaticLaw<T> {
    /// The magnitudes for the direction of `sign` (`>= 0` is positive).
    #[inline(always)]
    pub fn direction(&self, sign: T) -> DirectionFriction<T> {
        let m = sign.cmp_ge(T::ZERO);
        let (p, n) = (&self.positive, &self.negative);
        let lanewise = DirectionFriction {
            coulomb: T::select(m, p.coulomb, n.coulomb),
            breakaway: T::select(m, p.breakaway, n.breakaway),
            viscous: T::select(m, p.viscous, n.viscous),
        };
        T::pick(m, p, n, lanewise)
    }

    /// `exp(-|omega/omega_s|^delta)` in [0, 1] (`delta = 2`: `exp(-x*x)`,
    /// without `pow`). (No closures here or in [`Self::kinetic`], and `exp`
    /// written once: a closure called twice is not inlined, and then runs
    /// without the kernel's SIMD features.)
    #[inline(always)]
    pub fn shape(&self, omega: T) -> T {
        let x = omega.abs().div(self.stribeck_velocity);
        let square = self.stribeck_exponent.cmp_eq(T::splat(2.0));
        let exponent = if T::all(square) {
            -x * x
        } else {
            let general = -x.pow(self.stribeck_exponent);
            if T::all(!square) {
                general
            } else {
                T::select(square, -x * x, general)
            }
        };
        exponent.exp()
    }

    /// Friction without its viscous part while sliding at `omega != 0`:
    /// `+-(Tc_d + (Ts_d - Tc_d)*shape(omega))`, the sign of `omega`
    /// (`Tc_d` alone where `Ts_d = Tc_d`).
    #[inline(always)]
    pub fn kinetic(&self, omega: T) -> T {
        let d = self.direction(omega);
        let bump = d.breakaway.cmp_gt(d.coulomb);
        let magnitude = if T::all(!bump) {
            d.coulomb
        } else {
            let with_bump = d.coulomb + (d.breakaway - d.coulomb) * self.shape(omega);
            if T::all(bump) {
                with_bump
            } else {
                T::select(bump, with_bump, d.coulomb)
            }
        };
        T::select(omega.cmp_ge(T::ZERO), magnitude, -magnitude)
    }
}

impl<const N: usize> StaticLaw<Lanes<N>> {
    /// The laws of `N` plants side by side, lane `l` that of `each[l]`.
    pub fn lanes(each: &[&StaticLaw<f64>; N]) -> Self {
        let dir = |d: fn(&StaticLaw<f64>) -> &DirectionFriction| DirectionFriction {
            coulomb: Lanes::gather(each, |l| d(l).coulomb),
            breakaway: Lanes::gather(each, |l| d(l).breakaway),
            viscous: Lanes::gather(each, |l| d(l).viscous),
        };
        Self {
            positive: dir(|l| &l.positive),
            negative: dir(|l| &l.negative),
            stribeck_velocity: Lanes::gather(each, |l| l.stribeck_velocity),
            stribeck_exponent: Lanes::gather(each, |l| l.stribeck_exponent),
        }
    }
}

/// Whether a friction law is the plant's truth or the controller's model;
/// only changes the parameter names in error messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrictionRole {
    /// `Config.friction`.
    Plant,
    /// `Config.friction_model`.
    Model,
}

struct RoleNames {
    pos: [&'static str; 3],
    neg: [&'static str; 3],
    stribeck_velocity: &'static str,
    stribeck_exponent: &'static str,
    bristle_stiffness: &'static str,
    bristle_damping: &'static str,
}

impl FrictionRole {
    fn names(self) -> RoleNames {
        match self {
            FrictionRole::Plant => RoleNames {
                pos: ["friction.coulomb", "friction.static", "friction.viscous"],
                neg: [
                    "friction.coulomb_negative",
                    "friction.static_negative",
                    "friction.viscous_negative",
                ],
                stribeck_velocity: "friction.stribeck_velocity",
                stribeck_exponent: "friction.stribeck_exponent",
                bristle_stiffness: "friction.bristle_stiffness",
                bristle_damping: "friction.bristle_damping",
            },
            FrictionRole::Model => RoleNames {
                pos: [
                    "friction_model.coulomb",
                    "friction_model.static",
                    "friction_model.viscous",
                ],
                neg: [
                    "friction_model.coulomb_negative",
                    "friction_model.static_negative",
                    "friction_model.viscous_negative",
                ],
                stribeck_velocity: "friction_model.stribeck_velocity",
                stribeck_exponent: "friction_model.stribeck_exponent",
                bristle_stiffness: "friction_model.bristle_stiffness",
                bristle_damping: "friction_model.bristle_damping",
            },
        }
    }
}

/// Points of the tabulated Stribeck shape in the controller's model.
pub const STRIBECK_TABLE: usize = 257;

/// The shape is cut to zero where `exp(-x^delta)` falls below this.
const STRIBECK_TAIL: f64 = 1e-4;

/// One direction of the controller's friction model, in the step's number type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionModel<T> {
    /// `Tc`, N*m.
    pub coulomb: T,
    /// `Ts - Tc`, N*m.
    pub stribeck_excess: T,
    /// `B`, N*m*s/rad.
    pub viscous: T,
}

impl<T: Number> DirectionModel<T> {
    /// `positive` where `x >= 0`, else `negative` (lane by lane: a select
    /// per field; a scalar reads only the chosen direction).
    #[inline(always)]
    pub fn of_sign(positive: &Self, negative: &Self, x: T) -> Self {
        let m = x.cmp_ge(T::ZERO);
        let lanewise = Self {
            coulomb: T::select(m, positive.coulomb, negative.coulomb),
            stribeck_excess: T::select(m, positive.stribeck_excess, negative.stribeck_excess),
            viscous: T::select(m, positive.viscous, negative.viscous),
        };
        T::pick(m, positive, negative, lanewise)
    }
}

/// `(x * gain[0]) * gain[1]` for a gain split into two factors, as an
/// accumulator term: a float's `gain[1]` is 1 and is not multiplied
/// (`y * 1.0` is `y` to the bit).
#[inline(always)]
pub fn split_product<T: Number>(x: T, gain: &[T; 2]) -> T::Acc {
    let [g0, g1] = *gain;
    if T::SPLITS_GAINS {
        (x * g0).mul_acc(g1)
    } else {
        x.mul_acc(g0)
    }
}

/// `sat((x * gain[0]) * gain[1])` in [-1, 1] for a gain split into two
/// factors: the zero-speed ramp's product, and the `"demand"` rule's.
#[inline(always)]
pub fn saturated_product<T: Number>(x: T, gain: &[T; 2]) -> T {
    T::clamp_acc(split_product(x, gain), T::ONE)
}

/// The zero-speed ramp `sat(omega/omega_eps)`, computed as
/// `sat((omega * gain[0]) * gain[1])` in [-1, 1]: saturating fixed point
/// keeps the sign when the product overflows.
///
/// Outside the band the ramp is +-1, which is where a motor spends most of
/// its time, so the speeds where it saturates are found when it is built
/// (`ends`, from the product's own bits: the product is monotone in
/// `omega`) and there a scalar step skips the product: on a Cortex-M4 this
/// saves two Q7.24 products with their saturation and the float ramp's
/// clamp. (Lanes compute the product: in the batch kernel the two tests
/// cost more than they save.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ramp<T> {
    /// `1/omega_eps` per speed unit, as two factors (each within the number
    /// type's range, so fixed point can have a narrow band; a float's second
    /// factor is 1).
    pub gain: [T; 2],
    /// `[top, bottom]`: the ramp is +1 exactly where `omega > top` and -1
    /// exactly where `omega < bottom` (beyond the type's range where it
    /// never saturates).
    pub ends: [T; 2],
}

impl<T: Number> Ramp<T> {
    /// `sat((omega * gain[0]) * gain[1])` without the shortcut.
    #[inline(always)]
    fn product(&self, omega: T) -> T {
        saturated_product(omega, &self.gain)
    }

    /// `ramp(omega) * g` as an accumulator term, without the product where
    /// the ramp is +-1 (`1 * g` and `-1 * g` are `g` and `-g` to the bit,
    /// in fixed point too, whose accumulator holds `-g` exactly).
    // The two tests are written out here and in `at`: one helper returning
    // the side (an `Option<bool>`) gave the M4 Q7.24 step 5 instructions more.
    #[inline(always)]
    pub fn times(&self, omega: T, g: T) -> T::Acc {
        let [top, bottom] = self.ends;
        if T::SCALAR && T::all(omega.cmp_gt(top)) {
            return g.acc();
        }
        if T::SCALAR && T::all(omega.cmp_lt(bottom)) {
            return -g.acc();
        }
        self.product(omega).mul_acc(g)
    }

    /// The ramp at `omega`, in [-1, 1].
    #[inline(always)]
    pub fn at(&self, omega: T) -> T {
        let [top, bottom] = self.ends;
        if T::SCALAR && T::all(omega.cmp_gt(top)) {
            return T::ONE;
        }
        if T::SCALAR && T::all(omega.cmp_lt(bottom)) {
            return -T::ONE;
        }
        self.product(omega)
    }
}

/// Steps a search may take from its first guess before it gives up (the
/// guess is within a few units in the last place).
const RAMP_SEARCH: usize = 64;

impl<T: Scalar> Ramp<T> {
    /// The ramp of `gain` (`1/omega_eps` as two factors, both > 0).
    pub fn new(gain: [T; 2]) -> Self {
        let mut ramp = Self {
            gain,
            ends: [T::ONE; 2],
        };
        let total = gain[0].to_f64() * gain[1].to_f64();
        ramp.ends = [
            ramp.end(1.0 / total, T::ONE, Scalar::next_up),
            ramp.end(-1.0 / total, -T::ONE, Scalar::next_down),
        ];
        ramp
    }

    /// The last speed before the product reaches `full` (+-1) when `omega`
    /// moves by `outward` (`next_up` or `next_down`), from a guess; beyond
    /// the range (never skipped) where the search fails.
    fn end(&self, guess: f64, full: T, outward: fn(T) -> T) -> T {
        // Beyond the range on the side of `full` (the guess may be infinite).
        let never = T::from_f64(full.to_f64() * 2.0 * T::MAX);
        let inward = if full > T::ZERO {
            Scalar::next_down
        } else {
            Scalar::next_up
        };
        let mut x = T::from_f64(guess);
        for _ in 0..RAMP_SEARCH {
            if self.product(x) != full {
                break;
            }
            x = inward(x);
        }
        for _ in 0..RAMP_SEARCH {
            if self.product(x) == full {
                return never;
            }
            let next = outward(x);
            if next == x {
                return never;
            }
            if self.product(next) == full {
                return x;
            }
            x = next;
        }
        never
    }
}

impl<const N: usize> Ramp<Lanes<N>> {
    /// The ramps of `N` motors side by side, lane `l` that of `each[l]`.
    pub fn lanes(each: &[&Ramp<f64>; N]) -> Self {
        Self {
            gain: [
                Lanes::gather(each, |r| r.gain[0]),
                Lanes::gather(each, |r| r.gain[1]),
            ],
            ends: [
                Lanes::gather(each, |r| r.ends[0]),
                Lanes::gather(each, |r| r.ends[1]),
            ],
        }
    }
}

/// `F_hat(omega) = ramp(omega) * g(d) + B_d*omega` with `d` the direction of
/// `omega` and `g` its magnitude (`Tc_d`, or with the Stribeck bump): the
/// model's torque, written once for scalars and lanes.
#[inline(always)]
fn model_torque<T: Number>(
    directions: [&DirectionModel<T>; 2],
    ramp: &Ramp<T>,
    omega: T,
    magnitude: &impl Magnitude<T>,
) -> T {
    let [positive, negative] = directions;
    let d = DirectionModel::of_sign(positive, negative, omega);
    let g = magnitude.of(&d, omega);
    T::settle(ramp.times(omega, g) + d.viscous.mul_acc(omega))
}

/// A model's magnitude `g(d)` of direction `d` at `omega` (a trait, not a
/// closure: its body is always inlined, where a closure as large as a lane
/// lookup called from two places is not, and then runs without the
/// caller's SIMD features).
trait Magnitude<T: Number> {
    fn of(&self, d: &DirectionModel<T>, omega: T) -> T;
}

/// Coulomb + viscous: `g(d) = Tc_d`.
struct Coulomb;

impl<T: Number> Magnitude<T> for Coulomb {
    #[inline(always)]
    fn of(&self, d: &DirectionModel<T>, _: T) -> T {
        d.coulomb
    }
}

/// With the Stribeck bump where the shape has one ([`stribeck_magnitude`]).
struct Bumped<'s, S>(&'s S);

impl<T: Number, S: StribeckShape<T>> Magnitude<T> for Bumped<'_, S> {
    #[inline(always)]
    fn of(&self, d: &DirectionModel<T>, omega: T) -> T {
        stribeck_magnitude(d, self.0, omega)
    }
}

/// Where a model finds its Stribeck shape: a scalar model's own table
/// ([`FrictionModel`]) or one table per lane ([`LaneShapes`]).
pub trait StribeckShape<T: Number> {
    /// Where the bump applies (`Ts > Tc` in some direction): a flag, or one per lane.
    fn bump(&self) -> T::Mask;
    /// `phi(|omega|)` in [0, 1], the tabulated `exp(-|omega/omega_s|^delta)`.
    fn phi(&self, omega: T) -> T;
}

/// `g_hat(omega) = Tc_d + (Ts_d - Tc_d)*phi(|omega|)`, N*m, of direction `d`
/// where `shape` has a bump, else `Tc_d` (`phi` not evaluated where no lane
/// has one): the model's magnitude, written once for scalars and lanes.
#[inline(always)]
fn stribeck_magnitude<T: Number>(
    d: &DirectionModel<T>,
    shape: &impl StribeckShape<T>,
    omega: T,
) -> T {
    let bump = shape.bump();
    if T::all(!bump) {
        d.coulomb
    } else {
        let with_bump = T::settle(d.coulomb.acc() + d.stribeck_excess.mul_acc(shape.phi(omega)));
        T::select(bump, with_bump, d.coulomb)
    }
}

/// `sign * magnitude + viscous*omega`, saturated once.
#[inline(always)]
fn signed_torque<T: Number>(sign: T, magnitude: T, viscous: T, omega: T) -> T {
    T::settle(sign.mul_acc(magnitude) + viscous.mul_acc(omega))
}

/// The controller's friction model without a Stribeck bump (Coulomb +
/// viscous with the zero-speed ramp), in any [`Number`]: what the batch
/// kernel evaluates for `N` motors at once ([`Self::lanes`]) in a group
/// whose models have no bump (else [`StribeckModel`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoulombViscous<T: Number> {
    /// For `omega >= 0`.
    pub positive: DirectionModel<T>,
    /// For `omega < 0` (magnitudes).
    pub negative: DirectionModel<T>,
    /// The zero-speed ramp.
    pub ramp: Ramp<T>,
}

impl<T: Number> CoulombViscous<T> {
    /// `F_hat(omega) = sat(omega/omega_eps)*Tc_d + B_d*omega`, N*m:
    /// [`FrictionModel::torque`] of a model without a Stribeck bump, to the bit.
    #[inline(always)]
    pub fn torque(&self, omega: T) -> T {
        model_torque(
            [&self.positive, &self.negative],
            &self.ramp,
            omega,
            &Coulomb,
        )
    }
}

impl<const N: usize> CoulombViscous<Lanes<N>> {
    /// The models of `N` motors side by side, lane `l` that of `each[l]`
    /// (whose Stribeck bump, if any, is left out: check `has_stribeck`).
    pub fn lanes(each: &[&FrictionModel<f64>; N]) -> Self {
        let dir = |d: fn(&FrictionModel<f64>) -> &DirectionModel<f64>| DirectionModel {
            coulomb: Lanes::gather(each, |m| d(m).coulomb),
            stribeck_excess: Lanes::gather(each, |m| d(m).stribeck_excess),
            viscous: Lanes::gather(each, |m| d(m).viscous),
        };
        Self {
            positive: dir(|m| &m.positive),
            negative: dir(|m| &m.negative),
            ramp: Ramp::lanes(&each.map(|m| &m.ramp)),
        }
    }
}

/// The Stribeck shapes of `N` motors' models: lane `l` has its own table
/// (its own Stribeck velocity and exponent) and its own flag.
#[derive(Clone, Copy, Debug)]
pub struct LaneShapes<'a, const N: usize> {
    /// Lane `l`'s [`FrictionModel::shape`].
    pub tables: LaneTables<'a, N, STRIBECK_TABLE>,
    /// Lane `l`'s [`FrictionModel::has_stribeck`].
    pub bump: LaneMask<N>,
}

impl<const N: usize> StribeckShape<Lanes<N>> for LaneShapes<'_, N> {
    #[inline(always)]
    fn bump(&self) -> LaneMask<N> {
        self.bump
    }

    /// Lane `l`'s `phi(|omega[l]|)`, its absolute value the scalar's.
    #[inline(always)]
    fn phi(&self, omega: Lanes<N>) -> Lanes<N> {
        self.tables.at(Lanes(omega.0.map(Scalar::abs_val)))
    }
}

/// The controller's friction model with its Stribeck bump, in any
/// [`Number`]: the Coulomb + viscous model and where its shape is
/// ([`StribeckShape`]). In lanes ([`Self::lanes`]) what the batch kernel
/// evaluates for `N` motors at once.
#[derive(Clone, Copy, Debug)]
pub struct StribeckModel<T: Number, S> {
    /// The directions (with their `Ts - Tc`) and the ramp.
    pub coulomb_viscous: CoulombViscous<T>,
    /// The shape `phi` and where it applies.
    pub shape: S,
}

impl<T: Number, S: StribeckShape<T>> StribeckModel<T, S> {
    /// `F_hat(omega) = sat(omega/omega_eps)*g_hat(omega) + B_d*omega`, N*m:
    /// [`FrictionModel::torque`], to the bit.
    #[inline(always)]
    pub fn torque(&self, omega: T) -> T {
        let CoulombViscous {
            positive,
            negative,
            ramp,
        } = &self.coulomb_viscous;
        model_torque([positive, negative], ramp, omega, &Bumped(&self.shape))
    }
}

impl<'a, const N: usize> StribeckModel<Lanes<N>, LaneShapes<'a, N>> {
    /// The models of `N` motors side by side, lane `l` that of `each[l]`,
    /// with its bump if it has one.
    pub fn lanes(each: &[&'a FrictionModel<f64>; N]) -> Self {
        Self {
            coulomb_viscous: CoulombViscous::lanes(each),
            shape: LaneShapes {
                tables: LaneTables::new(each.map(|m| &m.shape)),
                bump: LaneMask::new(each.map(|m| m.has_stribeck)),
            },
        }
    }
}

/// A friction model as the low-speed rules and the LuGre observer read it:
/// its magnitudes per direction (the model's own, or adapted ones), its
/// zero-speed ramp and its Stribeck shape, in any [`Number`]. For a scalar
/// model see [`FrictionModel::view`]; for lanes, [`StribeckModel::view`].
#[derive(Clone, Copy, Debug)]
pub struct ModelView<'a, T: Number, S> {
    /// `[positive, negative]`.
    pub directions: [&'a DirectionModel<T>; 2],
    /// The zero-speed ramp.
    pub ramp: &'a Ramp<T>,
    /// Where the Stribeck shape is.
    pub shape: &'a S,
}

impl<T: Number, S: StribeckShape<T>> ModelView<'_, T, S> {
    /// The magnitudes of the direction of `x` (`>= 0` is positive).
    #[inline(always)]
    pub fn direction(&self, x: T) -> DirectionModel<T> {
        let [positive, negative] = self.directions;
        DirectionModel::of_sign(positive, negative, x)
    }

    /// The zero-speed ramp `sat(omega/omega_eps)` in [-1, 1].
    #[inline(always)]
    pub fn ramp(&self, omega: T) -> T {
        self.ramp.at(omega)
    }

    /// `g_hat(omega)` of direction `d`, N*m (>= 0).
    #[inline(always)]
    pub fn magnitude(&self, d: &DirectionModel<T>, omega: T) -> T {
        stribeck_magnitude(d, self.shape, omega)
    }

    /// `sign * g_hat(omega) + B_d*omega`, N*m: the law with its sign
    /// function replaced by `sign` (in [-1, 1]).
    #[inline(always)]
    pub fn torque_with(&self, d: &DirectionModel<T>, sign: T, omega: T) -> T {
        signed_torque(sign, self.magnitude(d, omega), d.viscous, omega)
    }

    /// `F_hat(omega)` with these magnitudes, N*m.
    #[inline(always)]
    pub fn torque(&self, omega: T) -> T {
        model_torque(self.directions, self.ramp, omega, &Bumped(self.shape))
    }
}

impl<'a, const N: usize> StribeckModel<Lanes<N>, LaneShapes<'a, N>> {
    /// The lanes' models as the low-speed rules read them (their own magnitudes).
    #[inline(always)]
    pub fn view(&self) -> ModelView<'_, Lanes<N>, LaneShapes<'a, N>> {
        let cv = &self.coulomb_viscous;
        ModelView {
            directions: [&cv.positive, &cv.negative],
            ramp: &cv.ramp,
            shape: &self.shape,
        }
    }
}

/// The controller's friction model `F_hat(omega)`: add, multiply, compare only.
///
/// ```text
/// F_hat(omega) = sat(omega/omega_eps) * g_hat(omega) + B_d*omega
/// g_hat(omega) = Tc_d + (Ts_d - Tc_d)*phi(|omega|)          (phi tabulated, 257 points)
/// ```
///
/// The parts are public so the low-speed rules ([`crate::low_speed`]) and the
/// LuGre observer ([`crate::lugre_observer`]) can replace the ramp by another
/// sign and the magnitudes by adapted ones ([`crate::adaptation`]).
// `repr(C)`: the coefficients before the table (see `ControllerConfig`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrictionModel<T: Scalar> {
    /// For `omega >= 0`.
    pub positive: DirectionModel<T>,
    /// For `omega < 0` (magnitudes).
    pub negative: DirectionModel<T>,
    /// The zero-speed ramp `sat(omega/omega_eps)`.
    pub ramp: Ramp<T>,
    /// Whether `phi` is evaluated at all (false for Coulomb + viscous).
    pub has_stribeck: bool,
    /// The Stribeck shape `phi(x)`, `x` in speed units, linearly
    /// interpolated in a table ([`crate::interpolant`]).
    pub shape: Table<T, STRIBECK_TABLE>,
    /// What [`Self::stribeck_error`] checks the table against: the shape's
    /// parameters and the speed unit it was built in. (Checked on request:
    /// the check takes sixteen times the table's points, more than the rest
    /// of a config's build.)
    shape_source: ShapeSource,
}

/// The exact Stribeck shape a [`FrictionModel`]'s table samples, and the
/// table's extent and speed unit (rad/s).
#[derive(Clone, Copy, Debug, PartialEq)]
struct ShapeSource {
    stribeck_velocity: f64,
    stribeck_exponent: f64,
    x_end: f64,
    speed_unit: f64,
}

impl ShapeSource {
    /// `exp(-|x/omega_s|^delta)`, the law's own [`FrictionParams::stribeck_shape`].
    fn shape(&self, x: f64) -> f64 {
        let params = FrictionParams {
            stribeck_velocity: self.stribeck_velocity,
            stribeck_exponent: self.stribeck_exponent,
            ..FrictionParams::coulomb_viscous(0.0, 0.0)
        };
        params.stribeck_shape(x)
    }
}

impl<T: Scalar> FrictionModel<T> {
    /// Builds the model of `params` in SI units; `zero_speed_band` is `omega_eps` (rad/s, > 0).
    pub fn new(params: &FrictionParams, zero_speed_band: f64) -> Result<Self, ConfigError> {
        Self::new_scaled(params, zero_speed_band, &Scaling::SI)
    }

    /// The same for speed and torque in the units of `scaling`.
    pub fn new_scaled(
        params: &FrictionParams,
        zero_speed_band: f64,
        scaling: &Scaling,
    ) -> Result<Self, ConfigError> {
        let scaling = scaling.checked()?;
        params.validate(FrictionRole::Model)?;
        let eps = positive(
            "friction_model.zero_speed_band",
            zero_speed_band,
            "finite and > 0 rad/s",
        )?;
        let (w, t) = (scaling.omega, scaling.torque);
        let gain = split_gain::<T>(w / eps).ok_or(ConfigError::new(
            "friction_model.zero_speed_band",
            eps,
            "wider for this number type: (speed unit / zero_speed_band) must not exceed \
             (max value / 2)^2, i.e. at least ranges.speed / 4096 in fixed point",
        ))?;
        for (name, value) in [
            (
                "friction_model.coulomb",
                params.positive.coulomb.max(params.negative.coulomb) / t,
            ),
            (
                "friction_model.static",
                params.positive.breakaway.max(params.negative.breakaway) / t,
            ),
            (
                "friction_model.viscous",
                params.positive.viscous.max(params.negative.viscous) * w / t,
            ),
        ] {
            coefficient::<T>(name, value, COEFFICIENT_RANGE)?;
        }
        let dir = |d: &DirectionFriction| DirectionModel {
            coulomb: T::from_f64(d.coulomb / t),
            stribeck_excess: T::from_f64((d.breakaway - d.coulomb) / t),
            viscous: T::from_f64(d.viscous * w / t),
        };
        let has_stribeck = params.has_stribeck();
        // The shape is cut to exactly zero where exp(-x^delta) falls below the tail.
        let x_end = params.stribeck_velocity
            * libm::pow(-libm::log(STRIBECK_TAIL), 1.0 / params.stribeck_exponent);
        // without a bump the shape is never evaluated
        let sampled =
            has_stribeck.then(|| Table::sample(|x| params.stribeck_shape(x), x_end, w, Some(0.0)));
        let shape = match sampled {
            None => Table::zero(),
            Some(Some(table)) => table,
            Some(None) => {
                return Err(ConfigError::new(
                    "friction_model.stribeck_velocity",
                    params.stribeck_velocity,
                    "within reach of the speed unit in this number type: 256 * (speed unit) / \
                     x_end must be finite and non-zero in it, x_end the shape's extent (1.7 to \
                     85 stribeck_velocity, by stribeck_exponent)",
                ))
            }
        };
        Ok(Self {
            positive: dir(&params.positive),
            negative: dir(&params.negative),
            ramp: Ramp::new(gain),
            shape,
            has_stribeck,
            shape_source: ShapeSource {
                stribeck_velocity: params.stribeck_velocity,
                stribeck_exponent: params.stribeck_exponent,
                x_end,
                speed_unit: w,
            },
        })
    }

    /// `[positive, negative]`: the magnitudes as built (adaptation replaces
    /// them in its state), borrowed rather than copied, so that a step
    /// without adaptation reads them where they are.
    #[inline(always)]
    pub fn directions(&self) -> [&DirectionModel<T>; 2] {
        [&self.positive, &self.negative]
    }

    /// The magnitudes for the direction of `omega` (`>= 0` is positive).
    #[inline(always)]
    pub fn direction(&self, omega: T) -> &DirectionModel<T> {
        if omega >= T::ZERO {
            &self.positive
        } else {
            &self.negative
        }
    }

    /// The piecewise-linear Stribeck shape `phi(x)` for `x >= 0`.
    #[inline]
    pub fn shape(&self, x: T) -> T {
        self.shape.at(x)
    }

    /// `F_hat(omega)`, N*m, with the same sign as `omega`.
    #[inline(always)]
    pub fn torque(&self, omega: T) -> T {
        self.torque_shaped(omega, true)
    }

    /// [`Self::torque`], the Stribeck bump left out where `may_have_bump`
    /// is false (a constant on the controller's lean step, whose model has
    /// none; else its own flag decides).
    #[inline(always)]
    pub(crate) fn torque_shaped(&self, omega: T, may_have_bump: bool) -> T {
        let directions = [&self.positive, &self.negative];
        if may_have_bump {
            model_torque(directions, &self.ramp, omega, &Bumped(self))
        } else {
            model_torque(directions, &self.ramp, omega, &Coulomb)
        }
    }

    /// The model with the magnitudes `directions` (its own, or adapted
    /// ones) as the low-speed rules read it.
    #[inline(always)]
    pub fn view<'a>(&'a self, directions: [&'a DirectionModel<T>; 2]) -> ModelView<'a, T, Self> {
        ModelView {
            directions,
            ramp: &self.ramp,
            shape: self,
        }
    }

    /// Largest error of the piecewise-linear Stribeck shape, as a fraction of
    /// `Ts - Tc` (0 without a bump): the table against `exp(-x^delta)` on 16
    /// points per interval over 1.5 times its extent, computed on each call.
    pub fn stribeck_error(&self) -> f64 {
        if !self.has_stribeck {
            return 0.0;
        }
        let source = &self.shape_source;
        self.shape.max_error(
            |x| source.shape(x),
            1.5 * source.x_end,
            source.speed_unit,
            16 * STRIBECK_TABLE,
        )
    }
}

impl<T: Scalar> StribeckShape<T> for FrictionModel<T> {
    #[inline(always)]
    fn bump(&self) -> bool {
        self.has_stribeck
    }

    #[inline(always)]
    fn phi(&self, omega: T) -> T {
        self.shape(omega.abs_val())
    }
}

/// `gain` as two factors whose product is `gain`, each at most half the
/// number type's range (`None` if that is impossible; a float's gain is
/// never split, its second factor is 1).
pub(crate) fn split_gain<T: Scalar>(gain: f64) -> Option<[T; 2]> {
    if gain <= T::MAX / 2.0 {
        Some([T::from_f64(gain), T::ONE])
    } else if !T::SPLITS_GAINS {
        None
    } else {
        let root = libm::sqrt(gain);
        (root <= T::MAX / 2.0).then(|| {
            let g = T::from_f64(root);
            [g, g]
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixed::Q24;

    fn stribeck() -> FrictionParams {
        let d = DirectionFriction {
            coulomb: 0.004,
            breakaway: 0.006,
            viscous: 2e-5,
        };
        FrictionParams {
            positive: d,
            negative: DirectionFriction {
                coulomb: 0.003,
                ..d
            },
            stribeck_velocity: 5.0,
            stribeck_exponent: 2.0,
            lugre: None,
        }
    }

    #[test]
    fn model_matches_the_law_outside_the_zero_speed_band() {
        let p = stribeck();
        let m = FrictionModel::<f64>::new(&p, 0.01).unwrap();
        assert!(m.stribeck_error() < 0.02, "{}", m.stribeck_error());
        for &w in &[-100.0, -7.0, -2.5, -0.5, 0.5, 2.5, 7.0, 100.0] {
            let d = p.direction(w);
            // the error is sampled on a grid, so allow 5 % above it
            let tol = 1.05 * m.stribeck_error() * (d.breakaway - d.coulomb) + 1e-15;
            assert!(
                (m.torque(w) - p.torque(w)).abs() <= tol,
                "omega={w} {} {} {tol}",
                m.torque(w),
                p.torque(w)
            );
        }
    }

    #[test]
    fn ramp_replaces_the_sign_near_zero() {
        let p = FrictionParams::coulomb_viscous(0.004, 0.0);
        let m = FrictionModel::<f32>::new(&p, 0.1).unwrap();
        assert_eq!(m.torque(0.0), 0.0);
        assert!((m.torque(0.05) - 0.002).abs() < 1e-9);
        assert!((m.torque(-1.0) + 0.004).abs() < 1e-9);
    }

    #[test]
    fn static_below_coulomb_is_refused() {
        let mut p = stribeck();
        p.negative.breakaway = 0.001;
        let e = FrictionModel::<f64>::new(&p, 0.1).unwrap_err();
        assert_eq!(e.parameter, "friction_model.static_negative");
        assert!(p.validate(FrictionRole::Plant).is_err());
    }

    #[test]
    fn the_reported_table_error_is_the_true_one() {
        // A cusp at zero (exponent 1/2): the chords' error, not the tail, is
        // the largest; at any Stribeck velocity (the scan spans 1.5 x_end).
        for stribeck_velocity in [5.0, 1e-3] {
            let p = FrictionParams {
                stribeck_exponent: 0.5,
                stribeck_velocity,
                ..stribeck()
            };
            let m = FrictionModel::<f64>::new(&p, 0.1).unwrap();
            // a scan 50 times as dense as the config's own, over the same span
            let x_end = 1.5 * stribeck_velocity * libm::pow(-libm::log(STRIBECK_TAIL), 2.0);
            let n = 200_000;
            let true_max = (0..=n)
                .map(|j| {
                    let x = x_end * j as f64 / n as f64;
                    (m.shape.at(x) - p.stribeck_shape(x)).abs()
                })
                .fold(0.0, f64::max);
            let reported = m.stribeck_error();
            assert!(true_max > 10.0 * STRIBECK_TAIL, "{true_max:e}");
            assert!(
                reported <= true_max * (1.0 + 1e-12) && reported >= 0.95 * true_max,
                "omega_s {stribeck_velocity}: {reported:e} vs {true_max:e}"
            );
        }
    }

    #[test]
    fn each_friction_term_must_fit_the_number_type_in_its_units() {
        let p = stribeck(); // Ts 6 mN*m, B 2e-5 N*m*s/rad
        let units = |omega: f64, torque: f64| Scaling {
            omega,
            theta: 1.0,
            current: 1.0,
            torque,
        };
        // Q7.24 holds up to 128 units: each term is checked in the controller's units
        let model = |s: Scaling| FrictionModel::<Q24>::new_scaled(&p, 0.1, &s).map(|_| ());
        assert!(model(units(1.0, 1e-4)).is_ok()); // 60 units of torque
        let named = |s: Scaling| model(s).unwrap_err().parameter;
        assert_eq!(named(units(1.0, 2e-5)), "friction_model.coulomb"); // 200 units
        assert_eq!(named(units(1.0, 4e-5)), "friction_model.static"); // Tc 100, Ts 150
                                                                      // B*omega_unit/torque_unit: 2e-5 * 400 / 5e-5 = 160 (Tc 80, Ts 120)
        assert_eq!(named(units(400.0, 5e-5)), "friction_model.viscous");
    }

    #[test]
    fn a_gain_splits_into_two_factors_only_when_one_cannot_hold_it() {
        let half = Q24::MAX / 2.0; // 64
        for gain in [0.5, 60.0, half, 100.0, 1000.0, half * half] {
            let [a, b] = split_gain::<Q24>(gain).unwrap();
            let product = a.to_f64() * b.to_f64();
            assert!((product / gain - 1.0).abs() < 1e-6, "{gain}: {a:?} * {b:?}");
            // half the range, rounded to the format
            assert!(a.to_f64() <= 64.0 && b.to_f64() <= 64.0, "{gain}");
            if gain <= half {
                assert_eq!(b, Q24::ONE, "{gain} fits one factor");
            }
        }
        for too_big in [1.01 * half * half, 1e6] {
            assert_eq!(split_gain::<Q24>(too_big), None, "{too_big}");
        }
    }
}

#[cfg(test)]
mod ramp_tests {
    use super::*;
    use crate::fixed::Q24;

    /// The shortcut against the product on every value within 200 steps of
    /// each end and of zero, and on a sweep across the range.
    fn ends_are_exact<T: Scalar>(gain: f64, sweep: impl Fn(f64) -> T) {
        let ramp = Ramp::new(split_gain::<T>(gain).unwrap());
        let [top, bottom] = ramp.ends;
        assert!(
            top > T::ZERO && bottom < T::ZERO,
            "{gain}: {top:?} {bottom:?}"
        );
        assert!(ramp.product(top) < T::ONE && ramp.product(top.next_up()) == T::ONE);
        assert!(ramp.product(bottom) > -T::ONE && ramp.product(bottom.next_down()) == -T::ONE);
        let check = |x: T| assert_eq!(ramp.at(x), ramp.product(x), "{gain}: at {x:?}");
        for start in [top, bottom, T::ZERO] {
            let (mut up, mut down) = (start, start);
            for _ in 0..200 {
                check(up);
                check(down);
                up = up.next_up();
                down = down.next_down();
            }
        }
        for k in -1000..=1000 {
            check(sweep(k as f64 / 1000.0));
        }
    }

    #[test]
    fn the_ramp_skips_its_product_exactly_where_it_is_saturated() {
        for gain in [1e-3, 0.37, 1.0, 10.0, 3141.59, 1e6, 3.3e7] {
            ends_are_exact::<f64>(gain, |u| u * 1e3 / gain);
            ends_are_exact::<f32>(gain, |u| (u * 1e3 / gain) as f32);
        }
        // Q7.24 in per-unit speed: the paper's band of 0.1 rad/s at 314 rad/s
        // (a split gain), and bands up to the whole range.
        for gain in [3141.59, 4000.0, 127.0, 2.0, 1.0] {
            ends_are_exact::<Q24>(gain, |u| Q24::from_f64(u * 100.0 / gain));
        }
    }

    #[test]
    fn a_ramp_that_never_saturates_is_never_skipped() {
        // Q7.24's largest speed times this gain stays below 1.
        let ramp = Ramp::new(split_gain::<Q24>(1.0 / 256.0).unwrap());
        let [top, bottom] = ramp.ends;
        assert_eq!([top, bottom], [Q24::from_f64(1e9), Q24::from_f64(-1e9)]);
        for x in [Q24::from_f64(127.9), Q24::from_f64(-128.0), Q24::ZERO] {
            assert_eq!(ramp.at(x), ramp.product(x));
            assert!(ramp.at(x).abs_val() < Q24::ONE);
        }
    }
}

#[cfg(test)]
mod table_reach_tests {
    use super::*;

    /// A speed unit so small that the Stribeck table's grid spacing is not
    /// finite in f32 (its index scale rounds to 0): refused, with the
    /// parameter named, where the model has a bump; a model without one
    /// never reads its shape and is built. (Found by the config fuzzer: the
    /// table was NaN and the first step returned NaN.)
    #[test]
    fn a_stribeck_table_out_of_the_number_types_reach_is_refused() {
        let d = DirectionFriction {
            coulomb: 2.98,
            breakaway: 2.98,
            viscous: 2.98,
        };
        let mut params = FrictionParams {
            positive: d,
            negative: d,
            stribeck_velocity: 2.98,
            stribeck_exponent: 2.98,
            lugre: None,
        };
        let tiny = Scaling {
            omega: 1.19e-125,
            theta: 1.0,
            current: 1.0,
            torque: 2.98,
        };
        let plain = FrictionModel::<f32>::new_scaled(&params, 1e-3, &tiny).unwrap();
        assert!(!plain.has_stribeck);
        assert_eq!(plain.torque(0.0), 0.0);
        params.negative.breakaway = 2.0 * d.coulomb;
        let e = FrictionModel::<f32>::new_scaled(&params, 1e-3, &tiny).unwrap_err();
        assert_eq!(e.parameter, "friction_model.stribeck_velocity");
        // f64 holds that grid: built, and its shape is finite.
        let wide = FrictionModel::<f64>::new_scaled(&params, 1e-3, &tiny).unwrap();
        assert!(wide.torque(0.0).is_finite() && wide.shape(0.0) == 1.0);
    }
}
