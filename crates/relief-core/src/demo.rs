//! The built-in demo, the thesis's Picture 13: two cubes side by side under a moving point light, the
//! left with a diffuse map only, the right with the same diffuse map and a tangent-space normal map.
//! Both maps are made here from one procedural brick height field, the normal map by the engine's own
//! height-to-normal conversion, so the repository ships no binary assets.

use std::sync::Arc;

use glam::{Mat4, Quat, Vec3};

use crate::colour::linear_to_srgb;
use crate::heightmap::{self, HeightField, NormalFilter};
use crate::scene::{Object, Scene};
use crate::tangents::{self, TangentMethod};
use crate::texture::{ColorSpace, Texture};
use crate::{Attenuation, Camera, Light, LightKind, Material, Mesh, NormalMapMode, Projection, primitives};

/// Texture side in texels.
pub const BRICK_SIZE: u32 = 256;
const BRICK_W: u32 = 64;
const BRICK_H: u32 = 32;
const MORTAR: f32 = 3.0;
const BEVEL: f32 = 4.0;
/// Height-to-normal strength for the brick map (height 0..1 over a few texels).
pub const BRICK_NORMAL_STRENGTH: f32 = 3.0;
/// Seconds for one orbit of the demo light.
pub const LIGHT_PERIOD: f32 = 8.0;

/// A cheap hash → 0..1, so the bricks look irregular but every run is identical.
fn hash(x: u32, y: u32) -> f32 {
    let mut h = x.wrapping_mul(0x8da6_b343) ^ y.wrapping_mul(0xd816_3841) ^ 0x9e37_79b9;
    h ^= h >> 13;
    h = h.wrapping_mul(0x85eb_ca6b);
    h ^= h >> 16;
    (h & 0xffff) as f32 / 65535.0
}

/// Which brick a texel belongs to and how far it is from the nearest mortar line (texels).
fn brick_cell(x: u32, y: u32) -> (u32, u32, f32) {
    let row = y / BRICK_H;
    let offset = if row % 2 == 1 { BRICK_W / 2 } else { 0 };
    let xs = (x + offset) % BRICK_SIZE;
    let col = xs / BRICK_W;
    let fx = (xs % BRICK_W) as f32 + 0.5;
    let fy = (y % BRICK_H) as f32 + 0.5;
    let edge = fx.min(BRICK_W as f32 - fx).min(fy).min(BRICK_H as f32 - fy);
    (row, col, edge)
}

/// The brick height field: 0 in the mortar, rising over a bevel to 1 on the brick faces, with a
/// little per-texel roughness. Tiles seamlessly.
pub fn brick_height() -> HeightField {
    HeightField::new(BRICK_SIZE, BRICK_SIZE, |x, y| {
        let (_, _, edge) = brick_cell(x, y);
        let t = ((edge - MORTAR) / BEVEL).clamp(0.0, 1.0);
        let profile = t * t * (3.0 - 2.0 * t);
        profile * (0.92 + 0.08 * hash(x, y)) + 0.05 * hash(x / 2 + 7, y / 2 + 3) * (1.0 - profile)
    })
}

/// sRGB diffuse map matching [`brick_height`]: bricks of varied red-brown, grey mortar.
pub fn brick_diffuse() -> Texture {
    let mut rgba = Vec::with_capacity((BRICK_SIZE * BRICK_SIZE * 4) as usize);
    for y in 0..BRICK_SIZE {
        for x in 0..BRICK_SIZE {
            let (row, col, edge) = brick_cell(x, y);
            let grain = 0.85 + 0.15 * hash(x, y);
            let linear = if edge < MORTAR + 0.5 {
                Vec3::splat(0.35) * grain
            } else {
                let tint = hash(col * 17 + 5, row * 31 + 11);
                Vec3::new(0.42 + 0.18 * tint, 0.12 + 0.06 * tint, 0.07 + 0.03 * tint) * grain
            };
            let s = |c: f32| (linear_to_srgb(c) * 255.0).round() as u8;
            rgba.extend_from_slice(&[s(linear.x), s(linear.y), s(linear.z), 255]);
        }
    }
    Texture::new(BRICK_SIZE, BRICK_SIZE, rgba, ColorSpace::Srgb).expect("brick diffuse has its exact size")
}

/// The brick height field as a linear texture (red channel, white high), the form a material's
/// `height_texture` takes: for bump, parallax and displacement with the demo's bricks.
pub fn brick_height_texture() -> Texture {
    let rgba: Vec<u8> =
        brick_height().data.iter().flat_map(|&h| [(h.clamp(0.0, 1.0) * 255.0).round() as u8, 0, 0, 255]).collect();
    Texture::new(BRICK_SIZE, BRICK_SIZE, rgba, ColorSpace::Linear).expect("brick heights have their exact size")
}

/// Linear tangent-space normal map from the brick height field (OpenGL convention).
pub fn brick_normal() -> Texture {
    let rgba = heightmap::normal_map_rgba8(&brick_height(), BRICK_NORMAL_STRENGTH, NormalFilter::Sobel);
    Texture::new(BRICK_SIZE, BRICK_SIZE, rgba, ColorSpace::Linear).expect("brick normal map has its exact size")
}

/// Where the demo light is at `time` seconds: a circle in front of and above the cubes.
pub fn light_position(time: f32) -> Vec3 {
    let a = time / LIGHT_PERIOD * std::f32::consts::TAU;
    Vec3::new(2.6 * a.sin(), 1.6 + 0.6 * (2.0 * a).cos(), 2.4 + 0.8 * a.cos())
}

/// Options for the demo scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DemoOptions {
    /// Seconds along the light's orbit.
    pub time: f32,
    /// How the cubes' tangents are generated (MikkTSpace by default).
    pub tangents: TangentMethod,
    /// Which cubes get the normal map: (left, right). Picture 13 is (false, true).
    pub normal_mapped: (bool, bool),
    /// Extra coloured point lights beside the main one (for benchmarks).
    pub extra_lights: u32,
}

impl Default for DemoOptions {
    fn default() -> Self {
        Self { time: 0.0, tangents: TangentMethod::MikkTSpace, normal_mapped: (false, true), extra_lights: 0 }
    }
}

/// The demo scene: two unit-ish cubes, one point light, a perspective camera.
pub fn demo_scene(options: &DemoOptions) -> Scene {
    let mut cube = primitives::cube(1.4);
    // A freshly generated cube already has tangents; regenerate with the chosen method so the
    // option is honoured end to end.
    if let Err(e) = tangents::generate_tangents(&mut cube, options.tangents) {
        debug_assert!(false, "built-in cube must take tangents: {e}");
    }
    let textures = vec![Arc::new(brick_diffuse()), Arc::new(brick_normal())];
    let base =
        Material { specular: Vec3::splat(0.35), shininess: 24.0, diffuse_texture: Some(0), ..Material::default() };
    let mapped = Material { normal_texture: Some(1), normal_mode: NormalMapMode::TangentSpace, ..base.clone() };
    let material_for = |on: bool| if on { 1 } else { 0 };
    let turn = Quat::from_rotation_y(-0.6) * Quat::from_rotation_x(0.0);
    let objects = vec![
        Object::new(
            0,
            material_for(options.normal_mapped.0),
            Mat4::from_rotation_translation(turn, Vec3::new(-1.3, 0.0, 0.0)),
        ),
        Object::new(
            0,
            material_for(options.normal_mapped.1),
            Mat4::from_rotation_translation(turn, Vec3::new(1.3, 0.0, 0.0)),
        ),
    ];
    let mut lights = vec![Light {
        kind: LightKind::Point {
            position: light_position(options.time),
            attenuation: Attenuation { constant: 1.0, linear: 0.07, quadratic: 0.02 },
        },
        color: Vec3::new(1.0, 0.95, 0.88) * 1.6,
        ambient: 0.06,
        range: None,
    }];
    for i in 0..options.extra_lights {
        let a = i as f32 / options.extra_lights.max(1) as f32 * std::f32::consts::TAU;
        let hue = Vec3::new(0.5 + 0.5 * a.cos(), 0.5 + 0.5 * (a + 2.1).cos(), 0.5 + 0.5 * (a + 4.2).cos());
        lights.push(Light::point(Vec3::new(3.0 * a.cos(), 0.5 + 0.3 * a.sin(), 2.0 + 1.5 * a.sin()), hue * 0.3));
    }
    Scene {
        meshes: vec![Arc::new(cube)],
        textures,
        materials: vec![base, mapped],
        objects,
        lights,
        camera: Camera {
            position: Vec3::new(0.0, 1.7, 5.2),
            target: Vec3::new(0.0, -0.05, 0.0),
            up: Vec3::Y,
            projection: Projection::Perspective { fov_y: 40f32.to_radians(), near: 0.1, far: 50.0 },
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brick_maps_tile_and_have_relief() {
        let h = brick_height();
        assert_eq!(h.data.len(), (BRICK_SIZE * BRICK_SIZE) as usize);
        let (lo, hi) = h.data.iter().fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        assert!(lo < 0.06 && hi > 0.9, "mortar low, bricks high: {lo}..{hi}");
        let n = brick_normal();
        // A brick's face points out of the surface; its bevel leans away from the brick.
        let centre = n.texel(32, 16);
        assert!(centre[2] > 200, "brick face faces +Z: {centre:?}");
        let left_edge = n.texel(5, 16);
        assert!(left_edge[0] < 128, "left bevel leans towards −x: {left_edge:?}");
    }

    #[test]
    fn demo_scene_is_valid_and_picture_13_shaped() {
        let scene = demo_scene(&DemoOptions::default());
        assert_eq!(scene.validate(), Ok(()));
        assert_eq!(scene.objects.len(), 2);
        assert_eq!(scene.materials[scene.objects[0].material].normal_texture, None);
        assert_eq!(scene.materials[scene.objects[1].material].normal_texture, Some(1));
        assert_ne!(light_position(0.0), light_position(LIGHT_PERIOD / 4.0));
    }
}

/// Options of the many-lights demo (`relief render --demo lights`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightsOptions {
    /// Coloured point lights in the room (256 by default); 0 is read as 1.
    pub lights: u32,
    /// Seconds; every light circles its own home position.
    pub time: f32,
    /// About how many lights reach any point of the walls and floor once there are enough of
    /// them: each light's range is chosen from the count so this stays constant.
    pub reach: f32,
}

impl Default for LightsOptions {
    fn default() -> Self {
        Self { lights: 256, time: 0.0, reach: 8.0 }
    }
}

/// Room size of the lights demo: a floor `ROOM`×`ROOM` and walls `ROOM / 2` high.
pub const ROOM: f32 = 12.0;

/// A brick-textured floor and three walls lit by `lights` coloured point lights. Each light's range
/// shrinks as their number grows (so about eight lights reach any point), which is what lets
/// clustered shading stay flat in cost while the count rises by orders of magnitude.
pub fn lights_scene(options: &LightsOptions) -> Scene {
    let n = options.lights.max(1);
    let tile = |mut mesh: Mesh, repeat: f32| {
        for uv in &mut mesh.uvs {
            *uv *= repeat;
        }
        mesh
    };
    let floor = tile(primitives::plane(ROOM, ROOM), 6.0);
    let wall = tile(primitives::quad(ROOM, ROOM / 2.0), 6.0);
    let half = ROOM / 2.0;
    let material = Material {
        specular: Vec3::splat(0.3),
        shininess: 32.0,
        diffuse_texture: Some(0),
        normal_texture: Some(1),
        normal_mode: NormalMapMode::TangentSpace,
        ..Material::default()
    };
    let walls = [
        Mat4::from_translation(Vec3::new(0.0, ROOM / 4.0, -half)),
        Mat4::from_rotation_translation(
            Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
            Vec3::new(-half, ROOM / 4.0, 0.0),
        ),
        Mat4::from_rotation_translation(
            Quat::from_rotation_y(-std::f32::consts::FRAC_PI_2),
            Vec3::new(half, ROOM / 4.0, 0.0),
        ),
    ];
    let mut objects = vec![Object::new(0, 0, Mat4::IDENTITY)];
    objects.extend(walls.iter().map(|&m| Object::new(1, 0, m)));

    // Lit area (floor and three walls) shared so that about `reach` ranges overlap any point.
    let area = ROOM * ROOM + 3.0 * ROOM * half;
    let range = (options.reach.max(0.1) * area / (std::f32::consts::PI * n as f32)).sqrt().min(6.0);
    let mut lights = Vec::with_capacity(n as usize);
    for i in 0..n {
        let (a, b, c) = (hash(i, 1), hash(i, 2), hash(i, 3));
        // Each light hovers over one surface, a third of its range away, so every light shows.
        let lift = range * 0.35;
        let phase = options.time * (0.5 + hash(i, 4)) + hash(i, 5) * std::f32::consts::TAU;
        let (swing_a, swing_b) = (phase.cos() * range * 0.3, phase.sin() * range * 0.3);
        let (u, v) = ((a - 0.5) * (ROOM - 1.0), b * (half - 0.5));
        let position = match (c * 5.0) as u32 {
            0 => Vec3::new(u + swing_a, v + 0.25 + swing_b * 0.5, -half + lift),
            1 => Vec3::new(-half + lift, v + 0.25 + swing_b * 0.5, u + swing_a),
            2 => Vec3::new(half - lift, v + 0.25 + swing_b * 0.5, u + swing_a),
            _ => Vec3::new(u + swing_a, lift, (hash(i, 7) - 0.5) * (ROOM - 1.0) + swing_b),
        };
        let hue = hash(i, 6) * std::f32::consts::TAU;
        let color = Vec3::new(0.6 + 0.4 * hue.cos(), 0.6 + 0.4 * (hue + 2.1).cos(), 0.6 + 0.4 * (hue + 4.2).cos());
        // Quadratic fall-off chosen so the brightest channel reaches the cut-off exactly at `range`.
        let quadratic = (color.max_element() / crate::light::LIGHT_CUTOFF - 1.0) / (range * range);
        lights.push(Light {
            kind: LightKind::Point { position, attenuation: Attenuation { constant: 1.0, linear: 0.0, quadratic } },
            color,
            ambient: 0.02 / n as f32,
            range: None,
        });
    }
    Scene {
        meshes: vec![Arc::new(floor), Arc::new(wall)],
        textures: vec![Arc::new(brick_diffuse()), Arc::new(brick_normal())],
        materials: vec![material],
        objects,
        lights,
        camera: Camera {
            position: Vec3::new(0.0, half * 0.9, half + 4.5),
            target: Vec3::new(0.0, 0.6, -1.0),
            up: Vec3::Y,
            projection: Projection::Perspective { fov_y: 60f32.to_radians(), near: 0.1, far: 60.0 },
        },
    }
}
