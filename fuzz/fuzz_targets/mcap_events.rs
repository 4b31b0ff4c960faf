#![no_main]
//! See `rrtrace::fuzz_targets::mcap_events`.
libfuzzer_sys::fuzz_target!(|data: &[u8]| rrtrace::fuzz_targets::mcap_events(data));
