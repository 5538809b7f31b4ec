//! Chooses the board's memory layout from the target: `memory-mps2.x` (QEMU `mps2-an386`,
//! Cortex-M4F) for `thumbv7em-*`, `memory-lm3s.x` (QEMU `lm3s6965evb -cpu cortex-m0`) for
//! `thumbv6m-*`, and hands it to cortex-m-rt's `link.x` as `memory.x` (for the M4F's `stress`
//! build with 256 KiB of flash instead of the 128 KiB budget). Sets `real_fixed` when
//! the planner computes in fixed point (feature `fixed`, or an M0 build without feature `f32`).
use std::{env, fs, path::PathBuf};

fn main() {
    let target = env::var("TARGET").unwrap_or_default();
    println!("cargo::rustc-check-cfg=cfg(board_m0)");
    println!("cargo::rustc-check-cfg=cfg(real_fixed)");
    println!("cargo::rustc-check-cfg=cfg(board_netduino)");
    let m0 = target.starts_with("thumbv6m");
    if m0 {
        println!("cargo::rustc-cfg=board_m0");
    }
    // The planner's real type: fixed point when asked for, and by default on the M0 (
    // 40 % fewer instructions per decision than software f32 there; see run.sh).
    let feature = |f: &str| env::var_os(format!("CARGO_FEATURE_{f}")).is_some();
    if feature("FIXED") || (m0 && !feature("F32")) {
        println!("cargo::rustc-cfg=real_fixed");
    }
    let netduino = feature("NETDUINOPLUS2");
    if netduino {
        println!("cargo::rustc-cfg=board_netduino");
    }
    let file = if m0 {
        "memory-lm3s.x"
    } else if netduino {
        "memory-stm32f405.x"
    } else {
        "memory-mps2.x"
    };
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let mut text = fs::read_to_string(file).unwrap_or_else(|e| panic!("reading {file}: {e}"));
    if !m0 && feature("STRESS") {
        // The stress build (a test image: the case generator besides the planner) does not fit
        // the 128 KiB flash budget in fixed point; it gets 256 KiB of the board's 4 MiB.
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with("FLASH") && l.ends_with("LENGTH = 128K"))
            .unwrap_or_else(|| panic!("{file}: no FLASH region of 128K"))
            .to_string();
        text = text.replace(&line, &line.replace("LENGTH = 128K", "LENGTH = 256K"));
    }
    fs::write(out.join("memory.x"), text).expect("writing memory.x to OUT_DIR");
    // cortex-m-rt's feature `device` includes `device.x`: the board's one external interrupt
    // (src/board.rs), RTIC's dispatcher when the application defines it.
    fs::write(out.join("device.x"), "PROVIDE(IRQ0 = DefaultHandler);\n")
        .expect("writing device.x to OUT_DIR");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory-mps2.x");
    println!("cargo:rerun-if-changed=memory-lm3s.x");
    println!("cargo:rerun-if-changed=memory-stm32f405.x");
    println!("cargo:rerun-if-changed=build.rs");
    // defmt's linker script (its interned strings section): all output is defmt.
    println!("cargo:rustc-link-arg=-Tdefmt.x");
}
