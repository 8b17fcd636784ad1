//! The controller's observers and compensation of a register whose controllers
//! run a low-speed extension (the `"demand"` rule, the LuGre observer, the
//! `"reference"` rule under `"dob_rtob"`, adaptation of the friction model):
//! the core's [`LowSpeedCompensation`] and [`AdaptationLaw`], in lanes, in a
//! SIMD context of its own.

use stribeck_core::adaptation::{AdaptationLaw, AdaptationState};
use stribeck_core::blocks::{Command, LowSpeedCompensation, Observers};
use stribeck_core::friction::ModelView;
use stribeck_core::low_speed::loop_demand;
use stribeck_core::pid::PidOutput;
use stribeck_core::Lanes;

use super::{Coefficients, Shape, State};

/// A register's adaptation: the lanes' law and its memory.
pub(super) type Adaptation<'a, const M: usize> = (
    &'a AdaptationLaw<Lanes<M>>,
    &'a mut AdaptationState<Lanes<M>>,
);

/// What the step of an extended register returns: `[tau_dis_hat,
/// tau_ext_hat]`, and the compensation current with the command.
pub(super) type ExtendedStep<const M: usize> = ([Lanes<M>; 2], (Lanes<M>, PidOutput<Lanes<M>>));

/// The controller of register `c` after its speed command, as the core's
/// extended step runs it (`ControllerConfig::step` with a low-speed
/// extension): the model's magnitudes (adapted ones with `adaptation`), the
/// DOB, the rule's `F_hat` and the one the RTOB removes,
/// the RTOB, the compensation (under `"lugre"` the observer's, its bristle
/// torque updated in `state`), the adaptation's update, then `command` and the
/// loop's demand for the next period. `[omega, omega_ref, reference]` are the measured speed,
/// the speed command and the velocity loop's reference (zero in torque
/// mode). One call out of line (and cold), made by the general instances
/// only: with the call (and its branch) in every instance, the
/// common case (exact sensor) ran 45.5 to 47.3 instructions per
/// motor-step where 41.9 without it. Every argument is a reference, the
/// loop's state among them, updated in place: by value, the controller's
/// memory and the speeds were copied in and out by three `memcpy` calls
/// per register and period, and a copy of the memory kept apart from the
/// state cost its loads and stores (a velocity loop under `"demand"`:
/// 168.2, then 130.1, now 119.2 instructions per motor-step; the general
/// instance's other groups, an encoder's, unchanged at 61.6; callgrind,
/// `batch_throughput`).
#[inline(never)]
#[cold]
pub(super) fn extended_step<S: pulp::Simd, const M: usize>(
    simd: S,
    shape: &Shape,
    c: &Coefficients<'_, M>,
    command: &Command<'_, Lanes<M>>,
    state: &mut State<M>,
    adaptation: Option<Adaptation<'_, M>>,
    speeds: &[Lanes<M>; 3],
) -> ExtendedStep<M> {
    pulp::Simd::vectorize(
        simd,
        Extended {
            shape,
            c,
            command,
            s: state,
            adaptation,
            speeds,
        },
    )
}

/// [`extended_step`]'s arguments, as `pulp` runs it.
struct Extended<'a, 'c, 'm, const M: usize> {
    shape: &'a Shape,
    c: &'a Coefficients<'c, M>,
    command: &'a Command<'a, Lanes<M>>,
    s: &'m mut State<M>,
    adaptation: Option<Adaptation<'a, M>>,
    speeds: &'a [Lanes<M>; 3],
}

impl<const M: usize> pulp::WithSimd for Extended<'_, '_, '_, M> {
    type Output = ExtendedStep<M>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> ExtendedStep<M> {
        let Extended {
            shape,
            c,
            command,
            s,
            mut adaptation,
            speeds: &[omega, omega_ref, reference],
        } = self;
        let observers = Observers {
            dob: &c.dob,
            rtob: &c.rtob,
            shared_filter: shape.rtob_shares_dob_filter,
            previous_input: shape.previous_input,
        };
        let own = c.model.view();
        let adapted = adaptation
            .as_mut()
            .map(|(law, state)| law.directions(state, own.directions));
        let model = match &adapted {
            Some([positive, negative]) => ModelView {
                directions: [positive, negative],
                ..own
            },
            None => own,
        };
        let low_speed = LowSpeedCompensation {
            model,
            rule: shape.low_speed,
            demand: &c.demand,
            lugre: &c.lugre,
            compensation: shape.compensation,
        };
        let current = Lanes(s.current);
        let demand = Lanes(s.demand);
        let dis = observers.disturbance(&mut s.dob, current, omega);
        let [rule, removed] = low_speed.friction(omega, omega_ref, demand);
        let ext = observers.reaction(&mut s.rtob, current, omega, removed, dis);
        let mut bristle = Lanes(s.bristle);
        let speeds = [omega, omega_ref, demand];
        let torque = low_speed.torque(&mut bristle, [dis, ext], rule, speeds);
        s.bristle = bristle.0;
        if let Some((law, state)) = adaptation {
            law.update(state, &c.dob, &own, omega, dis);
        }
        let (comp, pid) = command.step(&mut s.pid, omega, reference, torque);
        s.demand = loop_demand([pid.p, pid.i, pid.d]).0;
        ([dis, ext], (comp, pid))
    }
}
