//! libFuzzer entry of the `design` target: `cropdust_fuzz::design` (tests/fuzz/lib.rs) on every input.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| cropdust_fuzz::design(data));
