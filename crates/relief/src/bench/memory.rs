//! Peak resident memory of `relief render` on a model, for `relief bench --suite models`.
//!
//! Each model is rendered by a fresh `relief render` process (the README's command, at the bench's
//! size and backend), which reports its own high-water mark (`VmHWM` of `/proc/self/status`) when
//! `RELIEF_REPORT_PEAK_RSS=1`; the demo's peak, from the same command with no model, is the
//! baseline of the driver and wgpu that every run pays. What a model adds above it is compared with
//! the data it brings: its decoded textures with their mip chains and its meshes' vertex and index
//! data.

use std::path::Path;
use std::process::Command;

use anyhow::{Context, bail};

use crate::gpu::GpuArgs;

/// The environment variable that makes `relief` print its peak resident memory before it exits.
pub const REPORT_PEAK: &str = "RELIEF_REPORT_PEAK_RSS";
/// The line it prints, followed by the peak in KiB.
const PEAK_LINE: &str = "relief: peak resident memory (KiB): ";

/// This process's peak resident set size in bytes (Linux), or `None` where `/proc` does not say.
pub fn own_peak_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.trim_start_matches("VmHWM:").trim().trim_end_matches("kB").trim().parse().ok()?;
    Some(kib * 1024)
}

/// Prints the line [`peak_of_render`] reads, when asked to by the environment.
pub fn report_own_peak_if_asked() {
    if std::env::var_os(REPORT_PEAK).is_some_and(|v| v == "1") {
        match own_peak_bytes() {
            Some(bytes) => eprintln!("{PEAK_LINE}{}", bytes / 1024),
            None => eprintln!("{PEAK_LINE}unknown (no VmHWM in /proc/self/status)"),
        }
    }
}

/// The median over `runs` fresh `relief render` processes of their peak resident memory in bytes:
/// of the demo when `model` is `None`.
pub fn peak_of_render(model: Option<&Path>, gpu: &GpuArgs, runs: u32) -> anyhow::Result<u64> {
    let exe = std::env::current_exe().context("finding the relief program to run")?;
    let out_dir = std::env::temp_dir().join(format!("relief-bench-memory-{}", std::process::id()));
    std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let mut peaks = Vec::new();
    for _ in 0..runs.max(1) {
        let mut command = Command::new(&exe);
        command.arg("render");
        if let Some(model) = model {
            command.arg(model);
        }
        command
            .args(["--out", &out_dir.join("frame.png").to_string_lossy()])
            .args(["--width", &gpu.width.to_string(), "--height", &gpu.height.to_string()])
            .env(REPORT_PEAK, "1");
        if let Some(backend) = clap::ValueEnum::to_possible_value(&gpu.backend) {
            command.args(["--backend", backend.get_name()]);
        }
        if let Some(msaa) = gpu.msaa.and_then(|m| clap::ValueEnum::to_possible_value(&m)) {
            command.args(["--msaa", msaa.get_name()]);
        }
        let output = command.output().with_context(|| format!("running {}", exe.display()))?;
        let stderr = String::from_utf8_lossy(&output.stderr);
        if !output.status.success() {
            bail!(
                "relief render {} failed: {}",
                model.map_or("(demo)".into(), |m| m.display().to_string()),
                stderr.trim()
            );
        }
        let Some(kib) =
            stderr.lines().find_map(|l| l.strip_prefix(PEAK_LINE)).and_then(|v| v.trim().parse::<u64>().ok())
        else {
            bail!("relief render printed no peak memory (is /proc mounted?): {}", stderr.trim());
        };
        peaks.push(kib * 1024);
    }
    let _ = std::fs::remove_dir_all(&out_dir);
    peaks.sort_unstable();
    Ok(peaks[peaks.len() / 2])
}

/// The bytes a model brings: every texture's texels with its mip chain (as imported, or as the
/// upload would build it) and every mesh's attributes and indices.
pub fn decoded_bytes(imported: &relief_assets::Imported) -> (u64, u64) {
    let textures: u64 = imported
        .textures
        .iter()
        .map(|t| {
            let chain: u64 = if t.has_mips() {
                t.mips.iter().map(|m| m.rgba8.len() as u64).sum()
            } else {
                t.mip_chain().iter().map(|m| m.rgba8.len() as u64).sum()
            };
            t.rgba8.len() as u64 + chain
        })
        .sum();
    let meshes: u64 = imported
        .meshes
        .iter()
        .map(|m| {
            let m = &m.mesh;
            let optional = m.optional.uv1.as_ref().map_or(0, |v| v.len() * 8)
                + m.optional.colors.as_ref().map_or(0, |c| c.len() * 16);
            (m.positions.len() * 12 + m.normals.len() * 12 + m.uvs.len() * 8 + m.tangents.len() * 16) as u64
                + m.indices.len() as u64 * 4
                + optional as u64
        })
        .sum();
    (textures, meshes)
}
