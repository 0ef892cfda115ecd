//! GPU twins of the scene data: `#[repr(C)]` structs laid out exactly as the WGSL structs in
//! `shader/types.wgsl` (`tests/wgsl.rs` checks every size and offset against naga's layout, and
//! every `VIEW_*`, `MODEL_*`, `ALPHA_*`, `NORMAL_*` and `LIGHT_*` constant against the codes here).
//! Scene structs convert into these with `from_*` and `new`; nothing else builds them. Matrices are
//! column-major (`Mat4::to_cols_array_2d`), colours linear RGB.

use bytemuck::{Pod, Zeroable};
use glam::{Mat3, Mat4, Vec3};
use relief_core::clusters::ClusterGrid;
use relief_core::{Camera, Light, LightKind, Material, NormalMapMode, ShadingModel};

mod codes;
#[cfg(any(test, feature = "testing"))]
pub use codes::MODEL_UNLIT;
pub use codes::{
    MODEL_FROM_MATERIAL, ViewMode, alpha_mode_code, light_kind_code, normal_mode_code, shading_model_code,
    surface_detail_code,
};

/// The per-frame uniform (group 0, binding 0), the WGSL `Frame`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct FrameRaw {
    /// The camera's projection times view, for the frame's target aspect.
    pub clip_from_world: [[f32; 4]; 4],
    /// The camera's view matrix (view space looks down −Z).
    pub view_from_world: [[f32; 4]; 4],
    /// Inverse of `clip_from_world`: the deferred pass rebuilds world positions from depth with it.
    pub world_from_clip: [[f32; 4]; 4],
    /// xyz: camera position, world space; w = 1.
    pub camera_position: [f32; 4],
    /// rgb: the sum over every light of its ambient coefficient × colour (ambient is not
    /// attenuated, so it is summed once here and culling cannot drop it); a = 0.
    pub ambient: [f32; 4],
    /// Lights in the light buffer (all of the scene's lights).
    pub light_count: u32,
    /// [`ViewMode::code`].
    pub view_mode: u32,
    /// [`shading_model_code`], or [`MODEL_FROM_MATERIAL`].
    pub shading_override: u32,
    /// 1 when lights come from the cluster lists, 0 when every light is applied to every pixel.
    pub culled: u32,
    /// Tiles across and down.
    pub cluster_tiles: [u32; 2],
    /// Depth slices of the cluster grid.
    pub cluster_slices: u32,
    /// Tile side in pixels.
    pub tile_px: u32,
    /// View depth where the first slice begins.
    pub cluster_near: f32,
    /// View depth where the last slice ends.
    pub cluster_far: f32,
    /// Slices / ln(far / near).
    pub slice_scale: f32,
    /// Seconds, for custom shaders.
    pub time: f32,
    /// Target size in pixels.
    pub target_size: [f32; 2],
    /// Padding to the WGSL layout; zero.
    pub _pad0: [f32; 2],
    /// The scene's first [`FIRST_LIGHTS`] lights again (zero past the end), so that unculled
    /// frames read the lights they unroll from this uniform rather than the storage buffer:
    /// software rasterisers load uniforms at a constant index far more cheaply.
    pub first_lights: [LightRaw; FIRST_LIGHTS],
}

/// How many lights [`FrameRaw::first_lights`] repeats: the largest tangent-light and unrolled
/// variant.
pub const FIRST_LIGHTS: usize = 8;

/// Per-frame settings that go into [`FrameRaw`] beside the camera.
#[derive(Clone, Copy, Debug)]
pub struct FrameSettings<'a> {
    /// The scene's lights, for the light count and the summed ambient term.
    pub lights: &'a [Light],
    /// What the fragment shader writes.
    pub view: ViewMode,
    /// One reflection model forced on every material; `None` keeps each material's own.
    pub shading_override: Option<ShadingModel>,
    /// Lights come from the cluster lists (forward+ and deferred) rather than all of them.
    pub culled: bool,
    /// The frame's cluster grid; its width and height are the target size in pixels, which also
    /// gives the projection's aspect ratio.
    pub grid: &'a ClusterGrid,
    /// Seconds, passed to custom shaders.
    pub time: f32,
}

impl FrameRaw {
    /// The uniform for one frame seen by `camera`.
    pub fn new(camera: &Camera, settings: &FrameSettings<'_>) -> Self {
        let grid = settings.grid;
        let aspect = grid.width as f32 / grid.height as f32;
        let clip_from_world = camera.clip_from_world(aspect);
        let ambient = settings.lights.iter().fold(Vec3::ZERO, |sum, l| sum + l.color * l.ambient);
        Self {
            clip_from_world: clip_from_world.to_cols_array_2d(),
            view_from_world: camera.view_from_world().to_cols_array_2d(),
            world_from_clip: clip_from_world.inverse().to_cols_array_2d(),
            camera_position: camera.eye().to_array(),
            ambient: ambient.extend(0.0).to_array(),
            light_count: settings.lights.len() as u32,
            view_mode: settings.view.code(),
            shading_override: settings.shading_override.map_or(MODEL_FROM_MATERIAL, shading_model_code),
            culled: u32::from(settings.culled),
            cluster_tiles: [grid.tiles_x, grid.tiles_y],
            cluster_slices: grid.slices,
            tile_px: grid.tile_px,
            cluster_near: grid.near,
            cluster_far: grid.far,
            slice_scale: grid.slice_scale(),
            time: settings.time,
            target_size: [grid.width as f32, grid.height as f32],
            _pad0: [0.0; 2],
            first_lights: std::array::from_fn(|i| {
                settings.lights.get(i).map_or_else(LightRaw::zeroed, LightRaw::from_light)
            }),
        }
    }
}

/// One entry of the light buffer (group 0, binding 1), the WGSL `Light`. Positions and directions
/// are world space.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct LightRaw {
    /// xyz: position (w = 1), or the direction the light travels (w = 0).
    pub position: [f32; 4],
    /// rgb: linear colour; a: the ambient coefficient.
    pub color: [f32; 4],
    /// Constant, linear, quadratic.
    pub attenuation: [f32; 3],
    /// Where the light is cut off (0: nowhere).
    pub range: f32,
    /// Unit, away from the light.
    pub spot_direction: [f32; 3],
    /// Cosine of the spot's inner half-angle: full intensity inside it. −1 for other kinds.
    pub spot_cos_inner: f32,
    /// Cosine of the spot's outer half-angle: no light outside it. −1 for other kinds.
    pub spot_cos_outer: f32,
    /// [`light_kind_code`].
    pub light_kind: u32,
    /// Padding to the WGSL layout; zero.
    pub _pad0: u32,
    /// Padding to the WGSL layout; zero.
    pub _pad1: u32,
}

impl LightRaw {
    /// The GPU form of `light`. Directions are normalised here (a zero direction becomes straight
    /// down for a directional light, −Z for a spot); attenuation is (1, 0, 0) and range 0 where the
    /// kind has none.
    pub fn from_light(light: &Light) -> Self {
        let color = light.color.extend(light.ambient).to_array();
        let range = light.range().unwrap_or(0.0);
        let terms = |a: relief_core::Attenuation| [a.constant, a.linear, a.quadratic];
        let base = Self {
            position: [0.0; 4],
            color,
            attenuation: [1.0, 0.0, 0.0],
            range: 0.0,
            spot_direction: [0.0, 0.0, -1.0],
            spot_cos_inner: -1.0,
            spot_cos_outer: -1.0,
            light_kind: light_kind_code(&light.kind),
            _pad0: 0,
            _pad1: 0,
        };
        match light.kind {
            LightKind::Point { position, attenuation } => {
                Self { position: position.extend(1.0).to_array(), attenuation: terms(attenuation), range, ..base }
            }
            LightKind::Directional { direction } => {
                Self { position: direction.normalize_or(Vec3::NEG_Y).extend(0.0).to_array(), ..base }
            }
            LightKind::Spot { position, direction, attenuation, inner_angle, outer_angle } => Self {
                position: position.extend(1.0).to_array(),
                attenuation: terms(attenuation),
                range,
                spot_direction: direction.normalize_or(Vec3::NEG_Z).to_array(),
                spot_cos_inner: inner_angle.cos(),
                spot_cos_outer: outer_angle.cos(),
                ..base
            },
        }
    }
}

/// A material's uniform (group 1, binding 0), the WGSL `Material`. Colours are linear RGB.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct MaterialRaw {
    /// Linear diffuse (base) colour.
    pub diffuse: [f32; 3],
    /// Multiplies the diffuse texture's alpha.
    pub opacity: f32,
    /// Multiplies each light's ambient term.
    pub ambient: [f32; 3],
    /// Fragments whose alpha is below this are discarded (for any mode but opaque).
    pub alpha_cutoff: f32,
    /// Specular colour of the Blinn-Phong and Phong models.
    pub specular: [f32; 3],
    /// The Blinn-Phong/Phong exponent.
    pub shininess: f32,
    /// Emitted colour, multiplied by the emissive texture.
    pub emissive: [f32; 3],
    /// Scales the tangent-space x and y of the decoded normal.
    pub normal_scale: f32,
    /// [`normal_mode_code`] (`NORMAL_NONE` when the material names no normal texture).
    pub normal_mode: u32,
    /// 1 for DirectX-convention normal maps (green points down).
    pub green_down: u32,
    /// [`shading_model_code`]: the model the material was made for.
    pub shading_model: u32,
    /// [`alpha_mode_code`].
    pub alpha_mode: u32,
    /// PBR metalness, clamped to 0..1.
    pub metallic: f32,
    /// PBR perceptual roughness, clamped to 0..1.
    pub roughness: f32,
    /// How much of the occlusion texture applies: 0 none, 1 all; clamped to 0..1.
    pub occlusion_strength: f32,
    /// 1 for an unlit material, 0 otherwise.
    pub unlit: f32,
    /// Per texture (diffuse, normal, emissive, metallic-roughness, occlusion, height) two rows of its UV
    /// transform, `(a, b, tx, set)` and `(c, d, ty, 0)`: uv' = (a·u + b·v + tx, c·u + d·v + ty),
    /// read from UV set `set` (KHR_texture_transform and TEXCOORD_1).
    pub uv: [[f32; 4]; 12],
    /// [`shininess_to_roughness`](relief_core::shading::shininess_to_roughness) of `shininess`:
    /// the roughness of a Blinn-Phong or Phong material lit as PBR, converted once here since no
    /// texel changes it.
    pub converted_roughness: f32,
    /// [`roughness_to_shininess`](relief_core::shading::roughness_to_shininess) of `roughness`:
    /// the exponent of a PBR material without a metallic-roughness texture lit as Blinn-Phong or
    /// Phong.
    pub converted_shininess: f32,
    /// `height_scale`: white above black in the mesh's local units (the object's scale applies
    /// on top, `ObjectRaw::scale`).
    pub height_scale: f32,
    /// Zero.
    pub _pad0: f32,
}

impl MaterialRaw {
    /// `has_normal_texture` is false when the material names no texture: the mode then falls back to
    /// the vertex normal instead of reading the 1×1 default.
    pub fn from_material(m: &Material, has_normal_texture: bool) -> Self {
        let normal_mode = if has_normal_texture { m.normal_mode } else { NormalMapMode::None };
        Self {
            diffuse: m.diffuse.to_array(),
            opacity: m.opacity,
            ambient: m.ambient.to_array(),
            alpha_cutoff: m.alpha_cutoff,
            specular: m.specular.to_array(),
            shininess: m.shininess,
            emissive: m.emissive.to_array(),
            normal_scale: m.normal_scale,
            normal_mode: normal_mode_code(normal_mode),
            green_down: u32::from(m.normal_green_down),
            shading_model: shading_model_code(m.shading),
            alpha_mode: alpha_mode_code(m.alpha_mode),
            metallic: m.metallic.clamp(0.0, 1.0),
            roughness: m.roughness.clamp(0.0, 1.0),
            occlusion_strength: m.occlusion_strength.clamp(0.0, 1.0),
            unlit: f32::from(u8::from(m.unlit)),
            uv: uv_rows([
                m.diffuse_uv,
                m.normal_uv,
                m.emissive_uv,
                m.metallic_roughness_uv,
                m.occlusion_uv,
                m.height_uv,
            ]),
            converted_roughness: relief_core::shading::shininess_to_roughness(m.shininess),
            converted_shininess: relief_core::shading::roughness_to_shininess(m.roughness.clamp(0.0, 1.0)),
            height_scale: if m.height_scale.is_finite() { m.height_scale } else { 0.0 },
            _pad0: 0.0,
        }
    }
}

/// The affine matrices of six UV transforms, two rows each (see [`MaterialRaw::uv`]).
fn uv_rows(transforms: [relief_core::material::UvTransform; 6]) -> [[f32; 4]; 12] {
    let mut rows = [[0.0; 4]; 12];
    for (i, t) in transforms.iter().enumerate() {
        let origin = t.apply(glam::Vec2::ZERO);
        let u = t.apply(glam::Vec2::X) - origin;
        let v = t.apply(glam::Vec2::Y) - origin;
        let set = if t.set == 1 { 1.0 } else { 0.0 };
        rows[i * 2] = [u.x, v.x, origin.x, set];
        rows[i * 2 + 1] = [u.y, v.y, origin.y, 0.0];
    }
    rows
}

/// An object's uniform (group 2, binding 0), the WGSL `Object`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ObjectRaw {
    /// The object's transform: local space to world space.
    pub world_from_local: [[f32; 4]; 4],
    /// The inverse transpose of `world_from_local`'s upper 3×3, for normals; WGSL's
    /// `mat3x3<f32>`: three columns, each padded to 16 bytes.
    pub normal_from_local: [[f32; 4]; 3],
    /// −1 when `world_from_local` mirrors (flipping tangent handedness), else 1.
    pub mirror_sign: f32,
    /// `|det|^(1/3)` of `world_from_local`'s upper 3×3: how much the object scales lengths, which
    /// turns a material's `height_scale` (local units) into world units.
    pub scale: f32,
    /// Padding to the WGSL layout; zero.
    pub _pad1: f32,
    /// Padding to the WGSL layout; zero.
    pub _pad2: f32,
    /// The object's forward-masked properties, for custom shaders (`CustomInput::user`).
    pub user: [[f32; 4]; relief_core::scene::USER_UNIFORMS],
}

impl ObjectRaw {
    /// The uniform for an object at `world_from_local` with its user uniforms (name, value) in
    /// slot order; slots past the list are zero and entries past
    /// [`USER_UNIFORMS`](relief_core::scene::USER_UNIFORMS) are dropped.
    pub fn new(world_from_local: Mat4, user: &[(std::sync::Arc<str>, glam::Vec4)]) -> Self {
        let mut slots = [[0.0; 4]; relief_core::scene::USER_UNIFORMS];
        for (slot, (_, v)) in slots.iter_mut().zip(user) {
            *slot = v.to_array();
        }
        let linear = Mat3::from_mat4(world_from_local);
        // Computed once here, never per vertex: the inverse transpose keeps normals perpendicular
        // under non-uniform scale (the thesis's swapped transforms, corrected).
        let normal_from_local = linear.inverse().transpose();
        let c = |v: Vec3| v.extend(0.0).to_array();
        Self {
            world_from_local: world_from_local.to_cols_array_2d(),
            normal_from_local: [c(normal_from_local.x_axis), c(normal_from_local.y_axis), c(normal_from_local.z_axis)],
            mirror_sign: if linear.determinant() < 0.0 { -1.0 } else { 1.0 },
            scale: linear.determinant().abs().cbrt(),
            _pad1: 0.0,
            _pad2: 0.0,
            user: slots,
        }
    }
}

/// The interleaved vertex the pipelines read: position, normal, uv, tangent.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct VertexRaw {
    /// Local space.
    pub position: [f32; 3],
    /// Local space.
    pub normal: [f32; 3],
    /// The first UV set.
    pub uv: [f32; 2],
    /// xyz: local-space tangent along +u; w = ±1, bitangent = cross(normal, tangent.xyz) · w.
    pub tangent: [f32; 4],
    /// The second UV set (the first again when the mesh has none).
    pub uv1: [f32; 2],
    /// Linear RGBA vertex colour, white when the mesh has none.
    pub color: [f32; 4],
}

impl VertexRaw {
    /// Shader locations 0 to 5, in field order.
    pub const ATTRIBUTES: [wgpu::VertexAttribute; 6] = wgpu::vertex_attr_array![
        0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x4, 4 => Float32x2, 5 => Float32x4
    ];

    /// The vertex buffer layout of an array of these (per-vertex step).
    pub fn layout() -> wgpu::VertexBufferLayout<'static> {
        wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<VertexRaw>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &Self::ATTRIBUTES,
        }
    }

    /// The interleaved vertices of `mesh`, one per mesh vertex. Optional attributes whose length
    /// does not match the mesh are ignored (the defaults are used).
    pub fn from_mesh(mesh: &relief_core::Mesh) -> Vec<VertexRaw> {
        let n = mesh.vertex_count();
        let uv1 = mesh.optional.uv1.as_ref().filter(|v| v.len() == n);
        let colors = mesh.optional.colors.as_ref().filter(|v| v.len() == n);
        (0..n)
            .map(|i| VertexRaw {
                position: mesh.positions[i].to_array(),
                normal: mesh.normals[i].to_array(),
                uv: mesh.uvs[i].to_array(),
                tangent: mesh.tangents[i].to_array(),
                uv1: uv1.map_or(mesh.uvs[i], |v| v[i]).to_array(),
                color: colors.map_or(glam::Vec4::ONE, |c| c[i]).to_array(),
            })
            .collect()
    }
}
