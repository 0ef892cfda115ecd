//! The one rule the test suites of every crate use for skipping. A test that cannot run here (no
//! GPU backend, no asset corpus, no `mkfifo`) calls [`skipped`], which prints a notice and, when
//! `RELIEF_SKIP_LOG` names a file, appends a line to it; `.ci/run` counts those lines, prints them
//! in its closing line and fails when there are any. Where the corpus is concerned, [`ci`] is the
//! one test of whether a skip is allowed at all.

use std::io::Write;

/// True when the environment says this is CI (`CI=true` or `CI=1`, which `.ci/run` sets): there,
/// a missing corpus is a failure, not a skip.
pub fn ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true" || v == "1")
}

/// Records that `what` (a test or a part of one) did not run, and `why`.
pub fn skipped(what: &str, why: &str) {
    eprintln!("\n*** NOTICE: {what} SKIPPED: {why}\n");
    if let Some(path) = std::env::var_os("RELIEF_SKIP_LOG") {
        record(std::path::Path::new(&path), what, why);
    }
}

/// Appends the skip's line to the log at `path` (a failure to write is ignored: the notice above
/// was printed, and a missing log makes `.ci/run` fail anyway).
fn record(path: &std::path::Path, what: &str, why: &str) {
    // One short line per append, so tests skipping in parallel do not interleave.
    if let Ok(mut file) = std::fs::OpenOptions::new().create(true).append(true).open(path) {
        let _ = writeln!(file, "{what}: {why}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_skip_is_one_line_in_the_log() {
        let path = std::env::temp_dir().join(format!("relief-skip-log-{}", std::process::id()));
        let _ = std::fs::remove_file(&path);
        record(&path, "the corpus tests", "no corpus");
        record(&path, "GL", "no driver");
        assert_eq!(
            std::fs::read_to_string(&path).ok().as_deref(),
            Some("the corpus tests: no corpus\nGL: no driver\n")
        );
        let _ = std::fs::remove_file(&path);
    }
}
