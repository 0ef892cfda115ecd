//! The engine's last step on every tangent: Gram–Schmidt against the vertex normal, with a
//! fallback where the tangent carries no direction off it, one at a time or four in packed lanes.

use glam::{Vec3, Vec4};

use super::lanes::Lanes;

/// A unit tangent perpendicular to `n` with w = +1, for vertices whose UVs define no direction.
///
/// A zero or non-finite `n` gets +X, so callers never see NaN.
pub fn orthonormal_fallback(n: Vec3) -> Vec4 {
    let n = n.normalize_or_zero();
    if n == Vec3::ZERO {
        return Vec4::new(1.0, 0.0, 0.0, 1.0);
    }
    n.any_orthonormal_vector().extend(1.0)
}

/// [`orthogonalise`] of each of up to four `(n, t)`, with the sign of each `t.w`, into `out`: in
/// packed lanes, each lane rounding as the scalar code does in the same order (glam's `Vec3` is scalar
/// `f32`), and the rare lane that falls back done by [`orthogonalise`] itself, so the bits are
/// its bits.
pub(super) fn orthogonalise_four(four: &[(Vec3, Vec4)], out: &mut [Vec4; 4]) {
    // Component c of input i at [c][i]; lanes past the inputs stay zero.
    let mut columns = [[0.0f32; 4]; 6];
    for (i, (n, t)) in four.iter().enumerate() {
        (columns[0][i], columns[1][i], columns[2][i]) = (n.x, n.y, n.z);
        (columns[3][i], columns[4][i], columns[5][i]) = (t.x, t.y, t.z);
    }
    let lanes = |c: usize| Lanes {
        x: Vec4::from_array(columns[c]),
        y: Vec4::from_array(columns[c + 1]),
        z: Vec4::from_array(columns[c + 2]),
    };
    let n = lanes(0).normalize_or_zero();
    let t_hat = lanes(3).normalize_or_zero();
    let t_perp = t_hat.project(n);
    let length_squared = t_perp.dot(t_perp);
    let unit = t_perp.scaled(Vec4::ONE / length_squared.sqrt());
    for (i, &(normal, t)) in four.iter().enumerate() {
        let n_zero = n.lane(i).iter().all(|&c| c == 0.0);
        let finite = t_perp.lane(i).iter().all(|c| c.is_finite());
        out[i] = if n_zero || !finite || length_squared[i] < 1e-8 {
            orthogonalise(normal, t.truncate(), t.w)
        } else {
            let [x, y, z] = unit.lane(i);
            Vec4::new(x, y, z, if t.w < 0.0 { -1.0 } else { 1.0 })
        };
    }
}

/// Gram–Schmidt `t` against `n`, falling back when `t` carries no direction off the normal.
pub(super) fn orthogonalise(n: Vec3, t: Vec3, w: f32) -> Vec4 {
    let n = n.normalize_or_zero();
    // Normalising first makes the "parallel to n" test independent of the mesh's scale.
    let t_hat = t.normalize_or_zero();
    let t_perp = t_hat - n * n.dot(t_hat);
    if n == Vec3::ZERO || !t_perp.is_finite() || t_perp.length_squared() < 1e-8 {
        return orthonormal_fallback(n);
    }
    t_perp.normalize().extend(if w < 0.0 { -1.0 } else { 1.0 })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packed_orthogonalisation_has_the_scalar_bits() {
        // Random normals and tangents of every length, and the cases that fall back or round.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
        };
        let mut jobs: Vec<(Vec3, Vec4)> = (0..20_000)
            .map(|i| {
                let scale = [1.0, 1e-20, 1e20, 3.0][i % 4];
                let n = Vec3::new(next(), next(), next()) * scale;
                let t = Vec4::new(next(), next(), next(), next()) * scale;
                (n, t)
            })
            .collect();
        let n = Vec3::new(0.3, -0.5, 0.8);
        jobs.extend([
            (Vec3::ZERO, Vec4::new(1.0, 0.0, 0.0, 1.0)),
            (n, Vec4::ZERO),
            (n, (n * 2.0).extend(-1.0)),
            (n, Vec4::new(f32::NAN, 0.0, 0.0, 1.0)),
            (Vec3::new(f32::INFINITY, 0.0, 0.0), Vec4::new(0.0, 1.0, 0.0, 1.0)),
            (n, Vec4::new(-0.0, 0.0, 1e-30, -0.0)),
        ]);
        let mut packed = Vec::new();
        for four in jobs.chunks(4) {
            let mut out = [Vec4::ZERO; 4];
            orthogonalise_four(four, &mut out);
            packed.extend_from_slice(&out[..four.len()]);
        }
        for ((n, t), p) in jobs.iter().zip(&packed) {
            let scalar = orthogonalise(*n, t.truncate(), t.w);
            assert_eq!(p.to_array().map(f32::to_bits), scalar.to_array().map(f32::to_bits), "n {n}, t {t}");
        }
    }

    #[test]
    fn fallback_is_unit_and_perpendicular_even_for_bad_normals() {
        for n in [Vec3::Z, Vec3::new(0.3, -2.0, 0.1), Vec3::ZERO, Vec3::NAN] {
            let t = orthonormal_fallback(n);
            assert!(t.is_finite());
            assert!((t.truncate().length() - 1.0).abs() < 1e-6);
            assert!(t.truncate().dot(n.normalize_or_zero()).abs() < 1e-6);
            assert_eq!(t.w, 1.0);
        }
    }
}
