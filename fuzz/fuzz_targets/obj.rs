//! `cargo +nightly fuzz run obj fuzz/corpus/obj`: see fuzz/README.md and [`relief_fuzz::obj`].

#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    // Errors are the expected outcome for most inputs; only a panic, abort or runaway allocation is a finding.
    let _ = relief_fuzz::obj(data);
});
