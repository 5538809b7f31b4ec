//! libFuzzer entry of the `scenario` target: `cropdust_fuzz::scenario` (tests/fuzz/lib.rs) on every input.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| cropdust_fuzz::scenario(data));
