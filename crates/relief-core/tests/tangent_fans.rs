//! MikkTSpace tangents per corner against a brute-force reading of its grouping rule, through the
//! public API, on one thread and on several (the mesh is big enough to be cut into runs).
//!
//! The rule, written out here without MikkTSpace's code: corners weld when position, normal and UV
//! are equal; a corner's group is the triangles reached from its own by crossing edges at its welded
//! vertex, through triangles of the same UV handedness; its tangent is the angle-weighted sum of the
//! group's per-triangle UV gradients, projected onto the normal's plane. A triangle with a repeated
//! position takes the tangent of the first good triangle with a corner welded to its corner.

#![allow(clippy::unwrap_used)]

use std::collections::HashMap;

use glam::{DVec3, Vec2, Vec3, Vec4};
use relief_core::tangents::{PARALLEL_MIN_TRIANGLES, generate_tangents_with_threads};
use relief_core::{Mesh, TangentMethod, primitives};

fn key(mesh: &Mesh, v: usize) -> [u32; 8] {
    let (p, n, uv) = (mesh.positions[v], mesh.normals[v], mesh.uvs[v]);
    // +0.0 so that −0 and +0 weld, as IEEE equality has them.
    [p.x, p.y, p.z, n.x, n.y, n.z, uv.x, uv.y].map(|x| (x + 0.0).to_bits())
}

/// UV with v pointing up the image, the direction the crate's bitangent follows.
fn uv_up(mesh: &Mesh, v: usize) -> glam::DVec2 {
    let uv = mesh.uvs[v].as_dvec2();
    glam::DVec2::new(uv.x, -uv.y)
}

fn expected_corner_tangents(mesh: &Mesh) -> Vec<Vec4> {
    let triangles = mesh.indices.len() / 3;
    let vert = |t: usize, k: usize| mesh.indices[t * 3 + k] as usize;
    let mut ids = HashMap::new();
    let welded: Vec<usize> = (0..mesh.positions.len())
        .map(|v| {
            let next = ids.len();
            *ids.entry(key(mesh, v)).or_insert(next)
        })
        .collect();
    let w = |t: usize, k: usize| welded[vert(t, k)];
    let degenerate = |t: usize| {
        let p = [0, 1, 2].map(|k| mesh.positions[vert(t, k)]);
        p[0] == p[1] || p[1] == p[2] || p[0] == p[2]
    };
    // Per good triangle: UV handedness and its UV gradient along u, turned to agree with it.
    let gradient: Vec<Option<(bool, DVec3)>> = (0..triangles)
        .map(|t| {
            if degenerate(t) {
                return None;
            }
            let p = [0, 1, 2].map(|k| mesh.positions[vert(t, k)].as_dvec3());
            let uv = [0, 1, 2].map(|k| uv_up(mesh, vert(t, k)));
            let (d0, d1) = (uv[1] - uv[0], uv[2] - uv[0]);
            let area = d0.perp_dot(d1);
            assert!(area != 0.0, "triangle {t}: the oracle covers only triangles with UV area");
            let s = d1.y * (p[1] - p[0]) - d0.y * (p[2] - p[0]);
            Some((area > 0.0, s.normalize() * area.signum()))
        })
        .collect();
    let mut by_edge: HashMap<(usize, usize), usize> = HashMap::new();
    for t in (0..triangles).filter(|&t| gradient[t].is_some()) {
        for k in 0..3 {
            let previous = by_edge.insert((w(t, k), w(t, (k + 1) % 3)), t);
            assert!(previous.is_none(), "the oracle covers only manifold meshes");
        }
    }
    let good_corner = |t: usize, k: usize| -> Vec4 {
        let (corner_w, n) = (w(t, k), mesh.normals[vert(t, k)].as_dvec3().normalize());
        let sign = gradient[t].unwrap().0;
        let mut group = vec![t];
        let mut i = 0;
        while i < group.len() {
            let g = group[i];
            i += 1;
            let at = (0..3).find(|&j| w(g, j) == corner_w).unwrap();
            let (next, prev) = (w(g, (at + 1) % 3), w(g, (at + 2) % 3));
            for edge in [(next, corner_w), (corner_w, prev)] {
                if let Some(&h) = by_edge.get(&edge)
                    && gradient[h].unwrap().0 == sign
                    && !group.contains(&h)
                {
                    group.push(h);
                }
            }
        }
        let project = |x: DVec3| (x - n * n.dot(x)).normalize_or_zero();
        let mut sum = DVec3::ZERO;
        for &g in &group {
            let at = (0..3).find(|&j| w(g, j) == corner_w).unwrap();
            let p = |j: usize| mesh.positions[vert(g, j)].as_dvec3();
            let (e0, e1) = (project(p((at + 1) % 3) - p(at)), project(p((at + 2) % 3) - p(at)));
            sum += e0.dot(e1).clamp(-1.0, 1.0).acos() * project(gradient[g].unwrap().1);
        }
        project(sum).as_vec3().extend(if sign { 1.0 } else { -1.0 })
    };
    let mut out = Vec::with_capacity(mesh.indices.len());
    for t in 0..triangles {
        for k in 0..3 {
            out.push(if gradient[t].is_some() {
                good_corner(t, k)
            } else {
                let (g, j) = (0..triangles)
                    .filter(|&g| gradient[g].is_some())
                    .flat_map(|g| (0..3).map(move |j| (g, j)))
                    .find(|&(g, j)| w(g, j) == w(t, k))
                    .unwrap();
                good_corner(g, j)
            });
        }
    }
    out
}

/// A torus folded in u (a mirror seam all round, on top of its wrap seams), jittered so no symmetry
/// hides a wrong group, plus a cone whose apex is shared by 40 triangles across a mirror, and
/// triangles with a repeated corner in both.
fn awkward_mesh() -> Mesh {
    let mut mesh = primitives::torus(2.0, 0.7, 128, 40);
    for uv in &mut mesh.uvs {
        uv.x = 0.5 - (uv.x - 0.5).abs();
    }
    for (i, p) in mesh.positions.iter_mut().enumerate() {
        let h = (i as u32).wrapping_mul(2_654_435_761);
        let jitter = Vec3::new((h & 255) as f32, ((h >> 8) & 255) as f32, ((h >> 16) & 255) as f32);
        *p += (jitter / 255.0 - 0.5) * 0.01;
    }
    let apex = mesh.positions.len() as u32;
    mesh.positions.push(Vec3::new(0.0, 4.0, 0.0));
    mesh.normals.push(Vec3::Y);
    mesh.uvs.push(Vec2::new(0.5, 0.5));
    let ring = 40u32;
    for k in 0..ring {
        let angle = k as f32 / ring as f32 * std::f32::consts::TAU;
        let r = 1.0 + 0.2 * (3.0 * angle).sin();
        mesh.positions.push(Vec3::new(r * angle.cos(), 3.5, -r * angle.sin()));
        mesh.normals.push(Vec3::new(angle.cos(), 1.0, -angle.sin()).normalize());
        // Mirrored about the x axis of the image: the apex's fan splits by handedness.
        mesh.uvs.push(Vec2::new(0.5 + 0.4 * angle.cos(), 0.5 + 0.4 * angle.sin().abs() + 0.001 * k as f32));
    }
    for k in 0..ring {
        mesh.indices.extend([apex, apex + 1 + k, apex + 1 + (k + 1) % ring]);
    }
    for t in [5usize, 777, 3001, 5555] {
        let v = mesh.indices[t * 3];
        mesh.indices.extend([v, v, mesh.indices[t * 3 + 1]]);
    }
    mesh.indices.extend([apex, apex + 3, apex + 3]);
    assert!(mesh.indices.len() / 3 >= 2 * PARALLEL_MIN_TRIANGLES);
    mesh
}

#[test]
fn each_corner_gets_the_tangent_of_its_brute_force_group() {
    let source = awkward_mesh();
    let expected = expected_corner_tangents(&source);
    for threads in [1, 4] {
        let mut mesh = source.clone();
        generate_tangents_with_threads(&mut mesh, TangentMethod::MikkTSpace, threads).unwrap();
        assert!(mesh.vertex_count() > source.vertex_count(), "the mirror seams split vertices");
        let mut worst = 0.0f32;
        for (corner, &v) in mesh.indices.iter().enumerate() {
            let (actual, expected) = (mesh.tangents[v as usize], expected[corner]);
            assert_eq!(actual.w, expected.w, "{threads} threads, corner {corner}: handedness");
            worst = worst.max((actual - expected).abs().max_element());
        }
        // f32 against f64 sums over at most a few dozen triangles, and tangents within 1e-5
        // merged into one vertex, stay well under 1e-4; a triangle too many or too few in a group
        // of this jittered mesh moves the direction by far more.
        assert!(worst < 1e-4, "{threads} threads: worst component error {worst}");
    }
}
