//! The group's plant where it takes substeps (the static friction law with
//! any electrical model, or LuGre friction): stepped after every quad's
//! controller, quads side by side, in an AVX2 context of its own.

#[cfg(target_arch = "x86_64")]
use pulp::x86::V3;
use stribeck_core::motor::{LugrePlant, MotorStep, StaticPlant};
use stribeck_core::Lanes;

use super::{
    Out, RegisterValues, Signals, State, GROUP_SIZE, L, MOTORS_PER_REGISTER, REGISTERS_PER_GROUP,
};

/// The group's plant where it takes substeps: the static law two quads at
/// a time (a voltage-driven one quad by quad), LuGre all four at once. A
/// substep is a chain of operations, each waiting on the last (a division
/// and an `exp`; LuGre's implicit solve): quads side by side are chains the
/// core runs together. One quad at a time, the Stribeck law ran 1.45 times
/// slower than in pairs (and slower again in sixteen lanes, with more to
/// keep in registers), LuGre twice as slow as in sixteen lanes (1.2 times
/// in pairs). A voltage-driven armature is the exception: its step's 4x4
/// matrices take more registers than two quads side by side leave, and in
/// pairs it ran twice as slow as one quad at a time.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
pub(super) enum GroupPlant {
    Static([StaticPlant<Pair>; REGISTERS_PER_GROUP / 2]),
    Voltage([StaticPlant<L>; REGISTERS_PER_GROUP]),
    Lugre(LugrePlant<Lanes<GROUP_SIZE>>),
}

/// Two quads' lanes as the core's lane number.
pub(super) type Pair = Lanes<{ 2 * MOTORS_PER_REGISTER }>;

/// The group's plant over one period by the core's substeps (static law or
/// LuGre; [`GroupPlant`] says how many quads side by side), driven by each
/// quad's `drive` and `load`, after every quad's controller: updates the
/// quads' plant states and (with `record`) their friction, current and
/// bristle state. One function, in an AVX2 context of its own,
/// that the 24 instances with substeps call: inlined into each, its code
/// (the friction law's `exp`, ten substeps' selects) took the release build
/// past 9 minutes; the call costs a few instructions against the substeps'
/// hundreds.
#[cfg(target_arch = "x86_64")]
#[inline(never)]
pub(super) fn group_plant(
    simd: V3,
    plant: &GroupPlant,
    state: &mut [State; REGISTERS_PER_GROUP],
    signals: &mut [Signals; REGISTERS_PER_GROUP],
    record: bool,
) {
    pulp::Simd::vectorize(
        simd,
        GroupPeriod {
            plant,
            state,
            signals,
            record,
        },
    );
}

/// [`group_plant`]'s arguments, as `pulp` runs it.
#[cfg(target_arch = "x86_64")]
struct GroupPeriod<'a> {
    plant: &'a GroupPlant,
    state: &'a mut [State; REGISTERS_PER_GROUP],
    signals: &'a mut [Signals; REGISTERS_PER_GROUP],
    record: bool,
}

#[cfg(target_arch = "x86_64")]
impl pulp::WithSimd for GroupPeriod<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) {
        let GroupPeriod {
            plant,
            state,
            signals,
            record,
        } = self;
        match plant {
            GroupPlant::Static(pairs) => {
                let quads = state.chunks_exact_mut(2).zip(signals.chunks_exact_mut(2));
                for (plant, (state, signals)) in pairs.iter().zip(quads) {
                    period(plant, state, signals, record);
                }
            }
            GroupPlant::Voltage(each) => {
                let quads = state.chunks_exact_mut(1).zip(signals.chunks_exact_mut(1));
                for (plant, (state, signals)) in each.iter().zip(quads) {
                    period(plant, state, signals, record);
                }
            }
            GroupPlant::Lugre(plant) => {
                // the bristle state the period starts from
                if record {
                    for (s, out) in state.iter().zip(signals.iter_mut()) {
                        out.set(Out::Z, s.z);
                    }
                }
                period(plant, state, signals, record);
            }
        }
    }
}

/// A plant [`period`] steps: the core's `step` and the parts of [`State`]
/// it integrates, in its order. (A trait, not a closure: a closure is not
/// always inlined, and then runs without the AVX2 features.)
trait Integrated<const N: usize> {
    const PARTS: [Part; 4];
    fn step(&self, x: &mut [Lanes<N>; 4], i: Lanes<N>, tau: Lanes<N>) -> MotorStep<Lanes<N>>;
}

impl<const N: usize> Integrated<N> for StaticPlant<Lanes<N>> {
    const PARTS: [Part; 4] = [Part::Theta, Part::Omega, Part::Current, Part::Integral];
    #[inline(always)]
    fn step(&self, x: &mut [Lanes<N>; 4], i: Lanes<N>, tau: Lanes<N>) -> MotorStep<Lanes<N>> {
        StaticPlant::step(self, x, i, tau)
    }
}

impl<const N: usize> Integrated<N> for LugrePlant<Lanes<N>> {
    const PARTS: [Part; 4] = [Part::Theta, Part::Omega, Part::Z, Part::Current];
    #[inline(always)]
    fn step(&self, x: &mut [Lanes<N>; 4], i: Lanes<N>, tau: Lanes<N>) -> MotorStep<Lanes<N>> {
        LugrePlant::step(self, x, i, tau)
    }
}

/// `plant` over one period of `quads` (`N` lanes: all of theirs), driven by
/// their `drive` and `load`; with `record`, the friction and current of
/// its first substep.
#[inline(always)]
fn period<const N: usize, P: Integrated<N>>(
    plant: &P,
    quads: &mut [State],
    signals: &mut [Signals],
    record: bool,
) {
    let [a, b, c, d] = P::PARTS;
    let mut x = [
        gather(quads, a),
        gather(quads, b),
        gather(quads, c),
        gather(quads, d),
    ];
    let first = plant.step(
        &mut x,
        gather(quads, Part::Drive),
        gather(quads, Part::Load),
    );
    for (v, p) in x.into_iter().zip(P::PARTS) {
        scatter(v, quads, p);
    }
    if record {
        scatter_out(first.friction, signals, Out::TauFric);
        scatter_out(first.current, signals, Out::Current);
    }
}

/// A plant state or input of [`State`], for [`gather`] and [`scatter`].
#[derive(Clone, Copy)]
enum Part {
    Theta,
    Omega,
    Current,
    Integral,
    Z,
    Drive,
    Load,
}

impl State {
    #[inline(always)]
    fn part(&mut self, p: Part) -> &mut RegisterValues {
        match p {
            Part::Theta => &mut self.theta,
            Part::Omega => &mut self.omega,
            Part::Current => &mut self.armature_current,
            Part::Integral => &mut self.current_integral,
            Part::Z => &mut self.z,
            Part::Drive => &mut self.drive,
            Part::Load => &mut self.load,
        }
    }
}

/// `quads`' part `p` side by side.
#[inline(always)]
fn gather<const N: usize>(quads: &mut [State], p: Part) -> Lanes<N> {
    let mut all = [0.0; N];
    for (to, s) in all
        .chunks_exact_mut(MOTORS_PER_REGISTER)
        .zip(quads.iter_mut())
    {
        to.copy_from_slice(s.part(p));
    }
    Lanes(all)
}

/// `v` back into `quads`' part `p`.
#[inline(always)]
fn scatter<const N: usize>(v: Lanes<N>, quads: &mut [State], p: Part) {
    for (from, s) in v.0.chunks_exact(MOTORS_PER_REGISTER).zip(quads.iter_mut()) {
        s.part(p).copy_from_slice(from);
    }
}

/// `v` into the quads' recorded output `out`.
#[inline(always)]
fn scatter_out<const N: usize>(v: Lanes<N>, signals: &mut [Signals], out: Out) {
    for (from, s) in
        v.0.chunks_exact(MOTORS_PER_REGISTER)
            .zip(signals.iter_mut())
    {
        s.slot(out).copy_from_slice(from);
    }
}
