//! Detects whether the build carries the x86-64 loop-interleave flag of the repository root's
//! `.cargo/config.toml` (`-C llvm-args=-force-vector-interleave=2`) and sets the cfg
//! `cropdust_vector_interleave` when it does, so that the program can say which batch loop it
//! runs ([`isa::VECTOR_INTERLEAVE`](src/isa.rs)). A build from another directory, or with
//! `RUSTFLAGS` set, lacks the flag: the same bits, a slower batch loop.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(cropdust_vector_interleave)");
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-env-changed=CARGO_ENCODED_RUSTFLAGS");
    let flags = std::env::var("CARGO_ENCODED_RUSTFLAGS").unwrap_or_default();
    if flags
        .split('\x1f')
        .any(|f| f.contains("-force-vector-interleave=2"))
    {
        println!("cargo::rustc-cfg=cropdust_vector_interleave");
    }
}
