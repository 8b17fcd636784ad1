//! Proof that `stribeck-core` builds without `std` or `alloc`.
//!
//! Built as a staticlib with `panic = "abort"` and this crate's own panic
//! handler (`cargo build -p stribeck-nostd-check --profile nostd`); kept out
//! of the workspace's default members. It exposes one C-callable controller
//! step so the optimiser keeps the core's code in the archive.
#![no_std]
#![deny(unsafe_code)]

use stribeck_core::{
    presets, Compensation, ControlMode, ControllerConfig, ControllerInput, ControllerState,
};

#[cfg(not(test))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    loop {}
}

/// Builds the paper's controller and runs `steps` steps at `omega` (rad/s);
/// returns the last current command (A), or NaN if the config is refused.
// An exported symbol is the only "unsafe" here: it keeps the code in the archive.
#[allow(unsafe_code)]
#[unsafe(no_mangle)]
pub extern "C" fn stribeck_nostd_run(omega: f32, steps: u32) -> f32 {
    let params = presets::table1_controller(ControlMode::Velocity, Compensation::DobRtob);
    let Ok(config) = ControllerConfig::<f32>::new(&params, 1e-4) else {
        return f32::NAN;
    };
    let mut state = ControllerState::default();
    let input = ControllerInput {
        omega,
        omega_ref: 10.0,
        ..ControllerInput::default()
    };
    let mut current = 0.0;
    for _ in 0..steps {
        current = config.step(&mut state, &input).current;
    }
    current
}
