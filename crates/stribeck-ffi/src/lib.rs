//! C ABI of the stribeck controller, for firmware written in C.
//!
//! The caller owns all memory: a config and a state are plain C structs of a
//! fixed size (`StribeckConfigF32`, `StribeckStateF32`, and the Q7.24 pair),
//! declared statically or on the stack; nothing is allocated. The config is
//! built once from physical parameters ([`StribeckParams`], SI units) by
//! [`stribeck_config_f32_init`] or [`stribeck_config_q24_init`], which return
//! [`STRIBECK_OK`] or an error code with the name of the bad parameter, its
//! value and its allowed range in a [`StribeckError`]; then
//! [`stribeck_step_f32`] / [`stribeck_step_q24`] run one control period
//! (`stribeck_core::ControllerConfig::step`: no allocation, no panic path).
//! The Q7.24 step takes and returns raw `int32_t` bits of per-unit signals in
//! the units [`stribeck_config_q24_scaling`] reports.
//!
//! Built as a staticlib with the `nostd` profile (`panic = "abort"`, this
//! crate's panic handler); `include/stribeck.h` is generated from this file
//! by cbindgen and checked to be current by the `header_is_current` test.
#![cfg_attr(not(test), no_std)]

mod abi;
mod io;
mod storage;

pub use abi::*;
pub use io::*;
pub use storage::*;

#[cfg(not(test))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    // No step can reach this (the panic-check crate proves it); a config
    // build that did would stop here rather than unwind into C.
    loop {}
}

#[cfg(test)]
mod tests;
