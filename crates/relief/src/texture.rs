//! `relief texture …`: the texture tools of `relief_assets::texture_tools` on the command line,
//! with their options and the `clap::ValueEnum`s that name the library's closed sets (wrap mode,
//! convention, filter), each mapped by one `From`.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, Subcommand, ValueEnum};
use relief_assets::ImportBudget;
use relief_assets::texture_tools::{self, SpaceDirection, SpaceOptions};
use relief_core::heightmap::{NormalConvention, NormalFilter, NormalMapOptions, WrapMode};

#[derive(Args, Debug)]
pub struct TextureArgs {
    #[command(subcommand)]
    pub tool: Tool,
}

#[derive(Subcommand, Debug)]
pub enum Tool {
    /// Make a tangent-space normal map (PNG) from a height map (its luminance, white high).
    HeightToNormal(HeightToNormalArgs),
    /// Flip a normal map's green channel: OpenGL <-> DirectX convention.
    FlipGreen(FlipGreenArgs),
    /// Turn an object-space normal map into a tangent-space one for MODEL's first mesh, in the
    /// tangent basis the renderer draws it with.
    ObjectToTangent(SpaceArgs),
    /// Turn a tangent-space normal map into an object-space one for MODEL's first mesh.
    TangentToObject(SpaceArgs),
    /// Say what a texture is and what is wrong with it: tangent-space normal map or not, OpenGL or
    /// DirectX (or undetermined), sRGB-encoded or tagged, normalised, two-channel.
    Inspect(InspectArgs),
}

#[derive(Args, Debug)]
pub struct HeightToNormalArgs {
    /// Height map (PNG, JPEG or WebP; 16-bit PNGs keep their depth).
    pub input: PathBuf,
    /// Output normal map (.png).
    pub out: PathBuf,
    /// Slope scale: a height step from black to white rises this many texels.
    #[arg(long, default_value_t = 2.0, value_parser = parse_strength)]
    pub strength: f32,
    /// How the heights continue past the image's edges.
    #[arg(long, value_enum, default_value_t = WrapArg::Repeat)]
    pub wrap: WrapArg,
    /// Which way the output's green channel points.
    #[arg(long, value_enum, default_value_t = ConventionArg::Opengl)]
    pub convention: ConventionArg,
    /// The difference stencil for the slopes.
    #[arg(long, value_enum, default_value_t = FilterArg::Sobel)]
    pub filter: FilterArg,
}

#[derive(Args, Debug)]
pub struct FlipGreenArgs {
    /// Normal map to flip.
    pub input: PathBuf,
    /// Output (.png; 8-bit stays 8-bit, 16-bit stays 16-bit).
    pub out: PathBuf,
}

#[derive(Args, Debug)]
pub struct SpaceArgs {
    /// A model (.glb, .gltf, .obj): its first mesh's UVs, normals and tangents (from the file, or
    /// MikkTSpace) define the basis.
    pub model: PathBuf,
    /// The normal map to convert.
    pub input: PathBuf,
    /// Output (.png), the input's size.
    pub out: PathBuf,
    /// Convention of the tangent-space side (written by object-to-tangent, read by
    /// tangent-to-object).
    #[arg(long, value_enum, default_value_t = ConventionArg::Opengl)]
    pub convention: ConventionArg,
    /// Texels filled past the edge of every UV island, so filtering at seams reads converted
    /// texels.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(0..=64))]
    pub padding: u32,
}

#[derive(Args, Debug)]
pub struct InspectArgs {
    /// The texture to inspect.
    pub file: PathBuf,
    /// Print one JSON object instead of the report.
    #[arg(long)]
    pub json: bool,
}

/// `--wrap`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum WrapArg {
    /// The heights tile (seamless textures).
    Repeat,
    /// The heights do not tile: each edge continues along its own slope.
    Clamp,
}

impl From<WrapArg> for WrapMode {
    fn from(arg: WrapArg) -> Self {
        match arg {
            WrapArg::Repeat => Self::Repeat,
            WrapArg::Clamp => Self::Clamp,
        }
    }
}

/// `--convention`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ConventionArg {
    /// Green up the image (OpenGL, glTF, Blender, Relief).
    Opengl,
    /// Green down the image (DirectX, Unreal).
    Directx,
}

impl From<ConventionArg> for NormalConvention {
    fn from(arg: ConventionArg) -> Self {
        match arg {
            ConventionArg::Opengl => Self::OpenGl,
            ConventionArg::Directx => Self::DirectX,
        }
    }
}

/// `--filter`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FilterArg {
    /// 3 × 3 Sobel: smooths across the other axis.
    Sobel,
    /// Central difference: sharpest, noisier.
    Central,
}

impl From<FilterArg> for NormalFilter {
    fn from(arg: FilterArg) -> Self {
        match arg {
            FilterArg::Sobel => Self::Sobel,
            FilterArg::Central => Self::CentralDifference,
        }
    }
}

fn parse_strength(s: &str) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|_| format!("strength `{s}` is not a number"))?;
    if !v.is_finite() || !(0.0..=10_000.0).contains(&v) {
        return Err(format!("strength `{s}` must be between 0 and 10000"));
    }
    Ok(v)
}

pub fn run(args: &TextureArgs) -> anyhow::Result<()> {
    let budget = ImportBudget::default();
    match &args.tool {
        Tool::HeightToNormal(a) => {
            let options = NormalMapOptions {
                strength: a.strength,
                filter: a.filter.into(),
                wrap: a.wrap.into(),
                convention: a.convention.into(),
            };
            texture_tools::height_to_normal_file(&a.input, &a.out, &options, &budget)?;
            println!("wrote {}", a.out.display());
        }
        Tool::FlipGreen(a) => {
            texture_tools::flip_green_file(&a.input, &a.out, &budget)?;
            println!("wrote {}", a.out.display());
        }
        Tool::ObjectToTangent(a) => convert(a, SpaceDirection::ObjectToTangent, &budget)?,
        Tool::TangentToObject(a) => convert(a, SpaceDirection::TangentToObject, &budget)?,
        Tool::Inspect(a) => {
            let report = texture_tools::inspect_file(&a.file, &budget)?;
            let name = a.file.display().to_string();
            if a.json {
                println!("{}", report.to_json(&name)?);
            } else {
                print!("{}", report.to_text(&name));
            }
        }
    }
    Ok(())
}

fn convert(a: &SpaceArgs, direction: SpaceDirection, budget: &ImportBudget) -> anyhow::Result<()> {
    let options = SpaceOptions { convention: a.convention.into(), padding: a.padding };
    let covered = texture_tools::convert_space_file(&a.model, &a.input, &a.out, direction, &options, budget)
        .with_context(|| format!("converting {}", a.input.display()))?;
    println!("wrote {} ({covered} texels inside the mesh's triangles)", a.out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn strength_is_checked() {
        assert_eq!(parse_strength("2.5"), Ok(2.5));
        assert!(parse_strength("-1").is_err());
        assert!(parse_strength("nan").is_err());
        assert!(parse_strength("abc").unwrap_err().contains("not a number"));
    }

    #[test]
    fn option_names_map_to_the_library() {
        assert_eq!(WrapMode::from(WrapArg::Clamp), WrapMode::Clamp);
        assert_eq!(NormalConvention::from(ConventionArg::Directx), NormalConvention::DirectX);
        assert_eq!(NormalFilter::from(FilterArg::Central), NormalFilter::CentralDifference);
        assert_eq!(ConventionArg::from_str("opengl", false), Ok(ConventionArg::Opengl));
    }
}
