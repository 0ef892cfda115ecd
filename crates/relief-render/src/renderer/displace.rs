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

/// The displaced meshes of the frames so far.
#[derive(Debug, Default)]
pub(super) struct DisplacedMeshes {
    cache: HashMap<Key, Arc<Mesh>>,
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
                Some(moved) => moved.clone(),
                None => {
                    let uv = m.height_uv;
                    let moved =
                        displaced_mesh(mesh, texture, |p| uv.apply(p), m.height_scale, m.displacement_levels).map_err(
                            |e| RenderError::Displacement { material: object.material, message: e.to_string() },
                        )?;
                    let moved = Arc::new(moved);
                    self.cache.insert(key, moved.clone());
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
