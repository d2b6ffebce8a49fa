//! Puts `memory.x` where cortex-m-rt's `link.x` finds it, and links defmt's
//! script into this board's binary (here rather than in rustflags, so that
//! the emulated board's build shares the dependencies' artifacts).

use std::env;
use std::fs;
use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap_or_default());
    fs::copy("memory.x", out.join("memory.x")).unwrap_or_else(|e| panic!("copying memory.x: {e}"));
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rustc-link-arg-bins=-Tdefmt.x");
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=HANDCTL_CAN_BITRATE");
}
