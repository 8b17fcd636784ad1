//! Caller-owned storage: a config and a state as fixed-size C structs.
//!
//! C cannot hold a Rust struct whose layout is not `repr(C)`, so each is an
//! opaque block of 64-bit words (8-byte aligned in C and Rust alike) with a
//! compile-time proof that the Rust value fits in it. The config carries a
//! `ready` word: a step on a block that no successful init wrote does
//! nothing but report it, instead of reading garbage. The word also says
//! whether the config takes the core's lean step, so that one compare
//! picks it (the word comes first: a load without an offset to build).

use core::mem::{align_of, size_of};

use stribeck_core::{ControllerConfig, ControllerState, Scalar, Q24};

/// Size of a config block in 64-bit words (room for fields still to come).
pub const STRIBECK_CONFIG_WORDS: usize = 1024;
/// Size of a state block in 64-bit words.
pub const STRIBECK_STATE_WORDS: usize = 48;

/// The `ready` word of a config that an init call wrote.
// "SSSS": a byte repeated is a Thumb-2 immediate, so the check is one
// compare (no constant to build) on every step.
const READY: u32 = 0x5353_5353;
/// The `ready` word of a config that an init call wrote and that takes the
/// lean step (`ControllerConfig::is_lean`): "LLLL", an immediate too.
const READY_LEAN: u32 = 0x4c4c_4c4c;

/// An f32 controller config: write it with `stribeck_config_f32_init` only.
#[repr(C)]
pub struct StribeckConfigF32 {
    /// Opaque: set by a successful init.
    pub ready: u32,
    /// Opaque.
    pub opaque: [u64; STRIBECK_CONFIG_WORDS],
}

/// A Q7.24 controller config: write it with `stribeck_config_q24_init` only.
#[repr(C)]
pub struct StribeckConfigQ24 {
    /// Opaque: set by a successful init.
    pub ready: u32,
    /// Opaque.
    pub opaque: [u64; STRIBECK_CONFIG_WORDS],
}

/// An f32 controller state: reset it with `stribeck_state_f32_reset`
/// (zeroed memory, e.g. static storage, is a reset state too).
#[repr(C)]
pub struct StribeckStateF32 {
    /// Opaque.
    pub opaque: [u64; STRIBECK_STATE_WORDS],
}

/// A Q7.24 controller state: reset it with `stribeck_state_q24_reset`
/// (zeroed memory is a reset state too).
#[repr(C)]
pub struct StribeckStateQ24 {
    /// Opaque.
    pub opaque: [u64; STRIBECK_STATE_WORDS],
}

/// A config block of one precision, as the step reads it.
pub(crate) trait ConfigBlock {
    /// The controller's number type.
    type Number: Scalar;
    /// The config an init call wrote if it takes the lean step; the step
    /// then compiles to that path alone.
    fn lean(&self) -> Option<&ControllerConfig<Self::Number>>;
    /// The config an init call wrote if it does not take the lean step (the
    /// step's other case).
    fn other(&self) -> Option<&ControllerConfig<Self::Number>>;
}

// The structs are written out, not made by the macro: cbindgen reads them
// from the source and does not expand macros.
macro_rules! storage {
    ($config:ident, $state:ident, $t:ty) => {
        const _: () = assert!(
            size_of::<ControllerConfig<$t>>() <= 8 * STRIBECK_CONFIG_WORDS
                && align_of::<ControllerConfig<$t>>() <= 8
                && size_of::<ControllerState<$t>>() <= 8 * STRIBECK_STATE_WORDS
                && align_of::<ControllerState<$t>>() <= 8,
            "a controller no longer fits its C block: raise the WORDS constants (an ABI change)"
        );

        impl $config {
            /// The config an init call wrote, if one did.
            // The f32 config has no scaling to report: only tests read it whole.
            #[allow(dead_code)]
            pub(crate) fn get(&self) -> Option<&ControllerConfig<$t>> {
                // SAFETY: `ready` is READY or READY_LEAN only after `set`
                // wrote a valid config into the block, which is large and
                // aligned enough (asserted above); it is never written
                // otherwise.
                (self.ready == READY || self.ready == READY_LEAN)
                    .then(|| unsafe { &*self.opaque.as_ptr().cast::<ControllerConfig<$t>>() })
            }
        }

        impl ConfigBlock for $config {
            type Number = $t;

            #[inline(always)]
            fn lean(&self) -> Option<&ControllerConfig<$t>> {
                if self.ready != READY_LEAN {
                    return None;
                }
                // SAFETY: as in `get`.
                let config = unsafe { &*self.opaque.as_ptr().cast::<ControllerConfig<$t>>() };
                if !config.is_lean() {
                    // SAFETY: `set` writes READY_LEAN only for a config that
                    // `is_lean`, which nothing changes afterwards. (Told to
                    // the optimiser so the step keeps the lean path alone.)
                    unsafe { core::hint::unreachable_unchecked() }
                }
                Some(config)
            }

            #[inline(always)]
            fn other(&self) -> Option<&ControllerConfig<$t>> {
                if self.ready != READY {
                    return None;
                }
                // SAFETY: as in `get`.
                let config = unsafe { &*self.opaque.as_ptr().cast::<ControllerConfig<$t>>() };
                if config.is_lean() {
                    // SAFETY: `set` writes READY only for a config that is
                    // not lean, which nothing changes afterwards.
                    unsafe { core::hint::unreachable_unchecked() }
                }
                Some(config)
            }
        }

        impl $config {
            /// Stores `config` and marks the block ready.
            pub(crate) fn set(&mut self, config: ControllerConfig<$t>) {
                let config_is_lean = config.is_lean();
                // SAFETY: the block is large and aligned enough (asserted
                // above); `write` does not read or drop the old bytes.
                unsafe {
                    self.opaque
                        .as_mut_ptr()
                        .cast::<ControllerConfig<$t>>()
                        .write(config)
                };
                self.ready = if config_is_lean { READY_LEAN } else { READY };
            }
        }

        impl $state {
            /// The state in the block.
            ///
            /// The block holds a valid state: it was reset, or it is zeroed
            /// memory, which is the reset state (tested), and only steps
            /// write it after that.
            pub(crate) fn get_mut(&mut self) -> &mut ControllerState<$t> {
                // SAFETY: large and aligned enough (asserted above); its
                // bytes are those of a state (see above).
                unsafe { &mut *self.opaque.as_mut_ptr().cast::<ControllerState<$t>>() }
            }

            /// Writes the reset state.
            pub(crate) fn reset(&mut self) {
                // SAFETY: as in `get_mut`; `write` neither reads nor drops.
                unsafe {
                    self.opaque
                        .as_mut_ptr()
                        .cast::<ControllerState<$t>>()
                        .write(ControllerState::default())
                };
            }
        }
    };
}

storage!(StribeckConfigF32, StribeckStateF32, f32);
storage!(StribeckConfigQ24, StribeckStateQ24, Q24);
