//! The one rule the test suites of every crate use for skipping. A test that cannot run here (no
//! GPU backend, no `mkfifo`) calls [`skipped`], which prints a notice and, when `RELIEF_SKIP_LOG`
//! names a file, appends a line to it; `.ci/run` counts those lines, prints them in its closing
//! line and fails when there are any. The asset corpus is part of the repository
//! ([`corpus_dir`]), so a missing corpus is never a skip: it is a broken checkout.

use std::io::Write;

/// True when the environment says this is CI (`CI=true` or `CI=1`, which `.ci/run` sets): there,
/// a tool the suite needs that is missing (the viewer's Xvfb, xdotool, xwd) is a failure, since
/// `.ci/run` installs them, not a skip.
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

/// Appends the skip's line to the log at `path`. A log that cannot be written fails the test:
/// a skip that `.ci/run` cannot count would let it close on a clean line.
fn record(path: &std::path::Path, what: &str, why: &str) {
    // One short line per append, so tests skipping in parallel do not interleave.
    let written = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .and_then(|mut file| writeln!(file, "{what}: {why}"));
    if let Err(e) = written {
        panic!("the skip of {what} could not be recorded in RELIEF_SKIP_LOG={}: {e}", path.display());
    }
}

/// The asset corpus that ships with the repository (`assets/corpus/`: real models and textures
/// with their licences, `MANIFEST.md` and `SHA256SUMS.txt`). Panics, naming the path, when it is
/// not there: the tests that read it cannot mean anything without it.
pub fn corpus_dir() -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/corpus");
    assert!(
        dir.join("MANIFEST.md").is_file(),
        "the asset corpus is missing at {} (it is part of the repository: is this a full checkout?)",
        dir.display()
    );
    dir
}

/// A PNG that is a header only: the signature, an IHDR chunk declaring `width × height` RGBA8 and
/// an empty IDAT (a PNG reader reads chunks up to the first IDAT before it reports a size). About
/// 50 bytes that a decoder would need `width × height × 4` bytes for, for tests of size limits.
pub fn png_header_only(width: u32, height: u32) -> Vec<u8> {
    let chunk = |kind: &[u8], data: &[u8]| {
        let mut typed = kind.to_vec();
        typed.extend_from_slice(data);
        let mut out = (data.len() as u32).to_be_bytes().to_vec();
        out.extend_from_slice(&typed);
        out.extend(crc32(&typed).to_be_bytes());
        out
    };
    let mut ihdr = width.to_be_bytes().to_vec();
    ihdr.extend(height.to_be_bytes());
    ihdr.extend([8, 6, 0, 0, 0]);
    let mut png = vec![0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
    png.extend(chunk(b"IHDR", &ihdr));
    png.extend(chunk(b"IDAT", &[]));
    png
}

/// PNG's CRC-32 (ISO 3309), bit by bit: tests make a handful of small chunks.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 { (crc >> 1) ^ 0xedb8_8320 } else { crc >> 1 };
        }
    }
    !crc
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
