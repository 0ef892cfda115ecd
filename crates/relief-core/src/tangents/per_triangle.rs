//! [`TangentMethod::PerTriangle`](super::TangentMethod::PerTriangle): each triangle's UV gradient
//! (the thesis's equation 23) summed at its vertices, then orthogonalised against the normal.

use glam::{Vec2, Vec3, Vec4};

use super::orthogonal::orthogonalise;
use crate::Mesh;

/// UV with v turned to point up the image, so +V is the bitangent direction of the convention.
fn uv_up(uv: Vec2) -> Vec2 {
    Vec2::new(uv.x, -uv.y)
}

/// Equation 23 accumulated per vertex; expects validated input.
pub(super) fn per_triangle(mesh: &Mesh) -> Vec<Vec4> {
    let n = mesh.positions.len();
    let mut t_sum = vec![Vec3::ZERO; n];
    let mut b_sum = vec![Vec3::ZERO; n];
    for [i0, i1, i2] in mesh.triangles() {
        let [i0, i1, i2] = [i0 as usize, i1 as usize, i2 as usize];
        let e1 = mesh.positions[i1] - mesh.positions[i0];
        let e2 = mesh.positions[i2] - mesh.positions[i0];
        if e1.cross(e2).length_squared() == 0.0 {
            continue;
        }
        let d1 = uv_up(mesh.uvs[i1]) - uv_up(mesh.uvs[i0]);
        let d2 = uv_up(mesh.uvs[i2]) - uv_up(mesh.uvs[i0]);
        let (a, b) = (d1.x * d2.y, d2.x * d1.y);
        let det = a - b;
        // Relative test: a determinant lost to cancellation is as degenerate as an exact zero.
        if det == 0.0 || det.abs() <= 1e-6 * (a.abs() + b.abs()) {
            continue;
        }
        let r = 1.0 / det;
        let t = r * (d2.y * e1 - d1.y * e2);
        let b = r * (-d2.x * e1 + d1.x * e2);
        if !t.is_finite() || !b.is_finite() {
            continue;
        }
        for i in [i0, i1, i2] {
            t_sum[i] += t;
            b_sum[i] += b;
        }
    }
    mesh.normals
        .iter()
        .zip(t_sum.iter().zip(&b_sum))
        .map(|(&normal, (&t, &b))| {
            let normal = normal.normalize_or_zero();
            let tangent = orthogonalise(normal, t, 1.0);
            let w = if normal.cross(tangent.truncate()).dot(b) < 0.0 { -1.0 } else { 1.0 };
            tangent.truncate().extend(w)
        })
        .collect()
}
