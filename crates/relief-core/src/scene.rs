//! A render-ready scene: the flat snapshot the renderer draws. Later layers (the entity hierarchy,
//! importers) produce one of these each frame; the renderer never sees anything else.

use std::sync::Arc;

use glam::Mat4;

use crate::{Camera, Light, Material, Mesh, texture::Texture};

/// One drawable: a mesh with a material at a place.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Object {
    pub mesh: usize,
    pub material: usize,
    pub world_from_local: Mat4,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// Shared with the world that made the snapshot, so a frame copies handles, not vertices.
    pub meshes: Vec<Arc<Mesh>>,
    pub textures: Vec<Arc<Texture>>,
    pub materials: Vec<Material>,
    pub objects: Vec<Object>,
    pub lights: Vec<Light>,
    pub camera: Camera,
    /// Per object (by index; missing entries mean none): the values of its properties whose render
    /// mask includes the forward pass, in property-name order, each widened to a vec4 (a float or
    /// integer fills x, a bool is 0 or 1, vec2/vec3 fill xy/xyz, vec4, colours and quaternions all
    /// four). At most [`USER_UNIFORMS`] reach the shader; they are `c.user[0..]` in a custom shader.
    pub user_uniforms: Vec<Vec<(Arc<str>, glam::Vec4)>>,
    /// Per mesh (by index; missing entries mean none): extra vertex attributes.
    pub mesh_extras: Vec<Option<Arc<MeshExtras>>>,
}

/// Vertex attributes beyond the [`Mesh`] layout that some models carry: a second UV set (glTF's
/// `TEXCOORD_1`, which occlusion maps often use) and vertex colours (`COLOR_0`, linear RGBA,
/// multiplying the base colour). Each, when present, has one entry per mesh vertex.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshExtras {
    pub uv1: Option<Vec<glam::Vec2>>,
    pub colors: Option<Vec<glam::Vec4>>,
}

/// How many forward-masked properties of one object reach its custom shader.
pub const USER_UNIFORMS: usize = 8;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    #[error("object {object} refers to mesh {mesh}, but the scene has {count} meshes")]
    MissingMesh { object: usize, mesh: usize, count: usize },
    #[error("object {object} refers to material {material}, but the scene has {count} materials")]
    MissingMaterial { object: usize, material: usize, count: usize },
    #[error("material {material} refers to texture {texture}, but the scene has {count} textures")]
    MissingTexture { material: usize, texture: usize, count: usize },
    #[error("mesh {mesh}: {source}")]
    Mesh { mesh: usize, source: crate::MeshError },
}

impl Scene {
    /// Checks every cross-reference so the renderer can index without bounds failures.
    pub fn validate(&self) -> Result<(), SceneError> {
        for (mesh, m) in self.meshes.iter().enumerate() {
            m.validate().map_err(|source| SceneError::Mesh { mesh, source })?;
        }
        for (material, m) in self.materials.iter().enumerate() {
            for texture in [
                m.diffuse_texture,
                m.normal_texture,
                m.emissive_texture,
                m.occlusion_texture,
                m.metallic_roughness_texture,
            ]
            .into_iter()
            .flatten()
            {
                if texture >= self.textures.len() {
                    return Err(SceneError::MissingTexture { material, texture, count: self.textures.len() });
                }
            }
        }
        for (object, o) in self.objects.iter().enumerate() {
            if o.mesh >= self.meshes.len() {
                return Err(SceneError::MissingMesh { object, mesh: o.mesh, count: self.meshes.len() });
            }
            if o.material >= self.materials.len() {
                return Err(SceneError::MissingMaterial { object, material: o.material, count: self.materials.len() });
            }
        }
        Ok(())
    }
}
