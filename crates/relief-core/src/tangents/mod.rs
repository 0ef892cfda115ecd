//! Per-vertex tangent generation: MikkTSpace (the default, what normal-map bakers assume) and the
//! per-triangle accumulation of the thesis's equation 23, both producing tangents in the crate's
//! convention (xyz along +u, bitangent = cross(n, t.xyz) · w pointing up the image).
//!
//! This module is the public face; the work is in one module each: `mikk` (the MikkTSpace
//! algorithm, per corner), `chunks` (MikkTSpace over threads), `split` (per-corner tangents to
//! per-vertex ones, splitting vertices), `per_triangle` (equation 23), `orthogonal` (the
//! Gram–Schmidt step and its fallback), with `corners` (the per-corner result) and `lanes` (packed
//! vector arithmetic) below them.

use crate::{Mesh, MeshError};

mod chunks;
mod corners;
mod lanes;
mod mikk;
mod orthogonal;
mod per_triangle;
#[cfg(any(test, feature = "bevy-reference"))]
pub mod reference;
mod split;

pub use orthogonal::orthonormal_fallback;

/// How [`generate_tangents`] derives tangents from positions, normals and UVs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TangentMethod {
    /// Mikkelsen's MikkTSpace (Relief's own implementation, equal to `bevy_mikktspace`'s within
    /// 1e-6 with the same vertex splits); matches what baking tools assume.
    #[default]
    MikkTSpace,
    /// Accumulates each triangle's UV gradient (the thesis's equation 23) at its vertices.
    PerTriangle,
}

impl TangentMethod {
    /// Parses the names used on command lines and in scene files: `mikktspace`, `per-triangle`
    /// (ASCII case ignored).
    pub fn parse(s: &str) -> Option<Self> {
        let s = s.trim();
        if s.eq_ignore_ascii_case("mikktspace") {
            Some(Self::MikkTSpace)
        } else if s.eq_ignore_ascii_case("per-triangle") {
            Some(Self::PerTriangle)
        } else {
            None
        }
    }
}

/// Fills `mesh.tangents` (one per vertex) with `method`.
///
/// Positions, normals and UVs must have equal lengths and every index must be in range; tangents
/// already present are ignored and replaced. Vertices whose UVs give no direction (degenerate UVs,
/// zero-area or unreferenced) get [`orthonormal_fallback`], so the result never holds NaN.
///
/// With [`TangentMethod::MikkTSpace`] the vertex count may grow: where corners sharing one vertex
/// receive different tangents (a UV mirror seam, a change of handedness) that vertex is split and
/// the affected indices re-pointed, rather than averaging the tangents away. The other attributes
/// of a split vertex are copied.
///
/// A MikkTSpace run on a mesh of [`PARALLEL_MIN_TRIANGLES`] or more uses every available thread
/// where there are [`PARALLEL_MIN_THREADS`] or more; [`generate_tangents_with_threads`] chooses the
/// count.
pub fn generate_tangents(mesh: &mut Mesh, method: TangentMethod) -> Result<(), MeshError> {
    let threads = crate::parallel::available_threads();
    generate_tangents_with_threads(mesh, method, if threads >= PARALLEL_MIN_THREADS { threads } else { 1 })
}

/// Meshes with fewer triangles than this run MikkTSpace on one thread: below it, starting threads
/// and the overlap between chunks cost more than they save.
pub const PARALLEL_MIN_TRIANGLES: usize = 4096;

/// Fewer threads than this run MikkTSpace on one: the parts of a split run that do not divide
/// (welding, the check for the edge-sort quirk, the fan index, each run's borrowed neighbours)
/// cost about as much as the single-threaded run's fan work itself. On two threads a split run
/// took 10–13 % longer than one thread (2026-12-18, 2 cores: the 2M-triangle sphere 729 against
/// 647 ms; FlightHelmet, DamagedHelmet and the dragon alike); from those parts' times, four is the
/// least where splitting should pay. More threads were not available to measure it.
pub const PARALLEL_MIN_THREADS: usize = 4;

/// The triangle count from which a scheduler should give one mesh's MikkTSpace run all of
/// `threads` (to split) rather than one of them: [`PARALLEL_MIN_TRIANGLES`] with
/// [`PARALLEL_MIN_THREADS`] or more, never below.
pub fn parallel_split_at(threads: usize) -> usize {
    if threads >= PARALLEL_MIN_THREADS { PARALLEL_MIN_TRIANGLES } else { usize::MAX }
}

/// [`generate_tangents`] on at most `threads` threads. With more than one, a large mesh is cut
/// into runs of consecutive triangles and each run goes to MikkTSpace together with every triangle
/// that shares a vertex with it, so each vertex sees its whole fan (and, past a triangle without
/// UV area, the fans that decide its handedness; see `chunks`). The result equals the
/// single-threaded one (MikkTSpace's tangent at a vertex depends only on the triangles around it;
/// the tests compare the two).
pub fn generate_tangents_with_threads(mesh: &mut Mesh, method: TangentMethod, threads: usize) -> Result<(), MeshError> {
    check_inputs(mesh)?;
    match method {
        TangentMethod::MikkTSpace => mikktspace(mesh, threads),
        TangentMethod::PerTriangle => mesh.tangents = per_triangle::per_triangle(mesh),
    }
    Ok(())
}

/// Tangents are about to be replaced, so their length is not checked.
fn check_inputs(mesh: &Mesh) -> Result<(), MeshError> {
    mesh.check_layout(false)
}

/// MikkTSpace's tangent per corner, then per vertex.
fn mikktspace(mesh: &mut Mesh, threads: usize) {
    let corners = chunks::corner_tangents(mesh, threads);
    split::split_vertices(mesh, &corners);
}

#[cfg(test)]
mod tests {
    use glam::{Vec2, Vec3, Vec4};

    use super::*;
    use crate::primitives;

    const METHODS: [TangentMethod; 2] = [TangentMethod::MikkTSpace, TangentMethod::PerTriangle];

    fn bitangent(n: Vec3, t: Vec4) -> Vec3 {
        n.cross(t.truncate()) * t.w
    }

    fn assert_unit_perpendicular(mesh: &Mesh) {
        assert_eq!(mesh.tangents.len(), mesh.positions.len());
        for (t, n) in mesh.tangents.iter().zip(&mesh.normals) {
            assert!(t.is_finite(), "{t}");
            assert!((t.truncate().length() - 1.0).abs() < 1e-5, "{t} not unit");
            assert!(t.truncate().dot(*n).abs() < 1e-5, "{t} not perpendicular to {n}");
            assert!(t.w == 1.0 || t.w == -1.0, "{t}");
        }
    }

    #[test]
    fn parse_accepts_both_names() {
        assert_eq!(TangentMethod::parse("mikktspace"), Some(TangentMethod::MikkTSpace));
        assert_eq!(TangentMethod::parse("per-triangle"), Some(TangentMethod::PerTriangle));
        assert_eq!(TangentMethod::parse("MikkTSpace"), Some(TangentMethod::MikkTSpace));
        assert_eq!(TangentMethod::parse("mikk"), None);
        assert_eq!(TangentMethod::default(), TangentMethod::MikkTSpace);
    }

    #[test]
    fn upright_quad_has_tangent_plus_x_and_bitangent_up() {
        for method in METHODS {
            let mut quad = primitives::quad(2.0, 1.0);
            generate_tangents(&mut quad, method).expect("valid mesh");
            assert_eq!(quad.vertex_count(), 4, "{method:?}");
            for (&t, &n) in quad.tangents.iter().zip(&quad.normals) {
                assert_eq!(t, Vec4::new(1.0, 0.0, 0.0, 1.0), "{method:?}");
                assert_eq!(bitangent(n, t), Vec3::Y, "{method:?}");
            }
        }
    }

    #[test]
    fn mirrored_quad_flips_tangent_and_handedness_but_keeps_bitangent_up() {
        for method in METHODS {
            let mut quad = primitives::quad(2.0, 1.0);
            for uv in &mut quad.uvs {
                uv.x = 1.0 - uv.x;
            }
            generate_tangents(&mut quad, method).expect("valid mesh");
            assert_eq!(quad.vertex_count(), 4, "{method:?}");
            for (&t, &n) in quad.tangents.iter().zip(&quad.normals) {
                assert_eq!(t, Vec4::new(-1.0, 0.0, 0.0, -1.0), "{method:?}");
                assert_eq!(bitangent(n, t), Vec3::Y, "{method:?}");
            }
        }
    }

    #[test]
    fn degenerate_uvs_and_zero_area_give_finite_perpendicular_tangents() {
        let equal_uvs = Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            normals: vec![Vec3::Z; 3],
            uvs: vec![Vec2::splat(0.5); 3],
            tangents: Vec::new(),
            indices: vec![0, 1, 2],
            optional: Default::default(),
        };
        let zero_area = Mesh {
            positions: vec![Vec3::ONE; 3],
            normals: vec![Vec3::new(0.0, 1.0, 1.0).normalize(); 3],
            uvs: vec![Vec2::ZERO, Vec2::X, Vec2::Y],
            tangents: Vec::new(),
            indices: vec![0, 1, 2],
            optional: Default::default(),
        };
        for method in METHODS {
            for source in [&equal_uvs, &zero_area] {
                let mut mesh = source.clone();
                generate_tangents(&mut mesh, method).expect("valid mesh");
                assert_unit_perpendicular(&mesh);
                assert_eq!(mesh.validate(), Ok(()));
            }
        }
    }

    #[test]
    fn mikktspace_matches_per_triangle_on_the_cube() {
        let cube = primitives::cube(2.0);
        let mut mikk = cube.clone();
        generate_tangents(&mut mikk, TangentMethod::MikkTSpace).expect("valid mesh");
        let mut tri = cube.clone();
        generate_tangents(&mut tri, TangentMethod::PerTriangle).expect("valid mesh");
        assert_eq!(mikk.vertex_count(), 24);
        assert_unit_perpendicular(&mikk);
        for (i, (a, b)) in mikk.tangents.iter().zip(&tri.tangents).enumerate() {
            assert!(a.abs_diff_eq(*b, 1e-6), "vertex {i}: {a} vs {b}");
            assert_eq!(a.w, 1.0);
            if mikk.normals[i] == Vec3::Z {
                assert!(a.abs_diff_eq(Vec4::new(1.0, 0.0, 0.0, 1.0), 1e-6), "{a}");
            }
        }
    }

    /// Two triangles sharing the edge x = 0, mirrored about it: u runs 0→1 towards the seam on
    /// both sides, the way a symmetric character's texture is laid out.
    pub(super) fn mirror_seam() -> Mesh {
        Mesh {
            positions: vec![
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(0.0, -1.0, 0.0),
                Vec3::new(-1.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
            ],
            normals: vec![Vec3::Z; 4],
            uvs: vec![Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 0.5), Vec2::new(0.0, 0.5)],
            tangents: Vec::new(),
            indices: vec![2, 1, 0, 3, 0, 1],
            optional: Default::default(),
        }
    }

    #[test]
    fn mikktspace_splits_vertices_shared_across_a_mirror_seam() {
        let mut mesh = mirror_seam();
        generate_tangents(&mut mesh, TangentMethod::MikkTSpace).expect("valid mesh");
        assert_eq!(mesh.validate(), Ok(()));
        assert_eq!(mesh.vertex_count(), 6, "both seam vertices split");
        assert_unit_perpendicular(&mesh);
        let expected = [Vec4::new(1.0, 0.0, 0.0, 1.0), Vec4::new(-1.0, 0.0, 0.0, -1.0)];
        for (triangle, expected) in mesh.triangles().zip(expected) {
            for i in triangle {
                let t = mesh.tangents[i as usize];
                assert!(t.abs_diff_eq(expected, 1e-6), "{t} vs {expected}");
                assert!(bitangent(Vec3::Z, t).abs_diff_eq(Vec3::Y, 1e-6));
            }
        }
        // Splitting copies the other attributes, so the geometry is unchanged.
        let original = mirror_seam();
        for (corner, &i) in mesh.indices.iter().enumerate() {
            let j = original.indices[corner] as usize;
            assert_eq!(mesh.positions[i as usize], original.positions[j]);
            assert_eq!(mesh.uvs[i as usize], original.uvs[j]);
        }
    }

    #[test]
    fn invalid_input_is_an_error_not_a_panic() {
        let mut mesh = mirror_seam();
        mesh.uvs.pop();
        assert_eq!(
            generate_tangents(&mut mesh, TangentMethod::MikkTSpace),
            Err(MeshError::AttributeLength { name: "uvs", len: 3, expected: 4 })
        );
        let mut mesh = mirror_seam();
        mesh.indices[4] = 9;
        assert_eq!(
            generate_tangents(&mut mesh, TangentMethod::PerTriangle),
            Err(MeshError::IndexOutOfRange { at: 4, index: 9, vertices: 4 })
        );
        let mut mesh = mirror_seam();
        mesh.indices.pop();
        assert_eq!(generate_tangents(&mut mesh, TangentMethod::MikkTSpace), Err(MeshError::IndexCount(5)));
    }
}
