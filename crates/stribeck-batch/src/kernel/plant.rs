//! The group's plant where it takes substeps (the static friction law with
//! any electrical model, or LuGre friction): stepped after every quad's
//! register's controller, lanes side by side, in a SIMD context of its own.
//! Its lanes are the group's, whatever the registers' width: the plan and
//! the arithmetic are the same at every [`super::SimdLevel`].

use stribeck_core::motor::{LugrePlant, MotorStep, StaticPlant};
use stribeck_core::Lanes;

use super::{Out, RegisterValues, Signals, State, GROUP_SIZE};

/// Lanes of a static-law plant stepped together.
pub(super) const STATIC_LANES: usize = 8;

/// Lanes of a voltage-driven plant stepped together.
pub(super) const VOLTAGE_LANES: usize = 4;

/// The group's plant where it takes substeps: the static law eight lanes at
/// a time (a voltage-driven four by four), LuGre all sixteen at once. A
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
    Static([StaticPlant<Lanes<STATIC_LANES>>; GROUP_SIZE / STATIC_LANES]),
    Voltage([StaticPlant<Lanes<VOLTAGE_LANES>>; GROUP_SIZE / VOLTAGE_LANES]),
    Lugre(LugrePlant<Lanes<GROUP_SIZE>>),
}

/// The group's plant over one period by the core's substeps (static law or
/// LuGre; [`GroupPlant`] says how many quads side by side), driven by each
/// quad's `drive` and `load`, after every quad's controller: updates the
/// registers' plant states and (with `record`) their friction, current and
/// bristle state. One function, in a SIMD context of its own,
/// that the 12 instances with substeps call (two per shape and width): inlined into each, its code
/// (the friction law's `exp`, ten substeps' selects) took the release build
/// past 9 minutes; the call costs a few instructions against the substeps'
/// hundreds.
#[inline(never)]
pub(super) fn group_plant<S: pulp::Simd, const M: usize, const R: usize>(
    simd: S,
    plant: &GroupPlant,
    state: &mut [State<M>; R],
    signals: &mut [Signals<M>; R],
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
struct GroupPeriod<'a, const M: usize, const R: usize> {
    plant: &'a GroupPlant,
    state: &'a mut [State<M>; R],
    signals: &'a mut [Signals<M>; R],
    record: bool,
}

impl<const M: usize, const R: usize> pulp::WithSimd for GroupPeriod<'_, M, R> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) {
        let GroupPeriod {
            plant,
            state,
            signals,
            record,
        } = self;
        let mut group = Registers { state, signals };
        match plant {
            GroupPlant::Static(each) => {
                for (p, plant) in each.iter().enumerate() {
                    period(plant, &mut group, p * STATIC_LANES, record);
                }
            }
            GroupPlant::Voltage(each) => {
                for (p, plant) in each.iter().enumerate() {
                    period(plant, &mut group, p * VOLTAGE_LANES, record);
                }
            }
            GroupPlant::Lugre(plant) => {
                // the bristle state the period starts from
                if record {
                    for (s, out) in group.state.iter().zip(group.signals.iter_mut()) {
                        out.set(Out::Z, s.z);
                    }
                }
                period(plant, &mut group, 0, record);
            }
        }
    }
}

/// A plant [`period`] steps: the core's `step` and the parts of [`State`]
/// it integrates, in its order. (A trait, not a closure: a closure is not
/// always inlined, and then runs without the kernel's SIMD features.)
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

/// The group's registers, as the plant reads and writes them lane by lane.
struct Registers<'a, const M: usize, const R: usize> {
    state: &'a mut [State<M>; R],
    signals: &'a mut [Signals<M>; R],
}

/// `plant` over one period of the group's lanes `first..first + N`,
/// driven by their `drive` and `load`; with `record`, the friction and
/// current of its first substep.
#[inline(always)]
fn period<const N: usize, const M: usize, const R: usize, P: Integrated<N>>(
    plant: &P,
    group: &mut Registers<'_, M, R>,
    first: usize,
    record: bool,
) {
    let [a, b, c, d] = P::PARTS;
    let mut x = [a, b, c, d].map(|p| group.gather(first, p));
    let first_step = plant.step(
        &mut x,
        group.gather(first, Part::Drive),
        group.gather(first, Part::Load),
    );
    for (v, p) in x.into_iter().zip(P::PARTS) {
        group.scatter(v, first, p);
    }
    if record {
        group.scatter_out(first_step.friction, first, Out::TauFric);
        group.scatter_out(first_step.current, first, Out::Current);
    }
}

/// A plant state or input of [`State`], for [`Registers::gather`] and
/// [`Registers::scatter`].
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

impl<const M: usize> State<M> {
    #[inline(always)]
    fn part(&mut self, p: Part) -> &mut RegisterValues<M> {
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

impl<const M: usize, const R: usize> Registers<'_, M, R> {
    /// Lane `l` of the group: its register and its lane there.
    #[inline(always)]
    fn at(l: usize) -> (usize, usize) {
        (l / M, l % M)
    }

    /// Part `p` of lanes `first..first + N`, side by side.
    #[inline(always)]
    fn gather<const N: usize>(&mut self, first: usize, p: Part) -> Lanes<N> {
        let mut all = [0.0; N];
        for (k, to) in all.iter_mut().enumerate() {
            let (q, j) = Self::at(first + k);
            if let Some(v) = self.state.get_mut(q).and_then(|s| s.part(p).get(j)) {
                *to = *v;
            }
        }
        Lanes(all)
    }

    /// `v` back into part `p` of lanes `first..first + N`.
    #[inline(always)]
    fn scatter<const N: usize>(&mut self, v: Lanes<N>, first: usize, p: Part) {
        for (k, from) in v.0.iter().enumerate() {
            let (q, j) = Self::at(first + k);
            if let Some(to) = self.state.get_mut(q).and_then(|s| s.part(p).get_mut(j)) {
                *to = *from;
            }
        }
    }

    /// `v` into the recorded output `out` of lanes `first..first + N`.
    #[inline(always)]
    fn scatter_out<const N: usize>(&mut self, v: Lanes<N>, first: usize, out: Out) {
        for (k, from) in v.0.iter().enumerate() {
            let (q, j) = Self::at(first + k);
            if let Some(to) = self.signals.get_mut(q).and_then(|s| s.slot(out).get_mut(j)) {
                *to = *from;
            }
        }
    }
}
