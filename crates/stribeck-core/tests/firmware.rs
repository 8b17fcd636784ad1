//! The firmware example (`examples/firmware.rs`), checked: the pulse keeps its
//! speed, a config swap between ticks does not bump the command, and the
//! tick's integer path (counter wrap, count scaling) is exact.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)] // test code may panic

#[allow(dead_code)] // the example's `main` and printing helpers
#[path = "../examples/firmware.rs"]
mod firmware;

use firmware::*;
use stribeck_core::{ControlMode, Scalar, Q24};

#[test]
fn a_pulse_leaves_the_rotor_at_nearly_impulse_over_inertia() {
    let run = pulse_scenario(5000).unwrap();
    // The ideal plant keeps 97.4 %; encoder resolution at breakaway (no speed
    // reading until the rotor moves a count per period), the current loop and
    // the one-sample delay cost a few percent more.
    let ratio = run.final_speed / run.expected;
    assert!((0.90..1.0).contains(&ratio), "{run:?}");
    assert!(
        (run.measured_speed - run.final_speed).abs() < 0.05,
        "{run:?}"
    );
}

#[test]
fn swapping_the_pid_between_ticks_does_not_bump_the_command() {
    let run = swap_scenario().unwrap();
    let step = (run.around_swap.1 - run.around_swap.0).abs();
    // The swap's own effect is Delta Kp * e of one tick: a few mA.
    assert!(
        (run.around_swap.1 - run.unswapped_command).abs() < 0.01,
        "{run:?}"
    );
    // The swap tick's step is no larger than the encoder jitter of the ticks
    // around it, under either config ...
    assert!(
        step <= run.largest_change_before.max(run.largest_change_after),
        "{run:?}"
    );
    // ... unlike a swap that would start from a fresh state (the load's
    // integral and the observers lost).
    assert!(
        (run.reset_command - run.around_swap.0).abs() > 4.0 * step,
        "{run:?}"
    );
    assert!((run.speed.1 - 20.0).abs() < 0.1, "{run:?}");
}

/// A counter that returns the given readings, then holds the last.
struct Readings<'a>(&'a [u32]);

impl Encoder for Readings<'_> {
    fn counts(&mut self) -> u32 {
        let (first, rest) = self.0.split_first().unwrap();
        if !rest.is_empty() {
            self.0 = rest;
        }
        *first
    }
}

struct Sink;

impl CurrentDriver for Sink {
    fn set_current(&mut self, _: Q24) {}
}

#[test]
fn the_tick_reads_speed_across_the_counter_wrap() {
    let params = drive_params(ControlMode::Velocity, velocity_pid(100.0, 20.0));
    let readings = [u32::MAX - 5, 10, 10];
    let mut drive = Drive::start(Readings(&readings), Sink, &params).unwrap();
    // 16 counts in one period, in per-unit speed: exactly 16 * 25600 bits
    // (2*pi/2^17 rad per count / 1e-4 s / (3000 rpm) = 25600 * 2^-24).
    let scale =
        CountScale::new(core::f64::consts::TAU / 131072.0 / 1e-4 / (100.0 * core::f64::consts::PI))
            .unwrap();
    assert_eq!(scale.apply(16).to_bits(), 16 * 25600);
    assert_eq!(scale.apply(-16).to_bits(), -16 * 25600);
    assert_eq!(scale.apply(i32::MAX).to_bits(), i32::MAX, "saturates");
    let positive = drive.tick();
    assert!(
        positive.to_f64() < 0.0,
        "16 counts forward with no reference: brake"
    );
    let held = drive.tick();
    assert!(
        held.to_f64() > positive.to_f64(),
        "no motion, no proportional part"
    );
}

#[test]
fn a_config_in_other_units_is_refused() {
    let params = drive_params(ControlMode::Velocity, velocity_pid(100.0, 20.0));
    let mut drive = Drive::start(Readings(&[0]), Sink, &params).unwrap();
    let mut other = params;
    other.max_angle *= 2.0;
    let scaling = Drive::<Readings, Sink>::scaling(&other).unwrap();
    let config =
        stribeck_core::ControllerConfig::new_scaled(&other.controller, TS, scaling).unwrap();
    assert_eq!(drive.configure(config).unwrap_err().parameter, "scaling");
}

#[test]
fn count_scales_round_to_the_nearest_bit() {
    for per_count in [1.28 * 2f64.powi(-24), 1e-3, 0.37, 3.0e-9] {
        let scale = CountScale::new(per_count).unwrap();
        assert!((scale.per_count() - per_count).abs() <= per_count * 2f64.powi(-30));
        for counts in [1, 7, -3, 1000, -123_456, 10_000_000] {
            let exact = counts as f64 * per_count * 2f64.powi(24);
            let got = scale.apply(counts).to_bits() as f64;
            if exact.abs() < i32::MAX as f64 {
                assert!(
                    (got - exact).abs() <= 0.5 + exact.abs() * 2f64.powi(-30),
                    "{per_count} {counts}"
                );
            }
        }
    }
    assert!(CountScale::new(0.0).is_none());
    assert!(CountScale::new(f64::NAN).is_none());
    assert!(CountScale::new(200.0).is_none());
}
