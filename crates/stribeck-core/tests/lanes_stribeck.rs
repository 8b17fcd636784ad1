//! The controller's friction model with its Stribeck bump in `Lanes<4>`
//! (`StribeckModel::lanes`, one table per lane), gathered from four
//! `FrictionModel<f64>`s of different Stribeck velocities, exponents and
//! magnitudes per direction, against each lane's own
//! `FrictionModel::<f64>::torque` (the oracle), bit for bit: over speeds
//! from the zero-speed band to beyond each table's end, the grid points
//! themselves, signed zeros, infinities and NaN; with every lane bumped,
//! some lanes without a bump (their Coulomb + viscous bits, a Coulomb
//! friction of -0 included), and none. It needs no SIMD CPU.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)] // test code may panic

use stribeck_core::friction::{StribeckModel, STRIBECK_TABLE};
use stribeck_core::interpolant::{LaneTables, Table};
use stribeck_core::{DirectionFriction, FrictionModel, FrictionParams, Lanes};

/// A small LCG in [0, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn between(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

const LANES: usize = 4;

/// Lane `l`'s model: Stribeck velocities decades apart, exponents across
/// [0.5, 4], `Ts > Tc` of its own per direction unless `flat` (and then, in
/// lane 3, a Coulomb friction of -0).
fn model(l: usize, flat: bool, rng: &mut Rng) -> FrictionModel<f64> {
    let coulomb = if flat && l == 3 {
        -0.0
    } else {
        0.004 * rng.between(0.5, 1.5)
    };
    let mut direction = |coulomb: f64| {
        let breakaway = if flat {
            coulomb
        } else {
            coulomb * rng.between(1.05, 3.0)
        };
        DirectionFriction {
            coulomb,
            breakaway,
            viscous: 2e-5 * rng.between(0.5, 2.0),
        }
    };
    let positive = direction(coulomb);
    let negative = direction(0.7 * coulomb);
    let params = FrictionParams {
        positive,
        negative,
        stribeck_velocity: [0.02, 0.7, 5.0, 150.0][l] * rng.between(0.8, 1.25),
        stribeck_exponent: [0.5, 1.0 + rng.next(), 2.0, 4.0][l],
        lugre: None,
    };
    FrictionModel::new(&params, 0.05 * rng.between(0.5, 2.0)).unwrap()
}

/// Speeds for lane `l` of `m`: the special values, the zero-speed band, the
/// grid points of its table and between them, and beyond its end, both ways.
fn speeds(m: &FrictionModel<f64>, rng: &mut Rng) -> Vec<f64> {
    let mut w = vec![
        0.0,
        -0.0,
        f64::MIN_POSITIVE,
        -5e-324,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        -f64::NAN,
        f64::MAX,
        -f64::MAX,
        1e300,
    ];
    let grid = 1.0 / m.shape.scale; // a table interval, rad/s
    let end = grid * (STRIBECK_TABLE - 1) as f64;
    for i in 0..STRIBECK_TABLE + 3 {
        let at = grid * i as f64;
        w.extend([at, -at, at + 0.5 * grid, -(at + 0.3 * grid)]);
    }
    for _ in 0..2000 {
        // log-uniform from far inside the zero-speed band to 100 x the end
        let magnitude = (end * 1e-6) * (1e8f64).powf(rng.next());
        w.push(if rng.next() < 0.5 {
            magnitude
        } else {
            -magnitude
        });
    }
    w.extend([end, -end, end * (1.0 + 1e-15), end * (1.0 - 1e-15)]);
    w
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

/// Every speed of every lane, the other lanes at speeds of their own, so a
/// lane's index is never another's.
fn lanes_equal_each_lanes_model(flat: [bool; LANES], seed: u64) {
    let mut rng = Rng(seed);
    let models: [FrictionModel<f64>; LANES] = core::array::from_fn(|l| model(l, flat[l], &mut rng));
    for (m, flat) in models.iter().zip(flat) {
        assert_eq!(m.has_stribeck, !flat);
    }
    let each = models.each_ref();
    let lanes = StribeckModel::lanes(&each);
    let tables = LaneTables::new(each.map(|m| &m.shape));
    let per_lane: [Vec<f64>; LANES] = core::array::from_fn(|l| speeds(&models[l], &mut rng));
    let longest = per_lane.iter().map(Vec::len).max().unwrap();
    for k in 0..longest {
        // lane l takes its k-th speed; the shorter lists wrap around
        let w: [f64; LANES] =
            core::array::from_fn(|l| per_lane[l][(k * (l + 1)) % per_lane[l].len()]);
        let torque = lanes.torque(Lanes(w));
        let shape = tables.at(Lanes(w));
        for l in 0..LANES {
            let want = models[l].torque(w[l]);
            assert!(
                same(torque.0[l], want),
                "flat {flat:?}, lane {l}, omega {:e}: lanes {:e}, scalar {want:e}",
                w[l],
                torque.0[l]
            );
            let phi = models[l].shape.at(w[l]);
            assert!(
                same(shape.0[l], phi),
                "lane {l} table at {:e}: lanes {:e}, scalar {phi:e}",
                w[l],
                shape.0[l]
            );
        }
    }
}

#[test]
fn the_lane_stribeck_model_is_each_lanes_model_bit_for_bit() {
    for (seed, flat) in [
        (1, [false; LANES]),
        (2, [false; LANES]),
        (3, [false, true, false, true]),
        (4, [true, false, false, false]),
        (5, [true; LANES]),
    ] {
        lanes_equal_each_lanes_model(flat, seed);
    }
}

/// `LaneTables::at` of tables that end on a value other than 0 and start on
/// -0, each lane's grid its own, against each lane's `Table::at`: at and
/// between the grid points, at the end exactly and beyond, and the special
/// values.
#[test]
fn lane_tables_are_each_lanes_table_bit_for_bit() {
    let mut rng = Rng(11);
    let tables: [Table<f64, 9>; LANES] = core::array::from_fn(|l| {
        let x_end = [0.3, 1.0, 7.0, 1e3][l];
        let f = move |x: f64| {
            if x == 0.0 {
                -0.0
            } else {
                2.0 + (x / x_end).sin()
            }
        };
        Table::sample(f, x_end, 1.0, None).unwrap()
    });
    assert!(tables
        .iter()
        .all(|t| t.values[0].to_bits() == (-0.0f64).to_bits()));
    let lanes = LaneTables::new(tables.each_ref());
    let xs: [Vec<f64>; LANES] = core::array::from_fn(|l| {
        let grid = 1.0 / tables[l].scale;
        let mut x = vec![0.0, -0.0, f64::NAN, f64::INFINITY, -1.0, 1e300, 5e-324];
        for i in 0..12 {
            let at = grid * i as f64;
            x.extend([at, at * (1.0 - 1e-16), at * (1.0 + 1e-16), at + 0.5 * grid]);
        }
        x.extend((0..500).map(|_| grid * 10.0 * rng.next()));
        x
    });
    for k in 0..xs.iter().map(Vec::len).max().unwrap() {
        let x: [f64; LANES] = core::array::from_fn(|l| xs[l][(k * (l + 3)) % xs[l].len()]);
        let got = lanes.at(Lanes(x));
        for l in 0..LANES {
            let want = tables[l].at(x[l]);
            assert!(
                same(got.0[l], want),
                "lane {l} at {:e}: lanes {:e}, scalar {want:e}",
                x[l],
                got.0[l]
            );
        }
    }
}
