//! The metrics' per-sample terms ([`Running`]) in `Lanes<4>` against each
//! lane's own `Running<f64>` (what [`crate::Accumulator::record`] takes),
//! bit for bit, and the excess against its definition
//! `max(if r > 0 { off } else { -off })`, over samples that include
//! signed zeros, NaN, infinities and both signs of the reference.
#![allow(clippy::indexing_slicing)] // test code may panic

use stribeck_core::Lanes;

use super::{direction, Running};

const LANES: usize = 4;

/// Samples of a lane: a sweep with exact zeros, -0, a NaN and an infinity.
fn sample(k: usize, l: usize) -> [f64; 3] {
    let x = (k as f64 * 0.37 + l as f64).sin() * 20.0;
    match (k + 3 * l) % 17 {
        0 => [0.0, -0.0, 0.0],
        1 => [-0.0, 0.0, -0.0],
        2 => [f64::NAN, x, -x],
        3 => [x, f64::NAN, f64::INFINITY],
        _ => [x, 0.1 * x - 0.3, -0.05 * x],
    }
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

#[test]
fn lanes_take_each_lanes_scalar_terms_bit_for_bit() {
    // a positive, a negative and a tiny reference, and one that stays at -0
    let r = [10.0, -7.5, 1e-300, -0.0];
    let band = r.map(|r: f64| 0.02 * r.abs());
    let mut lanes = Running::new(Lanes::splat(f64::NEG_INFINITY));
    let mut each = [Running::new(f64::NEG_INFINITY); LANES];
    let mut excess = [f64::NEG_INFINITY; LANES];
    for k in 0..500 {
        let s: [[f64; 3]; LANES] = core::array::from_fn(|l| sample(k, l));
        let at = |i: usize| Lanes(s.map(|x| x[i]));
        lanes.record(at(0), at(1), at(2));
        let sign = Lanes(r.map(direction));
        let outside = lanes.track(at(0), Lanes(r), sign, Lanes(band));
        for (l, e) in each.iter_mut().enumerate() {
            let [omega, error, current] = s[l];
            e.record(omega, error, current);
            let out = e.track(omega, r[l], direction(r[l]), band[l]);
            assert_eq!(outside.get(l), out, "step {k} lane {l}");
            // the definition, with f64::max (which a NaN leaves as it is)
            let off = omega - r[l];
            excess[l] = excess[l].max(if r[l] > 0.0 { off } else { -off });
        }
    }
    for (l, e) in each.iter().enumerate() {
        let pairs = [
            (lanes.peak_omega.0[l], e.peak_omega),
            (lanes.error_squares.0[l], e.error_squares),
            (lanes.rtob_peak.0[l], e.rtob_peak),
            (lanes.peak_current.0[l], e.peak_current),
            (lanes.excess.0[l], e.excess),
        ];
        for (i, (a, b)) in pairs.iter().enumerate() {
            assert!(same(*a, *b), "lane {l} term {i}: {a:e} vs {b:e}");
        }
        assert_eq!(e.excess, excess[l], "lane {l}");
        // a NaN sample was met and left the peaks finite
        assert!(e.peak_omega.is_finite() && e.peak_current.is_infinite());
    }
}
