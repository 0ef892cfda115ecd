//! FBX, COLLADA, 3DS, Blender, PLY, STL, DirectX X, MilkShape and LightWave import through Assimp
//! (the system `libassimp`, bound by `russimp`), behind the `assimp` cargo feature.
//!
//! Assimp triangulates and merges identical vertices; everything else is done here as for OBJ:
//! missing normals are generated smooth, tangents come from MikkTSpace where a normal map is used,
//! and Assimp's texture coordinates (origin bottom-left, v up, like OBJ's) are flipped once, in
//! [`geometry::v_up_uv_to_relief`] (no `FlipUVs` step is asked of Assimp, so the flip cannot happen twice).
//! Node transforms are decomposed into translation, rotation and scale.
//!
//! Materials take Assimp's Phong-style keys (diffuse, ambient, specular × shininess strength,
//! shininess, opacity, emissive, two-sided) and the diffuse, emissive, normal and height texture
//! slots. Assimp puts many OBJ/FBX normal maps in the height slot, so a height-slot image that looks
//! like a normal map (mostly blue) is used as one and any other is converted from heights. Embedded
//! textures (compressed PNG, JPEG or TGA, `*0`-style references, or raw ARGB8888 texels) are decoded from
//! memory; texture files are looked up relative to the model, with Windows separators accepted,
//! and failing that by file name beside the model (absolute paths from the exporting machine point
//! nowhere here). A texture that cannot be used is a warning and the magenta checker.
//!
//! Cameras and lights are attached to the node that shares their name (Assimp's rule), with the
//! placement Assimp gives them in that node's space (position, look-at or direction, up) kept in a
//! child node when it is not Relief's default (origin, looking or shining down −Z, +Y up); see
//! [`camera`] and [`light`] for the unit conversions.

use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::rc::Rc;

use glam::{Mat3, Mat4, Quat, Vec2, Vec3, Vec4};
use relief_core::heightmap::{HeightField, NormalFilter, normal_map_rgba8};
use relief_core::texture::{ColorSpace, Texture, TextureId};
use relief_core::{AlphaMode, Material, NormalMapMode, Projection};
use russimp::RussimpError;
use russimp::camera::Camera as AiCamera;
use russimp::light::{Light as AiLight, LightSourceType};
use russimp::material::{DataContent, Material as AiMaterial, PropertyTypeInfo, TextureType};
use russimp::node::Node;
use russimp::scene::{PostProcess, Scene};

use crate::geometry::{self, GeometryError, MissingNormals, RawPrimitive, Shading};
use crate::images::{self, Decoded};
use crate::{ImportError, Imported, ImportedCamera, ImportedLight, ImportedLightKind, ImportedNode};

/// Raw embedded textures larger than this per side are refused (as decoded images are).
const MAX_DIMENSION: u32 = 16384;

/// Where a material slot's texture comes from.
enum Source {
    /// Embedded in the model file (russimp resolved the `*N` or file-name reference).
    Embedded(Rc<std::cell::RefCell<russimp::material::Texture>>),
    /// A file name as the model stores it.
    File(String),
}

struct AssimpImporter {
    path: PathBuf,
    model_dir: PathBuf,
    /// (texture identity, sRGB, height slot) → (texture, converted from a height map).
    textures: HashMap<(String, bool, bool), (TextureId, bool)>,
    out: Imported,
}

fn floats<'a>(m: &'a AiMaterial, key: &str) -> Option<&'a [f32]> {
    m.properties.iter().find(|p| p.key == key && p.semantic == TextureType::None && p.index == 0).and_then(|p| match &p
        .data
    {
        PropertyTypeInfo::FloatArray(v) if !v.is_empty() && v.iter().all(|x| x.is_finite()) => Some(v.as_slice()),
        _ => None,
    })
}

fn float(m: &AiMaterial, key: &str) -> Option<f32> {
    floats(m, key).map(|v| v[0])
}

fn color(m: &AiMaterial, key: &str) -> Option<Vec3> {
    floats(m, key).filter(|v| v.len() >= 3).map(|v| Vec3::new(v[0], v[1], v[2]).max(Vec3::ZERO))
}

fn integer(m: &AiMaterial, key: &str) -> Option<i32> {
    m.properties.iter().find(|p| p.key == key && p.semantic == TextureType::None).and_then(|p| match &p.data {
        PropertyTypeInfo::IntegerArray(v) => v.first().copied(),
        _ => None,
    })
}

fn string(m: &AiMaterial, key: &str, semantic: TextureType) -> Option<String> {
    m.properties.iter().find(|p| p.key == key && p.semantic == semantic && p.index == 0).and_then(|p| match &p.data {
        PropertyTypeInfo::String(s) if !s.trim().is_empty() => Some(s.trim().to_string()),
        _ => None,
    })
}

/// The material's texture in `slot`, embedded or by file name.
fn source(m: &AiMaterial, slot: TextureType) -> Option<(Source, String)> {
    let file = string(m, "$tex.file", slot);
    if let Some(embedded) = m.textures.get(&slot) {
        let name = file.unwrap_or_else(|| embedded.borrow().filename.clone());
        return Some((Source::Embedded(embedded.clone()), name));
    }
    file.map(|f| (Source::File(f.clone()), f))
}

/// True when most texels are bluish and not grey: a tangent-space normal map (blue ≈ z ≥ ½
/// everywhere), not a height map.
pub fn looks_like_normal_map(decoded: &Decoded) -> bool {
    let texels = decoded.rgba8.chunks_exact(4);
    let total = texels.len().max(1);
    let bluish = texels
        .filter(|t| {
            let grey = t[0].abs_diff(t[1]) <= 8 && t[1].abs_diff(t[2]) <= 8;
            !grey && t[2] >= 128 && t[2] >= t[0] && t[2] >= t[1]
        })
        .count();
    bluish * 100 >= total * 60
}

/// A height image (0..1 from black to white, red channel) to a tangent-space normal map, OpenGL
/// convention.
fn height_to_normal_texture(decoded: &Decoded, multiplier: f32) -> Texture {
    let w = decoded.width;
    let field = HeightField::new(w, decoded.height, |x, y| {
        f32::from(decoded.rgba8[(y as usize * w as usize + x as usize) * 4]) / 255.0
    });
    let rgba8 = normal_map_rgba8(&field, geometry::BUMP_STRENGTH * multiplier, NormalFilter::Sobel);
    Decoded { width: w, height: decoded.height, rgba8 }.to_texture(ColorSpace::Linear)
}

/// Decodes TGA bytes, with the same size and allocation limits as [`images::decode`].
fn decode_tga(bytes: &[u8]) -> Result<Decoded, String> {
    let mut reader = image::ImageReader::with_format(std::io::Cursor::new(bytes), image::ImageFormat::Tga);
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_DIMENSION);
    limits.max_image_height = Some(MAX_DIMENSION);
    limits.max_alloc = Some(1 << 30);
    reader.limits(limits);
    let rgba = reader.decode().map_err(|e| format!("TGA: {e}"))?.into_rgba8();
    let (width, height) = rgba.dimensions();
    if width == 0 || height == 0 {
        return Err(format!("image has a zero dimension ({width}×{height})"));
    }
    Ok(Decoded { width, height, rgba8: rgba.into_raw() })
}

/// Decodes an embedded texture: compressed bytes (`height` 0; PNG or JPEG sniffed from content, TGA
/// by the format hint) or
/// `width × height` raw ARGB8888 texels (stored b, g, r, a; row 0 at the top).
fn decode_embedded(t: &russimp::material::Texture) -> Result<Decoded, String> {
    if t.height == 0 {
        return match &t.data {
            // TGA has no signature to sniff; Assimp's format hint names it.
            DataContent::Bytes(bytes) if t.ach_format_hint.eq_ignore_ascii_case("tga") => decode_tga(bytes),
            DataContent::Bytes(bytes) => images::decode(bytes).map_err(|e| {
                if t.ach_format_hint.is_empty() { e } else { format!("{e} (format hint `{}`)", t.ach_format_hint) }
            }),
            DataContent::Texel(_) => Err("compressed texture delivered as texels".into()),
        };
    }
    let (w, h) = (t.width, t.height);
    if w == 0 || w > MAX_DIMENSION || h > MAX_DIMENSION {
        return Err(format!("raw texture size {w}×{h} is out of range"));
    }
    let count = w as usize * h as usize;
    let mut rgba8 = Vec::with_capacity(count * 4);
    match &t.data {
        DataContent::Texel(texels) if texels.len() == count => {
            for texel in texels {
                let (b, g, r, a) = (texel.b, texel.g, texel.r, texel.a);
                rgba8.extend_from_slice(&[r, g, b, a]);
            }
        }
        DataContent::Bytes(bytes) if bytes.len() == count * 4 => {
            for bgra in bytes.chunks_exact(4) {
                rgba8.extend_from_slice(&[bgra[2], bgra[1], bgra[0], bgra[3]]);
            }
        }
        DataContent::Texel(v) => return Err(format!("raw {w}×{h} texture has {} texels", v.len())),
        DataContent::Bytes(v) => return Err(format!("raw {w}×{h} texture has {} bytes", v.len())),
    }
    Ok(Decoded { width: w, height: h, rgba8 })
}

impl AssimpImporter {
    /// `file` relative to the model's folder (Windows separators accepted); failing that, the same
    /// file name beside the model, matched exactly and then ignoring ASCII case (Windows exporters).
    fn resolve(&self, file: &str) -> PathBuf {
        let file = file.replace('\\', "/");
        let direct = self.model_dir.join(&file);
        if direct.is_file() {
            return direct;
        }
        let Some(name) = Path::new(&file).file_name() else { return direct };
        let beside = self.model_dir.join(name);
        if beside.is_file() {
            return beside;
        }
        let dir = if self.model_dir.as_os_str().is_empty() { Path::new(".") } else { self.model_dir.as_path() };
        let wanted = name.to_string_lossy().to_ascii_lowercase();
        std::fs::read_dir(dir)
            .ok()
            .and_then(|entries| {
                entries
                    .flatten()
                    .find(|e| e.file_name().to_string_lossy().to_ascii_lowercase() == wanted && e.path().is_file())
            })
            .map_or(direct, |e| e.path())
    }

    /// Loads (once) the texture in a material slot; in the height slot an image that does not look
    /// like a normal map is converted from heights (the second value says so).
    fn texture_of(
        &mut self,
        m: &AiMaterial,
        slot: TextureType,
        color_space: ColorSpace,
        multiplier: f32,
    ) -> Option<(TextureId, bool)> {
        let (source, name) = source(m, slot)?;
        let height_slot = slot == TextureType::Height;
        let identity = match &source {
            Source::Embedded(t) => format!("embedded:{:p}", Rc::as_ptr(t)),
            Source::File(f) if f.starts_with('*') => format!("missing-embedded:{f}"),
            Source::File(f) => self.resolve(f).to_string_lossy().into_owned(),
        };
        let key = (identity, color_space == ColorSpace::Srgb, height_slot);
        if let Some(&done) = self.textures.get(&key) {
            return Some(done);
        }
        let decoded = match &source {
            Source::Embedded(t) => decode_embedded(&t.borrow()).map_err(|e| format!("embedded texture: {e}")),
            Source::File(f) if f.starts_with('*') => Err("embedded texture reference with no such texture".into()),
            Source::File(f) => {
                let resolved = self.resolve(f);
                // Hot reload watches the file used, and the one beside the model that a missing
                // file's name would fall back to.
                let beside = Path::new(&f.replace('\\', "/")).file_name().map(|n| self.model_dir.join(n));
                for path in std::iter::once(resolved.clone()).chain(beside) {
                    if !self.out.dependencies.contains(&path) {
                        self.out.dependencies.push(path);
                    }
                }
                images::decode_file(&resolved)
            }
        };
        let mut from_height = false;
        let texture = match decoded {
            Ok(decoded) if height_slot && !looks_like_normal_map(&decoded) => {
                from_height = true;
                height_to_normal_texture(&decoded, multiplier)
            }
            Ok(decoded) => decoded.to_texture(color_space),
            Err(e) => {
                self.out.warn(format!(
                    "{}: texture `{name}` cannot be used ({e}); a magenta/black checker stands in",
                    self.path.display()
                ));
                images::fallback_texture(color_space)
            }
        };
        let id = self.out.textures.len();
        self.out.textures.push(texture);
        self.textures.insert(key, (id, from_height));
        Some((id, from_height))
    }

    fn material(&mut self, m: &AiMaterial) -> Material {
        let defaults = Material::default();
        let mut out = Material {
            ambient: color(m, "$clr.ambient").unwrap_or(defaults.ambient),
            diffuse: color(m, "$clr.diffuse").unwrap_or(defaults.diffuse),
            emissive: color(m, "$clr.emissive").unwrap_or(defaults.emissive),
            ..defaults
        };
        let strength = float(m, "$mat.shinpercent").filter(|s| *s > 0.0).unwrap_or(1.0);
        out.specular = color(m, "$clr.specular").map_or(out.specular, |s| s * strength);
        if let Some(s) = float(m, "$mat.shininess").filter(|s| *s > 0.0) {
            out.shininess = s.clamp(1.0, 4096.0);
        }
        if let Some(opacity) = float(m, "$mat.opacity") {
            if opacity <= 0.0 {
                // A fully invisible material is an exporter's mistake far more often than intent.
                let name = string(m, "?mat.name", TextureType::None).unwrap_or_default();
                self.out
                    .warn(format!("{}: material `{name}` has opacity 0; drawn opaque instead", self.path.display()));
            } else {
                out.opacity = opacity.min(1.0);
            }
        }
        if out.opacity < 1.0 {
            out.alpha_mode = AlphaMode::Blend;
        }
        out.double_sided = integer(m, "$mat.twosided").is_some_and(|v| v != 0);

        let diffuse = [TextureType::Diffuse, TextureType::BaseColor]
            .into_iter()
            .find_map(|slot| self.texture_of(m, slot, ColorSpace::Srgb, 1.0));
        out.diffuse_texture = diffuse.map(|t| t.0);
        let emissive = [TextureType::Emissive, TextureType::EmissionColor]
            .into_iter()
            .find_map(|slot| self.texture_of(m, slot, ColorSpace::Srgb, 1.0));
        if let Some((id, _)) = emissive {
            out.emissive_texture = Some(id);
            // The texture multiplies `emissive`; a texture with a black factor means "as drawn".
            if out.emissive == Vec3::ZERO {
                out.emissive = Vec3::ONE;
            }
        }
        let bump_scale = float(m, "$mat.bumpscaling").filter(|s| *s > 0.0).unwrap_or(1.0);
        let normal = [TextureType::Normals, TextureType::NormalCamera, TextureType::Height]
            .into_iter()
            .find_map(|slot| self.texture_of(m, slot, ColorSpace::Linear, bump_scale));
        if let Some((id, from_height)) = normal {
            out.normal_texture = Some(id);
            out.normal_mode = NormalMapMode::TangentSpace;
            // A converted height map already has the bump scale in its slopes.
            out.normal_scale = if from_height { 1.0 } else { bump_scale };
        }
        out
    }
}

fn russimp_message(e: &RussimpError) -> String {
    match e {
        RussimpError::Import(message) => message.trim().to_string(),
        other => format!("{other:?}"),
    }
}

fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| (*s).to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "no message".into())
}

/// Assimp's row-major matrix as translation, rotation and scale (`None` when it has none).
fn decompose(t: &russimp::Matrix4x4) -> Option<(Vec3, Quat, Vec3)> {
    let m = Mat4::from_cols_array(&[
        t.a1, t.b1, t.c1, t.d1, t.a2, t.b2, t.c2, t.d2, t.a3, t.b3, t.c3, t.d3, t.a4, t.b4, t.c4, t.d4,
    ]);
    if !m.is_finite() || m.determinant() == 0.0 {
        return None;
    }
    let (scale, rotation, translation) = m.to_scale_rotation_translation();
    (scale.is_finite() && rotation.is_finite() && translation.is_finite()).then_some((
        translation,
        rotation.normalize(),
        scale,
    ))
}

/// A camera or light with where it sits in its node's space.
#[derive(Debug)]
struct Placed<T> {
    value: T,
    translation: Vec3,
    rotation: Quat,
}

/// What a camera or light node carries.
#[derive(Debug)]
enum Attachment {
    Camera(ImportedCamera),
    Light(ImportedLight),
}

fn v3(v: &russimp::Vector3D) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

/// The rotation that turns Relief's camera frame (looking down −Z, +Y up) to look along `forward`
/// with `up` as near as it can be (its part along `forward` removed); `None` when `forward` has no
/// direction. An `up` along `forward` (or zero) is replaced by +Y, or +Z when looking along ±Y,
/// with a note.
fn look_rotation(forward: Vec3, up: Vec3, label: &str, notes: &mut Vec<String>) -> Option<Quat> {
    let f = forward.try_normalize()?;
    let u = match (up - f * f.dot(up)).try_normalize() {
        Some(u) => u,
        None => {
            notes.push(format!("{label}: its up vector {up} is zero or along its view direction; +Y up is assumed"));
            (Vec3::Y - f * f.y).try_normalize().or_else(|| (Vec3::Z - f * f.z).try_normalize())?
        }
    };
    // Right-handed: screen right is forward × up, and the frame's +Z points backwards.
    let right = f.cross(u);
    Some(Quat::from_mat3(&Mat3::from_cols(right, u, -f)).normalize())
}

/// An Assimp camera as a Relief perspective camera, placed in its node's space.
///
/// Field of view: `aiCamera::mHorizontalFOV` is documented in Assimp 5.2's `camera.h` as "the angle
/// between the center line of the screen and the left or right border", a half angle, but Assimp
/// 5.2's importers store the FULL horizontal angle: COLLADA's `xfov` and FBX's `FieldOfView` are
/// copied unchanged (assimp/assimp#2256 and #5691; FBX was halved only after 5.2). The test
/// fixtures confirm it: COLLADA `xfov` 60° arrives as 1.0472 rad, and the corpus spider's Blender
/// camera (35 mm lens, 32 mm sensor, 49.1° across) as 0.8576 rad. It is read as the full angle.
/// Relief's projection wants the full vertical angle; it is `2·atan(tan(fov_x / 2) / aspect)`
/// with the authored aspect. When the file gives none (`mAspect` 0 means unknown) a square frame
/// is assumed, so the vertical angle equals the horizontal one: a landscape viewport then shows at
/// least the authored width, and more above and below than a wide authored frame had.
///
/// A horizontal angle of 0 is how Assimp marks an orthographic camera, whose width russimp 3.2 does
/// not expose; such a camera, any non-finite value and any angle outside (0, π) are notes and no
/// camera. A near plane ≤ 0 becomes Assimp's default 0.1 and a far plane not beyond it
/// `max(1000, 2·near)`, with notes.
fn camera(c: &AiCamera, notes: &mut Vec<String>) -> Option<Placed<ImportedCamera>> {
    let label = format!("camera `{}`", c.name);
    let (position, look_at, up) = (v3(&c.position), v3(&c.look_at), v3(&c.up));
    let scalars = [c.aspect, c.clip_plane_far, c.clip_plane_near, c.horizontal_fov];
    if !(scalars.iter().all(|x| x.is_finite()) && position.is_finite() && look_at.is_finite() && up.is_finite()) {
        notes.push(format!("{label} has a non-finite value; skipped"));
        return None;
    }
    let fov_x = c.horizontal_fov;
    if fov_x == 0.0 {
        notes.push(format!(
            "{label} has a horizontal field of view of 0, Assimp's mark of an orthographic camera, \
             whose width the Assimp binding does not expose; skipped"
        ));
        return None;
    }
    let aspect = (c.aspect > 0.0).then_some(c.aspect);
    let fov_y = match aspect {
        Some(a) => 2.0 * ((fov_x * 0.5).tan() / a).atan(),
        None => fov_x,
    };
    if !(fov_x > 0.0 && fov_x < std::f32::consts::PI && fov_y > 0.0 && fov_y < std::f32::consts::PI) {
        notes.push(format!(
            "{label}: horizontal field of view {fov_x} rad with aspect {} gives no usable perspective; skipped",
            c.aspect
        ));
        return None;
    }
    let mut near = c.clip_plane_near;
    if near <= 0.0 {
        notes.push(format!("{label}: near plane {near} is not positive; 0.1 used"));
        near = 0.1;
    }
    let mut far = c.clip_plane_far;
    if far <= near {
        let fallback = (near * 2.0).max(1000.0);
        notes.push(format!("{label}: far plane {far} is not beyond the near plane {near}; {fallback} used"));
        far = fallback;
    }
    let rotation = look_rotation(look_at, up, &label, notes).unwrap_or_else(|| {
        notes.push(format!("{label}: its look-at vector is zero; it looks down −Z"));
        Quat::IDENTITY
    });
    Some(Placed {
        value: ImportedCamera {
            name: c.name.clone(),
            projection: Projection::Perspective { fov_y, near, far },
            aspect_ratio: aspect,
        },
        translation: position,
        rotation,
    })
}

/// An Assimp point, spot or directional light as an [`ImportedLight`], placed in its node's space.
///
/// Colour and intensity: Assimp folds the file's intensity into `mColorDiffuse` (COLLADA's colour
/// × intensity, FBX's colour × intensity / 100); `mColorSpecular` is not used (Relief's lights
/// have one colour) and `mColorAmbient` neither. The diffuse colour is split into a colour whose
/// brightest channel is 1 and an intensity, so their product is what Assimp gives.
///
/// Fall-off: Assimp gives `1 / (constant + linear·d + quadratic·d²)`, which is the thesis's
/// attenuation and Relief's own, so the terms are kept as given, with one change: a constant below
/// 1 is raised to 1, because FBX's decay arrives as `(0, 0, 2/decay²)` (or `(0, linear, 0)`), which
/// is infinite at the light; with 1 the light is as bright as its colour at its centre and the
/// same as the file's far from it. `range` stays `None`: Relief derives the cut-off from the
/// attenuation (where it falls to 1/256). Directional lights have no fall-off.
///
/// Cones: `mAngleInnerCone` and `mAngleOuterCone` are FULL angles (2π for a point light; COLLADA's
/// `falloff_angle` and FBX's cone angles are copied to them in radians), and glTF's and Relief's
/// are half angles: they are halved, the outer one kept within π/2 and the inner one within the
/// outer, with a note when that changes them.
///
/// Ambient, area and untyped lights (FBX area and volume lights arrive untyped), black lights and
/// lights with non-finite values are notes and no light.
fn light(l: &AiLight, notes: &mut Vec<String>) -> Option<Placed<ImportedLight>> {
    let label = format!("light `{}`", l.name);
    let skip = |notes: &mut Vec<String>, why: &str| {
        notes.push(format!("{label} {why}; skipped"));
        None
    };
    let is_directional = match l.light_source_type {
        LightSourceType::Point | LightSourceType::Spot => false,
        LightSourceType::Directional => true,
        LightSourceType::Ambient => return skip(notes, "is an ambient light, which Relief does not import"),
        LightSourceType::Area => return skip(notes, "is an area light, which Relief does not have"),
        LightSourceType::Undefined => return skip(notes, "has no light type (Assimp could not convert it)"),
    };
    let diffuse = Vec3::new(l.color_diffuse.r, l.color_diffuse.g, l.color_diffuse.b);
    let (position, direction) = (v3(&l.pos), v3(&l.direction));
    let attenuation = [l.attenuation_constant, l.attenuation_linear, l.attenuation_quadratic];
    let cones = [l.angle_inner_cone, l.angle_outer_cone];
    let spot = l.light_source_type == LightSourceType::Spot;
    let finite = diffuse.is_finite()
        && (is_directional || (position.is_finite() && attenuation.iter().all(|x| x.is_finite())))
        && (!(is_directional || spot) || direction.is_finite())
        && (!spot || cones.iter().all(|x| x.is_finite()));
    if !finite {
        return skip(notes, "has a non-finite value");
    }
    let diffuse = diffuse.max(Vec3::ZERO);
    let peak = diffuse.max_element();
    if peak <= 0.0 {
        return skip(notes, "is black");
    }
    let color = diffuse / peak;
    let intensity = peak;
    let attenuation = (!is_directional).then(|| {
        let [constant, linear, quadratic] = attenuation.map(|x| x.max(0.0));
        if constant < 1.0 {
            notes.push(format!(
                "{label}: attenuation constant {constant} raised to 1, so the light is finite at its centre"
            ));
        }
        relief_core::Attenuation { constant: constant.max(1.0), linear, quadratic }
    });
    if !(intensity.is_finite() && intensity > 0.0) {
        return skip(notes, "has an intensity Relief cannot use");
    }
    let kind = if is_directional {
        ImportedLightKind::Directional
    } else if spot {
        let [inner_full, outer_full] = cones;
        if outer_full <= 0.0 {
            return skip(notes, "is a spot light with no cone");
        }
        let outer_angle = (outer_full * 0.5).min(std::f32::consts::FRAC_PI_2);
        let inner_angle = (inner_full * 0.5).clamp(0.0, outer_angle);
        if outer_angle != outer_full * 0.5 || inner_angle != inner_full * 0.5 {
            notes.push(format!(
                "{label}: cone {inner_full}..{outer_full} rad (full angles) kept to half angles \
                 {inner_angle}..{outer_angle}"
            ));
        }
        ImportedLightKind::Spot { inner_angle, outer_angle }
    } else {
        ImportedLightKind::Point
    };
    let rotation = if is_directional || spot {
        direction.try_normalize().map_or_else(
            || {
                notes.push(format!("{label}: its direction is zero; it shines down −Z"));
                Quat::IDENTITY
            },
            |d| Quat::from_rotation_arc(Vec3::NEG_Z, d),
        )
    } else {
        Quat::IDENTITY
    };
    // Assimp leaves a directional light's position undefined.
    let translation = if is_directional { Vec3::ZERO } else { position };
    Some(Placed {
        value: ImportedLight { name: l.name.clone(), kind, color, intensity, range: None, attenuation },
        translation,
        rotation,
    })
}

/// Attaches the placed camera or light to the node named `name` (the root, with a note, when none
/// is), through a child node named `"{name} (camera)"` or `"{name} (light)"` carrying the
/// placement when it is not the identity or the node already has one of its kind. Children are
/// appended, so parents stay before children.
fn attach(
    nodes: &mut Vec<ImportedNode>,
    by_name: &HashMap<String, usize>,
    name: &str,
    placed: Placed<Attachment>,
    notes: &mut Vec<String>,
) {
    let kind = match placed.value {
        Attachment::Camera(_) => "camera",
        Attachment::Light(_) => "light",
    };
    let Some(root) = nodes.first() else { return };
    let target = match by_name.get(name).filter(|_| !name.is_empty()) {
        Some(&i) => i,
        None => {
            notes.push(format!("{kind} `{name}` names no node; attached at the root `{}`", root.name));
            0
        }
    };
    let occupied = match placed.value {
        Attachment::Camera(_) => nodes[target].camera.is_some(),
        Attachment::Light(_) => nodes[target].light.is_some(),
    };
    // Compare the rotation's axis part, so that even a tiny turn is kept.
    let identity = placed.translation == Vec3::ZERO && placed.rotation.xyz().length() < 1e-7;
    let index = if identity && !occupied {
        target
    } else {
        let mut child = ImportedNode::new(format!("{name} ({kind})"), Some(target));
        (child.translation, child.rotation) = (placed.translation, placed.rotation);
        nodes.push(child);
        nodes.len() - 1
    };
    match placed.value {
        Attachment::Camera(c) => nodes[index].camera = Some(c),
        Attachment::Light(l) => nodes[index].light = Some(l),
    }
}

/// Converts and attaches every camera and light of the scene (see [`camera`], [`light`] and
/// [`attach`]); what it could not use is returned as notes.
fn attach_cameras_and_lights(nodes: &mut Vec<ImportedNode>, cameras: &[AiCamera], lights: &[AiLight]) -> Vec<String> {
    let mut by_name = HashMap::new();
    for (i, node) in nodes.iter().enumerate() {
        by_name.entry(node.name.clone()).or_insert(i);
    }
    let mut notes = Vec::new();
    for c in cameras {
        if let Some(p) = camera(c, &mut notes) {
            let placed =
                Placed { value: Attachment::Camera(p.value), translation: p.translation, rotation: p.rotation };
            attach(nodes, &by_name, &c.name, placed, &mut notes);
        }
    }
    for l in lights {
        if let Some(p) = light(l, &mut notes) {
            let placed = Placed { value: Attachment::Light(p.value), translation: p.translation, rotation: p.rotation };
            attach(nodes, &by_name, &l.name, placed, &mut notes);
        }
    }
    notes
}

pub fn import(path: &Path) -> Result<Imported, ImportError> {
    crate::uri::check_readable(path).map_err(|source| ImportError::Io { path: path.to_path_buf(), source })?;
    let fail = |message: String| ImportError::Assimp { path: path.to_path_buf(), message };
    let path_str = path.to_str().ok_or_else(|| fail("the path is not valid UTF-8, which Assimp requires".into()))?;
    if path_str.contains('\0') {
        return Err(fail("the path contains a NUL character".into()));
    }
    let steps = vec![
        PostProcess::Triangulate,
        PostProcess::JoinIdenticalVertices,
        PostProcess::SortByPrimitiveType,
        PostProcess::ValidateDataStructure,
    ];
    // Assimp reports bad files as errors; the unwind guard is a second line of defence against a
    // panic in the binding's conversion of what Assimp returned.
    let scene = match catch_unwind(AssertUnwindSafe(|| Scene::from_file(path_str, steps))) {
        Ok(Ok(scene)) => scene,
        Ok(Err(e)) => return Err(fail(russimp_message(&e))),
        Err(panic) => return Err(fail(format!("the Assimp binding panicked: {}", panic_message(panic.as_ref())))),
    };

    let mut importer = AssimpImporter {
        path: path.to_path_buf(),
        model_dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        textures: HashMap::new(),
        out: Imported::default(),
    };
    for m in &scene.materials {
        let material = importer.material(m);
        importer.out.materials.push(material);
    }
    let mut default_material = None;

    // Each Assimp mesh is one material's triangles: `(mesh, material)` in `Imported`, or `None`
    // when it had none to draw.
    let mut instances: Vec<Option<(usize, usize)>> = Vec::with_capacity(scene.meshes.len());
    for (index, m) in scene.meshes.iter().enumerate() {
        let name = if m.name.is_empty() { format!("mesh {index}") } else { m.name.clone() };
        let mut indices = Vec::with_capacity(m.faces.len() * 3);
        let mut other = 0usize;
        for face in &m.faces {
            match face.0.as_slice() {
                [a, b, c] => indices.extend_from_slice(&[*a, *b, *c]),
                _ => other += 1,
            }
        }
        if indices.is_empty() {
            importer.out.warn(format!("{}: mesh `{name}` has no triangles; skipped", path.display()));
            instances.push(None);
            continue;
        }
        if other > 0 {
            importer.out.warn(format!("{}: mesh `{name}`: {other} point and line faces skipped", path.display()));
        }
        let material = match usize::try_from(m.material_index).ok().filter(|&i| i < importer.out.materials.len()) {
            Some(i) => i,
            None => *default_material.get_or_insert_with(|| {
                importer.out.materials.push(Material::default());
                importer.out.materials.len() - 1
            }),
        };
        let uv_set = |set: usize| {
            m.texture_coords
                .get(set)
                .and_then(Option::as_ref)
                .map(|uvs| uvs.iter().map(|t| geometry::v_up_uv_to_relief(Vec2::new(t.x, t.y))).collect())
        };
        let raw = RawPrimitive {
            name: name.clone(),
            positions: m.vertices.iter().map(v3).collect(),
            normals: (!m.normals.is_empty()).then(|| m.normals.iter().map(v3).collect()),
            uv0: uv_set(0),
            uv1: uv_set(1),
            colors: m
                .colors
                .first()
                .and_then(Option::as_ref)
                .map(|c| c.iter().map(|c| Vec4::new(c.r, c.g, c.b, c.a)).collect()),
            indices,
            ..Default::default()
        };
        let shading = Shading {
            normal_mapped: importer.out.materials[material].normal_texture.is_some() && raw.uv0.is_some(),
            normal_uv_set: 0,
            missing_normals: MissingNormals::Smooth,
        };
        let imported = geometry::finish(raw, shading, &mut importer.out.warnings).map_err(|e| match e {
            GeometryError::Invalid(why) => fail(format!("mesh `{name}`: {why}")),
            GeometryError::Mesh(source) => ImportError::Mesh { path: path.to_path_buf(), name: name.clone(), source },
        })?;
        instances.push(Some((importer.out.meshes.len(), material)));
        importer.out.meshes.push(imported);
    }

    let instance_of = |mesh: &u32, node_name: &str, warnings: &mut Vec<String>| {
        let found = usize::try_from(*mesh).ok().and_then(|i| instances.get(i).copied());
        if found.is_none() {
            warnings.push(format!("{}: node `{node_name}` names mesh {mesh}, which does not exist", path.display()));
        }
        found.flatten()
    };
    match &scene.root {
        Some(root) => {
            // Depth first, parents before children, without recursion (hierarchies can be deep).
            let mut stack: Vec<(Rc<Node>, Option<usize>)> = vec![(root.clone(), None)];
            while let Some((node, parent)) = stack.pop() {
                let mut out = ImportedNode::new(node.name.clone(), parent);
                match decompose(&node.transformation) {
                    Some((t, r, s)) => (out.translation, out.rotation, out.scale) = (t, r, s),
                    None => importer.out.warn(format!(
                        "{}: node `{}` has an unusable transform; identity used",
                        path.display(),
                        node.name
                    )),
                }
                let mut warnings = Vec::new();
                out.instances = node.meshes.iter().filter_map(|m| instance_of(m, &node.name, &mut warnings)).collect();
                for w in warnings {
                    importer.out.warn(w);
                }
                let index = importer.out.nodes.len();
                importer.out.nodes.push(out);
                for child in node.children.borrow().iter().rev() {
                    stack.push((child.clone(), Some(index)));
                }
            }
        }
        None => {
            let mut root = ImportedNode::new(
                path.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned()),
                None,
            );
            root.instances = instances.iter().flatten().copied().collect();
            importer.out.nodes.push(root);
        }
    }
    for note in attach_cameras_and_lights(&mut importer.out.nodes, &scene.cameras, &scene.lights) {
        importer.out.warn(format!("{}: {note}", path.display()));
    }
    if importer.out.meshes.is_empty() {
        importer.out.warn(format!("{}: no triangle meshes", path.display()));
    }
    Ok(importer.out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_maps_and_height_maps_are_told_apart() {
        let flat_normal = Decoded { width: 2, height: 1, rgba8: vec![128, 128, 255, 255, 120, 140, 250, 255] };
        assert!(looks_like_normal_map(&flat_normal));
        let grey = Decoded { width: 2, height: 1, rgba8: vec![200, 200, 200, 255, 30, 30, 30, 255] };
        assert!(!looks_like_normal_map(&grey));
    }

    #[test]
    fn raw_embedded_texels_are_bgra() {
        let t = russimp::material::Texture {
            width: 1,
            height: 1,
            filename: String::new(),
            ach_format_hint: "argb8888".into(),
            data: DataContent::Bytes(vec![3, 2, 1, 4]),
        };
        assert_eq!(decode_embedded(&t).expect("raw").rgba8, vec![1, 2, 3, 4]);
        let short = russimp::material::Texture { width: 2, height: 2, ..t };
        assert!(decode_embedded(&short).is_err());
    }

    #[test]
    fn row_major_matrices_decompose() {
        let mut m = russimp::Matrix4x4::default();
        (m.a1, m.b2, m.c3, m.d4) = (2.0, 2.0, 2.0, 1.0);
        (m.a4, m.b4, m.c4) = (1.0, 2.0, 3.0);
        let (t, r, s) = decompose(&m).expect("invertible");
        assert!(t.abs_diff_eq(Vec3::new(1.0, 2.0, 3.0), 1e-6));
        assert!(s.abs_diff_eq(Vec3::splat(2.0), 1e-6));
        assert!(r.abs_diff_eq(Quat::IDENTITY, 1e-6));
    }

    fn ai(v: Vec3) -> russimp::Vector3D {
        russimp::Vector3D { x: v.x, y: v.y, z: v.z }
    }

    fn ai_camera(name: &str) -> AiCamera {
        AiCamera {
            name: name.into(),
            aspect: 2.0,
            clip_plane_far: 100.0,
            clip_plane_near: 0.25,
            horizontal_fov: std::f32::consts::FRAC_PI_2,
            look_at: ai(Vec3::NEG_Z),
            position: ai(Vec3::ZERO),
            up: ai(Vec3::Y),
        }
    }

    fn ai_light(name: &str, kind: LightSourceType) -> AiLight {
        AiLight {
            up: ai(Vec3::Y),
            pos: ai(Vec3::ZERO),
            name: name.into(),
            angle_inner_cone: 1.0,
            angle_outer_cone: 2.0,
            attenuation_linear: 0.0,
            attenuation_quadratic: 0.5,
            attenuation_constant: 1.0,
            color_ambient: russimp::Color3D::default(),
            color_specular: russimp::Color3D { r: 2.0, g: 1.0, b: 0.0 },
            color_diffuse: russimp::Color3D { r: 2.0, g: 1.0, b: 0.0 },
            direction: ai(Vec3::NEG_Z),
            size: russimp::Vector2D::default(),
            light_source_type: kind,
        }
    }

    /// A root and a node `Holder` at (10, 0, 0) turned 90° about +Y.
    fn two_nodes() -> Vec<ImportedNode> {
        let mut holder = ImportedNode::new("Holder".into(), Some(0));
        holder.translation = Vec3::new(10.0, 0.0, 0.0);
        holder.rotation = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
        vec![ImportedNode::new("root".into(), None), holder]
    }

    fn world(nodes: Vec<ImportedNode>) -> Imported {
        Imported { nodes, ..Imported::default() }
    }

    #[test]
    fn a_placed_camera_gets_a_child_node_with_its_exact_world_frame() {
        let mut nodes = two_nodes();
        let camera = AiCamera {
            position: ai(Vec3::new(1.0, 2.0, 3.0)),
            look_at: ai(Vec3::new(2.0, 0.0, 0.0)),
            up: ai(Vec3::new(0.0, 3.0, 1.0)),
            ..ai_camera("Holder")
        };
        let notes = attach_cameras_and_lights(&mut nodes, &[camera, ai_camera("Holder")], &[]);
        assert!(notes.is_empty(), "{notes:?}");
        // The default-placed second camera would fit on the node itself, but the first took a
        // child node, so the node's own slot is the second's.
        assert_eq!(nodes.len(), 3);
        assert_eq!((nodes[2].name.as_str(), nodes[2].parent), ("Holder (camera)", Some(1)));
        assert!(nodes[1].camera.is_some() && nodes[2].camera.is_some());
        let imported = world(nodes);
        let m = imported.world_from_nodes()[2];
        let holder = imported.world_from_nodes()[1];
        assert!(m.transform_point3(Vec3::ZERO).abs_diff_eq(holder.transform_point3(Vec3::new(1.0, 2.0, 3.0)), 1e-5));
        let forward = m.transform_vector3(Vec3::NEG_Z);
        assert!(forward.abs_diff_eq(holder.transform_vector3(Vec3::X), 1e-6), "{forward}");
        // Up keeps its part across the view direction: (0, 3, 1) minus nothing along X.
        let up = m.transform_vector3(Vec3::Y);
        assert!(up.abs_diff_eq(holder.transform_vector3(Vec3::new(0.0, 3.0, 1.0).normalize()), 1e-6), "{up}");
        let Some(ImportedCamera { projection: Projection::Perspective { fov_y, near, far }, aspect_ratio, .. }) =
            &imported.nodes[2].camera
        else {
            panic!("no perspective camera");
        };
        // 90° across at 2:1 is 2·atan(1/2) = 53.13° tall.
        assert!((fov_y - 2.0 * 0.5f32.atan()).abs() < 1e-6, "{fov_y}");
        assert_eq!((*near, *far, *aspect_ratio), (0.25, 100.0, Some(2.0)));
    }

    #[test]
    fn unknown_aspect_keeps_the_angle_and_a_zero_angle_is_orthographic() {
        let mut notes = Vec::new();
        let square = camera(&AiCamera { aspect: 0.0, ..ai_camera("c") }, &mut notes).expect("camera");
        assert_eq!(square.value.aspect_ratio, None);
        let right_angle = std::f32::consts::FRAC_PI_2;
        assert!(matches!(square.value.projection, Projection::Perspective { fov_y, .. } if fov_y == right_angle));
        assert!(notes.is_empty());
        assert!(camera(&AiCamera { horizontal_fov: 0.0, ..ai_camera("o") }, &mut notes).is_none());
        assert!(notes.last().is_some_and(|n| n.contains("orthographic")), "{notes:?}");
        assert!(camera(&AiCamera { horizontal_fov: 4.0, ..ai_camera("wide") }, &mut notes).is_none());
        let fixed = camera(&AiCamera { clip_plane_near: 0.0, clip_plane_far: -1.0, ..ai_camera("clip") }, &mut notes);
        assert!(matches!(fixed.unwrap().value.projection, Projection::Perspective { near: 0.1, far: 1000.0, .. }));
    }

    #[test]
    fn spot_cones_are_halved_and_the_fall_off_is_kept() {
        let mut nodes = two_nodes();
        let spot = AiLight {
            pos: ai(Vec3::new(0.0, 1.0, 0.0)),
            direction: ai(Vec3::new(0.0, 0.0, 5.0)),
            ..ai_light("Holder", LightSourceType::Spot)
        };
        let notes = attach_cameras_and_lights(&mut nodes, &[], &[spot]);
        assert!(notes.is_empty(), "{notes:?}");
        let spot = nodes[2].light.clone().expect("the spot on a child node");
        assert_eq!(spot.kind, ImportedLightKind::Spot { inner_angle: 0.5, outer_angle: 1.0 });
        // Diffuse (2, 1, 0): colour (1, ½, 0) at 2, with the file's fall-off.
        assert_eq!((spot.color, spot.intensity, spot.range), (Vec3::new(1.0, 0.5, 0.0), 2.0, None));
        let expected = relief_core::Attenuation { constant: 1.0, linear: 0.0, quadratic: 0.5 };
        assert_eq!(spot.attenuation, Some(expected));
        let imported = world(nodes);
        let (m, holder) = (imported.world_from_nodes()[2], imported.world_from_nodes()[1]);
        // Shining along the node's +Z (antiparallel to Relief's −Z) from (0, 1, 0) in its space.
        assert!(m.transform_vector3(Vec3::NEG_Z).abs_diff_eq(holder.transform_vector3(Vec3::Z), 1e-6));
        assert!(m.transform_point3(Vec3::ZERO).abs_diff_eq(Vec3::new(10.0, 1.0, 0.0), 1e-5));

        // Over-wide cones are kept within a hemisphere, inner within outer.
        let mut notes = Vec::new();
        let wide = AiLight { angle_inner_cone: 7.0, angle_outer_cone: 4.0, ..ai_light("w", LightSourceType::Spot) };
        let wide = light(&wide, &mut notes).expect("light");
        let half_pi = std::f32::consts::FRAC_PI_2;
        assert_eq!(wide.value.kind, ImportedLightKind::Spot { inner_angle: half_pi, outer_angle: half_pi });
        assert_eq!(notes.len(), 1, "{notes:?}");

        // FBX's quadratic decay (0, 0, q) is infinite at the light: the constant becomes 1.
        let fbx = AiLight {
            attenuation_constant: 0.0,
            attenuation_quadratic: 2e-7,
            ..ai_light("fbx", LightSourceType::Point)
        };
        let fbx = light(&fbx, &mut notes).expect("light");
        assert_eq!((fbx.value.intensity, fbx.translation, fbx.rotation), (2.0, Vec3::ZERO, Quat::IDENTITY));
        let expected = relief_core::Attenuation { constant: 1.0, linear: 0.0, quadratic: 2e-7 };
        assert_eq!(fbx.value.attenuation, Some(expected));
        assert!(notes.last().is_some_and(|n| n.contains("constant 0 raised to 1")), "{notes:?}");
        // Directional lights have none.
        let sun = light(&ai_light("sun", LightSourceType::Directional), &mut notes).expect("light");
        assert_eq!(sun.value.attenuation, None);
    }

    #[test]
    fn default_placed_lights_stay_on_their_node_and_directional_lights_ignore_position() {
        let mut nodes = two_nodes();
        let sun = AiLight { pos: ai(Vec3::new(5.0, 5.0, 5.0)), ..ai_light("Holder", LightSourceType::Directional) };
        assert!(attach_cameras_and_lights(&mut nodes, &[], &[sun]).is_empty());
        assert_eq!(nodes.len(), 2);
        let light = nodes[1].light.as_ref().expect("on the node");
        // A directional light keeps the diffuse colour's brightness and has no fall-off.
        assert_eq!((light.kind, light.intensity), (ImportedLightKind::Directional, 2.0));
    }

    #[test]
    fn cameras_and_lights_naming_no_node_attach_at_the_root() {
        let mut nodes = two_nodes();
        let notes = attach_cameras_and_lights(
            &mut nodes,
            &[ai_camera("Nowhere")],
            &[ai_light("", LightSourceType::Point), ai_light("Holder", LightSourceType::Point)],
        );
        assert_eq!(notes.len(), 2, "{notes:?}");
        assert!(notes.iter().all(|n| n.contains("names no node") && n.contains("`root`")), "{notes:?}");
        assert!(nodes[0].camera.is_some() && nodes[0].light.is_some() && nodes[1].light.is_some());
    }

    #[test]
    fn non_finite_and_unsupported_cameras_and_lights_are_notes_not_panics() {
        let nan = f32::NAN;
        let cameras = [
            AiCamera { horizontal_fov: nan, ..ai_camera("Holder") },
            AiCamera { position: ai(Vec3::new(0.0, nan, 0.0)), ..ai_camera("Holder") },
            AiCamera { aspect: f32::INFINITY, ..ai_camera("Holder") },
            AiCamera { clip_plane_near: nan, ..ai_camera("Holder") },
        ];
        let lights = [
            AiLight {
                color_diffuse: russimp::Color3D { r: nan, g: 0.0, b: 0.0 },
                ..ai_light("Holder", LightSourceType::Point)
            },
            AiLight { angle_outer_cone: nan, ..ai_light("Holder", LightSourceType::Spot) },
            AiLight { attenuation_quadratic: f32::INFINITY, ..ai_light("Holder", LightSourceType::Point) },
            AiLight { direction: ai(Vec3::splat(nan)), ..ai_light("Holder", LightSourceType::Directional) },
            AiLight { color_diffuse: russimp::Color3D::default(), ..ai_light("Holder", LightSourceType::Point) },
            ai_light("Holder", LightSourceType::Ambient),
            ai_light("Holder", LightSourceType::Area),
            ai_light("Holder", LightSourceType::Undefined),
        ];
        let mut nodes = two_nodes();
        let notes = attach_cameras_and_lights(&mut nodes, &cameras, &lights);
        assert_eq!(notes.len(), cameras.len() + lights.len(), "{notes:?}");
        assert!(notes.iter().all(|n| n.ends_with("skipped")), "{notes:?}");
        assert_eq!(nodes, two_nodes());
        // A NaN in a direction that does not count (a point light's) is harmless.
        let point = AiLight { direction: ai(Vec3::splat(nan)), ..ai_light("p", LightSourceType::Point) };
        assert!(light(&point, &mut Vec::new()).is_some());
    }

    #[test]
    fn look_rotation_builds_a_right_handed_frame() {
        let mut notes = Vec::new();
        // Looking down −Z with +Y up is no rotation at all.
        let q = look_rotation(Vec3::new(0.0, 0.0, -3.0), Vec3::new(0.0, 2.0, 0.0), "c", &mut notes).unwrap();
        assert!(q.abs_diff_eq(Quat::IDENTITY, 1e-6), "{q}");
        // Looking along +X with +Y up: screen right is +Z.
        let q = look_rotation(Vec3::X, Vec3::Y, "c", &mut notes).unwrap();
        assert!((q * Vec3::X).abs_diff_eq(Vec3::Z, 1e-6));
        assert!(notes.is_empty());
        // Up along the view direction is replaced by a perpendicular one, with a note.
        let q = look_rotation(Vec3::NEG_Y, Vec3::Y, "c", &mut notes).unwrap();
        assert!((q * Vec3::NEG_Z).abs_diff_eq(Vec3::NEG_Y, 1e-6));
        assert!((q * Vec3::Y).dot(Vec3::NEG_Y).abs() < 1e-6);
        assert_eq!(notes.len(), 1);
        assert!(look_rotation(Vec3::ZERO, Vec3::Y, "c", &mut notes).is_none());
    }
}
