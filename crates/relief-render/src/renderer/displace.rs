//! Displacement mapping at draw time: an object whose material says
//! [`SurfaceDetail::Displacement`] is drawn with a refined, displaced copy of its mesh
//! ([`relief_core::displacement`]). The copy is made once per mesh, height texture, scale, level
//! and UV transform, and kept while some object draws it. Because it is an ordinary mesh in the
//! frame's scene, every pass that draws geometry draws the moved surface.

use std::borrow::Cow;
use std::collections::{HashMap, HashSet};
use std::sync::Arc;

use relief_core::displacement::displaced_mesh;
use relief_core::scene::Scene;
use relief_core::{Material, Mesh, SurfaceDetail};

use super::RenderError;

/// What a displaced mesh is made from: the source mesh and height texture (by address: an asset
/// that is replaced is a new `Arc`), the scale's bits, the level and the UV transform's bits.
type Key = (usize, usize, u32, u32, [u32; 6]);

fn key(mesh: &Arc<Mesh>, texture: &Arc<relief_core::texture::Texture>, m: &Material) -> Key {
    let uv = m.height_uv;
    (
        Arc::as_ptr(mesh) as usize,
        Arc::as_ptr(texture) as usize,
        m.height_scale.to_bits(),
        m.displacement_levels,
        [uv.offset.x, uv.offset.y, uv.rotation, uv.scale.x, uv.scale.y, uv.set as f32].map(f32::to_bits),
    )
}

/// A displaced mesh with the assets it was made from: holding them keeps their addresses, the
/// key, from being reused by other assets while the entry lives.
#[derive(Debug)]
struct Entry {
    displaced: Arc<Mesh>,
    _sources: (Arc<Mesh>, Arc<relief_core::texture::Texture>),
}

/// The displaced meshes of the frames so far.
#[derive(Debug, Default)]
pub(super) struct DisplacedMeshes {
    cache: HashMap<Key, Entry>,
}

impl DisplacedMeshes {
    /// `scene` as drawn: unchanged when no object displaces, otherwise a copy whose displacing
    /// objects point at displaced meshes appended after the scene's own.
    pub(super) fn apply<'a>(&mut self, scene: &'a Scene) -> Result<Cow<'a, Scene>, RenderError> {
        let displaces = |material: usize| {
            scene.materials.get(material).is_some_and(|m| m.effective_surface_detail() == SurfaceDetail::Displacement)
        };
        if !scene.objects.iter().any(|o| displaces(o.material)) {
            self.cache.clear();
            return Ok(Cow::Borrowed(scene));
        }
        let mut out = scene.clone();
        let mut appended: HashMap<Key, usize> = HashMap::new();
        let mut used = HashSet::new();
        for object in &mut out.objects {
            if !displaces(object.material) {
                continue;
            }
            let m = &scene.materials[object.material];
            // Bad indices are left for the scene's validation to report.
            let (Some(mesh), Some(texture)) =
                (scene.meshes.get(object.mesh), m.height_texture.and_then(|t| scene.textures.get(t)))
            else {
                continue;
            };
            let key = key(mesh, texture, m);
            used.insert(key);
            if let Some(&index) = appended.get(&key) {
                object.mesh = index;
                continue;
            }
            let moved = match self.cache.get(&key) {
                Some(entry) => entry.displaced.clone(),
                None => {
                    let uv = m.height_uv;
                    let moved =
                        displaced_mesh(mesh, texture, |p| uv.apply(p), m.height_scale, m.displacement_levels).map_err(
                            |e| RenderError::Displacement { material: object.material, message: e.to_string() },
                        )?;
                    let moved = Arc::new(moved);
                    let entry = Entry { displaced: moved.clone(), _sources: (mesh.clone(), texture.clone()) };
                    self.cache.insert(key, entry);
                    moved
                }
            };
            out.meshes.push(moved);
            object.mesh = out.meshes.len() - 1;
            appended.insert(key, object.mesh);
        }
        self.cache.retain(|k, _| used.contains(k));
        Ok(Cow::Owned(out))
    }
}

#[cfg(test)]
mod tests {
    use glam::Mat4;
    use relief_core::primitives;
    use relief_core::scene::Object;
    use relief_core::texture::{ColorSpace, Texture};

    use super::*;

    fn scene(surface_detail: SurfaceDetail) -> Scene {
        let grey =
            Texture::new(2, 2, [128u8, 0, 0, 255].repeat(4), ColorSpace::Linear).unwrap_or_else(|e| panic!("{e}"));
        let material = Material {
            height_texture: Some(0),
            height_scale: 0.5,
            surface_detail,
            displacement_levels: 1,
            ..Material::default()
        };
        Scene {
            meshes: vec![Arc::new(primitives::quad(1.0, 1.0))],
            textures: vec![Arc::new(grey)],
            materials: vec![material],
            objects: vec![Object::new(0, 0, Mat4::IDENTITY), Object::new(0, 0, Mat4::from_translation(glam::Vec3::X))],
            ..Scene::default()
        }
    }

    #[test]
    fn displaced_meshes_are_made_once_shared_and_remade_when_their_source_changes() {
        let mut displaced = DisplacedMeshes::default();
        assert!(matches!(displaced.apply(&scene(SurfaceDetail::Bump)), Ok(Cow::Borrowed(_))), "nothing displaces");

        let original = scene(SurfaceDetail::Displacement);
        let first = displaced.apply(&original).unwrap_or_else(|e| panic!("{e}")).into_owned();
        // Both objects share one appended mesh: 2 triangles split once into 8.
        assert_eq!(first.meshes.len(), 2);
        assert_eq!((first.objects[0].mesh, first.objects[1].mesh), (1, 1));
        assert_eq!(first.meshes[1].indices.len() / 3, 8);
        let again = displaced.apply(&original).unwrap_or_else(|e| panic!("{e}")).into_owned();
        assert!(Arc::ptr_eq(&first.meshes[1], &again.meshes[1]), "the next frame reuses it");

        // A replaced source (a reload makes a new Arc) makes a new displaced mesh.
        let mut reloaded = original.clone();
        reloaded.meshes[0] = Arc::new(primitives::quad(2.0, 2.0));
        let remade = displaced.apply(&reloaded).unwrap_or_else(|e| panic!("{e}")).into_owned();
        assert!(!Arc::ptr_eq(&first.meshes[1], &remade.meshes[1]));
        assert_eq!(displaced.cache.len(), 1, "entries no object draws are dropped");
    }
}
