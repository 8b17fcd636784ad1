//! The controller's parts against closed forms: each low-pass
//! discretisation, the Stribeck curve of any exponent in any units, and
//! the Q7.24 constants.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)] // test code may panic

use stribeck_core::friction::{FrictionRole, STRIBECK_TABLE};
use stribeck_core::lowpass::{coefficients, MIN_CUTOFF_TIMES_PERIOD};
use stribeck_core::presets::table1_controller;
use stribeck_core::*;

/// The table of `lowpass.rs`'s docs, for `x = g ts`.
fn closed_form(method: Method, x: f64) -> (f64, f64, f64) {
    match method {
        Method::Zoh => ((-x).exp(), 0.0, 1.0 - (-x).exp()),
        Method::Bilinear => ((2.0 - x) / (2.0 + x), x / (2.0 + x), x / (2.0 + x)),
        Method::BackwardDiff => (1.0 / (1.0 + x), x / (1.0 + x), 0.0),
    }
}

const METHODS: [Method; 3] = [Method::Zoh, Method::Bilinear, Method::BackwardDiff];

#[test]
fn each_low_pass_is_its_difference_equation() {
    for method in METHODS {
        for (g, ts) in [(100.0, 1e-3), (150.0, 1e-4), (1.0, 1e-6)] {
            let (a, b0, b1) = closed_form(method, g * ts);
            let got = coefficients("g", g, ts, method).unwrap();
            let close = |x: f64, y: f64| (x - y).abs() <= 1e-15 * (1.0 + y.abs());
            assert!(
                close(got.0, a) && close(got.1, b0) && close(got.2, b1),
                "{method:?} {got:?}"
            );
            let lp = LowpassConfig::<f64>::new("g", g, ts, method).unwrap();
            let (mut state, mut y, mut u_prev) = (LowpassState::default(), 0.0, 0.0);
            let input: Vec<f64> = (0..200)
                .map(|k| ((k * 37 % 11) as f64 - 5.0) * 0.3)
                .collect();
            let mut block = vec![0.0; input.len()];
            lp.block(&mut LowpassState::default(), &input, &mut block);
            for (k, &u) in input.iter().enumerate() {
                y = a * y + b0 * u + b1 * u_prev;
                u_prev = u;
                let got = lp.step(&mut state, u);
                assert!((got - y).abs() < 1e-13, "{method:?} k={k}: {got} vs {y}");
                assert_eq!(block[k], got);
            }
            state.reset();
            assert_eq!(state, LowpassState::default());
        }
    }
}

#[test]
fn each_method_has_its_range_and_its_name() {
    for (method, top, name) in [
        (Method::Zoh, 1.0, "zoh"),
        (Method::Bilinear, 1.0, "bilinear"),
        (Method::BackwardDiff, 0.2, "backward_diff"),
    ] {
        assert_eq!(method.max_cutoff_times_period(), top);
        assert_eq!(Method::parse(name), Some(method));
        let text = method.range_text();
        assert!(
            text.contains(name) && text.contains(&format!("{top}]")),
            "{text}"
        );
        // both ends are inside, a step beyond either is refused, naming the cutoff
        for x in [MIN_CUTOFF_TIMES_PERIOD, top] {
            assert!(
                coefficients("g", x / 1e-4, 1e-4, method).is_ok(),
                "{method:?} {x}"
            );
        }
        for x in [0.99 * MIN_CUTOFF_TIMES_PERIOD, 1.01 * top] {
            let e = coefficients("observer.cutoff", x / 1e-4, 1e-4, method).unwrap_err();
            assert_eq!((e.parameter, e.allowed), ("observer.cutoff", text));
        }
    }
    assert_eq!(Method::parse("exact"), Some(Method::Zoh));
    assert_eq!(Method::parse("tustin"), Some(Method::Bilinear));
    assert_eq!(Method::parse("euler"), None);
    assert_eq!(Method::default(), Method::Zoh);
}

#[test]
fn observers_of_every_method_are_their_difference_equation() {
    let (jn, ktn, g, ts) = (9.1e-5, 0.134, 300.0, 1e-4);
    for method in METHODS {
        let params = ObserverParams {
            nominal_inertia: jn,
            nominal_torque_constant: ktn,
            cutoff: g,
            method,
        };
        let dob = DobConfig::<f64>::new(&params, ts, "observer.cutoff").unwrap();
        let (a, b0, b1) = closed_form(method, g * ts);
        // zoh: the filter without its own delay, on the exact pseudo-derivative gain
        let (b_now, b_prev, c) = match method {
            Method::Zoh => (b1, 0.0, jn * (g * ts).exp_m1() / ts),
            _ => (b0, b1, jn * g),
        };
        assert_eq!(dob.uses_previous_input, method == Method::Bilinear);
        let current: Vec<f64> = (0..300).map(|k| 0.5 * ((k % 7) as f64 - 3.0)).collect();
        let omega: Vec<f64> = (0..300).map(|k| 10.0 * (k as f64 * 0.05).sin()).collect();
        let mut out = vec![0.0; 300];
        dob.block(&mut DobState::default(), &current, &omega, &mut out);
        let (mut y, mut u_prev, mut i_prev) = (0.0, 0.0, 0.0);
        for k in 0..300 {
            let u = ktn * i_prev + c * omega[k];
            y = a * y + b_now * u + b_prev * u_prev;
            u_prev = u;
            i_prev = current[k];
            let want = y - c * omega[k];
            assert!(
                (out[k] - want).abs() < 1e-12,
                "{method:?} k={k}: {} vs {want}",
                out[k]
            );
        }
    }
}

#[test]
fn q24_constants_are_the_format() {
    assert_eq!(Q24::resolution(), 2f64.powi(-24));
    assert_eq!(Q24::max_value(), (2f64.powi(31) - 1.0) / 2f64.powi(24));
    assert_eq!(Fixed::<16>::resolution(), 2f64.powi(-16));
    assert_eq!(Fixed::<16>::max_value(), (2f64.powi(31) - 1.0) / 65536.0);
    assert_eq!(Q24::from_f64(Q24::max_value()).to_bits(), i32::MAX);
    assert_eq!(Q24::from_f64(Q24::resolution()).to_bits(), 1);
}

fn stribeck(exponent: f64) -> FrictionParams {
    let d = DirectionFriction {
        coulomb: 0.004,
        breakaway: 0.007,
        viscous: 3e-5,
    };
    FrictionParams {
        positive: d,
        negative: DirectionFriction {
            coulomb: 0.002,
            breakaway: 0.005,
            viscous: 1e-5,
        },
        stribeck_velocity: 2.5,
        stribeck_exponent: exponent,
        lugre: None,
    }
}

/// `g(w) = Tc + (Ts - Tc) exp(-|w/ws|^delta)` of the direction of `w`, written out.
fn magnitude(p: &FrictionParams, w: f64) -> f64 {
    let d = if w >= 0.0 { &p.positive } else { &p.negative };
    let shape = (-(w.abs() / p.stribeck_velocity).powf(p.stribeck_exponent)).exp();
    d.coulomb + (d.breakaway - d.coulomb) * shape
}

/// `F(w) = g(w) sgn(w) + B w`.
fn law(p: &FrictionParams, w: f64) -> f64 {
    magnitude(p, w) * w.signum() + p.direction(w).viscous * w
}

const SPEEDS: [f64; 12] = [
    -40.0, -6.0, -3.1, -1.7, -0.4, -0.15, 0.15, 0.3, 1.2, 2.5, 4.4, 30.0,
];

#[test]
fn stribeck_curves_of_any_exponent() {
    for exponent in [0.5, 1.0, 1.5, 2.0, 3.3, 4.0] {
        let p = stribeck(exponent);
        p.validate(FrictionRole::Plant).unwrap();
        for w in SPEEDS {
            let shape = (-(w.abs() / 2.5).powf(exponent)).exp();
            assert!(
                (p.stribeck_shape(w) - shape).abs() < 1e-15,
                "delta={exponent} w={w}"
            );
            assert!((p.torque(w) - law(&p, w)).abs() < 1e-15);
            assert!((p.stribeck_magnitude(w) - magnitude(&p, w)).abs() < 1e-15);
        }
    }
    for bad in [0.49, 4.01, f64::NAN] {
        let e = stribeck(bad).validate(FrictionRole::Model).unwrap_err();
        assert_eq!(e.parameter, "friction_model.stribeck_exponent");
    }
}

/// The model in the units of `scaling` and number type `T` against the
/// law with `sgn` replaced by the ramp `sat(w/eps)`, beyond the table's error.
fn model_error<T: Scalar>(exponent: f64, scaling: &Scaling) -> f64 {
    let p = stribeck(exponent);
    let eps = 0.1;
    let m = FrictionModel::<T>::new_scaled(&p, eps, scaling).unwrap();
    assert!(m.has_stribeck && STRIBECK_TABLE == 257);
    // 257 points resolve the shape to 0.1 % but for the cusp of delta < 1 at 0
    let table = if exponent < 1.0 { 0.15 } else { 1e-3 };
    assert!(
        m.stribeck_error() < table,
        "delta={exponent}: {}",
        m.stribeck_error()
    );
    let mut worst: f64 = -1.0;
    for w in SPEEDS.into_iter().chain([-0.06, 0.0, 0.03, 0.08]) {
        let got = m.torque(T::from_f64(w / scaling.omega)).to_f64() * scaling.torque;
        let d = p.direction(w);
        let want = (w / eps).clamp(-1.0, 1.0) * magnitude(&p, w) + d.viscous * w;
        let allowed = 1.05 * m.stribeck_error() * (d.breakaway - d.coulomb);
        worst = worst.max((got - want).abs() - allowed);
    }
    worst
}

#[test]
fn stribeck_models_in_scaled_and_fixed_point_units() {
    let q = Scaling::from_ranges(314.0, 628.0, 2.0, 0.134).unwrap();
    let odd = Scaling {
        omega: 3.0,
        theta: 1.0,
        current: 0.7,
        torque: 0.02,
    };
    for exponent in [0.5, 1.3, 2.0, 4.0] {
        assert!(
            model_error::<f64>(exponent, &Scaling::SI) <= 1e-12,
            "f64 delta={exponent}"
        );
        assert!(
            model_error::<f64>(exponent, &odd) <= 1e-12,
            "f64 odd delta={exponent}"
        );
        // Q7.24 rounds the speed, the table and its index scale: within
        // 1e-6 N*m more (the bump is 3e-3 N*m, a wrong unit is off by all of it)
        let e = model_error::<Q24>(exponent, &q);
        assert!(e <= 1e-6, "q24 delta={exponent}: {e}");
        let e = model_error::<f32>(exponent, &odd);
        assert!(e <= 1e-8, "f32 delta={exponent}: {e}");
    }
}

#[test]
fn reset_returns_every_state_to_rest() {
    let p = table1_controller(ControlMode::Position, Compensation::DobRtob);
    let c = ControllerConfig::<f64>::new(&p, 1e-4).unwrap();
    let mut s = ControllerState::default();
    for k in 0..50 {
        let x = ControllerInput {
            omega: k as f64,
            theta: 0.1,
            omega_ref: 5.0,
            theta_ref: 1.0,
        };
        c.step(&mut s, &x);
    }
    let (mut pid, mut dob) = (s.velocity_pid, s.dob);
    assert!(pid != PidState::default() && dob != DobState::default());
    pid.reset();
    dob.reset();
    s.reset();
    assert_eq!((pid, dob), (PidState::default(), DobState::default()));
    assert_eq!(s, ControllerState::default());
}

/// The LuGre law of the plant, written out from its docs (Canudas de Wit et
/// al. 1995): `dz/dt = w - s0 |w| z / g(w)`, `F = s0 z + s1 dz/dt + B w`.
#[test]
fn lugre_bristle_rate_and_torque_are_the_1995_law() {
    let bristles = Lugre {
        bristle_stiffness: 65.0,
        bristle_damping: 0.0769,
    };
    let p = FrictionParams {
        lugre: Some(bristles),
        ..stribeck(2.0)
    };
    for w in SPEEDS.into_iter().chain([0.0]) {
        for z in [-3e-4, -1e-5, 0.0, 2e-6, 1e-4] {
            let rate = w - 65.0 * w.abs() * z / magnitude(&p, w);
            let torque = 65.0 * z + 0.0769 * rate + p.direction(w).viscous * w;
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-9);
            let got = bristles.bristle_rate(&p, w, z);
            assert!(close(got, rate), "dz/dt at w {w}, z {z}: {got} vs {rate}");
            let got = bristles.torque(&p, w, z);
            assert!(close(got, torque), "F at w {w}, z {z}: {got} vs {torque}");
        }
    }
    // In steady sliding the bristles give the static curve back.
    for w in SPEEDS {
        let z = magnitude(&p, w) * w.signum() / 65.0;
        assert!(bristles.bristle_rate(&p, w, z).abs() <= 1e-12 * w.abs());
        assert!((bristles.torque(&p, w, z) - law(&p, w)).abs() <= 1e-12 * law(&p, w).abs());
    }
}

#[test]
fn a_stribeck_bump_in_either_direction_is_seen_and_none_is_not() {
    let flat = FrictionParams::coulomb_viscous(0.004, 2e-5);
    assert!(!flat.has_stribeck(), "Ts = Tc both ways");
    for positive in [true, false] {
        let mut p = flat;
        let d = if positive {
            &mut p.positive
        } else {
            &mut p.negative
        };
        d.breakaway = 1.2 * d.coulomb;
        assert!(
            p.has_stribeck(),
            "Ts > Tc in the {} direction only",
            if positive { "positive" } else { "negative" }
        );
    }
}

#[test]
fn an_integrator_gain_keeps_every_fraction_bit_its_mantissa_holds() {
    use stribeck_core::fixed::FixedGain;
    // A mantissa of exactly i32::MAX fits: the gain keeps all 24 extra bits.
    let edge = i32::MAX as f64 / 2f64.powi(48);
    let g = FixedGain::<24>::from_f64(edge);
    assert_eq!((g.mantissa, g.shift), (i32::MAX, 24));
    assert_eq!(g.to_f64(), edge);
    // One LSB of the mantissa more does not fit: one extra bit fewer.
    let over = FixedGain::<24>::from_f64((i32::MAX as f64 + 1.0) / 2f64.powi(48));
    assert_eq!((over.mantissa, over.shift), (1 << 30, 23));
}

#[test]
fn a_fixed_point_value_prints_its_format_and_value() {
    assert_eq!(format!("{:?}", Q24::from_f64(-0.75)), "Q7.24(-0.75)");
    assert_eq!(format!("{:?}", Fixed::<16>::from_f64(2.5)), "Q15.16(2.5)");
}
