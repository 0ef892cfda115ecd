//! From an [`Imported`] model to something that draws: entities in a `World`
//! ([`Imported::instantiate`]) or a flat render-ready `Scene` ([`Imported::to_scene`]), with a
//! default light rig and an auto-framed camera when the file brings none.
//!
//! Light units: KHR_lights_punctual gives candela (point, spot) and lux (directional) for a
//! physically based model Relief does not have yet. Until it does, `intensity` multiplies the colour
//! as the Blinn-Phong lights' own intensity, and a point light's inverse-square fall-off becomes
//! the attenuation 1 / (1 + d²). Formats that state their own fall-off terms (Assimp's) keep them.

use std::sync::Arc;

use glam::{Mat4, Vec3};
use relief_core::property::Value;
use relief_core::scene::{Object, Scene};
use relief_core::texture::Texture;
use relief_core::world::{EntityId, EntityKind, World, props};
use relief_core::{Attenuation, Camera, Light, LightKind, Projection};

use crate::{Imported, ImportedLight, ImportedLightKind, InstantiateError};

/// The inverse-square law with the singularity at d = 0 removed.
const INVERSE_SQUARE: Attenuation = Attenuation { constant: 1.0, linear: 0.0, quadratic: 1.0 };

/// The vertical field of view of the auto-framed camera, radians.
pub const AUTO_FOV_Y: f32 = 0.7;

fn light_kind(light: &ImportedLight, world_from_node: Mat4) -> LightKind {
    let position = world_from_node.transform_point3(Vec3::ZERO);
    let direction = world_from_node.transform_vector3(Vec3::NEG_Z).normalize_or(Vec3::NEG_Z);
    let attenuation = light.attenuation.unwrap_or(INVERSE_SQUARE);
    match light.kind {
        ImportedLightKind::Point => LightKind::Point { position, attenuation },
        ImportedLightKind::Directional => LightKind::Directional { direction },
        ImportedLightKind::Spot { inner_angle, outer_angle } => {
            LightKind::Spot { position, direction, attenuation, inner_angle, outer_angle }
        }
    }
}

/// Axis-aligned bounds (min, max) of meshes' positions, each placed in the world by its transform;
/// `None` when there are none.
fn bounds<'a>(placed: impl IntoIterator<Item = (Mat4, &'a [Vec3])>) -> Option<(Vec3, Vec3)> {
    let mut bounds: Option<(Vec3, Vec3)> = None;
    for (world_from_local, positions) in placed {
        for &p in positions {
            let p = world_from_local.transform_point3(p);
            bounds = Some(match bounds {
                Some((lo, hi)) => (lo.min(p), hi.max(p)),
                None => (p, p),
            });
        }
    }
    bounds
}

/// Axis-aligned bounds (min, max) of every drawn vertex in world space, or `None` when nothing is drawn.
fn world_bounds(imported: &Imported, world_from_nodes: &[Mat4]) -> Option<(Vec3, Vec3)> {
    bounds(imported.nodes.iter().zip(world_from_nodes).flat_map(|(node, &m)| {
        node.instances
            .iter()
            .filter_map(move |&(mesh, _)| imported.meshes.get(mesh).map(|i| (m, &i.mesh.positions[..])))
    }))
}

/// Axis-aligned bounds (min, max) of every object's mesh in world space, or `None` when nothing is
/// drawn: what a viewer frames.
pub fn scene_bounds(scene: &Scene) -> Option<(Vec3, Vec3)> {
    bounds(
        scene.objects.iter().filter_map(|o| scene.meshes.get(o.mesh).map(|m| (o.world_from_local, &m.positions[..]))),
    )
}

/// How to see a box whole: its centre, the radius of its bounding sphere, and the distance from
/// the centre at which that sphere fits a vertical field of view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Framing {
    /// The box's centre, where the eye looks.
    pub center: Vec3,
    /// Half the box's diagonal (at least 1e-3, so an empty box still frames).
    pub radius: f32,
    /// From the centre to the eye.
    pub distance: f32,
}

/// The [`Framing`] of the box `lo`..`hi` for a vertical field of view of `fov_y` radians.
pub fn framing(lo: Vec3, hi: Vec3, fov_y: f32) -> Framing {
    let radius = ((hi - lo).length() * 0.5).max(1e-3);
    Framing { center: (lo + hi) * 0.5, radius, distance: radius / (fov_y * 0.5).sin() }
}

/// A perspective camera in front of the bounds (+Z, glTF's front, slightly above) at the
/// distance where the bounding sphere fits the vertical field of view.
pub fn framing_camera(lo: Vec3, hi: Vec3) -> Camera {
    let Framing { center, radius, distance } = framing(lo, hi, AUTO_FOV_Y);
    let direction = Vec3::new(0.0, 0.25, 1.0).normalize();
    Camera {
        position: center + direction * distance,
        target: center,
        up: Vec3::Y,
        projection: Projection::Perspective {
            fov_y: AUTO_FOV_Y,
            near: (distance - radius * 1.5).max(distance * 1e-3),
            far: distance + radius * 1.5,
        },
    }
}

/// A key light from the upper left front and a dimmer, cooler fill from the right, both
/// directional so the model's scale does not matter; the key carries a little ambient so faces
/// turned away are not black.
pub fn default_light_rig() -> Vec<Light> {
    vec![
        Light::directional(Vec3::new(0.6, -0.7, -0.8), Vec3::splat(0.9)).with_ambient(0.15),
        Light::directional(Vec3::new(-0.8, -0.2, -0.4), Vec3::new(0.25, 0.28, 0.35)),
    ]
}

impl Imported {
    /// A render-ready scene: every instance at its node's world transform, the file's lights, and
    /// its first camera. Without lights the scene gets [`default_light_rig`]; without a camera,
    /// [`framing_camera`] around the model's bounds.
    pub fn to_scene(&self) -> Scene {
        self.scene_with(self.textures.iter().cloned().map(Arc::new).collect())
    }

    /// [`to_scene`](Self::to_scene) without copying the textures (most of a model's bytes): they
    /// move into the scene, so the import's decoded texels exist once, not twice, until the
    /// caller drops the scene.
    pub fn into_scene(mut self) -> Scene {
        let textures = std::mem::take(&mut self.textures).into_iter().map(Arc::new).collect();
        self.scene_with(textures)
    }

    fn scene_with(&self, textures: Vec<Arc<Texture>>) -> Scene {
        let world_from_nodes = self.world_from_nodes();
        let mut scene = Scene {
            meshes: self.meshes.iter().map(|m| Arc::new(m.mesh.clone())).collect(),
            textures,
            materials: self.materials.clone(),
            ..Scene::default()
        };
        let mut camera = None;
        for (node, &m) in self.nodes.iter().zip(&world_from_nodes) {
            for &(mesh, material) in &node.instances {
                scene.objects.push(Object::new(mesh, material, m));
            }
            if let Some(light) = &node.light {
                scene.lights.push(Light {
                    kind: light_kind(light, m),
                    color: light.color * light.intensity,
                    ambient: 0.0,
                    // glTF's range, where given, is where the light ends (with the smooth window).
                    range: light.range.filter(|r| r.is_finite() && *r > 0.0),
                });
            }
            if let (None, Some(c)) = (&camera, &node.camera) {
                camera = Some(node_camera(m, c.projection));
            }
        }
        if scene.lights.is_empty() {
            scene.lights = default_light_rig();
        }
        scene.camera = camera.unwrap_or_else(|| self.framing_camera_with(&world_from_nodes));
        scene
    }

    /// Every camera of the file with its node's name, in node order (the first is the one
    /// [`to_scene`](Self::to_scene) looks through).
    pub fn cameras(&self) -> Vec<(String, Camera)> {
        let world_from_nodes = self.world_from_nodes();
        self.nodes
            .iter()
            .zip(&world_from_nodes)
            .filter_map(|(node, &m)| node.camera.as_ref().map(|c| (node.name.clone(), node_camera(m, c.projection))))
            .collect()
    }

    /// A camera framing the whole model ([`framing_camera`] around its world bounds), whatever
    /// cameras the file has; the default camera for a model with nothing drawn.
    pub fn framing_camera(&self) -> Camera {
        self.framing_camera_with(&self.world_from_nodes())
    }

    fn framing_camera_with(&self, world_from_nodes: &[Mat4]) -> Camera {
        match world_bounds(self, world_from_nodes) {
            Some((lo, hi)) => framing_camera(lo, hi),
            None => Camera::default(),
        }
    }

    /// Builds the model under `parent`: one entity per node (in [`Imported::nodes`] order, which
    /// is what the returned ids follow), a model entity per instance as the node's child, and
    /// cameras and lights as children at the node's origin looking down its −Z. Meshes, textures
    /// and materials are added to the world's assets, with texture references re-pointed.
    pub fn instantiate(&self, world: &World, parent: EntityId) -> Result<Vec<EntityId>, InstantiateError> {
        let texture_ids: Vec<usize> = self.textures.iter().map(|t| world.add_texture(t.clone()).0 as usize).collect();
        let remap = |t: Option<usize>| t.and_then(|t| texture_ids.get(t).copied());
        let material_ids: Vec<_> = self
            .materials
            .iter()
            .map(|m| {
                let mut m = m.clone();
                m.diffuse_texture = remap(m.diffuse_texture);
                m.normal_texture = remap(m.normal_texture);
                m.emissive_texture = remap(m.emissive_texture);
                m.occlusion_texture = remap(m.occlusion_texture);
                m.metallic_roughness_texture = remap(m.metallic_roughness_texture);
                world.add_material(m)
            })
            .collect();
        let mesh_ids: Vec<_> = self.meshes.iter().map(|m| world.add_mesh(m.mesh.clone())).collect();

        let mut entities: Vec<EntityId> = Vec::with_capacity(self.nodes.len());
        for node in &self.nodes {
            let node_parent = node.parent.and_then(|p| entities.get(p).copied()).unwrap_or(parent);
            let id = world.spawn(node_parent, EntityKind::Entity, &node.name)?;
            world.set(id, props::POSITION, Value::Vec3(node.translation))?;
            world.set(id, props::ROTATION, Value::Quat(node.rotation))?;
            world.set(id, props::SCALE, Value::Vec3(node.scale))?;
            for (k, &(mesh, material)) in node.instances.iter().enumerate() {
                let (Some(&mesh_id), Some(&material_id)) = (mesh_ids.get(mesh), material_ids.get(material)) else {
                    continue;
                };
                let name = self.meshes.get(mesh).map_or_else(|| format!("{}#{k}", node.name), |m| m.name.clone());
                world.spawn_model(id, &name, mesh_id, material_id)?;
            }
            if let Some(light) = &node.light {
                let light_id = match light.kind {
                    ImportedLightKind::Point => world.spawn_point_light(id, &light.name, Vec3::ZERO, light.color)?,
                    ImportedLightKind::Directional => {
                        world.spawn_directional_light(id, &light.name, Vec3::NEG_Z, light.color)?
                    }
                    ImportedLightKind::Spot { inner_angle, outer_angle } => {
                        let l = world.spawn_spot_light(id, &light.name, Vec3::ZERO, Vec3::NEG_Z, light.color)?;
                        world.set(l, props::INNER_ANGLE, Value::Float(inner_angle))?;
                        world.set(l, props::OUTER_ANGLE, Value::Float(outer_angle))?;
                        l
                    }
                };
                world.set(light_id, props::INTENSITY, Value::Float(light.intensity))?;
                if let Some(range) = light.range.filter(|r| r.is_finite() && *r > 0.0) {
                    world.set(light_id, props::RANGE, Value::Float(range))?;
                }
                let a = light.attenuation.unwrap_or(INVERSE_SQUARE);
                world.set(light_id, props::ATTENUATION, Value::Vec3(Vec3::new(a.constant, a.linear, a.quadratic)))?;
            }
            if let Some(camera) = &node.camera {
                let (fov_y, near, far, ortho) = match camera.projection {
                    Projection::Perspective { fov_y, near, far } => (fov_y, near, far, None),
                    Projection::Orthographic { height, near, far } => (AUTO_FOV_Y, near, far, Some(height)),
                };
                let c = world.spawn_camera(id, &camera.name, Vec3::ZERO, Vec3::NEG_Z, fov_y)?;
                world.set(c, props::NEAR, Value::Float(near))?;
                world.set(c, props::FAR, Value::Float(far))?;
                if let Some(height) = ortho {
                    world.set(c, props::ORTHO_HEIGHT, Value::Float(height))?;
                }
            }
            entities.push(id);
        }
        Ok(entities)
    }
}

/// A camera at a node's origin looking down its −Z with its +Y up.
fn node_camera(world_from_node: Mat4, projection: Projection) -> Camera {
    let position = world_from_node.transform_point3(Vec3::ZERO);
    let forward = world_from_node.transform_vector3(Vec3::NEG_Z).normalize_or(Vec3::NEG_Z);
    let up = world_from_node.transform_vector3(Vec3::Y).normalize_or(Vec3::Y);
    Camera { position, target: position + forward, up, projection }
}

#[cfg(test)]
mod tests {
    use relief_core::mesh::Mesh;

    use super::*;
    use crate::{ImportedMesh, ImportedNode};

    /// A unit box's corners drawn twice, the second doubled and moved +2 along X, and an instance
    /// of a mesh the file does not have.
    fn two_boxes() -> Imported {
        let corners = vec![Vec3::splat(-0.5), Vec3::splat(0.5)];
        let mesh = ImportedMesh { mesh: Mesh { positions: corners, ..Mesh::default() }, ..ImportedMesh::default() };
        let mut near = ImportedNode::new("near".into(), None);
        near.instances = vec![(0, 0), (7, 0)];
        let mut far = ImportedNode::new("far".into(), None);
        far.instances = vec![(0, 0)];
        far.translation = Vec3::new(2.0, 0.0, 0.0);
        far.scale = Vec3::splat(2.0);
        Imported { meshes: vec![mesh], nodes: vec![near, far], ..Imported::default() }
    }

    #[test]
    fn a_scene_has_the_bounds_of_the_model_it_was_built_from() {
        let imported = two_boxes();
        let expected = Some((Vec3::new(-0.5, -1.0, -1.0), Vec3::new(3.0, 1.0, 1.0)));
        assert_eq!(world_bounds(&imported, &imported.world_from_nodes()), expected);
        assert_eq!(scene_bounds(&imported.to_scene()), expected);
        assert_eq!(scene_bounds(&Scene::default()), None);
    }

    #[test]
    fn framing_fits_the_bounding_sphere_in_the_field_of_view() {
        let f = framing(Vec3::splat(-1.0), Vec3::new(3.0, 1.0, 1.0), 0.7);
        let radius = Vec3::new(4.0, 2.0, 2.0).length() * 0.5;
        assert_eq!(f.center, Vec3::new(1.0, 0.0, 0.0));
        assert!((f.radius - radius).abs() < 1e-6 && (f.distance * 0.35f32.sin() - radius).abs() < 1e-5, "{f:?}");
        let camera = framing_camera(Vec3::splat(-1.0), Vec3::new(3.0, 1.0, 1.0));
        assert!((camera.position.distance(camera.target) - f.distance).abs() < 1e-5);
    }
}
