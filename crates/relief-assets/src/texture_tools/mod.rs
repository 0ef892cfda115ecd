//! Texture tools, each a function here and a `relief texture …` subcommand: height maps to
//! tangent-space normal maps ([`height_to_normal_file`]), the green flip between the OpenGL and
//! DirectX conventions ([`flip_green_file`]), conversion between object-space and tangent-space
//! maps for a mesh ([`space`]), and [`inspect`], which says what a texture is and what is wrong
//! with it.
//!
//! This module owns reading and writing the images these tools work on, through the importers'
//! bounded reader and under an [`ImportBudget`]'s texel limit, so a tool refuses what an import
//! would. The math that needs no file lives in `relief_core::heightmap` (height fields, wrap modes,
//! conventions) and in [`space`] and [`inspect`] on plain texel slices. It never touches the GPU.

pub mod inspect;
pub mod space;

use std::path::{Path, PathBuf};

use relief_core::heightmap::{HeightField, NormalMapOptions, flip_green_rgba8, normal_map_rgba8_with};

use crate::ImportBudget;
use crate::images::Encoded;

pub use inspect::{
    ColourTags, Convention, Encoding, Inspection, TextureKind, TileVote, inspect_file, inspect_rgba8,
    is_two_channel_rgba8, normal_map_warnings,
};
pub use space::{SpaceDirection, SpaceOptions, convert_space_rgba8};

/// Bad input or output of a texture tool; every variant names the file and what is wrong with it.
#[derive(Debug, thiserror::Error)]
pub enum TextureToolError {
    /// An input image cannot be read, decoded, or is beyond the size limits.
    #[error("{}: {message}", path.display())]
    Read {
        /// The image file as given.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// The output cannot be written (or is not a `.png`).
    #[error("{}: {message}", path.display())]
    Write {
        /// The output file as given.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// The model file cannot be imported (the importer's error names the file).
    #[error(transparent)]
    Import(#[from] crate::ImportError),
    /// The model's first mesh cannot define a tangent basis for the map.
    #[error("{}: {message}", path.display())]
    Model {
        /// The model file as given.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
}

/// An image as read for a tool: the file's bytes (for container tags) and its header, checked
/// against the budget, not yet decoded.
#[derive(Debug)]
pub struct SourceImage {
    path: PathBuf,
    encoded: Encoded<'static>,
}

impl SourceImage {
    /// Reads `path` through the bounded reader and its header; a size of zero, past 16384 on a
    /// side, or more texels than `budget.max_texels` is refused before any texel is decoded.
    pub fn read(path: &Path, budget: &ImportBudget) -> Result<Self, TextureToolError> {
        let read_error = |message: String| TextureToolError::Read { path: path.to_path_buf(), message };
        let bytes = crate::uri::read_bounded(path).map_err(|e| read_error(format!("cannot read: {e}")))?;
        let encoded = Encoded::new(bytes).map_err(read_error)?;
        if encoded.texels() > budget.max_texels {
            return Err(read_error(format!(
                "{}×{} is {} texels, more than the limit of {}",
                encoded.width,
                encoded.height,
                encoded.texels(),
                budget.max_texels
            )));
        }
        Ok(Self { path: path.to_path_buf(), encoded })
    }

    /// Width and height in texels, as the header declares them.
    pub fn size(&self) -> (u32, u32) {
        (self.encoded.width, self.encoded.height)
    }

    /// The file's bytes as read.
    pub fn bytes(&self) -> &[u8] {
        self.encoded.bytes()
    }

    /// Decoded at the file's own depth and channels.
    pub fn decode(&self) -> Result<image::DynamicImage, TextureToolError> {
        self.encoded.decode_image().map_err(|message| TextureToolError::Read { path: self.path.clone(), message })
    }

    /// Decoded to 8-bit RGBA, row 0 at the top.
    pub fn decode_rgba8(&self) -> Result<Vec<u8>, TextureToolError> {
        Ok(self.decode()?.into_rgba8().into_raw())
    }
}

/// Checks that `out` names a `.png` in a folder that exists, before any work is done: normal maps
/// are data, and a lossy format (JPEG) would bend every vector.
pub fn check_png_output(out: &Path) -> Result<(), TextureToolError> {
    let write_error = |message: String| TextureToolError::Write { path: out.to_path_buf(), message };
    if out.extension().is_none_or(|e| !e.eq_ignore_ascii_case("png")) {
        return Err(write_error("the output must be a .png file (normal maps are data; JPEG would bend them)".into()));
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty())
        && !dir.is_dir()
    {
        return Err(write_error(format!("the folder {} does not exist", dir.display())));
    }
    Ok(())
}

/// Writes `image` as PNG to `out` (no sRGB or gamma chunk: the texels are data).
pub fn write_png(out: &Path, image: &image::DynamicImage) -> Result<(), TextureToolError> {
    check_png_output(out)?;
    let mut bytes = Vec::new();
    image
        .write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)
        .map_err(|e| TextureToolError::Write { path: out.to_path_buf(), message: format!("cannot encode: {e}") })?;
    std::fs::write(out, bytes)
        .map_err(|e| TextureToolError::Write { path: out.to_path_buf(), message: format!("cannot write: {e}") })
}

/// RGBA8 texels (row 0 at the top) as an image; `None` when the slice is not `width · height · 4`.
pub fn rgba8_image(width: u32, height: u32, rgba8: Vec<u8>) -> Option<image::DynamicImage> {
    image::RgbaImage::from_raw(width, height, rgba8).map(image::DynamicImage::ImageRgba8)
}

/// The heights of an image: its luminance in 0..1 from black to white, at the file's own depth (a
/// 16-bit height map keeps its 16 bits).
pub fn height_field_of(image: &image::DynamicImage) -> HeightField {
    let luma = image.to_luma32f();
    HeightField { width: luma.width(), height: luma.height(), data: luma.into_raw() }
}

/// `relief texture height-to-normal`: a height image in, a tangent-space normal map (PNG, RGBA8)
/// out, made by `relief_core::heightmap::height_to_normals_with` with `options`.
pub fn height_to_normal_file(
    input: &Path,
    out: &Path,
    options: &NormalMapOptions,
    budget: &ImportBudget,
) -> Result<(), TextureToolError> {
    check_png_output(out)?;
    let source = SourceImage::read(input, budget)?;
    let field = height_field_of(&source.decode()?);
    let (width, height) = (field.width, field.height);
    let image = rgba8_image(width, height, normal_map_rgba8_with(&field, options))
        .ok_or_else(|| TextureToolError::Read { path: input.to_path_buf(), message: "decoded size mismatch".into() })?;
    write_png(out, &image)
}

/// Flips the green channel of an image in place of its own depth: `max − g`, exactly −y under the
/// [−1, 1] decode, so twice is the identity. 8-bit images stay 8-bit RGBA, deeper ones 16-bit.
pub fn flip_green_image(image: image::DynamicImage) -> image::DynamicImage {
    use image::DynamicImage as D;
    match image {
        D::ImageLuma16(_)
        | D::ImageLumaA16(_)
        | D::ImageRgb16(_)
        | D::ImageRgba16(_)
        | D::ImageRgb32F(_)
        | D::ImageRgba32F(_) => {
            let mut deep = image.into_rgba16();
            for texel in deep.pixels_mut() {
                texel.0[1] = u16::MAX - texel.0[1];
            }
            D::ImageRgba16(deep)
        }
        other => {
            let mut rgba = other.into_rgba8();
            flip_green_rgba8(&mut rgba);
            D::ImageRgba8(rgba)
        }
    }
}

/// `relief texture flip-green`: the same map in the other convention (OpenGL ↔ DirectX).
pub fn flip_green_file(input: &Path, out: &Path, budget: &ImportBudget) -> Result<(), TextureToolError> {
    check_png_output(out)?;
    let source = SourceImage::read(input, budget)?;
    write_png(out, &flip_green_image(source.decode()?))
}

/// The first mesh of a model file, in its own local (object) space, with the tangents the renderer
/// would draw it with once normal-mapped: the file's own, or MikkTSpace's. (An import leaves a
/// mesh whose material has no normal map with placeholder tangents that follow no UV direction,
/// so those are regenerated here.)
pub fn first_mesh(model: &Path) -> Result<relief_core::Mesh, TextureToolError> {
    let imported = crate::import(model)?;
    let Some(first) = imported.meshes.into_iter().next() else {
        return Err(TextureToolError::Model { path: model.to_path_buf(), message: "the model has no mesh".into() });
    };
    let mut mesh = first.mesh;
    if !first.tangents_supplied {
        relief_core::tangents::generate_tangents(&mut mesh, relief_core::TangentMethod::MikkTSpace)
            .map_err(|e| TextureToolError::Model { path: model.to_path_buf(), message: e.to_string() })?;
    }
    Ok(mesh)
}

/// `relief texture object-to-tangent` and `tangent-to-object`: `input` converted for the first
/// mesh of `model` and written to `out` as PNG (see [`space`]). Returns how many texels the
/// mesh's triangles cover.
pub fn convert_space_file(
    model: &Path,
    input: &Path,
    out: &Path,
    direction: SpaceDirection,
    options: &SpaceOptions,
    budget: &ImportBudget,
) -> Result<usize, TextureToolError> {
    check_png_output(out)?;
    let source = SourceImage::read(input, budget)?;
    let (width, height) = source.size();
    let rgba8 = source.decode_rgba8()?;
    let mesh = first_mesh(model)?;
    let converted = convert_space_rgba8(&mesh, width, height, &rgba8, direction, options)
        .map_err(|message| TextureToolError::Model { path: model.to_path_buf(), message })?;
    let image = rgba8_image(width, height, converted.rgba8)
        .ok_or_else(|| TextureToolError::Read { path: input.to_path_buf(), message: "decoded size mismatch".into() })?;
    write_png(out, &image)?;
    Ok(converted.covered)
}
