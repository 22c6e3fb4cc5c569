//! `cargo +nightly fuzz run body`: see `fuzz/README.md` and `tests/fuzz_support/mod.rs`.
#![no_main]

#[path = "../../tests/fuzz_support/mod.rs"]
mod fuzz_support;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = fuzz_support::body(data);
});
