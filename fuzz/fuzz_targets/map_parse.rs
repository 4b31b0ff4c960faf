#![no_main]
//! See `rrtrace::fuzz_targets::map_parse`.
libfuzzer_sys::fuzz_target!(|data: &[u8]| rrtrace::fuzz_targets::map_parse(data));
