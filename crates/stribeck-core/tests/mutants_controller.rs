//! The controller step against its own equations, written out by hand.
//!
//! The oracle below is the module docs of `controller`, `dob`, `rtob` and
//! `pid` transcribed into plain f64 recursions, with every coefficient from
//! its closed form (`exp(-g ts)`, `(2-x)/(2+x)`, `tau/(tau+ts)`, ...), none
//! taken from the configs under test. It covers what mutation testing found
//! untested: the position loop, a reaction cutoff unlike the DOB's, model
//! feedforward at the reference speed, `Kd > 0` without a derivative filter,
//! the speed limit and its scaling in Q7.24, and each discretisation.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)] // test code may panic

use core::f64::consts::TAU;

use stribeck_core::presets::{table1_controller, CURRENT_LIMIT, TS};
use stribeck_core::*;

/// `(a, b_now, b_prev, c)` of an observer with cutoff `g` (rad/s), nominal inertia `jn`.
fn observer_coefficients(method: Method, g: f64, jn: f64) -> (f64, f64, f64, f64) {
    let x = g * TS;
    match method {
        Method::Zoh => {
            let a = (-x).exp();
            (a, 1.0 - a, 0.0, jn * (x.exp() - 1.0) / TS)
        }
        Method::Bilinear => ((2.0 - x) / (2.0 + x), x / (2.0 + x), x / (2.0 + x), jn * g),
        Method::BackwardDiff => (1.0 / (1.0 + x), x / (1.0 + x), 0.0, jn * g),
    }
}

/// `y[k] = a y[k-1] + b_now u[k] + b_prev u[k-1]` on `u = Ktn i + c omega - f`; returns `y - c omega`.
struct Observer {
    k: (f64, f64, f64, f64),
    ktn: f64,
    y: f64,
    u: f64,
}

impl Observer {
    fn new(p: &ControllerParams, cutoff: f64) -> Self {
        let o = &p.observer;
        let k = observer_coefficients(o.method, cutoff, o.nominal_inertia);
        Self {
            k,
            ktn: o.nominal_torque_constant,
            y: 0.0,
            u: 0.0,
        }
    }

    fn step(&mut self, current: f64, omega: f64, friction: f64) -> f64 {
        let (a, b_now, b_prev, c) = self.k;
        let u = self.ktn * current + c * omega - friction;
        self.y = a * self.y + b_now * u + b_prev * self.u;
        self.u = u;
        self.y - c * omega
    }
}

/// The PID of `pid.rs`'s docs: derivative on measurement, clamping anti-windup.
#[derive(Default)]
struct Pid {
    integral: f64,
    derivative: f64,
    last: Option<f64>,
}

impl Pid {
    fn step(&mut self, g: &PidParams, r: f64, y: f64, offset: f64, limit: f64) -> [f64; 4] {
        let e = r - y;
        let p = g.kp * e;
        let (alpha, beta) = (
            g.derivative_filter / (g.derivative_filter + TS),
            g.kd / (g.derivative_filter + TS),
        );
        let d = alpha * self.derivative - beta * (y - self.last.unwrap_or(y));
        let candidate = (self.integral + g.ki * TS * e).clamp(-g.integral_limit, g.integral_limit);
        let u = p + candidate + d + offset;
        let total = u.clamp(-limit, limit);
        let i = if (u > total && e > 0.0) || (u < total && e < 0.0) {
            self.integral
        } else {
            candidate
        };
        self.integral = i;
        self.derivative = d;
        self.last = Some(y);
        [p, i, d, (p + i + d + offset).clamp(-limit, limit)]
    }
}

/// `F_hat(w) = sat(w/eps) Tc + B w` (Coulomb + viscous, the same both ways).
fn model(p: &ControllerParams, w: f64) -> f64 {
    let f = &p.friction_model.positive;
    (w / p.zero_speed_band).clamp(-1.0, 1.0) * f.coulomb + f.viscous * w
}

/// The whole controller of `controller.rs`'s docs (ramp rule, no extension).
struct Oracle {
    p: ControllerParams,
    dob: Observer,
    rtob: Observer,
    velocity: Pid,
    position: Pid,
    current: f64,
}

impl Oracle {
    fn new(p: ControllerParams) -> Self {
        let (dob, rtob) = (
            Observer::new(&p, p.observer.cutoff),
            Observer::new(&p, p.reaction_cutoff.unwrap_or(p.observer.cutoff)),
        );
        Self {
            p,
            dob,
            rtob,
            velocity: Pid::default(),
            position: Pid::default(),
            current: 0.0,
        }
    }

    /// `[current, p, i, d, compensation, tau_dis_hat, tau_ext_hat, omega_ref]`.
    fn step(&mut self, x: &ControllerInput<f64>) -> [f64; 8] {
        let p = self.p;
        let tau_dis = self.dob.step(self.current, x.omega, 0.0);
        let tau_ext = -self.rtob.step(self.current, x.omega, model(&p, x.omega));
        let omega_r = match p.mode {
            ControlMode::Position => self.position.step(
                &p.position_pid,
                x.theta_ref,
                x.theta,
                x.omega_ref,
                p.speed_limit,
            )[3],
            _ => x.omega_ref,
        };
        let torque = match p.compensation {
            Compensation::None | Compensation::Lugre => 0.0,
            Compensation::Model if p.friction_from_reference => model(&p, omega_r),
            Compensation::Model => model(&p, x.omega),
            Compensation::Dob => tau_dis,
            Compensation::DobRtob => tau_dis + tau_ext,
        };
        let c = torque / p.observer.nominal_torque_constant;
        let [pp, ii, dd, total] = match p.mode {
            ControlMode::None => [0.0, 0.0, 0.0, c.clamp(-p.current_limit, p.current_limit)],
            _ => self
                .velocity
                .step(&p.velocity_pid, omega_r, x.omega, c, p.current_limit),
        };
        self.current = total;
        [total, pp, ii, dd, c, tau_dis, tau_ext, omega_r]
    }
}

fn parts(o: &ControllerOutput<f64>) -> [f64; 8] {
    [
        o.current,
        o.p,
        o.i,
        o.d,
        o.compensation,
        o.tau_dis_hat,
        o.tau_ext_hat,
        o.omega_ref,
    ]
}

/// Inputs that wander over speeds, angles and references (deterministic).
fn inputs(n: usize) -> impl Iterator<Item = ControllerInput<f64>> {
    (0..n).map(move |k| {
        let t = k as f64 * TS;
        ControllerInput {
            omega: 30.0 * (TAU * 7.0 * t).sin() + 3.0 * (TAU * 130.0 * t).cos(),
            theta: 2.0 * (TAU * 3.0 * t).sin(),
            omega_ref: 20.0 * (TAU * 5.0 * t).cos(),
            theta_ref: if k < n / 2 { 40.0 } else { -5.0 },
        }
    })
}

/// Runs the controller and the oracle side by side; the largest difference
/// of each part relative to the part's own largest magnitude.
fn worst_gap<T: Scalar>(p: ControllerParams, scaling: Scaling, n: usize) -> [f64; 8] {
    let config = ControllerConfig::<T>::new_scaled(&p, TS, scaling).unwrap();
    let mut state = ControllerState::default();
    let mut oracle = Oracle::new(p);
    let (mut gap, mut size) = ([0.0f64; 8], [1e-300f64; 8]);
    for x in inputs(n) {
        let q = config.input_from_si(x.omega, x.theta, x.omega_ref, x.theta_ref);
        let got = parts(&config.output_to_si(&config.step(&mut state, &q)));
        let want = oracle.step(&x);
        for k in 0..8 {
            gap[k] = gap[k].max((got[k] - want[k]).abs());
            size[k] = size[k].max(want[k].abs());
        }
    }
    core::array::from_fn(|k| gap[k] / size[k])
}

fn assert_f64_exact(p: ControllerParams) {
    let gap = worst_gap::<f64>(p, Scaling::SI, 4000);
    assert!(
        gap.iter().all(|&g| g < 1e-9),
        "{:?} {:?} {:?}: {gap:?}",
        p.mode,
        p.compensation,
        p.observer.method
    );
}

fn params(mode: ControlMode, compensation: Compensation) -> ControllerParams {
    let mut p = table1_controller(mode, compensation);
    p.velocity_pid = PidParams {
        kp: 0.01,
        ki: 0.2,
        kd: 0.0,
        derivative_filter: 0.0,
        integral_limit: 0.3,
    };
    p
}

#[test]
fn torque_mode_with_a_reaction_cutoff_of_its_own() {
    for method in [Method::Zoh, Method::Bilinear, Method::BackwardDiff] {
        for reaction in [None, Some(200.0_f64), Some(50.0), Some(1000.0)] {
            let mut p = params(ControlMode::None, Compensation::DobRtob);
            p.observer.method = method;
            p.reaction_cutoff = reaction;
            assert_f64_exact(p);
            // what lane-parallel kernels read to decide whether they mirror the step
            let c = ControllerConfig::<f64>::new(&p, TS).unwrap();
            assert_eq!(c.rtob_shares_dob_filter(), reaction.is_none());
            assert!(!c.friction_from_reference() && !c.is_extended());
        }
    }
}

#[test]
fn every_compensation_in_the_velocity_loop() {
    for c in [
        Compensation::None,
        Compensation::Model,
        Compensation::Dob,
        Compensation::DobRtob,
    ] {
        let mut p = params(ControlMode::Velocity, c);
        p.reaction_cutoff = Some(80.0);
        assert_f64_exact(p);
    }
}

#[test]
fn model_feedforward_at_the_reference_speed() {
    for low_speed in [LowSpeed::Ramp, LowSpeed::Reference] {
        let mut p = params(ControlMode::Velocity, Compensation::Model);
        p.friction_from_reference = true;
        p.low_speed = low_speed;
        assert_f64_exact(p);
    }
    // the same through the rule alone: "reference" without the flag
    let mut p = params(ControlMode::Velocity, Compensation::Model);
    p.low_speed = LowSpeed::Reference;
    let config = ControllerConfig::<f64>::new(&p, TS).unwrap();
    assert!(config.friction_from_reference());
    let out = config.step(
        &mut ControllerState::default(),
        &ControllerInput {
            omega_ref: 10.0,
            ..Default::default()
        },
    );
    assert!(
        (out.compensation - model(&p, 10.0) / p.observer.nominal_torque_constant).abs() < 1e-15
    );
}

#[test]
fn a_derivative_without_its_filter_is_the_backward_difference() {
    let mut p = params(ControlMode::Velocity, Compensation::Dob);
    p.velocity_pid.kd = 2e-6;
    assert_f64_exact(p);
    p.velocity_pid.derivative_filter = 1e-3;
    assert_f64_exact(p);
}

#[test]
fn position_loop_with_its_speed_limit() {
    for (ki, kd, limit) in [
        (0.0, 0.0, f64::INFINITY),
        (5.0, 0.0, 60.0),
        (5.0, 0.02, 150.0),
    ] {
        let mut p = params(ControlMode::Position, Compensation::DobRtob);
        p.position_pid = PidParams {
            kp: 10.0,
            ki,
            kd,
            derivative_filter: 1e-3,
            integral_limit: 30.0,
        };
        p.speed_limit = limit;
        assert_f64_exact(p);
    }
}

fn q_scaling() -> Scaling {
    Scaling::from_ranges(3000.0 * TAU / 60.0, 100.0 * TAU, CURRENT_LIMIT, 0.134).unwrap()
}

#[test]
fn q24_and_f32_follow_the_same_equations_in_scaled_units() {
    // Q7.24 rounds every product to 6e-8 of a range: the parts stay within
    // 0.1 % of their largest value (a wrong scale factor is off by 100 %).
    let mut p = params(ControlMode::Position, Compensation::DobRtob);
    p.position_pid = PidParams {
        kp: 10.0,
        ki: 0.0,
        kd: 0.0,
        derivative_filter: 0.0,
        integral_limit: 30.0,
    };
    p.speed_limit = 60.0;
    p.reaction_cutoff = Some(100.0);
    p.velocity_pid.kd = 1e-6;
    for scaling in [
        q_scaling(),
        Scaling {
            omega: 2.0,
            theta: 3.0,
            current: 0.5,
            torque: 0.1,
        },
    ] {
        let gap = worst_gap::<Q24>(p, scaling, 3000);
        assert!(gap.iter().all(|&g| g < 1e-3), "{scaling:?} {gap:?}");
        let gap = worst_gap::<f32>(p, scaling, 3000);
        assert!(gap.iter().all(|&g| g < 1e-3), "f32 {scaling:?} {gap:?}");
    }
}

#[test]
fn the_speed_limit_is_kept_in_q24_units() {
    let mut p = params(ControlMode::Position, Compensation::None);
    p.speed_limit = 50.0;
    let c = ControllerConfig::<Q24>::new_scaled(&p, TS, q_scaling()).unwrap();
    let mut s = ControllerState::default();
    for theta_ref in [300.0, -300.0] {
        let out = c.output_to_si(&c.step(&mut s, &c.input_from_si(0.0, 0.0, 0.0, theta_ref)));
        assert!(
            (out.omega_ref - 50.0f64.copysign(theta_ref)).abs() < 1e-5,
            "{out:?}"
        );
    }
}
