#![no_main]
//! See `rrtrace::fuzz_targets::replay`.
libfuzzer_sys::fuzz_target!(|data: &[u8]| rrtrace::fuzz_targets::replay(data));
