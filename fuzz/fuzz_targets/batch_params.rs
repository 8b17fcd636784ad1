//! The batch engine's parameter parser and overrides from arbitrary bytes.
//!
//! `Param::parse` accepts exactly the names in `NAMES`; `Overrides::push`
//! refuses unknown names and wrong lengths with errors that name them; an
//! override of any value (NaN, infinities, ...) applied to the Table I
//! motor gives configs that build or are refused, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use stribeck_batch::params::{OverrideError, Overrides, Param, NAMES};
use stribeck_core::{presets, ControllerConfig, MotorConfig, Q24};
use stribeck_fuzz::{q_scaling, Reader, PERIOD};

fuzz_target!(|data: &[u8]| {
    let mut r = Reader::new(data);
    let motors = 1 + r.byte() as usize % 3;
    let mut names = Vec::new();
    let mut values = Vec::new();
    for _ in 0..1 + r.byte() % 4 {
        // a known name, one mutated a little, or raw bytes
        let mut name: Vec<u8> = r.pick(&NAMES).as_bytes().to_vec();
        match r.byte() % 4 {
            0 => {}
            1 => {
                let at = r.byte() as usize % (name.len() + 1);
                name.insert(at, r.byte());
            }
            2 => name.truncate(r.byte() as usize % (name.len() + 1)),
            _ => name = (0..r.byte() % 40).map(|_| r.byte()).collect(),
        }
        let len = if r.byte() & 7 == 0 {
            r.byte() as usize % 4
        } else {
            motors
        };
        names.push(String::from_utf8_lossy(&name).into_owned());
        values.push((0..len).map(|_| r.any_f64()).collect::<Vec<f64>>());
    }
    let mut overrides = Overrides::new();
    for (name, v) in names.iter().zip(&values) {
        let known = NAMES.contains(&name.as_str());
        assert_eq!(Param::parse(name).is_some(), known, "{name:?}");
        match overrides.push(name, v, motors) {
            Ok(()) => assert!(known && v.len() == motors),
            Err(e) => {
                match &e {
                    OverrideError::Unknown(n) => assert!(!known && n == name),
                    OverrideError::Length { name: n, len, .. } => {
                        assert!(known && n == name && *len == v.len() && *len != motors)
                    }
                }
                assert!(e.to_string().contains(&format!("{name:?}")), "{e}");
            }
        }
    }
    let mode = r.mode();
    let compensation = r.compensation();
    for m in 0..motors + 1 {
        let mut motor = presets::hardware_realistic_motor();
        let mut controller = presets::table1_controller(mode, compensation);
        overrides.apply(m, &mut motor, &mut controller);
        let _ = MotorConfig::new(motor, PERIOD, presets::SUBSTEPS);
        let _ = ControllerConfig::<f64>::new(&controller, PERIOD);
        let _ = ControllerConfig::<Q24>::new_scaled(&controller, PERIOD, q_scaling(&controller));
    }
});
