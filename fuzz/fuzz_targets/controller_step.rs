//! The controller step in f64, f32 and Q7.24 from arbitrary inputs: never a
//! panic, no NaN or infinity in the state or the output, the command within
//! its limit, and a period with a NaN input holds the last command.
//!
//! The config is one a user could set up (any mode, compensation, low-speed
//! rule, Stribeck exponent, unequal cutoffs, adaptation); the inputs are any
//! f64 (NaN, infinities, subnormals, 1e308), and any i32 for Q7.24.
#![no_main]

use libfuzzer_sys::fuzz_target;
use stribeck_core::{ControllerConfig, ControllerInput, ControllerState, Scalar, Scaling, Q24};
use stribeck_fuzz::{non_finite, q_scaling, Reader, PERIOD};

struct Run<T: Scalar> {
    config: ControllerConfig<T>,
    state: ControllerState<T>,
}

impl<T: Scalar> Run<T> {
    fn new(params: &stribeck_core::ControllerParams, scaling: Scaling) -> Option<Self> {
        let config = ControllerConfig::new_scaled(params, PERIOD, scaling).ok()?;
        Some(Self {
            config,
            state: ControllerState::default(),
        })
    }

    fn step(&mut self, input: &ControllerInput<T>) {
        let before = self.state.current;
        let out = self.config.step(&mut self.state, input);
        let parts = [
            out.current,
            out.p,
            out.i,
            out.d,
            out.compensation,
            out.tau_dis_hat,
        ];
        let finite = parts
            .iter()
            .chain(&[out.tau_ext_hat, out.omega_ref])
            .all(|x| x.to_f64().is_finite());
        assert!(finite, "NaN or inf in the output {out:?} from {input:?}");
        let limit = self.config.current_limit();
        assert!(
            out.current <= limit && out.current >= -limit,
            "{:?} beyond +-{limit:?}",
            out.current
        );
        if out.held {
            assert!(out.current == before && self.state.current == before);
        }
    }

    /// The whole state, every float in it (its Debug rendering: slow, so not every step).
    fn check_state(&self) {
        if let Some(what) = non_finite(&self.state) {
            panic!("{what} in the state {:?}", self.state);
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let mut r = Reader::new(data);
    let params = r.plausible_controller();
    let (Some(mut f64_run), Some(mut f32_run), Some(mut q_run)) = (
        Run::<f64>::new(&params, Scaling::SI),
        Run::<f32>::new(&params, Scaling::SI),
        Run::<Q24>::new(&params, q_scaling(&params)),
    ) else {
        return;
    };
    let mut steps = 0;
    while !r.is_empty() && steps < 512 {
        steps += 1;
        let control = r.byte();
        let v = [r.any_f64(), r.any_f64(), r.any_f64(), r.any_f64()];
        // A run of calm periods between the hostile ones: the same input again.
        let repeat = 1 + (control >> 5) as usize * 4;
        let si = ControllerInput {
            omega: v[0],
            theta: v[1],
            omega_ref: v[2],
            theta_ref: v[3],
        };
        let single = ControllerInput {
            omega: v[0] as f32,
            theta: v[1] as f32,
            omega_ref: v[2] as f32,
            theta_ref: v[3] as f32,
        };
        let q = if control & 2 != 0 {
            // any i32 at all: the whole Q7.24 range, both limits included
            let raw = |x: f64| Q24::from_bits(x.to_bits() as i32);
            ControllerInput {
                omega: raw(v[0]),
                theta: raw(v[1]),
                omega_ref: raw(v[2]),
                theta_ref: raw(v[3]),
            }
        } else {
            q_run.config.input_from_si(v[0], v[1], v[2], v[3])
        };
        for _ in 0..repeat {
            f64_run.step(&si);
            f32_run.step(&single);
            q_run.step(&q);
        }
        if steps & 31 == 0 {
            f64_run.check_state();
            f32_run.check_state();
            q_run.check_state();
        }
        if control & 1 != 0 && control & 4 != 0 {
            f64_run.state.reset();
            f32_run.state.reset();
            q_run.state.reset();
        }
    }
    f64_run.check_state();
    f32_run.check_state();
    q_run.check_state();
});
