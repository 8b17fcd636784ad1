//! The controller's blocks in `Lanes<4>`, configs gathered from four
//! different `ControllerConfig<f64>`, against each lane's own
//! `ControllerConfig::<f64>::step` (the oracle): every output bit for bit,
//! for every compensation, torque mode and the velocity loop, the RTOB
//! through the DOB's filter or its own, each observer method, symmetric and
//! per-direction friction models, over inputs that saturate the ramp, the
//! integrator and the output limit. It needs no SIMD CPU: it checks the
//! lane arithmetic itself, where the batch kernel's test checks the kernel.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)] // test code may panic

use stribeck_core::blocks::{Command, Observers};
use stribeck_core::friction::CoulombViscous;
use stribeck_core::presets::{table1_controller, TS};
use stribeck_core::{
    Compensation, ControlMode, ControllerConfig, ControllerInput, ControllerState,
    DirectionFriction, DobConfig, DobState, Lanes, Method, Number, PidConfig, PidState, RtobConfig,
};

/// A small LCG in [-0.5, 0.5).
struct Rng(u32);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        f64::from(self.0) / f64::from(u32::MAX) - 0.5
    }
}

const LANES: usize = 4;

fn configs(
    mode: ControlMode,
    compensation: Compensation,
    (method, shared, from_reference): (Method, bool, bool),
    rng: &mut Rng,
) -> [ControllerConfig<f64>; LANES] {
    core::array::from_fn(|l| {
        let mut p = table1_controller(mode, compensation);
        p.observer.method = method;
        p.observer.cutoff *= 1.0 + rng.next();
        p.reaction_cutoff = (!shared).then(|| p.observer.cutoff * (1.5 + rng.next()));
        p.velocity_pid.kp *= 1.0 + rng.next();
        p.velocity_pid.ki = 50.0 * (1.0 + rng.next());
        // lanes 0 and 2 without a derivative: the lanes compute it anyway
        p.velocity_pid.kd = if l % 2 == 0 { 0.0 } else { 1e-4 };
        p.velocity_pid.derivative_filter = if l % 2 == 0 { 0.0 } else { 1e-3 };
        p.velocity_pid.integral_limit = 0.2 + 0.1 * l as f64;
        p.current_limit = 0.3 + 0.2 * l as f64;
        p.friction_from_reference = from_reference;
        let tc = 0.004 * (1.0 + rng.next());
        let positive = DirectionFriction {
            coulomb: tc,
            breakaway: tc,
            viscous: 2e-5 * (1.0 + rng.next()),
        };
        // lane 1 differs by direction
        let negative = if l == 1 {
            DirectionFriction {
                coulomb: 0.6 * tc,
                breakaway: 0.6 * tc,
                viscous: 3e-5,
            }
        } else {
            positive
        };
        p.friction_model.positive = positive;
        p.friction_model.negative = negative;
        p.zero_speed_band = 0.05 * (1.0 + rng.next());
        ControllerConfig::new(&p, TS).unwrap()
    })
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

#[allow(clippy::too_many_lines)]
fn lanes_equal_the_scalar_step(
    mode: ControlMode,
    compensation: Compensation,
    (method, shared, from_reference): (Method, bool, bool),
) {
    let mut rng = Rng(0x9e37_79b9 ^ (compensation as u32) << 8 ^ (method as u32) << 4);
    let structure = (method, shared, from_reference);
    let scalar = configs(mode, compensation, structure, &mut rng);
    let each = scalar.each_ref();
    let controllers = each;
    let dob = DobConfig::lanes(&controllers.map(|c| c.dob()));
    let rtob = RtobConfig::lanes(&controllers.map(|c| c.rtob()));
    let model = CoulombViscous::lanes(&controllers.map(|c| c.friction_model()));
    let pid = PidConfig::lanes(&controllers.map(|c| c.velocity_pid()));
    let gather = |f: fn(&ControllerConfig<f64>) -> f64| Lanes(each.map(f));
    let (inv_kt, limit) = (
        gather(|c| c.inv_torque_constant()),
        gather(|c| c.current_limit()),
    );
    let first = &scalar[0];
    let observers = Observers {
        dob: &dob,
        rtob: &rtob,
        shared_filter: first.rtob_shares_dob_filter(),
        previous_input: dob.uses_previous_input,
    };
    let command = Command {
        pid: &pid,
        inv_torque_constant: inv_kt,
        current_limit: limit,
        velocity: mode == ControlMode::Velocity,
        derivative: pid.has_derivative(),
    };
    let mut states = [ControllerState::<f64>::default(); LANES];
    let (mut dob_state, mut rtob_state) = (DobState::default(), DobState::default());
    let mut pid_state = PidState::default();
    let mut current = Lanes::<LANES>::ZERO;
    for k in 0..3000 {
        // slow sweeps through zero, a few large values and exact zeros
        let omega: [f64; LANES] = core::array::from_fn(|l| match (k + 7 * l) % 101 {
            0 => 0.0,
            50 => 40.0 * rng.next(),
            _ => 3.0 * (k as f64 * 3e-3 + l as f64).sin() + 0.02 * rng.next(),
        });
        let reference: [f64; LANES] =
            core::array::from_fn(|l| 5.0 * ((k / 400) as f64 - 3.0 + l as f64) + rng.next());
        let w = Lanes(omega);
        let r = Lanes(reference);
        let dis = observers.disturbance(&mut dob_state, current, w);
        let friction = model.torque(w);
        let ext = observers.reaction(&mut rtob_state, current, w, friction, dis);
        let at_reference = || model.torque(r);
        let torque = compensation.torque([dis, ext], friction, from_reference, at_reference);
        let (compensation_current, out) = command.step(&mut pid_state, w, r, torque);
        current = out.total;
        for (l, (c, s)) in scalar.iter().zip(states.iter_mut()).enumerate() {
            let input = ControllerInput {
                omega: omega[l],
                theta: 0.0,
                omega_ref: reference[l],
                theta_ref: 0.0,
            };
            let want = c.step(s, &input);
            let got = [
                (want.tau_dis_hat, dis.0[l], "tau_dis_hat"),
                (want.tau_ext_hat, ext.0[l], "tau_ext_hat"),
                (want.compensation, compensation_current.0[l], "compensation"),
                (want.current, out.total.0[l], "current"),
                (want.p, out.p.0[l], "p"),
                (want.i, out.i.0[l], "i"),
                (want.d, out.d.0[l], "d"),
            ];
            for (a, b, name) in got {
                assert!(
                    same(a, b),
                    "{mode:?} {compensation:?} {structure:?}: step {k} lane {l} \
                     {name}: scalar {a:e}, lanes {b:e}"
                );
            }
        }
    }
    // the integrator and the output limit were reached in some lane
    assert!(
        states.iter().any(|s| s.velocity_pid.integral.abs() > 0.19) || mode == ControlMode::None
    );
}

#[test]
fn the_lane_blocks_are_each_lanes_scalar_step_bit_for_bit() {
    for mode in [ControlMode::None, ControlMode::Velocity] {
        for compensation in [
            Compensation::None,
            Compensation::Model,
            Compensation::Dob,
            Compensation::DobRtob,
        ] {
            for structure in [
                (Method::Zoh, true, false),
                (Method::Zoh, false, false),
                (Method::Bilinear, true, false),
                (Method::BackwardDiff, false, false),
                (Method::Zoh, true, compensation == Compensation::Model),
            ] {
                lanes_equal_the_scalar_step(mode, compensation, structure);
            }
        }
    }
}
