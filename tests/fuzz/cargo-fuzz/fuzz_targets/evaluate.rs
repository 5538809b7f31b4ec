//! libFuzzer entry of the `evaluate` target: `cropdust_fuzz::evaluate` (tests/fuzz/lib.rs) on every input.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| cropdust_fuzz::evaluate(data));
