//! Object-space ↔ tangent-space normal maps for a mesh, in exactly the basis the renderer uses:
//! each triangle is rasterised in UV space, and at every texel centre inside it the vertex frames
//! are interpolated as the world-space path interpolates them (the normal and the vertex stage's
//! orthogonalised tangent, with w) and rebuilt by `relief_core::shading::tbn`, the CPU mirror of
//! `normals.wgsl`'s `tangent_frame` (normal normalised, tangent Gram–Schmidt orthogonalised,
//! bitangent cross(n, t) · sign(w)). The map decodes are the renderer's too: a tangent-space texel
//! through `shading::decode_tangent_normal` (scale 1), an object-space texel as `texel · 2 − 1`.
//! So a map converted here and drawn in the other mode shades the same.
//!
//! Texels no triangle covers are filled from covered neighbours for `padding` rings (so bilinear
//! and mip sampling at UV seams reads converted texels), and beyond that hold the flat (0, 0, 1).
//! Where UV islands overlap, the triangle drawn last wins.

use glam::{Mat3, Vec2, Vec3, Vec4};
use relief_core::Mesh;
use relief_core::heightmap::{NormalConvention, encode_normal_rgba8};
use relief_core::shading::{decode_tangent_normal, tbn};

/// Which way a map is converted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpaceDirection {
    /// An object-space map in, a tangent-space map out.
    ObjectToTangent,
    /// A tangent-space map in, an object-space map out.
    TangentToObject,
}

/// How [`convert_space_rgba8`] converts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SpaceOptions {
    /// The convention of the tangent-space side (written by object-to-tangent, read by
    /// tangent-to-object).
    pub convention: NormalConvention,
    /// Rings of texels filled past the edge of every UV island.
    pub padding: u32,
}

impl Default for SpaceOptions {
    fn default() -> Self {
        Self { convention: NormalConvention::OpenGl, padding: 4 }
    }
}

/// What a conversion made.
#[derive(Clone, Debug, PartialEq)]
pub struct Converted {
    /// The converted map, RGBA8, alpha 255, the input's size.
    pub rgba8: Vec<u8>,
    /// Texels some triangle covers.
    pub covered: usize,
}

/// Unit vectors per texel, row-major from the top row, and which texels a triangle covers.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvertedNormals {
    /// One unit vector per texel (the flat (0, 0, 1) where nothing covers or pads it).
    pub normals: Vec<Vec3>,
    /// True where a triangle covers the texel centre.
    pub covered: Vec<bool>,
}

/// The texels' bases: for every texel centre inside a triangle, the renderer's TBN there (columns
/// T, B, N in the mesh's local space). Triangles whose UV area is zero cover nothing.
pub fn texel_frames(mesh: &Mesh, width: u32, height: u32) -> Vec<Option<Mat3>> {
    let (w, h) = (width as usize, height as usize);
    let mut frames = vec![None; w * h];
    if w == 0 || h == 0 {
        return frames;
    }
    let vertex = |i: u32| -> Option<(Vec2, Vec3, Vec4)> {
        let i = i as usize;
        let (uv, n, t) = (*mesh.uvs.get(i)?, *mesh.normals.get(i)?, *mesh.tangents.get(i)?);
        // The vertex stage's frame: its normal normalised and its tangent made perpendicular.
        let frame = tbn(n, t);
        Some((uv * Vec2::new(width as f32, height as f32), frame.z_axis, frame.x_axis.extend(t.w)))
    };
    let size = Vec2::new(width as f32, height as f32);
    for triangle in mesh.triangles() {
        let (Some(a), Some(b), Some(c)) = (vertex(triangle[0]), vertex(triangle[1]), vertex(triangle[2])) else {
            continue;
        };
        let area = (b.0 - a.0).perp_dot(c.0 - a.0);
        if !area.is_finite() || area.abs() < 1e-12 {
            continue;
        }
        // Bounded so that a triangle with wild UVs costs at most a few copies of the image.
        let low = a.0.min(b.0).min(c.0).max(-2.0 * size).floor();
        let high = a.0.max(b.0).max(c.0).min(3.0 * size).ceil();
        for ty in low.y as i64..high.y as i64 {
            for tx in low.x as i64..high.x as i64 {
                let p = Vec2::new(tx as f32 + 0.5, ty as f32 + 0.5);
                let la = (b.0 - p).perp_dot(c.0 - p) / area;
                let lb = (c.0 - p).perp_dot(a.0 - p) / area;
                let lc = 1.0 - la - lb;
                const EDGE: f32 = -1e-5;
                if la < EDGE || lb < EDGE || lc < EDGE {
                    continue;
                }
                let n = a.1 * la + b.1 * lb + c.1 * lc;
                let t = a.2 * la + b.2 * lb + c.2 * lc;
                let x = tx.rem_euclid(width as i64) as usize;
                let y = ty.rem_euclid(height as i64) as usize;
                frames[y * w + x] = Some(tbn(n, t));
            }
        }
    }
    frames
}

/// Converts unit vectors per texel between the spaces: the float core of [`convert_space_rgba8`].
/// `input` holds tangent-space normals in `convention` or object-space ones, per `direction`.
pub fn convert_normals(
    mesh: &Mesh,
    width: u32,
    height: u32,
    input: &[Vec3],
    direction: SpaceDirection,
    options: &SpaceOptions,
) -> ConvertedNormals {
    let frames = texel_frames(mesh, width, height);
    let y_sign = if options.convention == NormalConvention::DirectX { -1.0 } else { 1.0 };
    let mut normals = vec![Vec3::Z; frames.len()];
    let mut covered = vec![false; frames.len()];
    for (i, frame) in frames.iter().enumerate() {
        let (Some(frame), Some(&v)) = (frame, input.get(i)) else { continue };
        normals[i] = match direction {
            SpaceDirection::ObjectToTangent => {
                // The frame is orthonormal, so its transpose takes object to tangent space.
                let n = frame.transpose() * v.normalize_or(frame.z_axis);
                Vec3::new(n.x, n.y * y_sign, n.z).normalize_or(Vec3::Z)
            }
            SpaceDirection::TangentToObject => (*frame * Vec3::new(v.x, v.y * y_sign, v.z)).normalize_or(frame.z_axis),
        };
        covered[i] = true;
    }
    pad(&mut normals, &covered, width as usize, height as usize, options.padding);
    ConvertedNormals { normals, covered }
}

/// Fills `rings` rings of uncovered texels around covered ones with the normalised mean of their
/// already filled 4-neighbours.
fn pad(normals: &mut [Vec3], covered: &[bool], w: usize, h: usize, rings: u32) {
    let mut filled = covered.to_vec();
    for _ in 0..rings {
        let mut next = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                if filled[i] {
                    continue;
                }
                let mut sum = Vec3::ZERO;
                let neighbours = [
                    (x > 0).then(|| i - 1),
                    (x + 1 < w).then(|| i + 1),
                    (y > 0).then(|| i - w),
                    (y + 1 < h).then(|| i + w),
                ];
                for j in neighbours.into_iter().flatten() {
                    if filled[j] {
                        sum += normals[j];
                    }
                }
                if sum != Vec3::ZERO {
                    next.push((i, sum.normalize_or(Vec3::Z)));
                }
            }
        }
        if next.is_empty() {
            break;
        }
        for (i, n) in next {
            normals[i] = n;
            filled[i] = true;
        }
    }
}

/// Converts an RGBA8 normal map (row 0 at the top, `width · height · 4` bytes) between object and
/// tangent space for `mesh`, whose UVs, normals and tangents define the basis. An error says why
/// the mesh cannot (no triangle with UV area).
pub fn convert_space_rgba8(
    mesh: &Mesh,
    width: u32,
    height: u32,
    rgba8: &[u8],
    direction: SpaceDirection,
    options: &SpaceOptions,
) -> Result<Converted, String> {
    let texels = width as usize * height as usize;
    if rgba8.len() != texels * 4 {
        return Err(format!("{} bytes of texels for a {width}×{height} image", rgba8.len()));
    }
    let decode = |c: u8| f32::from(c) / 255.0 * 2.0 - 1.0;
    let input: Vec<Vec3> = rgba8
        .chunks_exact(4)
        .map(|t| {
            let texel = Vec3::new(f32::from(t[0]), f32::from(t[1]), f32::from(t[2])) / 255.0;
            match direction {
                // As the renderer reads a tangent-space texel, with the convention applied below.
                SpaceDirection::TangentToObject => decode_tangent_normal(texel, 1.0, false),
                SpaceDirection::ObjectToTangent => Vec3::new(decode(t[0]), decode(t[1]), decode(t[2])),
            }
        })
        .collect();
    let converted = convert_normals(mesh, width, height, &input, direction, options);
    let covered = converted.covered.iter().filter(|&&c| c).count();
    if covered == 0 {
        return Err("its first mesh covers no texel of the map (no triangle has UV area inside it)".into());
    }
    Ok(Converted { rgba8: converted.normals.into_iter().flat_map(encode_normal_rgba8).collect(), covered })
}

#[cfg(test)]
mod tests {
    use std::f32::consts::{PI, TAU};

    use relief_core::TangentMethod;
    use relief_core::primitives::uv_sphere;

    use super::*;

    const W: u32 = 128;
    const H: u32 = 64;

    fn sphere() -> Mesh {
        uv_sphere(1.0, 48, 24)
    }

    /// The unit sphere's point (and normal) at (u, v), as `uv_sphere` parameterises it.
    fn direction(u: f32, v: f32) -> Vec3 {
        let (phi, theta) = (u * TAU, v * PI);
        Vec3::new(-phi.cos() * theta.sin(), theta.cos(), phi.sin() * theta.sin())
    }

    fn texel_uv(i: usize) -> (f32, f32) {
        ((((i % W as usize) as f32) + 0.5) / W as f32, (((i / W as usize) as f32) + 0.5) / H as f32)
    }

    /// Away from the poles, where the sphere's parameterisation pinches.
    fn mid_latitude(i: usize) -> bool {
        (0.2..0.8).contains(&texel_uv(i).1)
    }

    fn scattered_normals() -> Vec<Vec3> {
        (0..W * H)
            .map(|i| {
                let (a, b) = (i as f32 * 0.618, i as f32 * 0.0137);
                Vec3::new(a.cos() * b.sin(), a.sin() * b.sin(), b.cos()).normalize()
            })
            .collect()
    }

    #[test]
    fn object_to_tangent_to_object_round_trips_on_a_sphere() {
        let mesh = sphere();
        let object = scattered_normals();
        for convention in [NormalConvention::OpenGl, NormalConvention::DirectX] {
            let options = SpaceOptions { convention, padding: 0 };
            let tangent = convert_normals(&mesh, W, H, &object, SpaceDirection::ObjectToTangent, &options);
            let covered = tangent.covered.iter().filter(|&&c| c).count();
            // The sphere's UVs cover the image but for the gaps between its pole triangles.
            assert!(covered > (W * H) as usize * 95 / 100 && covered < (W * H) as usize, "{covered}");
            let back = convert_normals(&mesh, W, H, &tangent.normals, SpaceDirection::TangentToObject, &options);
            let worst = (0..object.len())
                .filter(|&i| tangent.covered[i])
                .map(|i| (object[i] - back.normals[i]).length())
                .fold(0.0, f32::max);
            assert!(worst < 1e-5, "{convention:?}: off by {worst}");
            // A real change of basis, not the identity.
            assert!(object.iter().zip(&tangent.normals).any(|(a, b)| (*a - *b).length() > 0.5));
        }
        // Through 8-bit maps: two quantisations of at most 1/255 per channel each.
        let rgba8: Vec<u8> = object.iter().flat_map(|&n| encode_normal_rgba8(n)).collect();
        let options = SpaceOptions::default();
        let tangent = convert_space_rgba8(&mesh, W, H, &rgba8, SpaceDirection::ObjectToTangent, &options).unwrap();
        let covered = convert_normals(&mesh, W, H, &object, SpaceDirection::ObjectToTangent, &options).covered;
        assert_eq!(tangent.covered, covered.iter().filter(|&&c| c).count());
        let back = convert_space_rgba8(&mesh, W, H, &tangent.rgba8, SpaceDirection::TangentToObject, &options).unwrap();
        let worst =
            (0..rgba8.len()).filter(|&b| covered[b / 4]).map(|b| rgba8[b].abs_diff(back.rgba8[b])).max().unwrap_or(0);
        assert!(worst <= 3, "off by {worst} of 255");
    }

    /// The sphere's own normals are its flat tangent-space map, and a tilted tangent-space normal
    /// leans along +u (x) and up the image, towards the north pole (y, OpenGL).
    #[test]
    fn the_basis_is_the_spheres_own() {
        let mesh = sphere();
        let options = SpaceOptions { padding: 0, ..SpaceOptions::default() };
        let geometric: Vec<Vec3> = (0..(W * H) as usize).map(|i| direction(texel_uv(i).0, texel_uv(i).1)).collect();
        let flat = convert_normals(&mesh, W, H, &geometric, SpaceDirection::ObjectToTangent, &options);
        for (i, n) in flat.normals.iter().enumerate().filter(|(i, _)| mid_latitude(*i)) {
            assert!(n.z > 0.998, "texel {i}: {n}");
        }
        let s = std::f32::consts::FRAC_1_SQRT_2;
        for (tilt, towards) in [(Vec3::new(s, 0.0, s), "u"), (Vec3::new(0.0, s, s), "north")] {
            let tilted = vec![tilt; (W * H) as usize];
            let object = convert_normals(&mesh, W, H, &tilted, SpaceDirection::TangentToObject, &options);
            for (i, n) in object.normals.iter().enumerate().filter(|(i, _)| mid_latitude(*i)) {
                let (u, v) = texel_uv(i);
                let (phi, theta) = (u * TAU, v * PI);
                let along = match towards {
                    "u" => Vec3::new(phi.sin(), 0.0, phi.cos()),
                    _ => Vec3::new(phi.cos() * theta.cos(), theta.sin(), -phi.sin() * theta.cos()),
                };
                let expected = (direction(u, v) + along).normalize();
                assert!(n.dot(expected) > 0.995, "{towards}, texel {i}: {n} vs {expected}");
            }
        }
    }

    /// Mirrored UVs (u → 1 − u) give tangents with w = −1; +x still follows +u, which now runs
    /// the other way round the sphere, and +y still points up the image.
    #[test]
    fn mirrored_uvs_keep_x_along_u_and_y_up_the_image() {
        let mut mesh = sphere();
        for uv in &mut mesh.uvs {
            uv.x = 1.0 - uv.x;
        }
        relief_core::tangents::generate_tangents(&mut mesh, TangentMethod::MikkTSpace).unwrap();
        assert!(mesh.tangents.iter().all(|t| t.w < 0.0));
        let options = SpaceOptions { padding: 0, ..SpaceOptions::default() };
        let s = std::f32::consts::FRAC_1_SQRT_2;
        for tilt in [Vec3::new(s, 0.0, s), Vec3::new(0.0, s, s)] {
            let object =
                convert_normals(&mesh, W, H, &vec![tilt; (W * H) as usize], SpaceDirection::TangentToObject, &options);
            for (i, n) in object.normals.iter().enumerate().filter(|(i, _)| mid_latitude(*i)) {
                let (u_mirrored, v) = texel_uv(i);
                let (u, theta) = (1.0 - u_mirrored, v * PI);
                let phi = u * TAU;
                let along = if tilt.x > 0.0 {
                    -Vec3::new(phi.sin(), 0.0, phi.cos())
                } else {
                    Vec3::new(phi.cos() * theta.cos(), theta.sin(), -phi.sin() * theta.cos())
                };
                let expected = (direction(u, v) + along).normalize();
                assert!(n.dot(expected) > 0.995, "{tilt}, texel {i}: {n} vs {expected}");
            }
        }
    }

    #[test]
    fn padding_fills_past_island_edges_and_bad_input_is_refused() {
        // A quad over the left half of the image only.
        let mut mesh = relief_core::primitives::quad(1.0, 1.0);
        for uv in &mut mesh.uvs {
            uv.x *= 0.5;
        }
        let tilted = encode_normal_rgba8(Vec3::new(0.6, 0.0, 0.8));
        let rgba8: Vec<u8> = (0..W * H).flat_map(|_| tilted).collect();
        let options = SpaceOptions { padding: 3, ..SpaceOptions::default() };
        let out = convert_space_rgba8(&mesh, W, H, &rgba8, SpaceDirection::TangentToObject, &options).unwrap();
        assert_eq!(out.covered, (W / 2 * H) as usize);
        let at = |x: u32| {
            let i = ((H / 2 * W + x) * 4) as usize;
            [out.rgba8[i], out.rgba8[i + 1], out.rgba8[i + 2], 255]
        };
        assert_eq!(at(W / 2 + 2), at(W / 2 - 1), "padded from the island's edge");
        assert_eq!(at(W / 2 + 3), [128, 128, 255, 255], "flat beyond the padding");
        assert_ne!(at(W / 2 - 1), [128, 128, 255, 255]);
        assert!(convert_space_rgba8(&mesh, W, H, &rgba8[4..], SpaceDirection::TangentToObject, &options).is_err());
        let mut no_area = mesh.clone();
        no_area.uvs.iter_mut().for_each(|uv| *uv = Vec2::splat(0.5));
        let e = convert_space_rgba8(&no_area, W, H, &rgba8, SpaceDirection::ObjectToTangent, &options).unwrap_err();
        assert!(e.contains("covers no texel"), "{e}");
    }
}
