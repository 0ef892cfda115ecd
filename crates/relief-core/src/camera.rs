//! Cameras: a pose (look-at) and a projection, producing `view_from_world` and `clip_from_view`.

use glam::{Mat4, Vec3, Vec4};

/// How view space maps to clip space. Both use WebGPU's 0..1 depth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// A pinhole camera; the horizontal field of view follows the aspect ratio.
    Perspective {
        /// Full vertical field of view, in radians.
        fov_y: f32,
        /// Distance to the near plane along view −Z, in scene units; must be > 0. Maps to depth 0.
        near: f32,
        /// Distance to the far plane along view −Z, in scene units; must exceed `near`. Maps to depth 1.
        far: f32,
    },
    /// Parallel projection; width follows the aspect ratio.
    Orthographic {
        /// Visible extent along view +Y, in scene units.
        height: f32,
        /// Distance to the near plane along view −Z, in scene units. Maps to depth 0.
        near: f32,
        /// Distance to the far plane along view −Z, in scene units. Maps to depth 1.
        far: f32,
    },
}

/// A look-at camera in world space: it sits at `position`, looks at `target`, and keeps `up` as
/// close to view +Y as the view direction allows. The default sits at (0, 0, 5) looking at the
/// origin with a 45° vertical field of view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye point, world space.
    pub position: Vec3,
    /// Point looked at, world space; must differ from `position`.
    pub target: Vec3,
    /// World-space direction that appears upwards on screen; must not be parallel to the view
    /// direction. Need not be normalised.
    pub up: Vec3,
    /// How view space maps to clip space.
    pub projection: Projection,
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            position: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            projection: Projection::Perspective { fov_y: 45f32.to_radians(), near: 0.1, far: 100.0 },
        }
    }
}

impl Camera {
    /// The eye as a homogeneous point, from which every shading equation takes its view vector
    /// (`v = normalize(eye.xyz − p · eye.w)`): the position with w = 1 in perspective; in
    /// orthographic projection, whose eye is at infinity, the unit direction towards the camera
    /// with w = 0, so highlights and parallax use the one direction every ray has rather than
    /// converging on a point no ray comes from.
    pub fn eye(&self) -> Vec4 {
        match self.projection {
            Projection::Perspective { .. } => self.position.extend(1.0),
            Projection::Orthographic { .. } => (self.position - self.target).normalize_or(Vec3::Z).extend(0.0),
        }
    }

    /// World space to view space (right-handed, looking down −Z, +Y up).
    pub fn view_from_world(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.position, self.target, self.up)
    }

    /// View space to clip space with WebGPU's 0..1 depth. `aspect` is width / height of the target.
    pub fn clip_from_view(&self, aspect: f32) -> Mat4 {
        match self.projection {
            Projection::Perspective { fov_y, near, far } => {
                glam::camera::rh::proj::directx::perspective(fov_y, aspect, near, far)
            }
            Projection::Orthographic { height, near, far } => {
                let half_h = height * 0.5;
                let half_w = half_h * aspect;
                glam::camera::rh::proj::directx::orthographic(-half_w, half_w, -half_h, half_h, near, far)
            }
        }
    }

    /// `clip_from_view(aspect) * view_from_world()`; `aspect` is width / height of the target.
    pub fn clip_from_world(&self, aspect: f32) -> Mat4 {
        self.clip_from_view(aspect) * self.view_from_world()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn approx(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-5
    }

    #[test]
    fn view_space_looks_down_negative_z_with_y_up() {
        let cam = Camera { position: Vec3::new(0.0, 0.0, 5.0), ..Camera::default() };
        let view_from_world = cam.view_from_world();
        assert!(approx(view_from_world.transform_point3(Vec3::ZERO), Vec3::new(0.0, 0.0, -5.0)));
        assert!(approx(view_from_world.transform_vector3(Vec3::Y), Vec3::Y));
        assert!(approx(view_from_world.transform_vector3(Vec3::X), Vec3::X));
    }

    #[test]
    fn perspective_depth_is_zero_at_near_and_one_at_far() {
        let cam = Camera {
            position: Vec3::ZERO,
            target: Vec3::NEG_Z,
            projection: Projection::Perspective { fov_y: 1.0, near: 0.5, far: 20.0 },
            ..Camera::default()
        };
        let m = cam.clip_from_world(16.0 / 9.0);
        assert!((m.project_point3(Vec3::new(0.0, 0.0, -0.5)).z).abs() < 1e-5);
        assert!((m.project_point3(Vec3::new(0.0, 0.0, -20.0)).z - 1.0).abs() < 1e-5);
    }

    #[test]
    fn orthographic_maps_height_to_the_unit_square() {
        let cam = Camera {
            position: Vec3::new(0.0, 0.0, 3.0),
            target: Vec3::ZERO,
            projection: Projection::Orthographic { height: 2.0, near: 0.1, far: 10.0 },
            ..Camera::default()
        };
        let m = cam.clip_from_world(2.0);
        assert!(approx(m.project_point3(Vec3::new(2.0, 1.0, 0.0)).truncate().extend(0.0), Vec3::new(1.0, 1.0, 0.0)));
        assert!(approx(
            m.project_point3(Vec3::new(-2.0, -1.0, 0.0)).truncate().extend(0.0),
            Vec3::new(-1.0, -1.0, 0.0)
        ));
    }
}
