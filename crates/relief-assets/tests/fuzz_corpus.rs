//! Replays the fuzz corpus (`fuzz/corpus/<target>/*`) on stable through the very code the
//! `cargo fuzz` targets run (`fuzz/src/lib.rs`, included below): no file may panic, and every file
//! named `valid-*` must import. The image target's valid seeds must also decode, without the
//! fallback texture's warning. See fuzz/README.md.

#![allow(clippy::unwrap_used)]

#[path = "../../../fuzz/src/lib.rs"]
mod harness;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

fn corpus_dir(target: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus").join(target)
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(a panic payload that is not a string)".into())
}

/// Runs every file of one target's corpus; returns the failures, one line each.
fn replay(target: &str, run: harness::Target) -> Vec<String> {
    let dir = corpus_dir(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot list the corpus folder {}: {e}", dir.display()))
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.is_file())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{}: empty corpus", dir.display());
    let mut failures = Vec::new();
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let bytes = std::fs::read(path).unwrap();
        match catch_unwind(AssertUnwindSafe(|| run(&bytes))) {
            Err(payload) => failures.push(format!("{target}/{name}: panicked: {}", panic_message(&*payload))),
            Ok(Err(e)) if name.starts_with("valid-") => {
                failures.push(format!("{target}/{name}: a valid seed failed to import: {e}"))
            }
            Ok(Ok(imported)) if target == "image" && name.starts_with("valid-") => {
                let fallbacks: Vec<&String> =
                    imported.warnings.iter().filter(|w| w.contains("cannot be used")).collect();
                if !fallbacks.is_empty() || imported.textures.len() != 3 {
                    failures.push(format!(
                        "{target}/{name}: a valid image did not decode into its 3 textures: {} textures, {fallbacks:?}",
                        imported.textures.len()
                    ));
                }
            }
            Ok(result) => {
                println!(
                    "{target}/{name}: {}",
                    result.map_or_else(|e| format!("error: {e}"), |i| format!("ok, {} warnings", i.warnings.len()))
                );
            }
        }
    }
    failures
}

#[test]
fn every_corpus_file_replays_without_panicking_and_valid_seeds_import() {
    let mut failures = Vec::new();
    let mut valid = 0;
    for &(target, run) in harness::TARGETS {
        failures.extend(replay(target, run));
        valid += std::fs::read_dir(corpus_dir(target))
            .unwrap()
            .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with("valid-"))
            .count();
    }
    assert!(valid >= 3, "the corpus has only {valid} valid-* seeds");
    assert!(failures.is_empty(), "{} corpus file(s) failed:\n{}", failures.len(), failures.join("\n"));
}

/// Every target has a corpus folder and every corpus folder a target.
#[test]
fn corpus_folders_match_targets() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus");
    let mut folders: Vec<String> =
        std::fs::read_dir(&root).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    folders.sort();
    let mut targets: Vec<String> = harness::TARGETS.iter().map(|(name, _)| name.to_string()).collect();
    targets.sort();
    assert_eq!(folders, targets);
}

/// A small deterministic stand-in for a fuzzing session that runs on stable in every CI run: each
/// corpus file is mutated many times (bytes flipped, tokens that parsers trip on spliced in, lines
/// repeated, the file cut short), and no mutant may panic. `cargo fuzz` goes much further; this
/// keeps the cheap cases from regressing. A failing mutant is written to
/// `target/test-artifacts/mutants/` so it can be added to the corpus.
#[test]
fn seeded_mutations_of_every_seed_never_panic() {
    const MUTANTS_PER_SEED: usize = 400;
    const TOKENS: &[&[u8]] = &[
        b"/",
        b"//",
        b"-",
        b"-1",
        b"0",
        b"4294967295",
        b"-2147483648",
        b"1e39",
        b"nan",
        b"inf",
        b"\n",
        b" ",
        b"\\\n",
        b"#",
        b"\"",
        b"{",
        b"}",
        b"[",
        b"]",
        b",",
        b":",
        b"null",
        b"f 1 2 3\n",
        b"vt\n",
        b"Kd 1 0\n",
    ];
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let artifacts = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/test-artifacts/mutants");
    let mut failures = Vec::new();
    let mut runs = 0;
    for &(target, run) in harness::TARGETS {
        let mut seeds: Vec<PathBuf> =
            std::fs::read_dir(corpus_dir(target)).unwrap().map(|e| e.unwrap().path()).collect();
        seeds.sort();
        for seed in &seeds {
            let original = std::fs::read(seed).unwrap();
            for m in 0..MUTANTS_PER_SEED {
                let mut bytes = original.clone();
                for _ in 0..1 + next() % 4 {
                    let at = if bytes.is_empty() { 0 } else { (next() % bytes.len() as u64) as usize };
                    match next() % 5 {
                        0 if !bytes.is_empty() => bytes[at] ^= 1 << (next() % 8),
                        1 => {
                            let token = TOKENS[(next() % TOKENS.len() as u64) as usize];
                            bytes.splice(at..at, token.iter().copied());
                        }
                        2 if !bytes.is_empty() => {
                            let end = (at + 1 + (next() % 16) as usize).min(bytes.len());
                            bytes.drain(at..end);
                        }
                        3 => {
                            let line_end = bytes[at..].iter().position(|&b| b == b'\n').map_or(bytes.len(), |p| at + p);
                            let line: Vec<u8> = bytes[at..line_end].to_vec();
                            bytes.splice(at..at, line);
                        }
                        _ => bytes.truncate(at),
                    }
                }
                runs += 1;
                if let Err(payload) = catch_unwind(AssertUnwindSafe(|| run(&bytes))) {
                    let name = format!("{target}-{}-{m}", seed.file_name().unwrap().to_string_lossy());
                    std::fs::create_dir_all(&artifacts).unwrap();
                    std::fs::write(artifacts.join(&name), &bytes).unwrap();
                    failures.push(format!("{name}: panicked: {}", panic_message(&*payload)));
                }
            }
        }
    }
    assert!(runs >= 1000, "only {runs} mutants");
    assert!(failures.is_empty(), "{} of {runs} mutants panicked:\n{}", failures.len(), failures.join("\n"));
}
