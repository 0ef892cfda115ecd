//! Oracles for a shaded frame that do not share the code path under test, so that an image of the
//! engine's own making can be accepted only when something independent agrees with it:
//!
//! - the **unculled render**: every light applied to every pixel, no cluster lists, no lookup;
//! - the **CPU mirror** of the equations (`relief_core::shading::shade`) on sampled pixels, with the
//!   surface point found by casting the pixel's ray at the scene's triangles on the CPU. Everything
//!   the shader would read there is found on the CPU too, from the scene's data and not from any
//!   GPU view: the UV, normal and tangent interpolated at the hit, the diffuse and normal textures
//!   sampled trilinearly at that UV (the level from the UV footprint of the neighbouring pixels'
//!   rays, as a GPU takes it from its derivatives), and the tangent frame built on the CPU. So a
//!   fault in texturing, UV transforms, the tangent frame or normal mapping shows here, as does a
//!   light that is lost, misplaced or mis-attenuated.

#![allow(dead_code)]

use glam::{Mat3, Vec2, Vec3, Vec4};
use image::RgbaImage;
use relief_core::colour;
use relief_core::scene::Scene;
use relief_core::shading::{self, Surface};
use relief_core::texture::{ColorSpace, Texture};
use relief_core::{NormalMapMode, SurfaceDetail};
use relief_render::{FrameOptions, GpuContext, OffscreenTarget, RenderTarget, Renderer};

/// Levels the CPU mirror may differ by on a sampled pixel. What is left between the two is the
/// GPU's own filtering arithmetic (texel weights in fixed point, its level-of-detail
/// approximation between mip levels) and the 8-bit rounding of the output: measured at most 4
/// levels on the demo at 480×270 (minified, so trilinear) and 2 at 1920×1080, on llvmpipe and
/// lavapipe alike. A normal map read with its green channel the wrong way round is 152 levels off.
pub const MIRROR_TOLERANCE: u8 = 4;

#[derive(Debug)]
pub struct OracleReport {
    /// Largest difference from the unculled render, in levels.
    pub unculled_max_diff: u8,
    pub mirror_samples: usize,
    pub mirror_max_diff: u8,
    pub mirror_worst: (u32, u32),
    /// Samples where the image is brighter than ambient light alone (so the light is tested).
    pub lit_samples: usize,
}

pub fn render(ctx: &GpuContext, scene: &Scene, size: (u32, u32), msaa: u32, options: &FrameOptions) -> RgbaImage {
    let target = OffscreenTarget::new(ctx, size.0, size.1, msaa).unwrap();
    let mut renderer = Renderer::new(ctx, target.format(), msaa);
    let mut gpu = renderer.upload(ctx, scene).unwrap();
    renderer.render(ctx, &mut gpu, scene, &target, options).unwrap();
    target.read_rgba8(ctx).unwrap()
}

/// Where a pixel's ray meets the scene.
#[derive(Clone, Copy, Debug)]
struct Hit {
    object: usize,
    position: Vec3,
    triangle: usize,
    /// Barycentric weights of the triangle's second and third corners.
    bary: Vec2,
}

/// The nearest hit of pixel centre `pixel`'s ray.
fn cast(scene: &Scene, size: (u32, u32), pixel: Vec2) -> Option<Hit> {
    let aspect = size.0 as f32 / size.1 as f32;
    let world_from_clip = scene.camera.clip_from_world(aspect).inverse();
    let ndc = Vec2::new(pixel.x / size.0 as f32 * 2.0 - 1.0, 1.0 - pixel.y / size.1 as f32 * 2.0);
    let origin = world_from_clip.project_point3(ndc.extend(0.0));
    let dir = world_from_clip.project_point3(ndc.extend(1.0)) - origin;
    let mut best: Option<(f32, usize, usize, Vec2)> = None;
    for (o, object) in scene.objects.iter().enumerate() {
        let mesh = &scene.meshes[object.mesh];
        for (t, tri) in mesh.indices.chunks_exact(3).enumerate() {
            let [a, b, c] =
                [0, 1, 2].map(|k| object.world_from_local.transform_point3(mesh.positions[tri[k] as usize]));
            // Möller–Trumbore.
            let (e1, e2) = (b - a, c - a);
            let p = dir.cross(e2);
            let det = e1.dot(p);
            if det.abs() < 1e-12 {
                continue;
            }
            let s = origin - a;
            let u = s.dot(p) / det;
            let q = s.cross(e1);
            let v = dir.dot(q) / det;
            let d = e2.dot(q) / det;
            if u < 0.0 || v < 0.0 || u + v > 1.0 || d <= 0.0 {
                continue;
            }
            if best.is_none_or(|(bd, ..)| d < bd) {
                best = Some((d, o, t, Vec2::new(u, v)));
            }
        }
    }
    best.map(|(d, object, triangle, bary)| Hit { object, position: origin + dir * d, triangle, bary })
}

/// A vertex attribute interpolated at `hit`.
fn interpolate<T>(scene: &Scene, hit: &Hit, values: &[T]) -> T
where
    T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
{
    let mesh = &scene.meshes[scene.objects[hit.object].mesh];
    let [a, b, c] = [0, 1, 2].map(|k| values[mesh.indices[hit.triangle * 3 + k] as usize]);
    a * (1.0 - hit.bary.x - hit.bary.y) + b * hit.bary.x + c * hit.bary.y
}

/// A texture's mip chain as whole textures, level 0 first (the CPU's own box filter,
/// `Texture::mip_chain`, which is what the renderer uploads), so that each level is sampled by the
/// CPU mirror of a bilinear sampler.
fn levels(texture: &Texture) -> Vec<Texture> {
    let below = texture.mip_chain().into_iter().map(|m| Texture {
        width: m.width,
        height: m.height,
        rgba8: m.rgba8,
        mips: Vec::new(),
        mipmaps: false,
        ..texture.clone()
    });
    std::iter::once(texture.clone()).chain(below).collect()
}

/// What a trilinear sampler returns at `uv` for a pixel whose footprint in UV is `du` along x and
/// `dv` along y (the GPU's level of detail: log2 of the longer footprint in texels).
fn sample_trilinear(levels: &[Texture], uv: Vec2, du: Vec2, dv: Vec2) -> Vec4 {
    let size = Vec2::new(levels[0].width as f32, levels[0].height as f32);
    let rho = (du * size).length().max((dv * size).length());
    let last = levels.len() - 1;
    let lod = rho.log2().clamp(0.0, last as f32);
    let (low, t) = (lod.floor() as usize, lod.fract());
    let a = shading::sample_bilinear(&levels[low], uv);
    if t == 0.0 || low == last { a } else { a.lerp(shading::sample_bilinear(&levels[low + 1], uv), t) }
}

/// The albedo and mapped world normal the shader would find at `hit`, from the scene's data alone.
/// `du`, `dv`: the UV footprint of the pixel (to the next pixel's hit along x and y).
fn surface_inputs(scene: &Scene, mips: &[Vec<Texture>], hit: &Hit, du: Vec2, dv: Vec2) -> (Vec3, Vec3) {
    let object = &scene.objects[hit.object];
    let mesh = &scene.meshes[object.mesh];
    let material = &scene.materials[object.material];
    assert!(
        material.surface_detail == SurfaceDetail::None && material.height_texture.is_none(),
        "the oracle models normal and diffuse maps only"
    );
    let uv = interpolate(scene, hit, &mesh.uvs);
    // A slot's UV transform moves the footprint with the coordinate.
    let sample = |levels: &[Texture], slot: &relief_core::material::UvTransform| {
        assert_eq!(slot.set, 0, "the oracle models the first UV set");
        let at = slot.apply(uv);
        sample_trilinear(levels, at, slot.apply(uv + du) - at, slot.apply(uv + dv) - at)
    };
    let colour = mesh.optional.colors.as_ref().map_or(Vec4::ONE, |c| interpolate(scene, hit, c));
    let mut albedo = material.diffuse * colour.truncate();
    if let Some(t) = material.diffuse_texture {
        assert_eq!(scene.textures[t].color_space, ColorSpace::Srgb, "a diffuse texture is colour");
        albedo *= sample(&mips[t], &material.diffuse_uv).truncate();
    }
    let normal_from_local = Mat3::from_mat4(object.world_from_local).inverse().transpose();
    let n = (normal_from_local * interpolate(scene, hit, &mesh.normals)).normalize();
    let normal = match (material.normal_texture, material.normal_mode) {
        (Some(t), NormalMapMode::TangentSpace) => {
            let texel = sample(&mips[t], &material.normal_uv).truncate();
            let local_tangent = interpolate(scene, hit, &mesh.tangents);
            // Tangents are directions on the surface: the model matrix moves them.
            let t_world = Mat3::from_mat4(object.world_from_local) * local_tangent.truncate();
            let frame = shading::tbn(n, t_world.normalize().extend(local_tangent.w));
            (frame * shading::decode_tangent_normal(texel, material.normal_scale, material.normal_green_down))
                .normalize()
        }
        (None, _) | (_, NormalMapMode::None) => n,
        (Some(_), mode) => panic!("the oracle does not model {mode:?} normal maps"),
    };
    (albedo, normal)
}

/// The face (object, geometric normal) a triangle belongs to, to tell face interiors from edges.
fn face(scene: &Scene, hit: &Hit) -> (usize, [i32; 3]) {
    let (object, triangle) = (hit.object, hit.triangle);
    let o = &scene.objects[object];
    let mesh = &scene.meshes[o.mesh];
    let n = mesh.normals[mesh.indices[triangle * 3] as usize];
    let n = (Mat3::from_mat4(o.world_from_local).inverse().transpose() * n).normalize();
    (object, (n * 100.0).round().as_ivec3().to_array())
}

/// Checks `image` (rendered from `scene` at `size` with `msaa` samples and `options`) against both
/// oracles on `ctx`. Samples lie on a grid `step` pixels apart, on face interiors only.
pub fn check(
    ctx: &GpuContext,
    scene: &Scene,
    image: &RgbaImage,
    size: (u32, u32),
    msaa: u32,
    options: &FrameOptions,
    step: u32,
) -> OracleReport {
    assert_eq!(image.dimensions(), size, "the image under test has the size it claims");
    let unculled = render(ctx, scene, size, msaa, &FrameOptions { culling: false, ..*options });
    let unculled_max_diff = image
        .pixels()
        .zip(unculled.pixels())
        .map(|(p, q)| (0..3).map(|i| p[i].abs_diff(q[i])).max().unwrap_or(0))
        .max()
        .unwrap_or(0);

    let mips: Vec<Vec<Texture>> = scene.textures.iter().map(|t| levels(t)).collect();
    let ambient_only: Vec<_> =
        scene.lights.iter().map(|l| relief_core::Light { color: l.color * l.ambient, ..*l }).collect();
    let mut report =
        OracleReport { unculled_max_diff, mirror_samples: 0, mirror_max_diff: 0, mirror_worst: (0, 0), lit_samples: 0 };
    for y in (step / 2..size.1).step_by(step as usize) {
        for x in (step / 2..size.0).step_by(step as usize) {
            let centre = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let Some(hit) = cast(scene, size, centre) else { continue };
            let here = face(scene, &hit);
            // Away from silhouettes and cube edges, where MSAA blends and the normal changes.
            let around: Vec<_> = [(-2.0, 0.0), (2.0, 0.0), (0.0, -2.0), (0.0, 2.0), (1.0, 0.0), (0.0, 1.0)]
                .iter()
                .map(|&(dx, dy)| cast(scene, size, centre + Vec2::new(dx, dy)).filter(|h| face(scene, h) == here))
                .collect();
            if around.iter().any(Option::is_none) {
                continue;
            }
            let (right, below) = (around[4].unwrap(), around[5].unwrap());
            let mesh = &scene.meshes[scene.objects[hit.object].mesh];
            let uv_at = |h: &Hit| interpolate(scene, h, &mesh.uvs);
            let (du, dv) = (uv_at(&right) - uv_at(&hit), uv_at(&below) - uv_at(&hit));
            let (albedo, n) = surface_inputs(scene, &mips, &hit, du, dv);
            let (object, position) = (hit.object, hit.position);
            let material = &scene.materials[scene.objects[object].material];
            let model = options.shading_override.unwrap_or(material.shading);
            let surface = Surface { position, normal: n, albedo };
            let expect = colour::encode_srgb8(
                shading::shade(&surface, material, model, scene.camera.eye(), &scene.lights).color(),
            );
            let ambient = colour::encode_srgb8(
                shading::shade(&surface, material, model, scene.camera.eye(), &ambient_only).ambient,
            );
            let got = image.get_pixel(x, y);
            let d = (0..3).map(|i| got[i].abs_diff(expect[i])).max().unwrap_or(0);
            report.mirror_samples += 1;
            report.lit_samples += usize::from((0..3).any(|i| got[i] > ambient[i].saturating_add(20)));
            if d > report.mirror_max_diff {
                report.mirror_max_diff = d;
                report.mirror_worst = (x, y);
            }
        }
    }
    report
}

/// Asserts both oracles agree with `image`: the unculled render within `unculled_tolerance` levels
/// (1 on the backend that made it), the CPU mirror within [`MIRROR_TOLERANCE`] on at least
/// `min_samples` sampled pixels, most of them lit by more than ambient light.
pub fn assert_agrees(label: &str, report: &OracleReport, unculled_tolerance: u8, min_samples: usize) {
    eprintln!("{label}: oracles {report:?}");
    assert!(
        report.unculled_max_diff <= unculled_tolerance,
        "{label}: differs from the unculled render by {} levels",
        report.unculled_max_diff
    );
    assert!(report.mirror_samples >= min_samples, "{label}: only {} sampled pixels", report.mirror_samples);
    assert!(
        report.lit_samples * 2 >= report.mirror_samples,
        "{label}: only {} of {} samples are lit beyond ambient: the light is missing",
        report.lit_samples,
        report.mirror_samples
    );
    assert!(
        report.mirror_max_diff <= MIRROR_TOLERANCE,
        "{label}: the CPU mirror of the equations differs by {} levels at {:?}",
        report.mirror_max_diff,
        report.mirror_worst
    );
}
