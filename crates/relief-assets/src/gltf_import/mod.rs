//! glTF 2.0 import: `.gltf` (with `.bin` files, images and data URIs) and `.glb`.
//!
//! The `gltf` crate parses and validates the JSON (every index in range); this module loads the
//! buffers and images itself, so that a claimed size is compared with the bytes present before
//! anything is allocated, a missing image costs a texture rather than the model, and no file is read
//! from outside the model's folder by scheme (no network).
//!
//! glTF's coordinate system is Relief's: right-handed, +Y up, the front of an asset facing +Z, UV
//! (0, 0) at the image's top-left, normal maps with +Y up the image and tangents whose w gives
//! bitangent = cross(normal, tangent.xyz) · w. Positions, normals, UVs and tangents are therefore
//! copied without any conversion.

mod accessors;
mod height;
mod materials;
mod scene;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::Instant;

use glam::{Quat, Vec2, Vec3, Vec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;
use gltf::texture::{MagFilter, MinFilter, WrappingMode};
use relief_core::material::UvTransform;
use relief_core::texture::{ColorSpace, Filter, TextureId, Wrap};
use relief_core::{AlphaMode, Material, NormalMapMode, Projection, ShadingModel};

use accessors::{Layout, component, fan_to_list, strip_to_list, unsigned, view_bytes};

use crate::budget::{BudgetItem, Meter};
use crate::geometry::{self, GeometryError, MissingNormals, RawPrimitive, Shading};
use crate::images::{self, Decoded};
use crate::uri::{self, UriSource};
use crate::{
    ImportError, ImportOptions, ImportTimings, Imported, ImportedCamera, ImportedLight, ImportedLightKind, ImportedNode,
};

/// Extensions whose data this importer reads. A file that *requires* any other is refused; one that
/// merely *uses* another is imported without it, with a warning.
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_unlit",
    "KHR_mesh_quantization",
    "KHR_texture_transform",
    "EXT_mesh_gpu_instancing",
    "EXT_texture_webp",
];

const TRANSFORM: &str = "KHR_texture_transform";
const INSTANCING: &str = "EXT_mesh_gpu_instancing";
const WEBP: &str = "EXT_texture_webp";

/// A perspective camera without `zfar` is infinite; Relief's projections need a finite far plane.
const INFINITE_FAR: f32 = 1000.0;

/// Elements an accessor without a buffer view (all zeros, perhaps with sparse values) may claim.
const MAX_VIEWLESS_ELEMENTS: usize = 1 << 24;

pub fn import(path: &Path, timings: &mut ImportTimings, options: &ImportOptions) -> Result<Imported, ImportError> {
    let started = Instant::now();
    let bytes =
        crate::uri::read_bounded(path).map_err(|source| ImportError::Io { path: path.to_path_buf(), source })?;
    let gltf_error = |source| ImportError::Gltf { path: path.to_path_buf(), source };
    let gltf = gltf::Gltf::from_slice_without_validation(&bytes).map_err(gltf_error)?;
    drop(bytes);
    // Checked before validation, whose message for an unknown required extension is less direct.
    if let Some(extension) = gltf.document.extensions_required().find(|e| !SUPPORTED_EXTENSIONS.contains(e)) {
        return Err(ImportError::RequiredExtension { path: path.to_path_buf(), extension: extension.to_string() });
    }
    let gltf::Gltf { document, blob } = gltf;
    let mut json = document.into_json();
    // The gltf crate's validation refuses any required extension it does not know, so the two that
    // Relief reads itself leave its list after the check above: quantized attributes need no code
    // of their own (every component type is read and normalised), instancing is read from JSON.
    json.extensions_required.retain(|e| e != "KHR_mesh_quantization" && e != INSTANCING);
    check_position_accessors(path, &json)?;
    let document = gltf::Document::from_json(json).map_err(gltf_error)?;
    // Before any buffer is read: a few hundred bytes of JSON can declare any count.
    let mut meter = Meter::new(options.budget);
    count_declared_geometry(&document, &mut meter).map_err(|over| over.into_error(path))?;

    let mut out = Imported::default();
    for extension in document.extensions_used().filter(|e| !SUPPORTED_EXTENSIONS.contains(e)) {
        out.warn(format!("{}: optional extension `{extension}` is not supported; ignored", path.display()));
    }
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let buffers = load_buffers(path, &base_dir, &document, blob, &mut out.dependencies, options)?;
    let mut importer = Importer {
        path: path.to_path_buf(),
        base_dir,
        buffers,
        images: HashMap::new(),
        textures: HashMap::new(),
        out,
        default_material: None,
        options: options.clone(),
        meter,
    };
    let threads = relief_core::parallel::available_threads();
    let read = started.elapsed();
    let decoding = Instant::now();
    importer.decode_images(&document, threads)?;
    importer.materials(&document);
    timings.decode = decoding.elapsed();
    let mesh_instances = importer.meshes(&document, threads, timings)?;
    importer.nodes(&document, &mesh_instances)?;
    // Reading accessors is parsing too; `meshes` timed it into `read_and_parse`.
    timings.read_and_parse += read;
    if document.skins().next().is_some() || document.animations().next().is_some() {
        importer.out.warn(format!("{}: skins and animations are not imported yet; ignored", path.display()));
    }
    Ok(importer.out)
}

/// gltf-json's validation reads each primitive's POSITION accessor (for its bounds) before it has
/// checked that the index exists, and panics when it does not; so that one index is checked here
/// first, and everything else is left to the validation.
fn check_position_accessors(path: &Path, json: &gltf::json::Root) -> Result<(), ImportError> {
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = primitive.attributes.get(&gltf::json::validation::Checked::Valid(gltf::Semantic::Positions));
            if let Some(index) = position
                && index.value() >= json.accessors.len()
            {
                return Err(ImportError::Primitive {
                    path: path.to_path_buf(),
                    mesh: m,
                    name: mesh.name.clone().unwrap_or_else(|| format!("mesh{m}")),
                    primitive: p,
                    why: format!("POSITION names accessor {} but the file has {}", index.value(), json.accessors.len()),
                });
            }
        }
    }
    Ok(())
}

/// Counts every triangle primitive's vertices and indices, as its accessors declare them, against
/// the budget (see [`crate::ImportBudget`] for what counts): what [`Importer::primitive`] reads
/// and [`geometry::finish`] makes of it is never more.
fn count_declared_geometry(document: &gltf::Document, meter: &mut Meter) -> Result<(), crate::budget::Over> {
    for mesh in document.meshes() {
        for p in mesh.primitives() {
            if !matches!(p.mode(), Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
                continue;
            }
            let read = [
                gltf::Semantic::Positions,
                gltf::Semantic::Normals,
                gltf::Semantic::TexCoords(0),
                gltf::Semantic::TexCoords(1),
                gltf::Semantic::Colors(0),
                gltf::Semantic::Tangents,
            ];
            let attributes = read.iter().filter_map(|s| p.get(s)).map(|a| a.count()).max().unwrap_or(0) as u64;
            let positions = p.get(&gltf::Semantic::Positions).map_or(0, |a| a.count()) as u64;
            let corners = p.indices().map_or(positions, |a| a.count() as u64);
            let listed = match p.mode() {
                Mode::Triangles => corners,
                _ => corners.saturating_sub(2).saturating_mul(3),
            };
            // Flat normals give every corner its own vertex.
            let flat = p.get(&gltf::Semantic::Normals).is_none();
            meter.take(BudgetItem::Vertices, if flat { attributes.max(listed) } else { attributes })?;
            meter.take(BudgetItem::Indices, listed)?;
        }
    }
    Ok(())
}

/// The files a glTF names (buffers and images, with the file-name fallbacks), read from its JSON
/// alone, for watching a model whose import failed (a `.bin` that is not there yet).
pub fn named_files(path: &Path) -> Vec<PathBuf> {
    let Ok(bytes) = crate::uri::read_bounded(path) else { return Vec::new() };
    let Ok(gltf) = gltf::Gltf::from_slice_without_validation(&bytes) else { return Vec::new() };
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let json = gltf.document.as_json();
    let uris =
        json.buffers.iter().filter_map(|b| b.uri.as_deref()).chain(json.images.iter().filter_map(|i| i.uri.as_deref()));
    let mut files = Vec::new();
    for uri in uris.filter(|u| !u.starts_with("data:")) {
        if let Ok(UriSource::File(file)) = uri::resolve(uri, &base_dir) {
            let beside = file.file_name().map(|name| base_dir.join(name)).filter(|b| *b != file);
            files.push(file);
            files.extend(beside);
        }
    }
    files
}

fn load_buffers(
    path: &Path,
    base_dir: &Path,
    document: &gltf::Document,
    mut blob: Option<Vec<u8>>,
    dependencies: &mut Vec<PathBuf>,
    options: &ImportOptions,
) -> Result<Vec<Vec<u8>>, ImportError> {
    let mut buffers = Vec::new();
    for buffer in document.buffers() {
        let fail = |why: String| ImportError::Buffer { path: path.to_path_buf(), buffer: buffer.index(), why };
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => {
                blob.take().ok_or_else(|| fail("refers to the GLB binary chunk, but the file has none".into()))?
            }
            gltf::buffer::Source::Uri(u) => match uri::resolve(u, base_dir).map_err(&fail)? {
                UriSource::Data { bytes, .. } => bytes,
                UriSource::File(file) => {
                    dependencies.push(file.clone());
                    options.may_read(&file).map_err(&fail)?;
                    crate::uri::read_bounded(&file).map_err(|e| fail(format!("cannot read {}: {e}", file.display())))?
                }
            },
        };
        if data.len() < buffer.length() {
            return Err(fail(format!("claims {} bytes but only {} are present", buffer.length(), data.len())));
        }
        buffers.push(data);
    }
    Ok(buffers)
}

/// One use of a glTF texture: the same image as base colour and as data becomes two textures.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct TextureKey {
    texture: usize,
    srgb: bool,
}

struct Importer {
    path: PathBuf,
    base_dir: PathBuf,
    buffers: Vec<Vec<u8>>,
    /// Each image decoded once, whatever number of textures use it.
    images: HashMap<usize, Result<Rc<Decoded>, String>>,
    textures: HashMap<TextureKey, TextureId>,
    out: Imported,
    default_material: Option<usize>,
    /// The caller's read policy, consulted before each buffer or image file is read.
    options: ImportOptions,
    /// The import's totals against `options.budget`.
    meter: Meter,
}

impl Importer {
    fn accessor_error(&self, accessor: usize, why: String) -> ImportError {
        ImportError::Accessor { path: self.path.clone(), accessor, why }
    }

    /// Bytes `[offset, offset + len)` of a buffer view, checked against the buffer's real length.
    fn view_bytes(&self, view: &gltf::buffer::View) -> Result<&[u8], String> {
        view_bytes(&self.buffers, view)
    }

    /// Checks that `count` elements of `size` bytes at `offset` with the view's stride fit the view.
    fn layout<'s>(
        &'s self,
        view: &gltf::buffer::View,
        offset: usize,
        count: usize,
        size: usize,
    ) -> Result<Layout<'s>, String> {
        let bytes = self.view_bytes(view)?;
        let stride = view.stride().unwrap_or(size);
        if stride < size {
            return Err(format!("byteStride {stride} is smaller than the element size {size}"));
        }
        if count == 0 {
            return Ok(Layout { data: &[], stride, count });
        }
        // The last element's end, in checked arithmetic: an absurd count fails here, before any
        // allocation proportional to it.
        let end = (count - 1)
            .checked_mul(stride)
            .and_then(|n| n.checked_add(size))
            .and_then(|n| n.checked_add(offset))
            .ok_or_else(|| format!("{count} elements overflow the address range"))?;
        if end > bytes.len() {
            return Err(format!(
                "{count} elements of {size} bytes (stride {stride}) from offset {offset} need {end} bytes, but buffer view {} has {}",
                view.index(),
                bytes.len()
            ));
        }
        Ok(Layout { data: &bytes[offset..end], stride, count })
    }

    /// Every component of an accessor as f32 (sparse substitutions applied), `multiplicity` per
    /// element.
    fn read_floats(&self, a: &gltf::Accessor, expected: &[Dimensions]) -> Result<(Vec<f32>, usize), ImportError> {
        let fail = |why: String| self.accessor_error(a.index(), why);
        if !expected.contains(&a.dimensions()) {
            return Err(fail(format!("has type {:?}, expected one of {expected:?}", a.dimensions())));
        }
        let n = a.dimensions().multiplicity();
        let component_size = a.data_type().size();
        let count = a.count();
        let mut values = match a.view() {
            Some(view) => {
                let layout = self.layout(&view, a.offset(), count, a.size()).map_err(&fail)?;
                let mut values = Vec::with_capacity(count * n);
                for i in 0..layout.count {
                    let e = layout.element(i);
                    for c in 0..n {
                        values.push(component(a.data_type(), a.normalized(), &e[c * component_size..]));
                    }
                }
                values
            }
            None => {
                // No view means zeros (plus any sparse values): nothing in the file bounds the
                // count, so a fixed limit does.
                if count > MAX_VIEWLESS_ELEMENTS {
                    return Err(fail(format!(
                        "has no buffer view and {count} elements (more than {MAX_VIEWLESS_ELEMENTS})"
                    )));
                }
                vec![0.0; count * n]
            }
        };
        if let Some(sparse) = a.sparse() {
            let indices = self.sparse_indices(a, &sparse)?;
            let values_view = sparse.values().view();
            let layout = self
                .layout(&values_view, sparse.values().offset(), sparse.count(), a.size())
                .map_err(|e| fail(format!("sparse values: {e}")))?;
            for (k, &index) in indices.iter().enumerate() {
                let e = layout.element(k);
                for c in 0..n {
                    values[index as usize * n + c] = component(a.data_type(), a.normalized(), &e[c * component_size..]);
                }
            }
        }
        Ok((values, n))
    }

    fn sparse_indices(
        &self,
        a: &gltf::Accessor,
        sparse: &gltf::accessor::sparse::Sparse,
    ) -> Result<Vec<u32>, ImportError> {
        let fail = |why: String| self.accessor_error(a.index(), format!("sparse indices: {why}"));
        if sparse.count() > a.count() {
            return Err(fail(format!("{} substitutions for {} elements", sparse.count(), a.count())));
        }
        let data_type = match sparse.indices().index_type() {
            gltf::accessor::sparse::IndexType::U8 => DataType::U8,
            gltf::accessor::sparse::IndexType::U16 => DataType::U16,
            gltf::accessor::sparse::IndexType::U32 => DataType::U32,
        };
        let layout = self
            .layout(&sparse.indices().view(), sparse.indices().offset(), sparse.count(), data_type.size())
            .map_err(&fail)?;
        let mut out = Vec::with_capacity(layout.count);
        for i in 0..layout.count {
            let index = unsigned(data_type, layout.element(i)).unwrap_or(u32::MAX);
            if index as usize >= a.count() {
                return Err(fail(format!("index {index} is out of range for {} elements", a.count())));
            }
            out.push(index);
        }
        Ok(out)
    }

    fn read_vec3(&self, a: &gltf::Accessor) -> Result<Vec<Vec3>, ImportError> {
        let (v, _) = self.read_floats(a, &[Dimensions::Vec3])?;
        Ok(v.chunks_exact(3).map(Vec3::from_slice).collect())
    }

    fn read_vec2(&self, a: &gltf::Accessor) -> Result<Vec<Vec2>, ImportError> {
        let (v, _) = self.read_floats(a, &[Dimensions::Vec2])?;
        Ok(v.chunks_exact(2).map(Vec2::from_slice).collect())
    }

    fn read_vec4(&self, a: &gltf::Accessor) -> Result<Vec<Vec4>, ImportError> {
        let (v, _) = self.read_floats(a, &[Dimensions::Vec4])?;
        Ok(v.chunks_exact(4).map(Vec4::from_slice).collect())
    }

    fn read_colors(&self, a: &gltf::Accessor) -> Result<Vec<Vec4>, ImportError> {
        let (v, n) = self.read_floats(a, &[Dimensions::Vec3, Dimensions::Vec4])?;
        Ok(v.chunks_exact(n)
            .map(|c| if n == 3 { Vec3::from_slice(c).extend(1.0) } else { Vec4::from_slice(c) })
            .collect())
    }

    fn read_indices(&self, a: &gltf::Accessor) -> Result<Vec<u32>, ImportError> {
        let fail = |why: String| self.accessor_error(a.index(), why);
        if a.dimensions() != Dimensions::Scalar
            || !matches!(a.data_type(), DataType::U8 | DataType::U16 | DataType::U32)
        {
            return Err(fail(format!(
                "indices must be unsigned scalars, found {:?} {:?}",
                a.dimensions(),
                a.data_type()
            )));
        }
        if a.sparse().is_some() {
            let (v, _) = self.read_floats(a, &[Dimensions::Scalar])?;
            return Ok(v.into_iter().map(|f| f as u32).collect());
        }
        let view = a.view().ok_or_else(|| fail("indices without a buffer view".into()))?;
        let layout = self.layout(&view, a.offset(), a.count(), a.size()).map_err(&fail)?;
        Ok((0..layout.count).map(|i| unsigned(a.data_type(), layout.element(i)).unwrap_or(u32::MAX)).collect())
    }

    /// Imports every primitive; returns each glTF mesh's `(mesh, material)` instances. Attributes
    /// are read in order on this thread; validation, normals and tangents then run in parallel.
    fn meshes(
        &mut self,
        document: &gltf::Document,
        threads: usize,
        timings: &mut ImportTimings,
    ) -> Result<Vec<Vec<(usize, usize)>>, ImportError> {
        let reading = Instant::now();
        struct Pending {
            mesh: usize,
            mesh_name: String,
            primitive: usize,
            name: String,
            material: usize,
        }
        let mut pending = Vec::new();
        let mut jobs = Vec::new();
        for mesh in document.meshes() {
            let mesh_name = mesh.name().map_or_else(|| format!("mesh{}", mesh.index()), str::to_string);
            let primitive_count = mesh.primitives().len();
            for primitive in mesh.primitives() {
                let name =
                    if primitive_count > 1 { format!("{mesh_name}#{}", primitive.index()) } else { mesh_name.clone() };
                let Some(raw) = self.primitive(&primitive, name.clone()).map_err(|e| match e {
                    ImportError::Accessor { accessor, why, .. } => ImportError::Primitive {
                        path: self.path.clone(),
                        mesh: mesh.index(),
                        name: mesh_name.clone(),
                        primitive: primitive.index(),
                        why: format!("accessor {accessor}: {why}"),
                    },
                    other => other,
                })?
                else {
                    let message = format!(
                        "{}: mesh `{mesh_name}` primitive {}: mode {:?} is not triangles; skipped",
                        self.path.display(),
                        primitive.index(),
                        primitive.mode()
                    );
                    self.out.warn(message);
                    continue;
                };
                let material = match primitive.material().index() {
                    Some(i) => i,
                    None => self.default_material(),
                };
                let m = &self.out.materials[material];
                let shading = Shading {
                    normal_mapped: m.normal_texture.is_some() && m.normal_mode == NormalMapMode::TangentSpace,
                    normal_uv_set: m.normal_uv.set,
                    missing_normals: MissingNormals::Flat,
                };
                pending.push(Pending {
                    mesh: mesh.index(),
                    mesh_name: mesh_name.clone(),
                    primitive: primitive.index(),
                    name,
                    material,
                });
                jobs.push((raw, shading));
            }
        }
        timings.read_and_parse += reading.elapsed();

        let building = Instant::now();
        let finished = geometry::finish_all(jobs, threads);
        timings.geometry = building.elapsed();
        let mut instances = vec![Vec::new(); document.meshes().len()];
        for (p, (result, warnings, tangent_time)) in pending.into_iter().zip(finished) {
            timings.tangents_thread_time += tangent_time;
            self.out.warnings.extend(warnings);
            let imported = result.map_err(|e| match e {
                GeometryError::Invalid(why) => ImportError::Primitive {
                    path: self.path.clone(),
                    mesh: p.mesh,
                    name: p.mesh_name,
                    primitive: p.primitive,
                    why,
                },
                GeometryError::Mesh(source) => ImportError::Mesh { path: self.path.clone(), name: p.name, source },
            })?;
            instances[p.mesh].push((self.out.meshes.len(), p.material));
            self.out.meshes.push(imported);
        }
        Ok(instances)
    }

    /// The primitive's attributes, or `None` for points and lines.
    fn primitive(&self, p: &gltf::Primitive, name: String) -> Result<Option<RawPrimitive>, ImportError> {
        let mode = p.mode();
        if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
            return Ok(None);
        }
        let positions = match p.get(&gltf::Semantic::Positions) {
            Some(a) => self.read_vec3(&a)?,
            None => Vec::new(),
        };
        let optional = |semantic: gltf::Semantic| p.get(&semantic);
        let mut raw = RawPrimitive {
            name,
            normals: optional(gltf::Semantic::Normals).map(|a| self.read_vec3(&a)).transpose()?,
            uv0: optional(gltf::Semantic::TexCoords(0)).map(|a| self.read_vec2(&a)).transpose()?,
            uv1: optional(gltf::Semantic::TexCoords(1)).map(|a| self.read_vec2(&a)).transpose()?,
            colors: optional(gltf::Semantic::Colors(0)).map(|a| self.read_colors(&a)).transpose()?,
            tangents: optional(gltf::Semantic::Tangents).map(|a| self.read_vec4(&a)).transpose()?,
            indices: match p.indices() {
                Some(a) => self.read_indices(&a)?,
                None => (0..positions.len() as u32).collect(),
            },
            positions,
        };
        raw.indices = match mode {
            Mode::TriangleStrip => strip_to_list(&raw.indices),
            Mode::TriangleFan => fan_to_list(&raw.indices),
            _ => raw.indices,
        };
        Ok(Some(raw))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans_become_lists_with_consistent_winding() {
        assert_eq!(strip_to_list(&[0, 1, 2, 3, 4]), vec![0, 1, 2, 2, 1, 3, 2, 3, 4]);
        assert_eq!(fan_to_list(&[0, 1, 2, 3]), vec![0, 1, 2, 0, 2, 3]);
        assert!(strip_to_list(&[0, 1]).is_empty());
    }

    #[test]
    fn normalised_components_follow_the_specification() {
        assert_eq!(component(DataType::I8, true, &[0x81]), -1.0);
        assert_eq!(component(DataType::I8, true, &[0x80]), -1.0);
        assert_eq!(component(DataType::U8, true, &[255]), 1.0);
        assert_eq!(component(DataType::U16, true, &[0xff, 0xff]), 1.0);
        assert_eq!(component(DataType::I16, false, &[0xfe, 0xff]), -2.0);
    }
}
