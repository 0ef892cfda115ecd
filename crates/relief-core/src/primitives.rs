//! Procedural meshes (cube, quad, plane, UV sphere, torus), each complete: positions, outward
//! normals, UVs laid out so the image reads upright and unmirrored from outside, MikkTSpace
//! tangents, and counter-clockwise u32 triangles.

use std::f32::consts::{PI, TAU};

use glam::{Vec2, Vec3};

use crate::Mesh;
use crate::tangents::{TangentMethod, generate_tangents, orthonormal_fallback};

/// Generates tangents for a mesh built here.
fn finish(mut mesh: Mesh) -> Mesh {
    // The data is valid by construction, so this cannot fail; the fallback only keeps the
    // "always a complete mesh" promise without an unwrap.
    if generate_tangents(&mut mesh, TangentMethod::MikkTSpace).is_err() {
        mesh.tangents = mesh.normals.iter().map(|&n| orthonormal_fallback(n)).collect();
    }
    mesh
}

/// Appends a flat rectangle centred on `centre`. `right` and `up` are half-extent vectors along
/// which the image's +u and up (−v) run; `cross(right, up)` must point along the normal, which is
/// what makes the image unmirrored when seen from the normal side.
fn push_rect(mesh: &mut Mesh, centre: Vec3, right: Vec3, up: Vec3) {
    let normal = right.cross(up).normalize();
    let base = mesh.positions.len() as u32;
    let corners = [
        (centre - right + up, Vec2::new(0.0, 0.0)),
        (centre + right + up, Vec2::new(1.0, 0.0)),
        (centre + right - up, Vec2::new(1.0, 1.0)),
        (centre - right - up, Vec2::new(0.0, 1.0)),
    ];
    for (position, uv) in corners {
        mesh.positions.push(position);
        mesh.normals.push(normal);
        mesh.uvs.push(uv);
    }
    // Top-left, bottom-left, bottom-right / top-left, bottom-right, top-right: CCW about `normal`.
    mesh.indices.extend([base, base + 3, base + 2, base, base + 2, base + 1]);
}

/// An axis-aligned cube of edge `size` centred at the origin: 24 vertices (4 per face, flat normals),
/// 12 triangles, each face's UVs covering 0..1.
///
/// The four side faces read upright (+Y is up the image) and unmirrored from outside. The top and
/// bottom faces continue the front (+Z) face's image as if the cube's net were folded from a
/// vertical strip: the top (+Y) face has up-the-image along −Z, the bottom (−Y) face along +Z, and
/// both have +u along +X. So each reads upright when the camera pitches over onto it from the front.
pub fn cube(size: f32) -> Mesh {
    let h = size * 0.5;
    let mut mesh = Mesh::default();
    // (outward normal, +u direction, up-the-image direction)
    let faces = [
        (Vec3::Z, Vec3::X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
        (Vec3::X, Vec3::NEG_Z, Vec3::Y),
        (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::X, Vec3::NEG_Z),
        (Vec3::NEG_Y, Vec3::X, Vec3::Z),
    ];
    for (normal, right, up) in faces {
        push_rect(&mut mesh, normal * h, right * h, up * h);
    }
    finish(mesh)
}

/// A `width` × `height` rectangle in the XY plane facing +Z, centred at the origin; UV (0, 0) at
/// (−w/2, +h/2) and (1, 1) at (+w/2, −h/2). 4 vertices, 2 triangles.
pub fn quad(width: f32, height: f32) -> Mesh {
    let mut mesh = Mesh::default();
    push_rect(&mut mesh, Vec3::ZERO, Vec3::X * (width * 0.5), Vec3::Y * (height * 0.5));
    finish(mesh)
}

/// A `width` × `depth` rectangle in the XZ plane facing +Y, centred at the origin; UV (0, 0) at
/// (−w/2, 0, −d/2), u along +X and v along +Z (so the image reads unmirrored from above, its top
/// edge at −Z). 4 vertices, 2 triangles.
pub fn plane(width: f32, depth: f32) -> Mesh {
    let mut mesh = Mesh::default();
    push_rect(&mut mesh, Vec3::ZERO, Vec3::X * (width * 0.5), Vec3::NEG_Z * (depth * 0.5));
    finish(mesh)
}

/// Indices of the CCW triangles of a `columns` × `rows` grid of quads stored row-major with
/// `columns + 1` vertices per row, rows running down the image and columns along +u.
fn grid_indices(indices: &mut Vec<u32>, first: u32, columns: u32, rows: u32) {
    let stride = columns + 1;
    for i in 0..rows {
        for j in 0..columns {
            let top_left = first + i * stride + j;
            let top_right = top_left + 1;
            let bottom_left = top_left + stride;
            let bottom_right = bottom_left + 1;
            indices.extend([top_left, bottom_left, bottom_right, top_left, bottom_right, top_right]);
        }
    }
}

/// A sphere of `radius` centred at the origin with smooth normals (position / radius).
///
/// Longitude: u runs counter-clockwise seen from +Y, starting at −X (u = 0 and u = 1 are the
/// duplicated seam vertices; u = 0.25 faces +Z, u = 0.5 faces +X), which with v = 0 at the north
/// pole (+Y) and v = 1 at the south pole makes an equirectangular image read unmirrored from
/// outside. `segments` (≥ 3) splits the longitude, `rings` (≥ 2) the latitude.
///
/// Each pole is `segments` vertices (one per pole triangle, at the middle of its segment's u
/// range) rather than one, so pole triangles get sensible UVs and none is degenerate. Totals:
/// `(segments + 1) · (rings − 1) + 2 · segments` vertices, `2 · segments · (rings − 1)` triangles.
pub fn uv_sphere(radius: f32, segments: u32, rings: u32) -> Mesh {
    let segments = segments.max(3);
    let rings = rings.max(2);
    let mut mesh = Mesh::default();
    let mut push = |normal: Vec3, uv: Vec2| {
        mesh.positions.push(normal * radius);
        mesh.normals.push(normal);
        mesh.uvs.push(uv);
    };
    let direction = |u: f32, v: f32| {
        let (phi, theta) = (u * TAU, v * PI);
        let (sin_theta, cos_theta) = theta.sin_cos();
        Vec3::new(-phi.cos() * sin_theta, cos_theta, phi.sin() * sin_theta)
    };
    let pole_u = |j: u32| (j as f32 + 0.5) / segments as f32;

    for j in 0..segments {
        push(Vec3::Y, Vec2::new(pole_u(j), 0.0));
    }
    for i in 1..rings {
        let v = i as f32 / rings as f32;
        for j in 0..=segments {
            let u = j as f32 / segments as f32;
            push(direction(u, v), Vec2::new(u, v));
        }
    }
    for j in 0..segments {
        push(Vec3::NEG_Y, Vec2::new(pole_u(j), 1.0));
    }

    let stride = segments + 1;
    let ring = |i: u32, j: u32| segments + (i - 1) * stride + j;
    let south = segments + (rings - 1) * stride;
    for j in 0..segments {
        mesh.indices.extend([j, ring(1, j), ring(1, j + 1)]);
    }
    grid_indices(&mut mesh.indices, ring(1, 0), segments, rings - 2);
    for j in 0..segments {
        let last = rings - 1;
        mesh.indices.extend([ring(last, j), south + j, ring(last, j + 1)]);
    }
    finish(mesh)
}

/// A torus lying in the XZ plane around +Y: a tube of `minor_radius` swept around a circle of
/// `major_radius`, with smooth analytic normals and duplicated seam vertices.
///
/// u runs around the ring counter-clockwise seen from +Y starting at +X; v runs around the tube
/// starting at the outer equator and going down first, so the image reads upright and unmirrored on
/// the outside. Segment counts are clamped to ≥ 3. Totals: `(major_segments + 1) · (minor_segments
/// + 1)` vertices, `2 · major_segments · minor_segments` triangles.
pub fn torus(major_radius: f32, minor_radius: f32, major_segments: u32, minor_segments: u32) -> Mesh {
    let major_segments = major_segments.max(3);
    let minor_segments = minor_segments.max(3);
    let mut mesh = Mesh::default();
    for i in 0..=minor_segments {
        let v = i as f32 / minor_segments as f32;
        let (sin_theta, cos_theta) = (v * TAU).sin_cos();
        for j in 0..=major_segments {
            let u = j as f32 / major_segments as f32;
            let (sin_phi, cos_phi) = (u * TAU).sin_cos();
            let radial = Vec3::new(cos_phi, 0.0, -sin_phi);
            let normal = radial * cos_theta - Vec3::Y * sin_theta;
            mesh.positions.push(radial * major_radius + normal * minor_radius);
            mesh.normals.push(normal);
            mesh.uvs.push(Vec2::new(u, v));
        }
    }
    grid_indices(&mut mesh.indices, 0, major_segments, minor_segments);
    finish(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all() -> Vec<(&'static str, Mesh)> {
        vec![
            ("cube", cube(2.0)),
            ("quad", quad(3.0, 2.0)),
            ("plane", plane(3.0, 2.0)),
            ("sphere", uv_sphere(1.5, 12, 7)),
            ("sphere_min", uv_sphere(1.0, 0, 0)),
            ("torus", torus(2.0, 0.5, 16, 8)),
            ("torus_min", torus(2.0, 0.5, 1, 1)),
        ]
    }

    #[test]
    fn every_primitive_validates_with_unit_normals_and_tangents() {
        for (name, mesh) in all() {
            assert_eq!(mesh.validate(), Ok(()), "{name}");
            for (n, t) in mesh.normals.iter().zip(&mesh.tangents) {
                assert!((n.length() - 1.0).abs() < 1e-5, "{name}: normal {n}");
                assert!((t.truncate().length() - 1.0).abs() < 1e-5, "{name}: tangent {t}");
                assert!(t.truncate().dot(*n).abs() < 1e-4, "{name}: {t} vs {n}");
            }
        }
    }

    #[test]
    fn triangles_wind_counter_clockwise_about_their_normals() {
        for (name, mesh) in all() {
            for [a, b, c] in mesh.triangles() {
                let p = |i: u32| mesh.positions[i as usize];
                let geometric = (p(b) - p(a)).cross(p(c) - p(a));
                assert!(geometric.length() > 0.0, "{name}: degenerate triangle");
                for i in [a, b, c] {
                    let n = mesh.normals[i as usize];
                    assert!(geometric.dot(n) > 0.0, "{name}: triangle {a} {b} {c}");
                }
            }
        }
    }

    #[test]
    fn textures_are_unmirrored_everywhere() {
        // w = +1 means cross(∂P/∂u, up-the-image) lies along the outward normal.
        for (name, mesh) in all() {
            assert!(mesh.tangents.iter().all(|t| t.w == 1.0), "{name}");
        }
    }

    #[test]
    fn cube_has_24_vertices_and_upright_faces() {
        let mesh = cube(2.0);
        assert_eq!(mesh.vertex_count(), 24);
        assert_eq!(mesh.triangle_count(), 12);
        for p in &mesh.positions {
            assert_eq!(p.abs(), Vec3::ONE);
        }
        // +Z face: u along +X, up the image along +Y, uv (0, 0) at its top-left corner.
        let (front_u, front_up) = (Vec3::X, Vec3::Y);
        for i in 0..24 {
            let n = mesh.normals[i];
            let t = mesh.tangents[i];
            let up = n.cross(t.truncate()) * t.w;
            if n == Vec3::Z {
                assert!(t.truncate().abs_diff_eq(front_u, 1e-6));
                assert!(up.abs_diff_eq(front_up, 1e-6));
                if mesh.uvs[i] == Vec2::ZERO {
                    assert_eq!(mesh.positions[i], Vec3::new(-1.0, 1.0, 1.0));
                }
            }
            if n == Vec3::Y {
                assert!(up.abs_diff_eq(Vec3::NEG_Z, 1e-6));
            }
            if n == Vec3::NEG_Y {
                assert!(up.abs_diff_eq(Vec3::Z, 1e-6));
            }
            if n.y == 0.0 {
                assert!(up.abs_diff_eq(Vec3::Y, 1e-6), "side faces are upright");
            }
        }
    }

    #[test]
    fn quad_and_plane_uv_corners() {
        let q = quad(4.0, 2.0);
        assert_eq!((q.vertex_count(), q.triangle_count()), (4, 2));
        for (p, uv) in q.positions.iter().zip(&q.uvs) {
            assert_eq!(*p, Vec3::new(-2.0 + 4.0 * uv.x, 1.0 - 2.0 * uv.y, 0.0));
        }
        assert!(q.normals.iter().all(|&n| n == Vec3::Z));

        let p = plane(4.0, 2.0);
        assert_eq!((p.vertex_count(), p.triangle_count()), (4, 2));
        for (pos, uv) in p.positions.iter().zip(&p.uvs) {
            assert_eq!(*pos, Vec3::new(-2.0 + 4.0 * uv.x, 0.0, -1.0 + 2.0 * uv.y));
        }
        assert!(p.normals.iter().all(|&n| n == Vec3::Y));
    }

    #[test]
    fn sphere_normals_are_position_over_radius_and_counts_match() {
        for (segments, rings) in [(12u32, 7u32), (3, 2), (5, 3)] {
            let radius = 1.5;
            let mesh = uv_sphere(radius, segments, rings);
            assert_eq!(mesh.vertex_count() as u32, (segments + 1) * (rings - 1) + 2 * segments);
            assert_eq!(mesh.triangle_count() as u32, 2 * segments * (rings - 1));
            for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
                assert!((*p / radius).abs_diff_eq(*n, 1e-6), "{p} vs {n}");
            }
            let north = mesh.uvs.iter().zip(&mesh.positions).filter(|(uv, _)| uv.y == 0.0);
            assert!(north.clone().count() == segments as usize);
            for (_, p) in north {
                assert_eq!(*p, Vec3::new(0.0, radius, 0.0));
            }
        }
        // Clamping: fewer than 3 segments or 2 rings behave as the minimum.
        assert_eq!(uv_sphere(1.0, 1, 1), uv_sphere(1.0, 3, 2));
    }

    #[test]
    fn sphere_longitude_runs_counter_clockwise_from_above() {
        let mesh = uv_sphere(1.0, 8, 4);
        let at = |u: f32| {
            mesh.uvs
                .iter()
                .position(|uv| *uv == Vec2::new(u, 0.5))
                .map(|i| mesh.positions[i])
                .expect("an equator vertex at this u")
        };
        assert!(at(0.0).abs_diff_eq(Vec3::NEG_X, 1e-6));
        assert!(at(0.25).abs_diff_eq(Vec3::Z, 1e-6));
        assert!(at(0.5).abs_diff_eq(Vec3::X, 1e-6));
        assert!(at(1.0).abs_diff_eq(Vec3::NEG_X, 1e-6), "seam duplicated");
    }

    #[test]
    fn torus_counts_and_normals() {
        let (major, minor) = (2.0, 0.5);
        for (ms, ns) in [(16u32, 8u32), (3, 3), (7, 4)] {
            let mesh = torus(major, minor, ms, ns);
            assert_eq!(mesh.vertex_count() as u32, (ms + 1) * (ns + 1));
            assert_eq!(mesh.triangle_count() as u32, 2 * ms * ns);
            for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
                // The normal points from the nearest point of the tube's centre circle.
                let centre = Vec3::new(p.x, 0.0, p.z).normalize() * major;
                assert!(((*p - centre) / minor).abs_diff_eq(*n, 1e-5), "{p} {n}");
            }
        }
        assert_eq!(torus(major, minor, 0, 2), torus(major, minor, 3, 3));
        let mesh = torus(major, minor, 4, 4);
        // uv (0, 0) sits on the outer equator at +X.
        assert_eq!(mesh.positions[0], Vec3::new(major + minor, 0.0, 0.0));
    }
}
