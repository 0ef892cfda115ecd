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
//! [`scene_objects`] for the unit conversions.

mod scene_objects;

use scene_objects::attach_cameras_and_lights;

use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::rc::Rc;

use glam::{Mat3, Mat4, Quat, Vec2, Vec3, Vec4};
use relief_core::texture::{ColorSpace, TextureId};
use relief_core::{AlphaMode, Material, NormalMapMode, Projection};
use russimp::RussimpError;
use russimp::camera::Camera as AiCamera;
use russimp::light::{Light as AiLight, LightSourceType};
use russimp::material::{DataContent, Material as AiMaterial, PropertyTypeInfo, TextureType};
use russimp::node::Node;
use russimp::scene::{PostProcess, Scene};

use crate::budget::{BudgetItem, Meter};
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
    /// The caller's read policy, consulted before each texture file is read (Assimp reads the
    /// model itself).
    options: crate::ImportOptions,
    /// The import's totals against `options.budget`.
    meter: Meter,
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

/// A TGA's declared size, from its header alone (TGA has no signature for [`images::Encoded`] to
/// sniff).
fn tga_size(bytes: &[u8]) -> Result<(u32, u32), String> {
    let reader = image::ImageReader::with_format(std::io::Cursor::new(bytes), image::ImageFormat::Tga);
    let (w, h) = reader.into_dimensions().map_err(|e| format!("TGA: {e}"))?;
    if w == 0 || h == 0 || w > MAX_DIMENSION || h > MAX_DIMENSION {
        return Err(format!("TGA size {w}×{h} is out of range"));
    }
    Ok((w, h))
}

/// Decodes TGA bytes no larger than their header declared, with the allocation limit of
/// [`images::Encoded::decode`].
fn decode_tga(bytes: &[u8]) -> Result<Decoded, String> {
    let (w, h) = tga_size(bytes)?;
    let mut reader = image::ImageReader::with_format(std::io::Cursor::new(bytes), image::ImageFormat::Tga);
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(w);
    limits.max_image_height = Some(h);
    limits.max_alloc = Some(1 << 30);
    reader.limits(limits);
    let rgba = reader.decode().map_err(|e| format!("TGA: {e}"))?.into_rgba8();
    let (width, height) = rgba.dimensions();
    if width == 0 || height == 0 {
        return Err(format!("image has a zero dimension ({width}×{height})"));
    }
    Ok(Decoded { width, height, rgba8: rgba.into_raw() })
}

/// An embedded texture's texels as declared (its header for compressed bytes, its size for raw
/// texels), before any is decoded.
fn embedded_texels(t: &russimp::material::Texture) -> Result<u64, String> {
    match (&t.data, t.height) {
        (DataContent::Bytes(bytes), 0) if t.ach_format_hint.eq_ignore_ascii_case("tga") => {
            tga_size(bytes).map(|(w, h)| u64::from(w) * u64::from(h))
        }
        (DataContent::Bytes(bytes), 0) => images::Encoded::new(&bytes[..]).map(|e| e.texels()),
        _ => Ok(u64::from(t.width) * u64::from(t.height)),
    }
}

/// Decodes an embedded texture: compressed bytes (`height` 0; PNG or JPEG sniffed from content, TGA
/// by the format hint) or
/// `width × height` raw ARGB8888 texels (stored b, g, r, a; row 0 at the top).
fn decode_embedded(t: &russimp::material::Texture) -> Result<Decoded, String> {
    if t.height == 0 {
        return match &t.data {
            // TGA has no signature to sniff; Assimp's format hint names it.
            DataContent::Bytes(bytes) if t.ach_format_hint.eq_ignore_ascii_case("tga") => decode_tga(bytes),
            DataContent::Bytes(bytes) => images::Encoded::new(&bytes[..]).and_then(|e| e.decode()).map_err(|e| {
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
    /// like a normal map is converted from heights (the second value says so). Its declared texels
    /// are counted against the budget before it is decoded.
    fn texture_of(
        &mut self,
        m: &AiMaterial,
        slot: TextureType,
        color_space: ColorSpace,
        multiplier: f32,
    ) -> Result<Option<(TextureId, bool)>, ImportError> {
        let Some((source, name)) = source(m, slot) else { return Ok(None) };
        let height_slot = slot == TextureType::Height;
        let identity = match &source {
            Source::Embedded(t) => format!("embedded:{:p}", Rc::as_ptr(t)),
            Source::File(f) if f.starts_with('*') => format!("missing-embedded:{f}"),
            Source::File(f) => self.resolve(f).to_string_lossy().into_owned(),
        };
        let key = (identity, color_space == ColorSpace::Srgb, height_slot);
        if let Some(&done) = self.textures.get(&key) {
            return Ok(Some(done));
        }
        let path = self.path.clone();
        let over = |over: crate::budget::Over| over.into_error(&path);
        let decoded = match &source {
            Source::Embedded(t) => match embedded_texels(&t.borrow()) {
                Ok(texels) => {
                    self.meter.take(BudgetItem::Texels, texels).map_err(over)?;
                    decode_embedded(&t.borrow())
                }
                Err(e) => Err(e),
            }
            .map_err(|e| format!("embedded texture: {e}")),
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
                match self.options.may_read(&resolved).and_then(|()| images::read_header(&resolved)) {
                    Ok(header) => {
                        self.meter.take(BudgetItem::Texels, header.texels()).map_err(over)?;
                        header.decode().map_err(|e| format!("{}: {e}", resolved.display()))
                    }
                    Err(e) => Err(e),
                }
            }
        };
        let mut from_height = false;
        let texture = match decoded {
            Ok(decoded) if height_slot && !looks_like_normal_map(&decoded) => {
                from_height = true;
                images::height_to_normal_texture(&decoded, multiplier)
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
        Ok(Some((id, from_height)))
    }

    /// The first of `slots` that has a texture.
    fn first_texture(
        &mut self,
        m: &AiMaterial,
        slots: &[TextureType],
        color_space: ColorSpace,
        multiplier: f32,
    ) -> Result<Option<(TextureId, bool)>, ImportError> {
        for &slot in slots {
            if let Some(found) = self.texture_of(m, slot, color_space, multiplier)? {
                return Ok(Some(found));
            }
        }
        Ok(None)
    }

    fn material(&mut self, m: &AiMaterial) -> Result<Material, ImportError> {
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

        let diffuse = self.first_texture(m, &[TextureType::Diffuse, TextureType::BaseColor], ColorSpace::Srgb, 1.0)?;
        out.diffuse_texture = diffuse.map(|t| t.0);
        let emissive =
            self.first_texture(m, &[TextureType::Emissive, TextureType::EmissionColor], ColorSpace::Srgb, 1.0)?;
        if let Some((id, _)) = emissive {
            out.emissive_texture = Some(id);
            // The texture multiplies `emissive`; a texture with a black factor means "as drawn".
            if out.emissive == Vec3::ZERO {
                out.emissive = Vec3::ONE;
            }
        }
        let bump_scale = float(m, "$mat.bumpscaling").filter(|s| *s > 0.0).unwrap_or(1.0);
        let slots = [TextureType::Normals, TextureType::NormalCamera, TextureType::Height];
        let normal = self.first_texture(m, &slots, ColorSpace::Linear, bump_scale)?;
        if let Some((id, from_height)) = normal {
            out.normal_texture = Some(id);
            out.normal_mode = NormalMapMode::TangentSpace;
            // A converted height map already has the bump scale in its slopes.
            out.normal_scale = if from_height { 1.0 } else { bump_scale };
        }
        Ok(out)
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

fn v3(v: &russimp::Vector3D) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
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

pub fn import(path: &Path, options: &crate::ImportOptions) -> Result<Imported, ImportError> {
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

    // Assimp has built its scene already (bounded only by the file's size); the budget bounds
    // what is converted from it, counted before any of it is.
    let mut meter = Meter::new(options.budget);
    for m in &scene.meshes {
        let triangles = m.faces.iter().filter(|f| f.0.len() == 3).count() as u64;
        meter.take(BudgetItem::Vertices, m.vertices.len() as u64).map_err(|over| over.into_error(path))?;
        meter.take(BudgetItem::Indices, triangles * 3).map_err(|over| over.into_error(path))?;
    }
    let mut importer = AssimpImporter {
        path: path.to_path_buf(),
        model_dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        textures: HashMap::new(),
        out: Imported::default(),
        options: options.clone(),
        meter,
    };
    for m in &scene.materials {
        let material = importer.material(m)?;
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
                importer
                    .meter
                    .take(BudgetItem::Instances, out.instances.len() as u64)
                    .map_err(|over| over.into_error(path))?;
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
            importer
                .meter
                .take(BudgetItem::Instances, root.instances.len() as u64)
                .map_err(|over| over.into_error(path))?;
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
}
