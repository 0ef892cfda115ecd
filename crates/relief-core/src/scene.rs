//! A render-ready scene: the flat snapshot the renderer draws. Later layers (the entity hierarchy,
//! importers) produce one of these each frame; the renderer never sees anything else.

use std::sync::Arc;

use glam::Mat4;

use crate::{Camera, Light, Material, Mesh, texture::Texture};

/// One drawable: a mesh with a material at a place, and the values its custom shader reads.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Index into [`Scene::meshes`].
    pub mesh: usize,
    /// Index into [`Scene::materials`].
    pub material: usize,
    /// The mesh's local space to world space; normals go through its inverse transpose.
    pub world_from_local: Mat4,
    /// The values of the object's properties whose render mask includes the forward pass, in
    /// property-name order, each widened to a vec4 (a float or integer fills x, a bool is 0 or 1,
    /// vec2/vec3 fill xy/xyz, vec4, colours and quaternions all four). At most [`USER_UNIFORMS`]
    /// reach the shader; they are `c.user[0..]` in a custom shader. Every value must be finite.
    pub user_uniforms: Vec<(Arc<str>, glam::Vec4)>,
}

impl Object {
    /// An object without user uniforms.
    pub fn new(mesh: usize, material: usize, world_from_local: Mat4) -> Self {
        Self { mesh, material, world_from_local, user_uniforms: Vec::new() }
    }
}

/// Everything one frame draws, flat and in world space: objects refer to meshes and materials by
/// index, materials to textures. [`Scene::validate`] checks that the references hold and the
/// numbers are finite; a hand-built scene should pass it before it reaches the renderer.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// Shared with the world that made the snapshot, so a frame copies handles, not vertices.
    pub meshes: Vec<Arc<Mesh>>,
    /// Images the materials' texture fields index.
    pub textures: Vec<Arc<Texture>>,
    /// Surfaces the objects index.
    pub materials: Vec<Material>,
    /// What is drawn; blended objects are sorted by the renderer, not here.
    pub objects: Vec<Object>,
    /// Every light, world space; each lights every object within its range.
    pub lights: Vec<Light>,
    /// The viewpoint, world space.
    pub camera: Camera,
}

/// How many forward-masked properties of one object reach its custom shader.
pub const USER_UNIFORMS: usize = 8;

/// A scene the renderer cannot draw, from [`Scene::validate`]. Objects, meshes, materials and
/// lights are named by their index in the scene.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// An object's mesh index is past the end of [`Scene::meshes`].
    #[error("object {object} refers to mesh {mesh}, but the scene has {count} meshes")]
    MissingMesh {
        /// Index of the object.
        object: usize,
        /// The mesh index it holds.
        mesh: usize,
        /// Meshes the scene has.
        count: usize,
    },
    /// An object's material index is past the end of [`Scene::materials`].
    #[error("object {object} refers to material {material}, but the scene has {count} materials")]
    MissingMaterial {
        /// Index of the object.
        object: usize,
        /// The material index it holds.
        material: usize,
        /// Materials the scene has.
        count: usize,
    },
    /// One of a material's texture indices is past the end of [`Scene::textures`].
    #[error("material {material} refers to texture {texture}, but the scene has {count} textures")]
    MissingTexture {
        /// Index of the material.
        material: usize,
        /// The texture index it holds.
        texture: usize,
        /// Textures the scene has.
        count: usize,
    },
    /// A mesh breaks the layout contract ([`Mesh::validate`]).
    #[error("mesh {mesh}: {source}")]
    Mesh {
        /// Index of the mesh.
        mesh: usize,
        /// What is wrong with it.
        source: crate::MeshError,
    },
    /// An object's `world_from_local` holds a NaN or an infinity.
    #[error("object {object}: its world transform has a value that is not finite (NaN or infinite)")]
    NonFiniteTransform {
        /// Index of the object.
        object: usize,
    },
    /// One of an object's [`user_uniforms`](Object::user_uniforms) holds a NaN or an infinity.
    #[error("object {object}: its user uniform `{property}` is not finite (NaN or infinite)")]
    NonFiniteUserUniform {
        /// Index of the object.
        object: usize,
        /// The property the uniform comes from.
        property: Arc<str>,
    },
    /// One of a light's numbers holds a NaN or an infinity.
    #[error("light {light}: its {what} is not finite (NaN or infinite)")]
    NonFiniteLight {
        /// Index of the light.
        light: usize,
        /// Which number: `colour`, `ambient coefficient`, `range`, `position`, `direction`,
        /// `attenuation` or `cone angle`.
        what: &'static str,
    },
    /// The camera's pose or projection holds a NaN or an infinity.
    #[error("the camera's {what} is not finite (NaN or infinite)")]
    NonFiniteCamera {
        /// `position, target or up vector`, or `projection`.
        what: &'static str,
    },
}

/// The first of a light's numbers that is not finite, by name.
fn non_finite_light_field(light: &crate::Light) -> Option<&'static str> {
    use crate::LightKind;
    let attenuation_finite = |a: &crate::Attenuation| [a.constant, a.linear, a.quadratic].iter().all(|v| v.is_finite());
    if !light.color.is_finite() {
        return Some("colour");
    }
    if !light.ambient.is_finite() {
        return Some("ambient coefficient");
    }
    if light.range.is_some_and(|r| !r.is_finite()) {
        return Some("range");
    }
    match &light.kind {
        LightKind::Point { position, attenuation } => (!position.is_finite())
            .then_some("position")
            .or((!attenuation_finite(attenuation)).then_some("attenuation")),
        LightKind::Directional { direction } => (!direction.is_finite()).then_some("direction"),
        LightKind::Spot { position, direction, attenuation, inner_angle, outer_angle } => {
            if !position.is_finite() {
                Some("position")
            } else if !direction.is_finite() {
                Some("direction")
            } else if !attenuation_finite(attenuation) {
                Some("attenuation")
            } else if !inner_angle.is_finite() || !outer_angle.is_finite() {
                Some("cone angle")
            } else {
                None
            }
        }
    }
}

impl Scene {
    /// Checks every mesh's contents and every cross-reference, so the renderer can index without
    /// bounds failures.
    pub fn validate(&self) -> Result<(), SceneError> {
        for (mesh, m) in self.meshes.iter().enumerate() {
            m.validate().map_err(|source| SceneError::Mesh { mesh, source })?;
        }
        self.validate_except_meshes()
    }

    /// [`validate`](Self::validate) without the meshes' own contents (their vertices, indices and
    /// attributes): for a renderer that validates each mesh once, when it first uploads it (a
    /// `Mesh` behind its `Arc` cannot change), instead of walking every vertex every frame.
    pub fn validate_except_meshes(&self) -> Result<(), SceneError> {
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
            if !o.world_from_local.is_finite() {
                return Err(SceneError::NonFiniteTransform { object });
            }
            if let Some((property, _)) = o.user_uniforms.iter().find(|(_, v)| !v.is_finite()) {
                return Err(SceneError::NonFiniteUserUniform { object, property: property.clone() });
            }
        }
        for (light, l) in self.lights.iter().enumerate() {
            if let Some(what) = non_finite_light_field(l) {
                return Err(SceneError::NonFiniteLight { light, what });
            }
        }
        let camera = &self.camera;
        if !camera.position.is_finite() || !camera.target.is_finite() || !camera.up.is_finite() {
            return Err(SceneError::NonFiniteCamera { what: "position, target or up vector" });
        }
        let (crate::Projection::Perspective { near, far, .. } | crate::Projection::Orthographic { near, far, .. }) =
            camera.projection;
        let extent = match camera.projection {
            crate::Projection::Perspective { fov_y, .. } => fov_y,
            crate::Projection::Orthographic { height, .. } => height,
        };
        if !near.is_finite() || !far.is_finite() || !extent.is_finite() {
            return Err(SceneError::NonFiniteCamera { what: "projection" });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use glam::{Mat4, Vec3};

    use super::*;
    use crate::demo::{self, DemoOptions};
    use crate::{Light, LightKind, Projection};

    #[test]
    fn a_mesh_with_a_bad_optional_attribute_is_refused_by_mesh_and_attribute() {
        let mut scene = demo::demo_scene(&DemoOptions::default());
        let mut cube = (*scene.meshes[0]).clone();
        cube.optional.colors = Some(vec![glam::Vec4::ONE; cube.vertex_count() - 1]);
        scene.meshes.push(Arc::new(cube));
        let e = scene.validate().unwrap_err();
        assert!(matches!(
            &e,
            SceneError::Mesh { mesh: 1, source: crate::MeshError::AttributeLength { name: "colors", .. } }
        ));
        assert!(e.to_string().starts_with("mesh 1: attribute `colors` has"), "{e}");
    }

    #[test]
    fn non_finite_transforms_lights_and_cameras_are_refused_by_name() {
        let good = demo::demo_scene(&DemoOptions::default());
        assert_eq!(good.validate(), Ok(()));

        let mut bad = good.clone();
        bad.objects[1].world_from_local = Mat4::from_translation(Vec3::new(f32::NAN, 0.0, 0.0));
        assert_eq!(bad.validate(), Err(SceneError::NonFiniteTransform { object: 1 }));

        let light_error = |light: Light| {
            let mut s = good.clone();
            s.lights.push(light);
            s.validate().unwrap_err().to_string()
        };
        let point = Light::point(Vec3::ONE, Vec3::ONE);
        assert!(light_error(Light::point(Vec3::splat(f32::INFINITY), Vec3::ONE)).contains("light 1: its position"));
        assert!(light_error(Light { color: Vec3::new(f32::NAN, 1.0, 1.0), ..point }).contains("colour"));
        assert!(light_error(Light { range: Some(f32::NAN), ..point }).contains("range"));
        assert!(light_error(Light::directional(Vec3::ONE, Vec3::ONE).with_ambient(f32::NAN)).contains("ambient"));
        let spot = Light {
            kind: LightKind::Spot {
                position: Vec3::ZERO,
                direction: Vec3::NEG_Z,
                attenuation: crate::Attenuation::default(),
                inner_angle: 0.2,
                outer_angle: f32::NAN,
            },
            ..point
        };
        assert!(light_error(spot).contains("cone angle"));

        let mut camera = good.clone();
        camera.camera.target.y = f32::NEG_INFINITY;
        assert!(matches!(camera.validate(), Err(SceneError::NonFiniteCamera { .. })));
        camera.camera = good.camera;
        camera.camera.projection = Projection::Perspective { fov_y: f32::NAN, near: 0.1, far: 10.0 };
        assert_eq!(camera.validate(), Err(SceneError::NonFiniteCamera { what: "projection" }));
    }

    #[test]
    fn non_finite_user_uniforms_are_refused_by_object_and_property() {
        let mut scene = demo::demo_scene(&DemoOptions::default());
        scene.objects[1].user_uniforms = vec![
            (Arc::from("glow"), glam::Vec4::new(0.5, 0.0, 0.0, 0.0)),
            (Arc::from("tint"), glam::Vec4::new(1.0, f32::INFINITY, 0.0, 1.0)),
        ];
        let e = scene.validate().unwrap_err();
        assert_eq!(e, SceneError::NonFiniteUserUniform { object: 1, property: Arc::from("tint") });
        assert_eq!(e.to_string(), "object 1: its user uniform `tint` is not finite (NaN or infinite)");

        scene.objects[1].user_uniforms[1].1.y = 0.25;
        assert_eq!(scene.validate(), Ok(()));
        scene.objects[0].user_uniforms.push((Arc::from("glow"), glam::Vec4::splat(f32::NAN)));
        assert_eq!(scene.validate(), Err(SceneError::NonFiniteUserUniform { object: 0, property: Arc::from("glow") }));
    }
}
