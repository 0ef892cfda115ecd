//! Where the viewer's camera comes from: the scene's (script, file, demo) until the user grabs it,
//! then an orbit or a fly camera around the scene's bounds.

use glam::Vec3;
use relief_assets::AUTO_FOV_Y;
use relief_core::camera::{Camera, Projection};
use relief_core::scene::Scene;
use winit::event::MouseButton;

use super::camera::{Fly, FlyKeys, Orbit};
use super::input::Drag;

/// The scene's camera until the user grabs it, then the user's orbit or fly camera.
#[derive(Debug)]
pub struct CameraRig {
    /// Whether the user has the camera (the panel says so).
    pub user: bool,
    orbit: Option<Orbit>,
    fly: Option<Fly>,
    /// The scene camera's field of view, which the user's camera keeps.
    fov_y: f32,
    bounds: Option<(Vec3, Vec3)>,
}

impl Default for CameraRig {
    fn default() -> Self {
        Self { user: false, orbit: None, fly: None, fov_y: AUTO_FOV_Y, bounds: None }
    }
}

impl CameraRig {
    /// Takes control from the scene (at the view it has now).
    fn grab(&mut self) -> Option<&mut Orbit> {
        self.user = true;
        self.orbit.as_mut()
    }

    /// Gives the camera back to the scene.
    pub fn release(&mut self) {
        self.user = false;
        self.fly = None;
    }

    /// A different scene: its own camera and bounds, not the last one's.
    pub fn forget_scene(&mut self) {
        self.release();
        self.bounds = None;
    }

    /// Frames the whole scene from where the user's orbit looks.
    pub fn frame_scene(&mut self) {
        let (bounds, fov) = (self.bounds, self.fov_y);
        self.fly = None;
        if let (Some(o), Some((lo, hi))) = (self.grab(), bounds) {
            o.frame(lo, hi, fov);
        }
    }

    /// Fly mode on (from where the orbit's eye is) or off.
    pub fn toggle_fly(&mut self) {
        self.fly = match self.fly.take() {
            Some(_) => None,
            None => self.grab().map(|o| Fly::from_orbit(o)),
        };
    }

    pub fn flying(&self) -> bool {
        self.fly.is_some()
    }

    /// A drag in a view `height` pixels tall: the fly camera looks; the orbit pans, or turns
    /// with the left button.
    pub fn drag(&mut self, drag: Drag, height: f32) {
        let Drag { button, dx, dy, pan } = drag;
        let fov = self.fov_y;
        if let Some(f) = &mut self.fly {
            self.user = true;
            f.look(dx, dy);
        } else if pan {
            if let Some(o) = self.grab() {
                o.pan(dx, dy, height, fov);
            }
        } else if button == MouseButton::Left
            && let Some(o) = self.grab()
        {
            o.rotate(dx, dy);
        }
    }

    /// `steps` wheel steps: the orbit zooms; the fly camera does not.
    pub fn zoom(&mut self, steps: f32) {
        if self.fly.is_none()
            && let Some(o) = self.grab()
        {
            o.zoom(steps);
        }
    }

    /// Takes the bounds of the first frame of a scene (later frames may animate within them).
    pub fn observe(&mut self, scene: &Scene) {
        if self.bounds.is_none() {
            self.bounds = relief_assets::scene_bounds(scene);
        }
    }

    fn radius(&self) -> f32 {
        self.bounds.map_or(10.0, |(lo, hi)| (hi - lo).length() * 0.5)
    }

    fn center(&self) -> Vec3 {
        self.bounds.map_or(Vec3::ZERO, |(lo, hi)| (lo + hi) * 0.5)
    }

    /// The camera to draw with this frame.
    pub fn resolve(&mut self, scene: &Camera, dt: f32, keys: FlyKeys) -> Camera {
        if !self.user || self.orbit.is_none() {
            self.fov_y = match scene.projection {
                Projection::Perspective { fov_y, .. } => fov_y,
                // The user's camera is a perspective one: at the field of view models are framed at.
                _ => AUTO_FOV_Y,
            };
            self.orbit = Some(Orbit::from_camera(scene));
            return *scene;
        }
        let (radius, center) = (self.radius(), self.center());
        if let Some(fly) = &mut self.fly {
            fly.step(dt, keys);
            return fly.camera(self.fov_y, center, radius);
        }
        self.orbit.map_or(*scene, |o| o.camera(self.fov_y, radius))
    }
}
