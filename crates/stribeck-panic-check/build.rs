//! Link arguments of the panic check (see `src/lib.rs`).
//!
//! `--no-undefined` turns an unresolved symbol of the shared library into a
//! link error (a shared library may normally leave symbols to the loader);
//! `-lc` resolves `memcpy` and friends, which `core` leaves to the platform.
//! The one symbol nothing defines is the one the panic handler calls.

fn main() {
    println!("cargo:rustc-cdylib-link-arg=-Wl,--no-undefined");
    println!("cargo:rustc-cdylib-link-arg=-lc");
    println!("cargo:rerun-if-changed=build.rs");
}
