//! The warnings `relief render` prints for a model's normal maps: mistakes the importer cannot
//! see, since the file says nothing about them.

use relief_core::Material;
use relief_core::texture::Texture;

use super::{ColourTags, Convention, Encoding, TextureKind, inspect_rgba8};

/// Warnings for the tangent-space normal maps of `materials` that look DirectX while the material
/// reads them as OpenGL (or the reverse), or that look sRGB-encoded, one line each naming the
/// material (by index) and the texture, for `relief render` to print. Each texture is inspected
/// once. A convention warning needs the tile vote's verdict: an undetermined map (too flat, or
/// made in both conventions, as DamagedHelmet's is) gives none, since flipping it would light
/// some of its parts inside out whichever way it went.
pub fn normal_map_warnings(materials: &[Material], textures: &[Texture]) -> Vec<String> {
    let mut seen = std::collections::HashMap::new();
    let mut out = Vec::new();
    for (index, material) in materials.iter().enumerate() {
        let Some(texture_id) = material.normal_texture else { continue };
        if material.normal_mode != relief_core::NormalMapMode::TangentSpace {
            continue;
        }
        let Some(texture) = textures.get(texture_id) else { continue };
        let report = seen
            .entry(texture_id)
            .or_insert_with(|| inspect_rgba8(texture.width, texture.height, &texture.rgba8, ColourTags::default()));
        if report.kind != TextureKind::TangentSpaceNormalMap {
            continue;
        }
        let what = format!("material {index}'s normal map (texture {texture_id})");
        match (report.convention, material.normal_green_down) {
            (Some(Convention::DirectX), false) => out.push(format!(
                "{what} looks DirectX (green down the image) but is read as OpenGL: its relief will light inside out; \
                 flip it with `relief texture flip-green`"
            )),
            (Some(Convention::OpenGl), true) => {
                out.push(format!("{what} looks OpenGL (green up the image) but the material reads it as DirectX"))
            }
            _ => {}
        }
        if report.encoding == Some(Encoding::Srgb) {
            out.push(format!(
                "{what} looks sRGB-encoded (vector lengths {:.3} as stored, {:.3} after an sRGB decode): normal maps \
                 are data; save it linear",
                report.lengths_linear.mean, report.lengths_srgb.mean
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use relief_core::heightmap::NormalConvention;

    use super::super::test_maps::{SIZE, bumps, map, srgb_encoded};
    use super::*;

    #[test]
    fn render_warnings_follow_the_materials_convention_flag() {
        let texture = |rgba8: Vec<u8>| {
            Texture::new(SIZE, SIZE, rgba8, relief_core::texture::ColorSpace::Linear).unwrap_or_else(|e| panic!("{e}"))
        };
        // Left half OpenGL, right half DirectX: undetermined, so no convention warning either way.
        let mut mixed = map(&bumps(), NormalConvention::OpenGl);
        for (i, t) in mixed.chunks_exact_mut(4).enumerate() {
            if i as u32 % SIZE >= SIZE / 2 {
                t[1] = 255 - t[1];
            }
        }
        let textures = vec![
            texture(map(&bumps(), NormalConvention::DirectX)),
            texture(srgb_encoded(&map(&bumps(), NormalConvention::OpenGl))),
            texture(map(&bumps(), NormalConvention::OpenGl)),
            texture(mixed),
        ];
        let material = |id: usize, green_down: bool| Material {
            normal_texture: Some(id),
            normal_mode: relief_core::NormalMapMode::TangentSpace,
            normal_green_down: green_down,
            ..Material::default()
        };
        let warnings = normal_map_warnings(
            &[
                material(0, false),
                material(1, false),
                material(2, false),
                material(0, true),
                material(3, false),
                material(3, true),
            ],
            &textures,
        );
        assert_eq!(warnings.len(), 2, "{warnings:?}");
        assert!(warnings[0].starts_with("material 0's normal map (texture 0) looks DirectX"), "{warnings:?}");
        assert!(warnings[1].starts_with("material 1's normal map (texture 1) looks sRGB-encoded"), "{warnings:?}");
    }
}
