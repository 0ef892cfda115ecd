//! The viewer's camera controllers, pure functions of input (no window, no GPU): an orbit around a
//! target (drag to orbit, pan, wheel to zoom, frame the scene) and a fly camera whose speed is in
//! scene units per second, so the distance covered does not depend on the frame rate.
//!
//! Angles are radians; yaw turns about +Y, pitch is the elevation above the XZ plane, and the
//! camera looks along −Z of its view space (the conventions of `relief_core::camera`).

use glam::Vec3;
use relief_assets::Framing;
use relief_core::camera::{Camera, Projection};

/// Pitch stays this far from ±90° so the view direction is never parallel to +Y (where `up`
/// would flip the picture).
const POLE_MARGIN: f32 = 0.01;
const MAX_PITCH: f32 = std::f32::consts::FRAC_PI_2 - POLE_MARGIN;
/// Radians per pixel of drag.
pub const ORBIT_RADIANS_PER_PIXEL: f32 = 0.008;
/// Each wheel step brings the camera this fraction closer.
const ZOOM_STEP: f32 = 0.1;

/// The unit vector from a target to an eye at `yaw`, `pitch`.
fn direction(yaw: f32, pitch: f32) -> Vec3 {
    Vec3::new(pitch.cos() * yaw.sin(), pitch.sin(), pitch.cos() * yaw.cos())
}

/// Yaw and pitch of the unit vector `d` (from target to eye), pitch clamped off the poles.
fn angles(d: Vec3) -> (f32, f32) {
    (d.x.atan2(d.z), d.y.clamp(-1.0, 1.0).asin().clamp(-MAX_PITCH, MAX_PITCH))
}

/// An eye orbiting `target` at `distance`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    pub target: Vec3,
    /// Scene units, always positive: zoom never reaches or crosses the target.
    pub distance: f32,
    pub yaw: f32,
    pub pitch: f32,
    /// The nearest zoom allowed, scene units.
    pub min_distance: f32,
}

impl Orbit {
    /// The orbit that sees what `camera` sees.
    pub fn from_camera(camera: &Camera) -> Self {
        let offset = camera.position - camera.target;
        let distance = offset.length().max(1e-4);
        let (yaw, pitch) = angles(offset / distance);
        Self { target: camera.target, distance, yaw, pitch, min_distance: distance * 1e-3 }
    }

    pub fn eye(&self) -> Vec3 {
        self.target + direction(self.yaw, self.pitch) * self.distance
    }

    /// Drags of `dx`, `dy` pixels: right turns the scene right, down tilts it towards the eye.
    pub fn rotate(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * ORBIT_RADIANS_PER_PIXEL;
        self.pitch = (self.pitch + dy * ORBIT_RADIANS_PER_PIXEL).clamp(-MAX_PITCH, MAX_PITCH);
    }

    /// Moves the target with the pointer: `dx`, `dy` pixels in a view `height` pixels tall with a
    /// vertical field of view `fov_y` radians, so a point at the target's depth follows the pointer.
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32, fov_y: f32) {
        let forward = -direction(self.yaw, self.pitch);
        let right = forward.cross(Vec3::Y).normalize_or_zero();
        let up = right.cross(forward);
        let units_per_pixel = 2.0 * self.distance * (fov_y * 0.5).tan() / height.max(1.0);
        self.target += (-right * dx + up * dy) * units_per_pixel;
    }

    /// `steps` wheel steps (positive is closer), each a fixed fraction of the distance.
    pub fn zoom(&mut self, steps: f32) {
        self.distance = (self.distance * (1.0 - ZOOM_STEP).powf(steps)).max(self.min_distance);
    }

    /// Centres the box `lo`..`hi` and backs off until its bounding sphere fits `fov_y`, as
    /// `relief render` frames a model.
    pub fn frame(&mut self, lo: Vec3, hi: Vec3, fov_y: f32) {
        let Framing { center, radius, distance } = relief_assets::framing(lo, hi, fov_y);
        self.target = center;
        self.distance = distance;
        self.min_distance = radius * 1e-3;
    }

    /// The camera at this orbit, its near and far planes around a scene of `radius` units.
    pub fn camera(&self, fov_y: f32, radius: f32) -> Camera {
        let eye = self.eye();
        let (near, far) = clip_planes(self.distance, radius);
        Camera {
            position: eye,
            target: self.target,
            up: Vec3::Y,
            projection: Projection::Perspective { fov_y, near, far },
        }
    }
}

/// Near and far planes for an eye `distance` from the centre of a scene of `radius`.
fn clip_planes(distance: f32, radius: f32) -> (f32, f32) {
    let radius = radius.max(1e-3);
    let near = (distance - radius * 2.0).max(distance * 1e-3).max(radius * 1e-4);
    (near, distance + radius * 2.0)
}

/// Which fly keys are held.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FlyKeys {
    pub forward: bool,
    pub back: bool,
    pub left: bool,
    pub right: bool,
    pub up: bool,
    pub down: bool,
}

/// A free camera: mouse drags turn it, keys move it at `speed` units per second.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fly {
    pub position: Vec3,
    pub yaw: f32,
    pub pitch: f32,
    /// Scene units per second.
    pub speed: f32,
}

impl Fly {
    /// Starts where `orbit`'s eye is, looking at its target, at a speed that crosses the orbit's
    /// distance in two seconds.
    pub fn from_orbit(orbit: &Orbit) -> Self {
        // The orbit's yaw/pitch point from target to eye; the fly camera looks the other way.
        let (yaw, pitch) = angles(-direction(orbit.yaw, orbit.pitch));
        Self { position: orbit.eye(), yaw, pitch, speed: orbit.distance * 0.5 }
    }

    pub fn forward(&self) -> Vec3 {
        direction(self.yaw, self.pitch)
    }

    pub fn look(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * ORBIT_RADIANS_PER_PIXEL;
        self.pitch = (self.pitch - dy * ORBIT_RADIANS_PER_PIXEL).clamp(-MAX_PITCH, MAX_PITCH);
    }

    /// Moves for `dt` seconds with `keys` held: `speed · dt` along the held directions.
    pub fn step(&mut self, dt: f32, keys: FlyKeys) {
        let forward = self.forward();
        let right = forward.cross(Vec3::Y).normalize_or_zero();
        let axis = |plus: bool, minus: bool| f32::from(u8::from(plus)) - f32::from(u8::from(minus));
        let wish = forward * axis(keys.forward, keys.back)
            + right * axis(keys.right, keys.left)
            + Vec3::Y * axis(keys.up, keys.down);
        self.position += wish.normalize_or_zero() * self.speed * dt.max(0.0);
    }

    /// The camera, its planes around a scene of `radius` units centred at `center`.
    pub fn camera(&self, fov_y: f32, center: Vec3, radius: f32) -> Camera {
        let (near, far) = clip_planes(self.position.distance(center), radius);
        let near = near.min(radius.max(1e-3) * 1e-2);
        Camera {
            position: self.position,
            target: self.position + self.forward(),
            up: Vec3::Y,
            projection: Projection::Perspective { fov_y, near, far },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn orbit() -> Orbit {
        let camera = Camera {
            position: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            projection: Projection::Perspective { fov_y: 0.8, near: 0.1, far: 100.0 },
        };
        Orbit::from_camera(&camera)
    }

    #[test]
    fn from_camera_keeps_the_eye_and_target() {
        let o = orbit();
        assert!((o.eye() - Vec3::new(0.0, 0.0, 5.0)).length() < 1e-5, "{:?}", o.eye());
        assert!((o.distance - 5.0).abs() < 1e-6);
    }

    #[test]
    fn orbit_never_flips_at_the_poles() {
        let mut o = orbit();
        // Far more drag than 90° in both directions: the eye stops short of the pole, the view
        // direction keeps its horizontal heading, and up stays up.
        for (dy, sign) in [(10_000.0, 1.0), (-10_000.0, -1.0)] {
            o.rotate(0.0, dy);
            let eye = o.eye();
            assert!(sign * eye.y > 4.99 && sign * eye.y < 5.0, "{eye:?}");
            assert!(eye.z > 0.0, "the eye crossed over the pole: {eye:?}");
            let c = o.camera(0.8, 1.0);
            let forward = (c.target - c.position).normalize();
            assert!(forward.cross(c.up).length() > 1e-3, "view direction parallel to up");
            let view = c.view_from_world();
            assert!(view.is_finite());
        }
    }

    #[test]
    fn zoom_never_crosses_the_target() {
        let mut o = orbit();
        o.zoom(2.0);
        assert!((o.distance - 5.0 * 0.81).abs() < 1e-5);
        for _ in 0..10_000 {
            o.zoom(5.0);
        }
        assert!(o.distance >= o.min_distance && o.distance > 0.0);
        assert!((o.eye() - o.target).dot(Vec3::Z) > 0.0, "the eye stays on its side of the target");
        o.zoom(-2.0);
        assert!(o.distance > o.min_distance);
    }

    #[test]
    fn pan_moves_the_target_across_the_view_by_the_pointer() {
        let mut o = orbit();
        let fov = 0.8_f32;
        // A drag of half the view height moves the target by half the visible height at its depth.
        o.pan(0.0, 50.0, 100.0, fov);
        let visible = 2.0 * 5.0 * (fov * 0.5).tan();
        assert!((o.target.y - visible * 0.5).abs() < 1e-4, "{:?}", o.target);
        o.pan(100.0, 0.0, 100.0, fov);
        assert!((o.target.x + visible).abs() < 1e-4, "dragging right moves the target left: {:?}", o.target);
        assert!((o.distance - 5.0).abs() < 1e-6);
    }

    #[test]
    fn frame_fits_the_box() {
        let mut o = orbit();
        o.frame(Vec3::splat(-1.0), Vec3::new(3.0, 1.0, 1.0), 0.8);
        assert_eq!(o.target, Vec3::new(1.0, 0.0, 0.0));
        let radius = Vec3::new(4.0, 2.0, 2.0).length() * 0.5;
        assert!((o.distance * (0.4_f32).sin() - radius).abs() < 1e-4);
        let c = o.camera(0.8, radius);
        let Projection::Perspective { near, far, .. } = c.projection else { unreachable!() };
        assert!(near > 0.0 && near < o.distance - radius && far > o.distance + radius);
    }

    #[test]
    fn fly_speed_is_independent_of_frame_rate() {
        let keys = FlyKeys { forward: true, right: true, ..FlyKeys::default() };
        let start = Fly::from_orbit(&orbit());
        let run = |fps: u32| {
            let mut f = start;
            for _ in 0..fps {
                f.step(1.0 / fps as f32, keys);
            }
            f.position
        };
        let (p30, p60, p144) = (run(30), run(60), run(144));
        assert!((p30 - p60).length() < 1e-4 && (p60 - p144).length() < 1e-4, "{p30} {p60} {p144}");
        // One second at `speed`, diagonals no faster than straight lines.
        assert!(((p60 - start.position).length() - start.speed).abs() < 1e-4);
    }

    #[test]
    fn fly_starts_looking_at_the_orbit_target() {
        let o = orbit();
        let f = Fly::from_orbit(&o);
        assert!((f.forward() - Vec3::NEG_Z).length() < 1e-5, "{}", f.forward());
        assert!((f.position - o.eye()).length() < 1e-5);
    }
}
