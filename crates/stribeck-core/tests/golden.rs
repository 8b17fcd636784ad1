//! Golden vectors: the Q7.24 and f32 controllers reproduce committed outputs bit for bit.
//!
//! `tests/golden/inputs.txt` holds the controller's parameters (`key = value`,
//! SI units) and 3000 input rows; `q24.txt` and `f32.txt` the outputs
//! `current i d tau_dis_hat tau_ext_hat` as raw `i32` bits and `f32` bit
//! patterns. They are written only by `tests/golden/regenerate.py` (through the
//! Python package) and checked here and by `tests/test_golden.py` the same way:
//! config from the parameter lines, inputs converted by
//! [`ControllerConfig::input_from_si`], one [`ControllerConfig::step`] per row.
//! The Q config is `new_scaled` with [`Scaling::from_ranges`]`(ranges.speed,
//! ranges.position, current_limit, observer.nominal_torque_constant)`, as
//! `precision="q"` builds it.
//!
//! A failure means the controller's arithmetic changed: if that was meant,
//! regenerate and say so in the commit; if not, it is a bug.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)] // test code may panic

use std::collections::BTreeMap;

use stribeck_core::*;

/// One set of vectors: a folder of `tests/golden/` with its three files.
struct Case {
    name: &'static str,
    inputs: &'static str,
    q24: &'static str,
    f32: &'static str,
}

macro_rules! case {
    ($name:literal, $dir:literal) => {
        Case {
            name: $name,
            inputs: include_str!(concat!("golden/", $dir, "inputs.txt")),
            q24: include_str!(concat!("golden/", $dir, "q24.txt")),
            f32: include_str!(concat!("golden/", $dir, "f32.txt")),
        }
    };
}

/// The paper's controller, and the low-speed extensions (regenerate.py's `CASES`).
const CASES: [Case; 3] = [
    case!("paper", ""),
    case!("low_speed_demand", "low_speed_demand/"),
    case!("low_speed_lugre", "low_speed_lugre/"),
];

const PAPER: &Case = &CASES[0];

const COLUMNS: &str = "current i d tau_dis_hat tau_ext_hat";

/// The parameter lines and the `(omega, omega_ref)` rows of `inputs.txt`.
struct Golden {
    params: BTreeMap<String, String>,
    rows: Vec<(f64, f64)>,
}

fn data_lines(text: &str) -> impl Iterator<Item = &str> {
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
}

impl Golden {
    fn load(case: &Case) -> Self {
        let mut params = BTreeMap::new();
        let mut rows = Vec::new();
        for line in data_lines(case.inputs) {
            if line == "omega omega_ref" {
                continue;
            }
            if let Some((key, value)) = line.split_once('=') {
                params.insert(key.trim().to_owned(), value.trim().to_owned());
            } else {
                let mut v = line.split_whitespace().map(|s| s.parse::<f64>().unwrap());
                rows.push((v.next().unwrap(), v.next().unwrap()));
            }
        }
        Self { params, rows }
    }

    fn text(&self, key: &str) -> &str {
        self.params
            .get(key)
            .unwrap_or_else(|| panic!("inputs.txt has no parameter {key}"))
    }

    fn optional(&self, key: &str) -> Option<&str> {
        self.params.get(key).map(String::as_str)
    }

    fn real(&self, key: &str) -> f64 {
        let v = self.text(key);
        v.parse()
            .unwrap_or_else(|e| panic!("parameter {key} = {v}: {e}"))
    }

    fn pid(&self, prefix: &str) -> PidParams {
        PidParams {
            kp: self.real(&format!("{prefix}.kp")),
            ki: self.real(&format!("{prefix}.ki")),
            kd: self.real(&format!("{prefix}.kd")),
            derivative_filter: self.real(&format!("{prefix}.derivative_filter")),
            integral_limit: self.real(&format!("{prefix}.integral_limit")),
        }
    }

    fn controller_params(&self) -> ControllerParams {
        let direction = |suffix: &str| DirectionFriction {
            coulomb: self.real(&format!("friction_model.coulomb{suffix}")),
            breakaway: self.real(&format!("friction_model.static{suffix}")),
            viscous: self.real(&format!("friction_model.viscous{suffix}")),
        };
        ControllerParams {
            mode: ControlMode::parse(self.text("controller")).unwrap(),
            compensation: Compensation::parse(self.text("compensation")).unwrap(),
            velocity_pid: self.pid("velocity_pid"),
            position_pid: self.pid("position_pid"),
            observer: ObserverParams {
                nominal_inertia: self.real("observer.nominal_inertia"),
                nominal_torque_constant: self.real("observer.nominal_torque_constant"),
                cutoff: self.real("observer.cutoff"),
                method: Method::parse(self.text("observer.method")).unwrap(),
            },
            // 0: None, the DOB's filter (the file's and the C ABI's encoding)
            reaction_cutoff: Some(self.real("observer.reaction_cutoff")).filter(|r| *r != 0.0),
            friction_model: FrictionParams {
                positive: direction(""),
                negative: direction("_negative"),
                stribeck_velocity: self.real("friction_model.stribeck_velocity"),
                stribeck_exponent: self.real("friction_model.stribeck_exponent"),
                lugre: self.optional("friction_model.model").map(|m| {
                    assert_eq!(m, "lugre");
                    Lugre {
                        bristle_stiffness: self.real("friction_model.bristle_stiffness"),
                        bristle_damping: self.real("friction_model.bristle_damping"),
                    }
                }),
            },
            zero_speed_band: self.real("friction_model.zero_speed_band"),
            friction_from_reference: match self.text("friction_from_reference") {
                "true" => true,
                "false" => false,
                other => panic!("friction_from_reference = {other}"),
            },
            low_speed: LowSpeed::parse(self.optional("low_speed").unwrap_or("ramp")).unwrap(),
            demand_band: self.optional("demand_band").map(|v| v.parse().unwrap()),
            adaptation: self
                .optional("adaptation.memory")
                .map(|_| AdaptationParams {
                    memory: self.real("adaptation.memory"),
                    band: self.real("adaptation.band"),
                    speed: self.real("adaptation.speed"),
                }),
            current_limit: self.real("current_limit"),
            speed_limit: self.real("speed_limit"),
        }
    }

    fn q_scaling(&self) -> Scaling {
        Scaling::from_ranges(
            self.real("ranges.speed"),
            self.real("ranges.position"),
            self.real("current_limit"),
            self.real("observer.nominal_torque_constant"),
        )
        .unwrap()
    }

    /// The controller over every row; each output as the raw bits of its columns.
    fn run<T: Scalar>(
        &self,
        config: &ControllerConfig<T>,
        bits: impl Fn(T) -> u32,
    ) -> Vec<[u32; 5]> {
        let mut state = ControllerState::default();
        self.rows
            .iter()
            .map(|&(omega, omega_ref)| {
                let input = config.input_from_si(omega, 0.0, omega_ref, 0.0);
                let o = config.step(&mut state, &input);
                [o.current, o.i, o.d, o.tau_dis_hat, o.tau_ext_hat].map(&bits)
            })
            .collect()
    }
}

/// The rows of an output file, each value parsed by `parse`.
fn expected(text: &str, parse: impl Fn(&str) -> u32) -> Vec<[u32; 5]> {
    let mut lines = data_lines(text);
    assert_eq!(lines.next(), Some(COLUMNS), "column line");
    lines
        .map(|line| {
            let v: Vec<u32> = line.split_whitespace().map(&parse).collect();
            <[u32; 5]>::try_from(v).unwrap()
        })
        .collect()
}

fn assert_bit_exact(name: &str, got: &[[u32; 5]], want: &[[u32; 5]], show: impl Fn(u32) -> String) {
    assert_eq!(got.len(), want.len(), "{name}: number of rows");
    let columns: Vec<&str> = COLUMNS.split(' ').collect();
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        for c in 0..5 {
            assert!(
                g[c] == w[c],
                "{name}: step {k}, {}: got {}, golden {} (regenerate only if the change is meant)",
                columns[c],
                show(g[c]),
                show(w[c]),
            );
        }
    }
}

#[test]
fn golden_files_cover_the_paths_they_claim() {
    let golden = Golden::load(PAPER);
    assert_eq!(golden.rows.len(), 3000);
    let params = golden.controller_params();
    assert_eq!(params.mode, ControlMode::Velocity);
    assert_eq!(params.compensation, Compensation::DobRtob);
    let q = expected(PAPER.q24, |s| s.parse::<i32>().unwrap() as u32);
    let one = 1 << 24; // the current limit, in its own unit
    let clamp = Q24::from_f64(params.velocity_pid.integral_limit / params.current_limit).to_bits();
    let count = |f: &dyn Fn(&[u32; 5]) -> bool| q.iter().filter(|r| f(r)).count();
    assert!(count(&|r| r[0] as i32 == one) > 50, "saturation at +limit");
    assert!(count(&|r| r[0] as i32 == -one) > 50, "saturation at -limit");
    assert!(
        count(&|r| (r[1] as i32).abs() == clamp) > 100,
        "integrator clamp"
    );
    let band = params.zero_speed_band;
    let creeping = golden
        .rows
        .iter()
        .filter(|(w, _)| *w != 0.0 && w.abs() < band);
    assert!(creeping.count() > 100, "zero-speed ramp");
    assert!(golden.rows.iter().filter(|(w, _)| *w > 0.0).count() > 500);
    assert!(golden.rows.iter().filter(|(w, _)| *w < 0.0).count() > 500);
}

#[test]
fn low_speed_cases_use_the_extensions() {
    let demand = Golden::load(&CASES[1]).controller_params();
    assert_eq!(demand.low_speed, LowSpeed::Demand);
    assert!(demand.adaptation.is_some() && demand.friction_model.has_stribeck());
    let lugre = Golden::load(&CASES[2]).controller_params();
    assert_eq!(lugre.compensation, Compensation::Lugre);
    assert!(lugre.friction_model.lugre.is_some());
    for case in &CASES[1..] {
        let golden = Golden::load(case);
        let config = ControllerConfig::<f32>::new(&golden.controller_params(), 1e-4).unwrap();
        assert!(config.is_extended(), "{}", case.name);
    }
    // adaptation moved: the adapted model differs from the given one after the run
    let golden = Golden::load(&CASES[1]);
    let config = ControllerConfig::<f64>::new(&golden.controller_params(), 1e-4).unwrap();
    let mut state = ControllerState::default();
    for &(omega, omega_ref) in &golden.rows {
        config.step(
            &mut state,
            &config.input_from_si(omega, 0.0, omega_ref, 0.0),
        );
    }
    let start = config.friction_estimate(&ControllerState::default());
    assert_ne!(config.friction_estimate(&state), start);
}

#[test]
fn q24_controller_matches_its_golden_vectors() {
    for case in &CASES {
        let golden = Golden::load(case);
        let config = ControllerConfig::<Q24>::new_scaled(
            &golden.controller_params(),
            golden.real("ts"),
            golden.q_scaling(),
        )
        .unwrap();
        let got = golden.run(&config, |v| v.to_bits() as u32);
        let want = expected(case.q24, |s| s.parse::<i32>().unwrap() as u32);
        assert_bit_exact(case.name, &got, &want, |b| format!("{}", b as i32));
    }
}

#[test]
fn f32_controller_matches_its_golden_vectors() {
    for case in &CASES {
        let golden = Golden::load(case);
        let config =
            ControllerConfig::<f32>::new(&golden.controller_params(), golden.real("ts")).unwrap();
        let got = golden.run(&config, f32::to_bits);
        let want = expected(case.f32, |s| u32::from_str_radix(s, 16).unwrap());
        assert_bit_exact(case.name, &got, &want, |b| format!("{:08x}", b));
    }
}
