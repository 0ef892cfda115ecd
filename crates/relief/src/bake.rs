//! `relief bake HIGH LOW`: `relief_assets::bake` on the command line. The first mesh of each
//! file is read in its own local space (export the two with their transforms applied, so they
//! overlap), and three PNGs are written beside each other: the tangent-space normal map, the
//! object-space one and the height map.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::Context;
use clap::Args;
use relief_assets::bake::{BakeOptions, bake};
use relief_assets::texture_tools::first_mesh;

#[derive(Args, Debug)]
pub struct BakeArgs {
    /// The detailed mesh (any format `relief render` reads); its first mesh is used.
    pub high: PathBuf,
    /// The mesh the maps are for, with UVs; its first mesh is used.
    pub low: PathBuf,
    /// Folder for the maps; written as LOW's name + `_tangent_normal.png`, `_object_normal.png`
    /// and `_height.png`.
    #[arg(long, default_value = ".")]
    pub out_dir: PathBuf,
    /// Map width in texels.
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(1..=16_384))]
    pub width: u32,
    /// Map height in texels.
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(1..=16_384))]
    pub height: u32,
    /// How far from LOW's surface, along its normal either way, HIGH is looked for (default: 5 %
    /// of LOW's bounding-box diagonal).
    #[arg(long, value_parser = parse_distance)]
    pub max_distance: Option<f32>,
    /// Texels each UV island is grown by, so filtering does not bleed the background in.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(0..=64))]
    pub padding: u32,
    /// Threads (0: every core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

fn parse_distance(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(d) if d.is_finite() && d > 0.0 => Ok(d),
        _ => Err(format!("`{s}` is not a positive distance")),
    }
}

pub fn run(args: &BakeArgs) -> anyhow::Result<()> {
    let high = first_mesh(&args.high).with_context(|| format!("reading the high mesh {}", args.high.display()))?;
    let low = first_mesh(&args.low).with_context(|| format!("reading the low mesh {}", args.low.display()))?;
    if !args.out_dir.is_dir() {
        anyhow::bail!("--out-dir {}: not a folder", args.out_dir.display());
    }
    let options = BakeOptions {
        width: args.width,
        height: args.height,
        max_distance: args.max_distance,
        padding: args.padding,
        threads: args.threads,
    };
    let bar = Mutex::new(ProgressBar { shown: std::io::stderr().is_terminal(), last: usize::MAX });
    let baked = bake(&high, &low, &options, &|done, total| {
        if let Ok(mut bar) = bar.lock() {
            bar.update(done, total);
        }
    })?;
    if bar.lock().is_ok_and(|b| b.shown) {
        eprintln!();
    }
    let stem = args.low.file_stem().and_then(|s| s.to_str()).unwrap_or("baked");
    let outputs = [
        ("tangent_normal", &baked.tangent_normals),
        ("object_normal", &baked.object_normals),
        ("height", &baked.heights),
    ];
    for (suffix, texture) in outputs {
        let path = args.out_dir.join(format!("{stem}_{suffix}.png"));
        write_png(&path, texture)?;
        println!("wrote {}", path.display());
    }
    let total = (args.width as usize) * (args.height as usize);
    println!(
        "{} of {total} texels covered by {}'s UVs; {} found no surface within the distance{}",
        baked.covered,
        args.low.display(),
        baked.missed,
        if baked.missed > 0 { " (raise --max-distance, or check that the meshes overlap)" } else { "" }
    );
    println!(
        "height map: black {:+.5}, white {:+.5} from the low surface along its normal (height_scale {:.5})",
        baked.height_min,
        baked.height_min + baked.height_scale,
        baked.height_scale
    );
    Ok(())
}

fn write_png(path: &Path, texture: &relief_core::texture::Texture) -> anyhow::Result<()> {
    let image = image::RgbaImage::from_raw(texture.width, texture.height, texture.rgba8.clone())
        .context("a baked map of the wrong size")?;
    image.save(path).with_context(|| format!("writing {}", path.display()))
}

/// A one-line bar on a terminal; nothing when standard error is a file or a pipe.
struct ProgressBar {
    shown: bool,
    last: usize,
}

impl ProgressBar {
    fn update(&mut self, done: usize, total: usize) {
        if !self.shown || total == 0 {
            return;
        }
        let percent = done * 100 / total;
        if percent == self.last {
            return;
        }
        self.last = percent;
        let filled = percent * 30 / 100;
        let mut err = std::io::stderr();
        let _ = write!(err, "\rbaking [{}{}] {percent:3} %", "#".repeat(filled), ".".repeat(30 - filled));
        let _ = err.flush();
    }
}
