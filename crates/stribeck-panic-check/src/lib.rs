//! Proof that no controller step of `stribeck-core` can reach a panic.
//!
//! The panic handler calls [`stribeck_panic_is_reachable`], a symbol that is
//! defined nowhere, and the crate is a shared library linked with
//! `-Wl,--no-undefined` (see `build.rs`), so the link only succeeds when the
//! optimiser has removed every call of the handler: when no panic is
//! reachable from the exported functions. Those run exactly
//! [`ControllerConfig::step`] in `f32`, `f64` and [`Q24`] on a config, state
//! and input passed by reference; no config is built here, since building one
//! validates and may legitimately reach panicking code in its dependencies.
//!
//! Build (CI, `.ci/run`):
//!
//! ```text
//! cargo rustc -p stribeck-panic-check --profile nostd -- -C overflow-checks=on
//! ```
//!
//! The `nostd` profile has `panic = "abort"` and fat LTO (in other profiles the
//! link proves nothing). `-C overflow-checks=on` reaches the step code because
//! the step is generic and monomorphised in this crate, so an integer overflow
//! in the Q7.24 path (an `i32`/`i64` operation that is not saturating or
//! explicitly wrapping) counts as a reachable panic too; plain
//! `cargo build -p stribeck-panic-check --profile nostd` checks without it.
//! Lint alone with `-p`, like `stribeck-nostd-check`: in a workspace-wide build
//! features unify and `std`, with its own panic handler, would join.
//!
//! What it does not prove: anything about the config constructors, `block`,
//! the plant or the sensor (not linked here), or about non-generic core code
//! beyond its panics (it is compiled with the profile's overflow checks, off).
//! (In `f32`/`f64` the step has no integer arithmetic to overflow; NaN and inf propagate.)
#![no_std]
#![deny(unsafe_code)]

use stribeck_core::{ControllerConfig, ControllerInput, ControllerOutput, ControllerState, Q24};

// An exported or imported symbol is "unsafe" only in the sense of linkage:
// nothing here dereferences a raw pointer.
#[allow(unsafe_code)]
extern "C" {
    /// Defined nowhere: referencing it fails the link.
    fn stribeck_panic_is_reachable() -> !;
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    // SAFETY: never runs; the library does not link while this call exists.
    #[allow(unsafe_code)]
    unsafe {
        stribeck_panic_is_reachable()
    }
}

/// One step of the `f32` controller: `*output = config.step(state, input)`.
#[allow(unsafe_code)]
#[unsafe(no_mangle)]
pub extern "C" fn stribeck_step_f32(
    config: &ControllerConfig<f32>,
    state: &mut ControllerState<f32>,
    input: &ControllerInput<f32>,
    output: &mut ControllerOutput<f32>,
) {
    *output = config.step(state, input);
}

/// One step of the `f64` controller: `*output = config.step(state, input)`.
#[allow(unsafe_code)]
#[unsafe(no_mangle)]
pub extern "C" fn stribeck_step_f64(
    config: &ControllerConfig<f64>,
    state: &mut ControllerState<f64>,
    input: &ControllerInput<f64>,
    output: &mut ControllerOutput<f64>,
) {
    *output = config.step(state, input);
}

/// One step of the Q7.24 controller: `*output = config.step(state, input)`.
#[allow(unsafe_code)]
#[unsafe(no_mangle)]
pub extern "C" fn stribeck_step_q24(
    config: &ControllerConfig<Q24>,
    state: &mut ControllerState<Q24>,
    input: &ControllerInput<Q24>,
    output: &mut ControllerOutput<Q24>,
) {
    *output = config.step(state, input);
}
