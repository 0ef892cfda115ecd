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

use crate::geometry::{self, GeometryError, MissingNormals, RawPrimitive, Shading};
use crate::images::{self, Decoded};
use crate::uri::{self, UriSource};
use crate::{ImportError, ImportTimings, Imported, ImportedCamera, ImportedLight, ImportedLightKind, ImportedNode};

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

pub fn import(path: &Path, timings: &mut ImportTimings) -> Result<Imported, ImportError> {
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

    let mut out = Imported::default();
    for extension in document.extensions_used().filter(|e| !SUPPORTED_EXTENSIONS.contains(e)) {
        out.warn(format!("{}: optional extension `{extension}` is not supported; ignored", path.display()));
    }
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let buffers = load_buffers(path, &base_dir, &document, blob, &mut out.dependencies)?;
    let mut importer = Importer {
        path: path.to_path_buf(),
        base_dir,
        buffers,
        images: HashMap::new(),
        textures: HashMap::new(),
        out,
        default_material: None,
    };
    let threads = relief_core::parallel::available_threads();
    let read = started.elapsed();
    let decoding = Instant::now();
    importer.decode_images(&document, threads);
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

/// Where an accessor's elements lie: `count` elements of `size` bytes, `stride` apart, from the
/// start of `data`. Only built after every byte it covers is known to exist.
struct Layout<'b> {
    data: &'b [u8],
    stride: usize,
    count: usize,
}

impl<'b> Layout<'b> {
    fn element(&self, i: usize) -> &'b [u8] {
        &self.data[i * self.stride..]
    }
}

/// Decodes one component as f32, applying glTF's normalisation rules for integer types.
fn component(data_type: DataType, normalized: bool, bytes: &[u8]) -> f32 {
    let b = |n: usize| bytes[n];
    match (data_type, normalized) {
        (DataType::F32, _) => f32::from_le_bytes([b(0), b(1), b(2), b(3)]),
        (DataType::I8, false) => b(0) as i8 as f32,
        (DataType::I8, true) => (b(0) as i8 as f32 / 127.0).max(-1.0),
        (DataType::U8, false) => b(0) as f32,
        (DataType::U8, true) => b(0) as f32 / 255.0,
        (DataType::I16, false) => i16::from_le_bytes([b(0), b(1)]) as f32,
        (DataType::I16, true) => (i16::from_le_bytes([b(0), b(1)]) as f32 / 32767.0).max(-1.0),
        (DataType::U16, false) => u16::from_le_bytes([b(0), b(1)]) as f32,
        (DataType::U16, true) => u16::from_le_bytes([b(0), b(1)]) as f32 / 65535.0,
        (DataType::U32, false) => u32::from_le_bytes([b(0), b(1), b(2), b(3)]) as f32,
        (DataType::U32, true) => u32::from_le_bytes([b(0), b(1), b(2), b(3)]) as f32 / u32::MAX as f32,
    }
}

fn unsigned(data_type: DataType, bytes: &[u8]) -> Option<u32> {
    Some(match data_type {
        DataType::U8 => bytes[0] as u32,
        DataType::U16 => u16::from_le_bytes([bytes[0], bytes[1]]) as u32,
        DataType::U32 => u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
        _ => return None,
    })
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
}

impl Importer {
    fn accessor_error(&self, accessor: usize, why: String) -> ImportError {
        ImportError::Accessor { path: self.path.clone(), accessor, why }
    }

    /// Bytes `[offset, offset + len)` of a buffer view, checked against the buffer's real length.
    fn view_bytes(&self, view: &gltf::buffer::View) -> Result<&[u8], String> {
        let buffer = self
            .buffers
            .get(view.buffer().index())
            .ok_or_else(|| format!("buffer view {} names a missing buffer", view.index()))?;
        let end = view.offset().checked_add(view.length()).ok_or("buffer view range overflows")?;
        buffer.get(view.offset()..end).ok_or_else(|| {
            format!(
                "buffer view {} covers bytes {}..{end} of buffer {}, which has {} bytes",
                view.index(),
                view.offset(),
                view.buffer().index(),
                buffer.len()
            )
        })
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

    /// The decoded image, from the cache [`Importer::decode_images`] filled for every image a
    /// material uses.
    fn image(&self, image: &gltf::Image) -> Result<Rc<Decoded>, String> {
        self.images
            .get(&image.index())
            .cloned()
            .unwrap_or_else(|| Err(format!("image {} was not decoded", image.index())))
    }

    /// Decodes every image a material uses, in parallel, into the cache [`Importer::image`] reads.
    /// Failures are cached too and reported by the texture that meets them.
    fn decode_images(&mut self, document: &gltf::Document, threads: usize) {
        enum Input<'b> {
            Bytes(&'b [u8]),
            Owned(Vec<u8>),
            File { file: PathBuf, beside: Option<PathBuf> },
            Failed(String),
        }
        let mut used = Vec::new();
        for m in document.materials() {
            let pbr = m.pbr_metallic_roughness();
            used.extend(pbr.base_color_texture().and_then(|i| image_of(document, &i.texture())));
            used.extend(pbr.metallic_roughness_texture().and_then(|i| image_of(document, &i.texture())));
            used.extend(m.normal_texture().and_then(|i| image_of(document, &i.texture())));
            used.extend(m.occlusion_texture().and_then(|i| image_of(document, &i.texture())));
            used.extend(m.emissive_texture().and_then(|i| image_of(document, &i.texture())));
        }
        used.sort_by_key(gltf::Image::index);
        used.dedup_by_key(|i| i.index());
        let mut dependencies = Vec::new();
        let inputs: Vec<(usize, Input)> = used
            .iter()
            .map(|image| {
                // `Image::source` unwraps what validation does not check; a malformed image costs
                // its textures, not the import.
                let json = &document.as_json().images[image.index()];
                let malformed = match (&json.uri, &json.buffer_view, &json.mime_type) {
                    (None, None, _) => Some("the image has neither a uri nor a bufferView"),
                    (_, Some(_), None) => Some("the image's bufferView comes without a mimeType"),
                    _ => None,
                };
                if let Some(why) = malformed {
                    return (image.index(), Input::Failed(why.into()));
                }
                let input = match image.source() {
                    gltf::image::Source::View { view, .. } => match self.view_bytes(&view) {
                        Ok(bytes) => Input::Bytes(bytes),
                        Err(e) => Input::Failed(e),
                    },
                    gltf::image::Source::Uri { uri, .. } => match uri::resolve(uri, &self.base_dir) {
                        Ok(UriSource::Data { bytes, .. }) => Input::Owned(bytes),
                        Ok(UriSource::File(file)) => {
                            // Exporters sometimes write absolute or foreign paths; the file beside
                            // the model with the same name is what was meant. Both are watched, so
                            // either appearing later reloads the model.
                            let beside = file.file_name().map(|name| self.base_dir.join(name)).filter(|b| *b != file);
                            dependencies.push(file.clone());
                            dependencies.extend(beside.clone());
                            Input::File { file, beside }
                        }
                        Err(e) => Input::Failed(e),
                    },
                };
                (image.index(), input)
            })
            .collect();
        let decoded = relief_core::parallel::run_jobs(
            inputs,
            threads,
            usize::MAX,
            |(_, input)| match input {
                Input::Bytes(b) => b.len(),
                Input::Owned(b) => b.len(),
                Input::File { file, .. } => std::fs::metadata(file).map_or(0, |m| m.len() as usize),
                Input::Failed(_) => 0,
            },
            |(index, input), _| {
                let result = match input {
                    Input::Bytes(bytes) => images::decode(bytes),
                    Input::Owned(bytes) => images::decode(&bytes),
                    Input::File { file, beside } => images::decode_file(&file).or_else(|first| match beside {
                        Some(beside) if beside.is_file() => images::decode_file(&beside),
                        _ => Err(first),
                    }),
                    Input::Failed(e) => Err(e),
                };
                (index, result)
            },
        );
        self.out.dependencies.extend(dependencies);
        for (index, result) in decoded {
            self.images.insert(index, result.map(Rc::new));
        }
    }

    /// The texture for one use, decoded and converted once per (texture, colour space).
    fn texture(
        &mut self,
        document: &gltf::Document,
        texture: &gltf::Texture,
        color_space: ColorSpace,
        slot: &str,
        material: &str,
    ) -> TextureId {
        let key = TextureKey { texture: texture.index(), srgb: color_space == ColorSpace::Srgb };
        if let Some(&id) = self.textures.get(&key) {
            return id;
        }
        let image = image_of(document, texture);
        let decoded = match &image {
            Some(image) => self.image(image),
            None => Err("it names no image Relief can read".into()),
        };
        let mut t = match decoded {
            Ok(decoded) => decoded.to_texture(color_space),
            Err(e) => {
                let image = image.map_or_else(|| "none".to_string(), |i| i.index().to_string());
                let message = format!(
                    "{}: material `{material}`: {slot} texture {} (image {image}) cannot be used ({e}); a magenta/black checker stands in",
                    self.path.display(),
                    texture.index(),
                );
                self.out.warn(message);
                // The checker keeps its own nearest filter, whatever the sampler says, to stay crisp.
                let id = self.out.textures.len();
                self.out.textures.push(images::fallback_texture(color_space));
                self.textures.insert(key, id);
                return id;
            }
        };
        let sampler = texture.sampler();
        t.filter = match sampler.mag_filter() {
            Some(MagFilter::Nearest) => Filter::Nearest,
            _ => Filter::Linear,
        };
        t.mipmaps = !matches!(sampler.min_filter(), Some(MinFilter::Nearest | MinFilter::Linear));
        let wrap = |mode| match mode {
            WrappingMode::Repeat => Wrap::Repeat,
            WrappingMode::ClampToEdge => Wrap::ClampToEdge,
            WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        };
        t.wrap_u = wrap(sampler.wrap_s());
        t.wrap_v = wrap(sampler.wrap_t());
        let id = self.out.textures.len();
        self.out.textures.push(t);
        self.textures.insert(key, id);
        id
    }

    /// `KHR_texture_transform` on a normal or occlusion texture, which the gltf crate leaves as
    /// JSON. A malformed one is ignored with a warning, as the texture still reads sensibly without.
    fn raw_transform(
        &mut self,
        value: Option<&gltf::json::Value>,
        material: &str,
    ) -> Option<gltf::json::extensions::texture::TextureTransform> {
        let parsed = gltf::json::deserialize::from_value(value?.clone());
        match parsed {
            Ok(t) => Some(t),
            Err(e) => {
                let message =
                    format!("{}: material `{material}`: {TRANSFORM} is malformed ({e}); ignored", self.path.display());
                self.out.warn(message);
                None
            }
        }
    }

    fn materials(&mut self, document: &gltf::Document) {
        for m in document.materials() {
            let material = self.material(document, &m);
            self.out.materials.push(material);
        }
    }

    fn material(&mut self, document: &gltf::Document, m: &gltf::Material) -> Material {
        let name = m.name().map_or_else(|| format!("#{}", m.index().unwrap_or(0)), str::to_string);
        let pbr = m.pbr_metallic_roughness();
        let [r, g, b, a] = pbr.base_color_factor();
        let base = Vec3::new(r, g, b);
        let mut out = from_metallic_roughness(base, a, pbr.metallic_factor(), pbr.roughness_factor());
        let transform = |info_set: u32, t: Option<gltf::json::extensions::texture::TextureTransform>| match t {
            Some(t) => UvTransform {
                set: t.tex_coord.unwrap_or(info_set),
                offset: Vec2::from(t.offset.0),
                rotation: t.rotation.0,
                scale: Vec2::from(t.scale.0),
            },
            None => UvTransform { set: info_set, ..UvTransform::default() },
        };
        // The gltf crate parses KHR_texture_transform only on plain texture infos; its public
        // wrapper hides the parsed struct, so the same JSON is read back from each.
        let parsed = |info: &gltf::texture::Info| {
            info.texture_transform().map(|t| gltf::json::extensions::texture::TextureTransform {
                offset: gltf::json::extensions::texture::TextureTransformOffset(t.offset()),
                rotation: gltf::json::extensions::texture::TextureTransformRotation(t.rotation()),
                scale: gltf::json::extensions::texture::TextureTransformScale(t.scale()),
                tex_coord: t.tex_coord(),
                extras: Default::default(),
            })
        };
        if let Some(info) = pbr.base_color_texture() {
            out.diffuse_texture = Some(self.texture(document, &info.texture(), ColorSpace::Srgb, "base colour", &name));
            out.diffuse_uv = transform(info.tex_coord(), parsed(&info));
        }
        if let Some(info) = pbr.metallic_roughness_texture() {
            let id = self.texture(document, &info.texture(), ColorSpace::Linear, "metallic-roughness", &name);
            out.metallic_roughness_texture = Some(id);
            out.metallic_roughness_uv = transform(info.tex_coord(), parsed(&info));
            // The renderer multiplies the factors by this texture per texel (blue metal, green rough).
        }
        if let Some(normal) = m.normal_texture() {
            out.normal_texture = Some(self.texture(document, &normal.texture(), ColorSpace::Linear, "normal", &name));
            out.normal_mode = NormalMapMode::TangentSpace;
            out.normal_scale = normal.scale();
            out.normal_uv = transform(normal.tex_coord(), self.raw_transform(normal.extension_value(TRANSFORM), &name));
        }
        if let Some(occlusion) = m.occlusion_texture() {
            out.occlusion_texture =
                Some(self.texture(document, &occlusion.texture(), ColorSpace::Linear, "occlusion", &name));
            out.occlusion_strength = occlusion.strength();
            let t = self.raw_transform(occlusion.extension_value(TRANSFORM), &name);
            out.occlusion_uv = transform(occlusion.tex_coord(), t);
        }
        // KHR_materials_emissive_strength scales the factor; emissive is HDR linear RGB, so the
        // product is stored and the renderer needs nothing new.
        out.emissive = Vec3::from(m.emissive_factor()) * m.emissive_strength().unwrap_or(1.0);
        if let Some(info) = m.emissive_texture() {
            out.emissive_texture = Some(self.texture(document, &info.texture(), ColorSpace::Srgb, "emissive", &name));
            out.emissive_uv = transform(info.tex_coord(), parsed(&info));
        }
        out.alpha_mode = match m.alpha_mode() {
            gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gltf::material::AlphaMode::Mask => AlphaMode::Mask,
            gltf::material::AlphaMode::Blend => AlphaMode::Blend,
        };
        out.alpha_cutoff = m.alpha_cutoff().unwrap_or(0.5);
        out.double_sided = m.double_sided();
        out.unlit = m.unlit();
        out
    }

    /// glTF's default material (base colour 1, metallic 1, roughness 1) for primitives without one.
    fn default_material(&mut self) -> usize {
        *self.default_material.get_or_insert_with(|| {
            self.out.materials.push(from_metallic_roughness(Vec3::ONE, 1.0, 1.0, 1.0));
            self.out.materials.len() - 1
        })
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

    fn nodes(&mut self, document: &gltf::Document, mesh_instances: &[Vec<(usize, usize)>]) -> Result<(), ImportError> {
        let roots: Vec<gltf::Node> = match document.default_scene().or_else(|| document.scenes().next()) {
            Some(scene) => scene.nodes().collect(),
            None => {
                let mut is_child = vec![false; document.nodes().len()];
                for n in document.nodes() {
                    for c in n.children() {
                        is_child[c.index()] = true;
                    }
                }
                document.nodes().filter(|n| !is_child[n.index()]).collect()
            }
        };
        let mut visited = vec![false; document.nodes().len()];
        // Depth-first without recursion, so a deep (or hostile) hierarchy cannot exhaust the stack.
        let mut stack: Vec<(gltf::Node, Option<usize>)> = roots.into_iter().rev().map(|n| (n, None)).collect();
        while let Some((node, parent)) = stack.pop() {
            if std::mem::replace(&mut visited[node.index()], true) {
                return Err(ImportError::Node {
                    path: self.path.clone(),
                    node: node.index(),
                    why: "is reached twice in the hierarchy (a node has one parent and no cycles)".into(),
                });
            }
            let name = node.name().map_or_else(|| format!("node{}", node.index()), str::to_string);
            let mut out = ImportedNode::new(name.clone(), parent);
            let (t, r, s) = node.transform().decomposed();
            out.translation = Vec3::from(t);
            out.rotation = Quat::from_array(r).normalize();
            out.scale = Vec3::from(s);
            if !(out.translation.is_finite() && out.rotation.is_finite() && out.scale.is_finite()) {
                return Err(ImportError::Node {
                    path: self.path.clone(),
                    node: node.index(),
                    why: "has a non-finite transform".into(),
                });
            }
            let mut instanced = Vec::new();
            if let Some(mesh) = node.mesh() {
                let drawn = mesh_instances.get(mesh.index()).cloned().unwrap_or_default();
                match node.extension_value(INSTANCING) {
                    Some(value) => instanced = self.gpu_instances(document, &node, &name, value, &drawn)?,
                    None => out.instances = drawn,
                }
            }
            out.camera = node.camera().map(|c| camera(&c, &name));
            out.light = node.light().map(|l| light(&l, &name));
            let index = self.out.nodes.len();
            self.out.nodes.push(out);
            // Each instance's transform applies before the node's, so each is a child of it.
            for mut instance in instanced {
                instance.parent = Some(index);
                self.out.nodes.push(instance);
            }
            let children: Vec<gltf::Node> = node.children().collect();
            stack.extend(children.into_iter().rev().map(|c| (c, Some(index))));
        }
        Ok(())
    }
}

impl Importer {
    /// `EXT_mesh_gpu_instancing`: one node per instance, carrying the instance's TRS and the
    /// node's mesh (the renderer draws each as its own object). Missing attributes are the
    /// identity; attributes of different lengths are an error.
    fn gpu_instances(
        &mut self,
        document: &gltf::Document,
        node: &gltf::Node,
        name: &str,
        value: &gltf::json::Value,
        drawn: &[(usize, usize)],
    ) -> Result<Vec<ImportedNode>, ImportError> {
        let fail = |why: String| ImportError::Node { path: self.path.clone(), node: node.index(), why };
        let attribute = |key: &str| -> Result<Option<gltf::Accessor>, ImportError> {
            match value.get("attributes").and_then(|a| a.get(key)) {
                None => Ok(None),
                Some(index) => index
                    .as_u64()
                    .and_then(|i| document.accessors().nth(i as usize))
                    .map(Some)
                    .ok_or_else(|| fail(format!("{INSTANCING} {key} names no accessor ({index})"))),
            }
        };
        let translations = attribute("TRANSLATION")?.map(|a| self.read_vec3(&a)).transpose()?;
        let rotations = attribute("ROTATION")?.map(|a| self.read_vec4(&a)).transpose()?;
        let scales = attribute("SCALE")?.map(|a| self.read_vec3(&a)).transpose()?;
        let lengths: Vec<usize> =
            [translations.as_ref().map(Vec::len), rotations.as_ref().map(Vec::len), scales.as_ref().map(Vec::len)]
                .into_iter()
                .flatten()
                .collect();
        let Some(&count) = lengths.first() else {
            self.out
                .warn(format!("{}: node `{name}`: {INSTANCING} has no attributes; drawn once", self.path.display()));
            let mut once = ImportedNode::new(format!("{name}#0"), None);
            once.instances = drawn.to_vec();
            return Ok(vec![once]);
        };
        if lengths.iter().any(|&n| n != count) {
            return Err(fail(format!("{INSTANCING} attributes have different lengths {lengths:?}")));
        }
        (0..count)
            .map(|i| {
                let mut instance = ImportedNode::new(format!("{name}#{i}"), None);
                instance.translation = translations.as_ref().map_or(Vec3::ZERO, |t| t[i]);
                instance.rotation = rotations.as_ref().map_or(Quat::IDENTITY, |r| Quat::from_vec4(r[i]).normalize());
                instance.scale = scales.as_ref().map_or(Vec3::ONE, |s| s[i]);
                if !(instance.translation.is_finite() && instance.rotation.is_finite() && instance.scale.is_finite()) {
                    return Err(fail(format!("{INSTANCING} instance {i} has a non-finite transform")));
                }
                instance.instances = drawn.to_vec();
                Ok(instance)
            })
            .collect()
    }
}

/// The image a texture shows: its `EXT_texture_webp` source where it has one (WebP is decoded
/// here, so it wins over the PNG or JPEG fallback), else its core `source`, which a file
/// requiring `EXT_texture_webp` may leave out.
fn image_of<'a>(document: &'a gltf::Document, texture: &gltf::Texture<'a>) -> Option<gltf::Image<'a>> {
    let webp = texture.extension_value(WEBP).and_then(|w| w.get("source")).and_then(gltf::json::Value::as_u64);
    webp.and_then(|i| document.images().nth(i as usize)).or_else(|| texture.source())
}

/// A glTF material: PBR shading from the base colour, metallic and roughness. The Blinn-Phong
/// fields hold the documented conversion (`relief_core::shading::surface_params`: specular =
/// lerp(0.04, base, metallic), shininess = 2/α² − 2 with α = roughness²) for tools that read
/// them; the renderer converts per pixel, with the textures applied, when Blinn-Phong is forced.
fn from_metallic_roughness(base: Vec3, alpha: f32, metallic: f32, roughness: f32) -> Material {
    let metallic = metallic.clamp(0.0, 1.0);
    let roughness = roughness.clamp(0.0, 1.0);
    let alpha_ggx = (roughness * roughness).max(1e-3);
    Material {
        diffuse: base,
        shading: ShadingModel::Pbr,
        opacity: alpha,
        specular: Vec3::splat(0.04).lerp(base, metallic),
        shininess: (2.0 / (alpha_ggx * alpha_ggx) - 2.0).clamp(1.0, 1024.0),
        metallic,
        roughness,
        ..Material::default()
    }
}

fn camera(c: &gltf::Camera, node: &str) -> ImportedCamera {
    let name = c.name().map_or_else(|| node.to_string(), str::to_string);
    match c.projection() {
        gltf::camera::Projection::Perspective(p) => ImportedCamera {
            name,
            projection: Projection::Perspective {
                fov_y: p.yfov(),
                near: p.znear(),
                far: p.zfar().unwrap_or(INFINITE_FAR.max(p.znear() * 2.0)),
            },
            aspect_ratio: p.aspect_ratio(),
        },
        gltf::camera::Projection::Orthographic(o) => ImportedCamera {
            name,
            // ymag is the half-height; Relief's orthographic height is the full extent.
            projection: Projection::Orthographic { height: 2.0 * o.ymag(), near: o.znear(), far: o.zfar() },
            aspect_ratio: (o.ymag() != 0.0).then(|| o.xmag() / o.ymag()),
        },
    }
}

fn light(l: &gltf::khr_lights_punctual::Light, node: &str) -> ImportedLight {
    use gltf::khr_lights_punctual::Kind;
    ImportedLight {
        name: l.name().map_or_else(|| node.to_string(), str::to_string),
        kind: match l.kind() {
            Kind::Point => ImportedLightKind::Point,
            Kind::Directional => ImportedLightKind::Directional,
            Kind::Spot { inner_cone_angle, outer_cone_angle } => {
                ImportedLightKind::Spot { inner_angle: inner_cone_angle, outer_angle: outer_cone_angle }
            }
        },
        color: Vec3::from(l.color()),
        intensity: l.intensity(),
        range: l.range(),
        attenuation: None,
    }
}

/// Triangle strip to list, alternating winding so every triangle keeps the strip's facing.
fn strip_to_list(strip: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(strip.len().saturating_sub(2) * 3);
    for i in 0..strip.len().saturating_sub(2) {
        if i % 2 == 0 {
            out.extend([strip[i], strip[i + 1], strip[i + 2]]);
        } else {
            out.extend([strip[i + 1], strip[i], strip[i + 2]]);
        }
    }
    out
}

fn fan_to_list(fan: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(fan.len().saturating_sub(2) * 3);
    for i in 1..fan.len().saturating_sub(1) {
        out.extend([fan[0], fan[i], fan[i + 1]]);
    }
    out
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

    #[test]
    fn metallic_roughness_maps_to_a_blinn_phong_lobe() {
        let rough = from_metallic_roughness(Vec3::ONE, 1.0, 0.0, 1.0);
        let smooth = from_metallic_roughness(Vec3::ONE, 1.0, 0.0, 0.2);
        assert!(rough.shininess < smooth.shininess);
        assert_eq!(rough.specular, Vec3::splat(0.04));
        let gold = from_metallic_roughness(Vec3::new(1.0, 0.8, 0.3), 1.0, 1.0, 0.5);
        assert_eq!(gold.specular, Vec3::new(1.0, 0.8, 0.3));
    }
}
