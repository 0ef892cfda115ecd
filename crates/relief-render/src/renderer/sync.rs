//! The GPU copies of a scene, in one place: meshes, textures, materials and per-object uniforms,
//! brought up to date with the scene each frame by [`Renderer::sync`]. The material's texture
//! bindings are described once, by [`MATERIAL_TEXTURES`], which makes both the bind-group layout and
//! each material's bind group (and which `tests/wgsl.rs` checks against the WGSL).

use std::sync::Arc;

use glam::Vec3;
use relief_core::scene::{Scene, SceneError};
use relief_core::texture::{ColorSpace, Texture};
use relief_core::{Material, Mesh};
use wgpu::util::DeviceExt;

use super::render_list::mesh_center;
use super::{FrameOptions, RenderError, Renderer};
use crate::GpuContext;
use crate::gpu_types::{MaterialRaw, ObjectRaw, VertexRaw};
use crate::target::RenderTarget;
use crate::texture::{self, GpuTexture};

/// The texture a material slot shows when the material has none.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DefaultTexture {
    /// 1×1 sRGB white: colour maps multiply by one.
    White,
    /// 1×1 linear white: data maps (metallic-roughness, occlusion) change nothing.
    WhiteLinear,
    /// 1×1 (0.5, 0.5, 1): the unperturbed tangent-space normal.
    FlatNormal,
}

/// One texture of the material bind group (group 1): the texture at `binding`, its sampler at
/// `binding + 1`, named `{name}_texture` and `{name}_sampler` in the WGSL.
#[derive(Clone, Copy, Debug)]
pub struct TextureSlot {
    /// The WGSL names' stem; only the naga test reads it, checking the WGSL against the table.
    #[cfg_attr(not(feature = "testing"), allow(dead_code))]
    pub name: &'static str,
    /// The texture's binding in group 1; the sampler's is one more.
    pub binding: u32,
    /// What is bound when the material has no texture in this slot.
    pub default: DefaultTexture,
    /// The material's texture for this slot, an index into `scene.textures`.
    pub texture_of: fn(&Material) -> Option<usize>,
}

/// Binding 0 of group 1 is the `MaterialRaw` uniform; these follow it.
pub const MATERIAL_TEXTURES: [TextureSlot; 6] = [
    TextureSlot { name: "diffuse", binding: 1, default: DefaultTexture::White, texture_of: |m| m.diffuse_texture },
    TextureSlot { name: "normal", binding: 3, default: DefaultTexture::FlatNormal, texture_of: |m| m.normal_texture },
    TextureSlot { name: "emissive", binding: 5, default: DefaultTexture::White, texture_of: |m| m.emissive_texture },
    TextureSlot {
        name: "metallic_roughness",
        binding: 7,
        default: DefaultTexture::WhiteLinear,
        texture_of: |m| m.metallic_roughness_texture,
    },
    TextureSlot {
        name: "occlusion",
        binding: 9,
        default: DefaultTexture::WhiteLinear,
        texture_of: |m| m.occlusion_texture,
    },
    // White is the top of the relief: no parallax depth and no slope.
    TextureSlot { name: "height", binding: 11, default: DefaultTexture::WhiteLinear, texture_of: |m| m.height_texture },
];

/// The 1×1 textures behind [`DefaultTexture`].
#[derive(Debug)]
pub(super) struct Defaults {
    white: GpuTexture,
    white_linear: GpuTexture,
    flat_normal: GpuTexture,
}

fn solid_texture(rgba: [u8; 4], color_space: ColorSpace) -> Texture {
    let mut t = Texture::new(1, 1, rgba.to_vec(), color_space).expect("a 1×1 texture with 4 bytes is valid");
    t.mipmaps = false;
    t
}

impl Defaults {
    pub(super) fn new(ctx: &GpuContext) -> Self {
        let upload = |rgba, space, label| {
            texture::upload(ctx, usize::MAX, &solid_texture(rgba, space), label).expect("1×1 fits any adapter")
        };
        Self {
            white: upload([255; 4], ColorSpace::Srgb, "relief default white"),
            white_linear: upload([255; 4], ColorSpace::Linear, "relief default white data"),
            flat_normal: upload([128, 128, 255, 255], ColorSpace::Linear, "relief default normal"),
        }
    }

    fn get(&self, which: DefaultTexture) -> &GpuTexture {
        match which {
            DefaultTexture::White => &self.white,
            DefaultTexture::WhiteLinear => &self.white_linear,
            DefaultTexture::FlatNormal => &self.flat_normal,
        }
    }
}

pub(super) fn uniform_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// The material bind-group layout, from [`MATERIAL_TEXTURES`].
pub(super) fn material_layout(ctx: &GpuContext) -> wgpu::BindGroupLayout {
    let mut entries = vec![uniform_entry(0, wgpu::ShaderStages::VERTEX_FRAGMENT)];
    for slot in &MATERIAL_TEXTURES {
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: slot.binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        });
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: slot.binding + 1,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        });
    }
    ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("relief material"),
        entries: &entries,
    })
}

#[derive(Debug)]
pub(super) struct GpuMesh {
    source: Arc<Mesh>,
    pub(super) vertices: wgpu::Buffer,
    pub(super) indices: wgpu::Buffer,
    pub(super) index_count: u32,
    /// Centre of the bounding box, local space; the sort key for blended objects.
    pub(super) center: Vec3,
}

#[derive(Debug)]
pub(super) struct GpuMaterial {
    source: Material,
    pub(super) bind_group: wgpu::BindGroup,
}

#[derive(Debug)]
pub(super) struct GpuObject {
    pub(super) buffer: wgpu::Buffer,
    pub(super) bind_group: wgpu::BindGroup,
}

/// A scene's GPU resources, made once by [`Renderer::upload`]; per-frame data (camera, lights,
/// transforms) is written by [`Renderer::render`].
#[derive(Debug, Default)]
pub struct GpuScene {
    pub(super) meshes: Vec<GpuMesh>,
    textures: Vec<(Arc<Texture>, GpuTexture)>,
    pub(super) materials: Vec<GpuMaterial>,
    pub(super) objects: Vec<GpuObject>,
}

impl GpuScene {
    pub(super) fn mesh_centers(&self) -> Vec<Vec3> {
        self.meshes.iter().map(|m| m.center).collect()
    }
}

/// Replaces slot `i` of `list`, or appends when `i` is its length.
fn put<T>(list: &mut Vec<T>, i: usize, value: T) {
    if i < list.len() {
        list[i] = value;
    } else {
        list.push(value);
    }
}

impl Renderer {
    /// Copies a scene's meshes, textures and materials to the GPU. Validates the scene first, so
    /// bad indices are an error here, not a panic later.
    pub fn upload(&self, ctx: &GpuContext, scene: &Scene) -> Result<GpuScene, RenderError> {
        let mut gpu = GpuScene::default();
        ctx.scoped("the scene's upload", || self.sync(ctx, &mut gpu, scene))??;
        Ok(gpu)
    }

    /// [`render`](Self::render) for a caller that keeps one scene's GPU copies across frames:
    /// uploads `scene` into `gpu` on the first frame (while `gpu` is `None`), and later frames
    /// render what is there (which `render` keeps in sync with the scene).
    pub fn render_uploading(
        &mut self,
        ctx: &GpuContext,
        gpu: &mut Option<GpuScene>,
        scene: &Scene,
        target: &dyn RenderTarget,
        options: &FrameOptions,
    ) -> Result<wgpu::SubmissionIndex, RenderError> {
        let gpu = match gpu {
            Some(g) => g,
            None => gpu.insert(self.upload(ctx, scene)?),
        };
        self.render(ctx, gpu, scene, target, options)
    }

    /// Brings `gpu` up to date with `scene`: uploads meshes and textures it has not seen (or whose
    /// `Arc` changed, as after a reload), rebuilds materials that changed, and adds object slots.
    /// Unchanged assets cost one pointer comparison, so this runs every frame.
    pub fn sync(&self, ctx: &GpuContext, gpu: &mut GpuScene, scene: &Scene) -> Result<(), RenderError> {
        // Mesh contents are validated in sync_meshes, once per uploaded mesh.
        scene.validate_except_meshes()?;
        sync_meshes(ctx, gpu, scene)?;
        let textures_changed = sync_textures(ctx, gpu, scene)?;
        self.sync_materials(ctx, gpu, scene, textures_changed);
        for i in gpu.objects.len()..scene.objects.len() {
            let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(&format!("relief object {i}")),
                size: std::mem::size_of::<ObjectRaw>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(&format!("relief object {i}")),
                layout: &self.object_layout,
                entries: &[wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }],
            });
            gpu.objects.push(GpuObject { buffer, bind_group });
        }
        Ok(())
    }

    fn sync_materials(&self, ctx: &GpuContext, gpu: &mut GpuScene, scene: &Scene, textures_changed: bool) {
        gpu.materials.truncate(scene.materials.len());
        for (i, m) in scene.materials.iter().enumerate() {
            if !textures_changed && gpu.materials.get(i).is_some_and(|g| g.source == *m) {
                continue;
            }
            let raw = MaterialRaw::from_material(m, m.normal_texture.is_some());
            let buffer = ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(&format!("relief material {i}")),
                contents: bytemuck::bytes_of(&raw),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let textures: Vec<(u32, &GpuTexture)> = MATERIAL_TEXTURES
                .iter()
                .map(|slot| {
                    let own = (slot.texture_of)(m).map(|t| &gpu.textures[t].1);
                    (slot.binding, own.unwrap_or_else(|| self.defaults.get(slot.default)))
                })
                .collect();
            let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }];
            for &(binding, t) in &textures {
                entries.push(wgpu::BindGroupEntry { binding, resource: wgpu::BindingResource::TextureView(&t.view) });
                entries.push(wgpu::BindGroupEntry {
                    binding: binding + 1,
                    resource: wgpu::BindingResource::Sampler(&t.sampler),
                });
            }
            let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(&format!("relief material {i}")),
                layout: &self.material_layout,
                entries: &entries,
            });
            put(&mut gpu.materials, i, GpuMaterial { source: m.clone(), bind_group });
        }
    }
}

/// Refuses a mesh whose vertex or index buffer would pass the adapter's buffer limit, before
/// wgpu is asked for it (and would refuse it less clearly).
fn check_mesh_size(mesh: usize, vertices: usize, indices: usize, max_bytes: u64) -> Result<(), RenderError> {
    let bytes = [vertices as u64 * std::mem::size_of::<VertexRaw>() as u64, indices as u64 * 4];
    match bytes.into_iter().zip(["vertex", "index"]).find(|&(b, _)| b > max_bytes) {
        Some((bytes, buffer)) => Err(RenderError::MeshTooLarge { mesh, buffer, bytes, max: max_bytes }),
        None => Ok(()),
    }
}

fn sync_meshes(ctx: &GpuContext, gpu: &mut GpuScene, scene: &Scene) -> Result<(), RenderError> {
    gpu.meshes.truncate(scene.meshes.len());
    let max_bytes = ctx.device.limits().max_buffer_size;
    for (i, mesh) in scene.meshes.iter().enumerate() {
        // A mesh's optional attributes live inside it, so the same mesh means the same vertices.
        if gpu.meshes.get(i).is_some_and(|g| Arc::ptr_eq(&g.source, mesh)) {
            continue;
        }
        mesh.validate().map_err(|source| SceneError::Mesh { mesh: i, source })?;
        check_mesh_size(i, mesh.positions.len(), mesh.indices.len(), max_bytes)?;
        let label = format!("relief mesh {i}");
        let uploaded = GpuMesh {
            source: mesh.clone(),
            vertices: ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(&label),
                contents: bytemuck::cast_slice(&VertexRaw::from_mesh(mesh)),
                usage: wgpu::BufferUsages::VERTEX,
            }),
            indices: ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(&label),
                contents: bytemuck::cast_slice(&mesh.indices),
                usage: wgpu::BufferUsages::INDEX,
            }),
            index_count: mesh.indices.len() as u32,
            center: mesh_center(&mesh.positions),
        };
        put(&mut gpu.meshes, i, uploaded);
    }
    Ok(())
}

/// Texel bytes written to the queue after which an upload submits them and waits, so that their
/// staging copies are freed before the next textures are staged: about one 2048² texture with its
/// mips.
const STAGING_FLUSH_BYTES: usize = 24 << 20;

/// Uploads new or replaced textures; true when any was.
fn sync_textures(ctx: &GpuContext, gpu: &mut GpuScene, scene: &Scene) -> Result<bool, RenderError> {
    gpu.textures.truncate(scene.textures.len());
    let changed: Vec<usize> = (0..scene.textures.len())
        .filter(|&i| !gpu.textures.get(i).is_some_and(|(source, _)| Arc::ptr_eq(source, &scene.textures[i])))
        .collect();
    // Mip chains are the CPU-heavy part of an upload. Imported textures bring theirs (built on the
    // loader threads); the others' are built here, all at once.
    let mut chains = relief_core::parallel::run_jobs(
        changed.iter().map(|&i| &scene.textures[i]).filter(|t| !t.has_mips()).collect(),
        relief_core::parallel::available_threads(),
        usize::MAX,
        |t| t.rgba8.len(),
        |t, _| t.mip_chain(),
    )
    .into_iter();
    let mut staged = 0usize;
    for &i in &changed {
        let texture = &scene.textures[i];
        let built;
        let levels = if texture.has_mips() {
            texture.mips.as_slice()
        } else {
            built = chains.next().unwrap_or_default();
            built.as_slice()
        };
        let uploaded = texture::upload_with_mips(ctx, i, texture, levels, &format!("relief texture {i}"))?;
        put(&mut gpu.textures, i, (texture.clone(), uploaded));
        // Each write is copied into a staging buffer that lives until a submission carrying it has
        // finished; unflushed, a model's whole texture set was staged at once beside the CPU copy
        // and the driver's (DamagedHelmet: 107 MB more at the peak).
        staged += texture.rgba8.len() + levels.iter().map(|l| l.rgba8.len()).sum::<usize>();
        if staged >= STAGING_FLUSH_BYTES {
            ctx.queue.submit(std::iter::empty());
            ctx.wait_idle();
            staged = 0;
        }
    }
    Ok(!changed.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meshes_past_the_buffer_limit_are_refused_by_buffer_before_wgpu_sees_them() {
        let max = 72 * 1000;
        assert!(check_mesh_size(3, 1000, 18_000, max).is_ok(), "exactly at the limit fits");
        let err = check_mesh_size(3, 1001, 10, max).unwrap_err();
        assert!(matches!(err, RenderError::MeshTooLarge { mesh: 3, buffer: "vertex", bytes: 72_072, .. }), "{err}");
        let err = check_mesh_size(4, 10, 18_001, max).unwrap_err();
        assert!(matches!(err, RenderError::MeshTooLarge { mesh: 4, buffer: "index", bytes: 72_004, .. }), "{err}");
        assert!(err.to_string().contains("mesh 4: its index buffer"), "{err}");
    }
}
