#![no_main]
//! See `rrtrace::fuzz_targets::jsonl_events`.
libfuzzer_sys::fuzz_target!(|data: &[u8]| rrtrace::fuzz_targets::jsonl_events(data));
