//! Q7.24's half of the `Scalar` contract, each method against its definition
//! in exact integer arithmetic (i128) over edge and random bit patterns: the
//! clamps, the accumulator's range test, the integrator's memory and the
//! unit gains. Mutation testing found these reached by no test on their own
//! (issue 11): the controller tests pass through them only at the values a
//! loop happens to produce.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)] // test code may panic

use stribeck_core::fixed::{FixedAcc, FixedIntegral};
use stribeck_core::{Number, Scalar, Q24};

const ONE: i64 = 1 << 24;

/// Edge values of the format and a fixed pseudo-random spread.
fn samples() -> Vec<i32> {
    let mut out = vec![i32::MIN, i32::MIN + 1, -1, 0, 1, i32::MAX - 1, i32::MAX];
    out.extend([ONE as i32, -(ONE as i32), ONE as i32 - 1, 1 - ONE as i32]);
    let mut seed = 0x9e37_79b9_u32;
    for _ in 0..200 {
        seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        out.push(seed as i32 >> (seed % 24));
    }
    out
}

fn q(bits: i32) -> Q24 {
    Q24::from_bits(bits)
}

#[test]
fn clamps_and_the_signal_range_are_their_definitions() {
    let xs = samples();
    for &x in &xs {
        // every i32 is inside the signal range: nothing to saturate
        assert!(q(x).is_ordinary());
        assert_eq!(q(x).saturate_signal(), q(x));
        for &bound in xs.iter().step_by(7) {
            let (lo, hi) = (bound.min(-bound.saturating_abs()), bound.saturating_abs());
            assert_eq!(
                q(x).clamp_to(q(lo), q(hi)),
                q(x.clamp(lo, hi)),
                "{x} in [{lo}, {hi}]"
            );
        }
    }
}

#[test]
fn acc_within_is_the_closed_interval() {
    let limits = [0, 1, ONE as i32, i32::MAX / 2, i32::MAX];
    for &limit in &limits {
        let l = limit as i64;
        let sums = [
            -l - 1,
            -l,
            -l + 1,
            0,
            l - 1,
            l,
            l + 1,
            i64::MIN / 4,
            i64::MAX / 4,
            3 * l,
        ];
        for sum in sums {
            let inside = (-l..=l).contains(&sum);
            assert_eq!(
                Q24::acc_within(FixedAcc(sum), q(limit)),
                inside,
                "{sum} within {limit}"
            );
        }
    }
}

#[test]
fn the_integrator_memory_holds_a_value_exactly() {
    for x in samples() {
        let memory = Q24::integral_from(q(x));
        assert_eq!(memory, FixedIntegral((x as i64) << 24), "{x}");
        assert_eq!(Q24::integral_value(memory), q(x));
    }
}

#[test]
fn a_unit_gain_outside_its_range_acts_as_the_nearest_inside_it() {
    // |c| < 1 is the contract; c = 1 or -1 (or beyond) is held at 1 - 2^-24.
    for (outside, inside) in [(ONE, ONE - 1), (-ONE, 1 - ONE), (3 * ONE, ONE - 1)] {
        let (a, b) = (
            Q24::unit_gain(q(outside as i32)),
            Q24::unit_gain(q(inside as i32)),
        );
        for x in samples() {
            let y = q(x / 3);
            assert_eq!(
                Q24::filter_pair(a, q(x), b, y),
                Q24::filter_pair(b, q(x), b, y),
                "{outside} at x = {x}"
            );
        }
    }
}

#[test]
fn a_table_index_scale_keeps_31_bits_of_its_factor_within_the_format() {
    let value = |scale: f64| Q24::index_scale_value(Q24::index_scale(scale));
    // exact where the factor is a power of two or an integer below 2^31
    for scale in [1.0, 0.5, 2f64.powi(-20), 84.0, (1u64 << 30) as f64] {
        assert_eq!(value(scale), scale, "{scale}");
    }
    // otherwise within half an LSB of a 31-bit multiplier
    for scale in [84.353_31, 0.1, 1e-6, 3.0e-9, 1234.567] {
        let relative = (value(scale) / scale - 1.0).abs();
        assert!(relative <= 2f64.powi(-30), "{scale}: {relative:e}");
    }
    // the multiplier stays below 2^31, and at most 62 fraction bits
    assert_eq!(value(2f64.powi(40)), 2f64.powi(31) - 1.0);
    assert_eq!(
        value(2f64.powi(-63)),
        2f64.powi(-62),
        "round half away at 62 bits"
    );
    // what cannot be a factor is none
    for bad in [0.0, -1.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
        assert_eq!(value(bad), 0.0, "{bad}");
    }
}
