//! Vertex normal generation for meshes that arrive without (or with unwanted) normals: smooth
//! angle-weighted normals for indexed meshes, and de-indexing to flat per-face normals.

use glam::{Vec2, Vec3};

use crate::Mesh;
use crate::tangents::orthonormal_fallback;

/// The normal given to vertices that no non-degenerate triangle touches.
pub const FALLBACK_NORMAL: Vec3 = Vec3::Y;

/// The unit face normal of a CCW triangle, or `None` when it has no area (or non-finite corners).
fn face_normal(p0: Vec3, p1: Vec3, p2: Vec3) -> Option<Vec3> {
    let n = (p1 - p0).cross(p2 - p0);
    n.is_finite().then(|| n.try_normalize()).flatten()
}

/// Angle-weighted smooth normals: each vertex averages the unit normals of the triangles around
/// it, weighted by the triangle's interior angle at that vertex.
///
/// Angle weighting (rather than area weighting) keeps the result independent of how a surface is
/// triangulated, e.g. a long sliver next to a vertex does not dominate it. Degenerate triangles and
/// triangles with an out-of-range index are skipped; vertices left without a contribution, or whose
/// contributions cancel, get [`FALLBACK_NORMAL`]. A trailing partial triangle is ignored. Never NaN.
pub fn smooth_normals(positions: &[Vec3], indices: &[u32]) -> Vec<Vec3> {
    let mut sums = vec![Vec3::ZERO; positions.len()];
    for triangle in indices.chunks_exact(3) {
        let [i0, i1, i2] = [triangle[0] as usize, triangle[1] as usize, triangle[2] as usize];
        let (Some(&p0), Some(&p1), Some(&p2)) = (positions.get(i0), positions.get(i1), positions.get(i2)) else {
            continue;
        };
        let Some(normal) = face_normal(p0, p1, p2) else {
            continue;
        };
        for (i, corner, a, b) in [(i0, p0, p1, p2), (i1, p1, p2, p0), (i2, p2, p0, p1)] {
            let angle = (a - corner).angle_between(b - corner);
            if angle.is_finite() {
                sums[i] += normal * angle;
            }
        }
    }
    sums.into_iter()
        .map(|n| {
            // Dividing (rather than multiplying by the reciprocal length) keeps axis-aligned sums
            // exactly unit, so a flat surface gets exactly its plane normal.
            let length = n.length();
            if length > 0.0 && length.is_finite() { n / length } else { FALLBACK_NORMAL }
        })
        .collect()
}

/// De-indexes `mesh` so every triangle owns three vertices carrying its face normal; indices become
/// `0..3·triangles`.
///
/// UVs and the optional attributes are copied from the source corners. Tangents are copied too, re-orthogonalised against the
/// new face normal (keeping w) so they stay perpendicular to it; corners whose source lacks a
/// tangent or UV get [`orthonormal_fallback`] and (0, 0). Triangles with an out-of-range index are
/// dropped. A zero-area triangle keeps its first corner's normal (or [`FALLBACK_NORMAL`]).
pub fn flat_normals(mesh: &Mesh) -> Mesh {
    let mut out = Mesh::default();
    let mut sources = Vec::with_capacity(mesh.indices.len());
    for triangle in mesh.triangles() {
        let corners = triangle.map(|i| i as usize);
        if corners.iter().any(|&i| i >= mesh.positions.len()) {
            continue;
        }
        let [p0, p1, p2] = corners.map(|i| mesh.positions[i]);
        let normal = face_normal(p0, p1, p2)
            .or_else(|| mesh.normals.get(corners[0]).and_then(|n| n.try_normalize()))
            .unwrap_or(FALLBACK_NORMAL);
        for i in corners {
            sources.push(i);
            out.indices.push(out.positions.len() as u32);
            out.positions.push(mesh.positions[i]);
            out.normals.push(normal);
            out.uvs.push(mesh.uvs.get(i).copied().unwrap_or(Vec2::ZERO));
            let tangent = match mesh.tangents.get(i) {
                Some(t) => {
                    let t_perp = t.truncate() - normal * normal.dot(t.truncate());
                    match t_perp.try_normalize() {
                        Some(t_perp) => t_perp.extend(if t.w < 0.0 { -1.0 } else { 1.0 }),
                        None => orthonormal_fallback(normal),
                    }
                }
                None => orthonormal_fallback(normal),
            };
            out.tangents.push(tangent);
        }
    }
    out.optional = mesh.optional.gather(&sources);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec4;

    /// A 3 × 2 grid of unit quads in the XY plane, CCW seen from +Z.
    fn grid() -> (Vec<Vec3>, Vec<u32>) {
        let (columns, rows) = (3u32, 2u32);
        let mut positions = Vec::new();
        for y in 0..=rows {
            for x in 0..=columns {
                // A little jitter in-plane so the test is not only about right angles.
                let jitter = ((x * 7 + y * 3) % 5) as f32 * 0.05;
                positions.push(Vec3::new(x as f32 + jitter, y as f32 - jitter, 0.0));
            }
        }
        let mut indices = Vec::new();
        for y in 0..rows {
            for x in 0..columns {
                let a = y * (columns + 1) + x;
                let (b, c, d) = (a + 1, a + columns + 2, a + columns + 1);
                indices.extend([a, b, c, a, c, d]);
            }
        }
        (positions, indices)
    }

    #[test]
    fn smooth_normals_of_a_flat_grid_are_plus_z() {
        let (positions, indices) = grid();
        let normals = smooth_normals(&positions, &indices);
        assert_eq!(normals.len(), positions.len());
        for n in normals {
            assert_eq!(n, Vec3::Z);
        }
    }

    #[test]
    fn smooth_normals_weight_by_angle() {
        // A corner of a cube: three faces meeting at the origin, one triangle each, one of them
        // split into two. Angle weighting still gives the symmetric diagonal.
        let positions = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z, Vec3::new(0.0, 1.0, 1.0)];
        // xy face (normal −Z), xz face (normal −Y), yz face split along its diagonal (normal −X).
        let indices = vec![0, 2, 1, 0, 1, 3, 0, 3, 4, 0, 4, 2];
        let n = smooth_normals(&positions, &indices)[0];
        assert!(n.abs_diff_eq(Vec3::splat(-1.0).normalize(), 1e-6), "{n}");
    }

    #[test]
    fn smooth_normals_skip_bad_triangles_and_never_nan() {
        let positions = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(5.0, 5.0, 5.0), Vec3::NAN];
        // Good, out of range, zero area (repeated index), and one through a NaN vertex.
        let indices = vec![0, 1, 2, 0, 1, 99, 3, 3, 3, 0, 1, 4, 0];
        let normals = smooth_normals(&positions, &indices);
        assert_eq!(normals, vec![Vec3::Z, Vec3::Z, Vec3::Z, FALLBACK_NORMAL, FALLBACK_NORMAL]);
    }

    #[test]
    fn flat_normals_de_indexes_with_face_normals() {
        // Two triangles folded along the x axis, sharing an edge.
        let mesh = Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
            normals: vec![Vec3::new(0.0, 1.0, 1.0).normalize(); 4],
            uvs: vec![Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::ONE],
            tangents: vec![Vec4::new(1.0, 0.0, 0.0, -1.0); 4],
            indices: vec![0, 1, 2, 1, 0, 3],
            optional: Default::default(),
        };
        let flat = flat_normals(&mesh);
        assert_eq!(flat.validate(), Ok(()));
        assert_eq!(flat.vertex_count(), 6);
        assert_eq!(flat.indices, (0..6).collect::<Vec<u32>>());
        assert_eq!(flat.normals, vec![Vec3::Z, Vec3::Z, Vec3::Z, Vec3::Y, Vec3::Y, Vec3::Y]);
        assert_eq!(flat.positions, [0, 1, 2, 1, 0, 3].map(|i| mesh.positions[i]).to_vec());
        assert_eq!(flat.uvs, [0, 1, 2, 1, 0, 3].map(|i| mesh.uvs[i]).to_vec());
        assert!(flat.tangents.iter().all(|&t| t == Vec4::new(1.0, 0.0, 0.0, -1.0)));
    }
}
