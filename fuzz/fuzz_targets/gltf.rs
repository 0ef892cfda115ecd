//! `cargo +nightly fuzz run gltf fuzz/corpus/gltf`: see fuzz/README.md and [`relief_fuzz::gltf`].

#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    // Errors are the expected outcome for most inputs; only a panic, abort or runaway allocation is a finding.
    let _ = relief_fuzz::gltf(data);
});
