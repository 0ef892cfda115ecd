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
