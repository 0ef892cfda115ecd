//! The world's asset registry: meshes, textures and materials, referred to by handle from entity
//! properties and shared (not copied) with every snapshot.

use std::sync::Arc;

use super::held::Held;
use super::{World, WorldError, lock, read, write};
use crate::property::{MaterialId, MeshId, TextureId};
use crate::texture::Texture;
use crate::{Material, Mesh};

#[derive(Debug, Default)]
pub(super) struct Assets {
    pub(super) meshes: Vec<Arc<Mesh>>,
    pub(super) textures: Vec<Arc<Texture>>,
    pub(super) materials: Vec<Material>,
}

impl World {
    /// Adds a mesh, with whatever optional attributes it carries (see [`crate::OptionalAttributes`]).
    pub fn add_mesh(&self, mesh: Mesh) -> MeshId {
        let mut assets = write(&self.inner.assets);
        assets.meshes.push(Arc::new(mesh));
        MeshId(assets.meshes.len() as u32 - 1)
    }

    /// Adds a texture; materials refer to it by the handle's index.
    pub fn add_texture(&self, texture: Texture) -> TextureId {
        let mut assets = write(&self.inner.assets);
        assets.textures.push(Arc::new(texture));
        TextureId(assets.textures.len() as u32 - 1)
    }

    /// Adds a material. Its texture indices are not checked here, only by
    /// [`Scene::validate`](crate::scene::Scene::validate) and [`World::update_material`].
    pub fn add_material(&self, material: Material) -> MaterialId {
        let mut assets = write(&self.inner.assets);
        assets.materials.push(material);
        MaterialId(assets.materials.len() as u32 - 1)
    }

    /// A copy of the material; [`WorldError::NoAsset`] for a handle this world never gave out.
    pub fn material(&self, id: MaterialId) -> Result<Material, WorldError> {
        read(&self.inner.assets)
            .materials
            .get(id.0 as usize)
            .cloned()
            .ok_or(WorldError::NoAsset { kind: "material", id: id.0 })
    }

    /// Changes a material in place (all models using it see the change next frame).
    ///
    /// `f` edits a copy with no lock on the assets held, so it may read them, add assets or take
    /// snapshots; edits are serialised, so two never lose each other's changes. A texture index
    /// the world does not have fails the call and leaves the material as it was. Inside a
    /// [`World::with_properties`] or another `update_material` closure, the call is refused with
    /// [`WorldError::Reentrant`].
    pub fn update_material<R>(&self, id: MaterialId, f: impl FnOnce(&mut Material) -> R) -> Result<R, WorldError> {
        self.may_take_outer_lock("World::update_material")?;
        let _edit = lock(&self.inner.material_edit);
        let mut edited = self.material(id)?;
        let r = {
            let _held = self.hold(Held::MaterialEdit);
            f(&mut edited)
        };
        let mut assets = write(&self.inner.assets);
        let texture_count = assets.textures.len();
        for t in [
            edited.diffuse_texture,
            edited.normal_texture,
            edited.emissive_texture,
            edited.occlusion_texture,
            edited.metallic_roughness_texture,
        ]
        .into_iter()
        .flatten()
        {
            if t >= texture_count {
                return Err(WorldError::NoAsset { kind: "texture", id: t as u32 });
            }
        }
        // Materials are never removed, so the slot read above is still there.
        if let Some(m) = assets.materials.get_mut(id.0 as usize) {
            *m = edited;
        }
        Ok(r)
    }

    /// Meshes added so far (assets are never removed).
    pub fn mesh_count(&self) -> usize {
        read(&self.inner.assets).meshes.len()
    }

    /// Textures added so far (assets are never removed).
    pub fn texture_count(&self) -> usize {
        read(&self.inner.assets).textures.len()
    }
}
