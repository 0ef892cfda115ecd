//! MikkTSpace on several threads: the mesh cut into runs of consecutive triangles, each run given
//! to [`mikk::corner_tangents`] with the neighbours its corners' tangents depend on, and the runs'
//! own corners joined in mesh order, equal to the single-threaded result.

use glam::Vec2;

use super::PARALLEL_MIN_TRIANGLES;
use super::corners::CornerTangents;
use super::mikk::{self, mikk_uv};
use crate::Mesh;

/// MikkTSpace's tangent for every corner, as [`mikk::corner_tangents`] gives it.
pub(super) fn corner_tangents(mesh: &Mesh, threads: usize) -> CornerTangents {
    let triangles = mesh.indices.len() / 3;
    let weld = mikk::weld(mesh);
    if threads <= 1 || triangles < PARALLEL_MIN_TRIANGLES || mikk::edge_order_may_matter(mesh, &weld) {
        // Where the reference's edge-sort quirk might touch the whole mesh's pairing, runs over
        // parts of it (each with its own last edges) could not reproduce it.
        return mikk::corner_tangents(mesh, None, &weld, true);
    }
    let fans = Fans::new(mesh, &weld);
    let chunks = threads.min(triangles.div_ceil(PARALLEL_MIN_TRIANGLES / 4)).max(1);
    let per_chunk = triangles.div_ceil(chunks);
    let parts = crate::parallel::run_chunks(chunks, |c| {
        let own = c * per_chunk..((c + 1) * per_chunk).min(triangles);
        let listed = chunk_triangles(mesh, &weld.class, &fans, own.clone());
        let corners = mikk::corner_tangents(mesh, Some(&listed), &weld, false);
        // The own triangles are consecutive among the listed ones, which keep mesh order.
        let first = listed.partition_point(|&t| (t as usize) < own.start);
        (corners, first * 3..(first + own.len()) * 3)
    });
    let mut all = CornerTangents { of_corner: Vec::with_capacity(mesh.indices.len()), values: Vec::new() };
    for (part, own) in &parts {
        all.extend_from(part, own.clone());
    }
    all
}

/// The triangles MikkTSpace must see to give the `own` run's corners their whole-mesh tangents, in
/// mesh order.
///
/// That is the own triangles, every triangle sharing a welded vertex with them (a corner's tangent
/// averages its fan), and, closed under repetition, every triangle sharing a welded vertex with a
/// listed triangle that [`may_group_with_any`]: such a triangle takes its handedness from whichever
/// fan reaches it first, possibly one around a vertex no own triangle has, and its handedness
/// decides where the fans around its other vertices are cut.
fn chunk_triangles(mesh: &Mesh, welded: &[u32], fans: &Fans, own: std::ops::Range<usize>) -> Vec<u32> {
    let triangles = mesh.indices.len() / 3;
    let mut listed = vec![false; triangles];
    let mut touched = vec![false; fans.start.len() - 1];
    let mut pending = Vec::new();
    let touch = |t: usize, touched: &mut Vec<bool>, pending: &mut Vec<u32>| {
        for &v in &mesh.indices[t * 3..t * 3 + 3] {
            let w = welded[v as usize];
            if !std::mem::replace(&mut touched[w as usize], true) {
                pending.push(w);
            }
        }
    };
    for t in own {
        listed[t] = true;
        touch(t, &mut touched, &mut pending);
    }
    while let Some(w) = pending.pop() {
        for &t in fans.of(w) {
            let t = t as usize;
            if !std::mem::replace(&mut listed[t], true) && fans.group_with_any[t] {
                touch(t, &mut touched, &mut pending);
            }
        }
    }
    // Original order is kept, so MikkTSpace meets each fan's triangles in the order a
    // whole-mesh run does and sums them in that order.
    (0..triangles).filter(|&t| listed[t]).map(|t| t as u32).collect()
}

/// The triangles around each welded vertex (compressed rows), and which triangles
/// [`may_group_with_any`].
struct Fans {
    start: Vec<u32>,
    triangles: Vec<u32>,
    group_with_any: Vec<bool>,
}

impl Fans {
    fn new(mesh: &Mesh, weld: &mikk::Weld) -> Self {
        let (welded, welded_count) = (&weld.class, weld.count);
        let mut start = vec![0u32; welded_count + 1];
        for &v in &mesh.indices {
            start[welded[v as usize] as usize + 1] += 1;
        }
        for i in 0..welded_count {
            start[i + 1] += start[i];
        }
        let mut next = start.clone();
        let mut triangles = vec![0u32; mesh.indices.len()];
        for (corner, &v) in mesh.indices.iter().enumerate() {
            let w = welded[v as usize] as usize;
            triangles[next[w] as usize] = (corner / 3) as u32;
            next[w] += 1;
        }
        let group_with_any = (0..mesh.indices.len() / 3).map(|t| may_group_with_any(mesh, t)).collect();
        Fans { start, triangles, group_with_any }
    }

    fn of(&self, welded: u32) -> &[u32] {
        &self.triangles[self.start[welded as usize] as usize..self.start[welded as usize + 1] as usize]
    }
}

/// Whether MikkTSpace may find no tangent direction of its own in triangle `t` (no UV area, or a
/// UV gradient that vanishes) and "group it with any" neighbour. A superset of MikkTSpace's test
/// (which compares with `f32::MIN_POSITIVE`): a false positive only borrows a few more triangles,
/// a false negative would change a tangent.
fn may_group_with_any(mesh: &Mesh, t: usize) -> bool {
    let [i0, i1, i2] = [0, 1, 2].map(|k| mesh.indices[t * 3 + k] as usize);
    let uv = [i0, i1, i2].map(|i| Vec2::from(mikk_uv(mesh.uvs[i])));
    let (d0, d1) = (uv[1] - uv[0], uv[2] - uv[0]);
    let (e0, e1) = (mesh.positions[i1] - mesh.positions[i0], mesh.positions[i2] - mesh.positions[i0]);
    let s_dir = d1.y * e0 - d0.y * e1;
    let t_dir = -d1.x * e0 + d0.x * e1;
    // NaN counts as vanishing too.
    let vanishes = |x: f32, scale: f32| x.abs().partial_cmp(&(1e-4 * scale)) != Some(std::cmp::Ordering::Greater);
    vanishes(d0.x * d1.y - d0.y * d1.x, (d0.x * d1.y).abs() + (d0.y * d1.x).abs())
        || vanishes(s_dir.length(), d1.y.abs() * e0.length() + d0.y.abs() * e1.length())
        || vanishes(t_dir.length(), d1.x.abs() * e0.length() + d0.x.abs() * e1.length())
}

#[cfg(test)]
mod tests {
    use glam::{Vec2, Vec3};

    use super::*;
    use crate::primitives;
    use crate::tangents::tests::mirror_seam;
    use crate::tangents::{TangentMethod, generate_tangents_with_threads};

    /// A mesh big enough to be split, with mirror seams (so vertices split), flat spots and
    /// duplicated vertices that MikkTSpace welds by value though their indices differ.
    fn awkward_big_mesh() -> Mesh {
        let mut mesh = primitives::torus(2.0, 0.7, 200, 100);
        assert!(mesh.indices.len() / 3 >= 2 * PARALLEL_MIN_TRIANGLES);
        for uv in &mut mesh.uvs {
            // Folding u about 0.5 mirrors half of the torus: a handedness seam all around.
            uv.x = 0.5 - (uv.x - 0.5).abs();
        }
        // A deterministic jitter breaks the torus's symmetry, under which a half fan and a whole
        // one would give the same direction and hide a wrong split.
        for (i, p) in mesh.positions.iter_mut().enumerate() {
            let h = (i as u32).wrapping_mul(2_654_435_761);
            let jitter = Vec3::new((h & 255) as f32, ((h >> 8) & 255) as f32, ((h >> 16) & 255) as f32);
            *p += (jitter / 255.0 - 0.5) * 0.01;
        }
        // Every 97th triangle gets a fresh copy of its first corner (same values, new index).
        for t in (0..mesh.indices.len() / 3).step_by(97) {
            let v = mesh.indices[t * 3] as usize;
            mesh.positions.push(mesh.positions[v]);
            mesh.normals.push(mesh.normals[v]);
            mesh.uvs.push(mesh.uvs[v]);
            mesh.indices[t * 3] = (mesh.positions.len() - 1) as u32;
        }
        mesh
    }

    #[test]
    fn threaded_mikktspace_equals_the_single_threaded_run() {
        let source = awkward_big_mesh();
        let mut single = source.clone();
        generate_tangents_with_threads(&mut single, TangentMethod::MikkTSpace, 1).unwrap();
        assert!(single.vertex_count() > source.vertex_count(), "the seam split vertices");
        for threads in [2, 3, 8] {
            let mut split = source.clone();
            generate_tangents_with_threads(&mut split, TangentMethod::MikkTSpace, threads).unwrap();
            assert_eq!(split.indices, single.indices, "{threads} threads: same vertex splits");
            assert_eq!(split.positions, single.positions);
            // Each vertex's fan is summed in the same order whichever thread holds it: bit for bit.
            for (i, (a, b)) in split.tangents.iter().zip(&single.tangents).enumerate() {
                let bits = |t: &glam::Vec4| t.to_array().map(f32::to_bits);
                assert_eq!(bits(a), bits(b), "{threads} threads: vertex {i}: {a:?} vs {b:?}");
            }
        }
    }

    #[test]
    fn a_chunk_that_misses_a_vertex_fan_would_be_caught() {
        // The comparison above is only worth something if cutting a fan changes the answer:
        // run one chunk's triangles alone, without the neighbours it borrows, and check that its
        // boundary corners then differ from the whole-mesh run.
        let mesh = awkward_big_mesh();
        let whole = corner_tangents(&mesh, 1).to_options();
        let half = mesh.indices.len() / 6;
        let listed: Vec<u32> = (0..half as u32).collect();
        let corners = mikk::corner_tangents(&mesh, Some(&listed), &mikk::weld(&mesh), false).to_options();
        let differing = corners
            .iter()
            .zip(&whole)
            .filter(|(a, b)| match (a, b) {
                (Some(a), Some(b)) => (*a - *b).abs().max_element() > 1e-6,
                _ => true,
            })
            .count();
        assert!(differing > 10, "only {differing} corners changed");
    }

    /// MikkTSpace welds corners with equal position, normal and UV as it sees them; IEEE equality,
    /// so −0 and +0 weld.
    fn welds(mesh: &Mesh, a: usize, b: usize) -> bool {
        mesh.positions[a] == mesh.positions[b]
            && mesh.normals[a] == mesh.normals[b]
            && mikk_uv(mesh.uvs[a]) == mikk_uv(mesh.uvs[b])
    }

    /// The triangles a run of `own` triangles needs, by the rule written out plainly and checked
    /// pair by pair: a triangle is needed if it shares a welded corner with an own triangle, or
    /// with a needed triangle that has no UV area (MikkTSpace lets the first fan that reaches
    /// such a triangle choose its handedness, and that handedness cuts the fans around its other
    /// corners).
    fn brute_force_fan_set(mesh: &Mesh, own: std::ops::Range<usize>) -> Vec<u32> {
        let n = mesh.indices.len() / 3;
        let corner = |t: usize, k: usize| mesh.indices[t * 3 + k] as usize;
        let shares = |a: usize, b: usize| (0..3).any(|i| (0..3).any(|j| welds(mesh, corner(a, i), corner(b, j))));
        let no_uv_area = |t: usize| {
            let [a, b, c] = [0, 1, 2].map(|k| mesh.uvs[corner(t, k)].as_dvec2());
            (b - a).perp_dot(c - a) == 0.0
        };
        let mut needed: Vec<bool> = (0..n).map(|t| own.contains(&t)).collect();
        loop {
            let sources: Vec<usize> = (0..n).filter(|&t| own.contains(&t) || (needed[t] && no_uv_area(t))).collect();
            let next: Vec<bool> = (0..n).map(|t| needed[t] || sources.iter().any(|&s| shares(s, t))).collect();
            if next == needed {
                break;
            }
            needed = next;
        }
        (0..n).filter(|&t| needed[t]).map(|t| t as u32).collect()
    }

    fn mesh_of(positions: Vec<Vec3>, normals: Vec<Vec3>, uvs: Vec<Vec2>, indices: Vec<u32>) -> Mesh {
        Mesh { positions, normals, uvs, tangents: Vec::new(), indices, optional: Default::default() }
    }

    /// An open fan around A whose middle triangle (A, B, C) has collinear UVs, linked around C by
    /// a second such triangle to a mirrored triangle that comes first and touches neither A nor B.
    /// In a whole-mesh run that mirrored triangle gives both links its handedness, which cuts the
    /// fan at A; a run of triangle 2 alone that borrows only A's and B's fans joins it instead.
    fn group_with_any_chain() -> Mesh {
        let p = |x: f32, y: f32| Vec3::new(x, y, 0.0);
        let positions =
            vec![p(0.0, 0.0), p(1.0, 0.0), p(0.0, 1.0), p(1.0, 1.0), p(0.5, 2.0), p(0.5, -1.0), p(-1.0, 0.5)];
        let uv = Vec2::new;
        let uvs =
            vec![uv(0.0, 0.0), uv(1.0, 0.0), uv(2.0, 0.0), uv(3.0, 0.0), uv(2.5, 1.0), uv(0.5, 1.0), uv(-0.5, -1.0)];
        let [a, b, c, d, e, f, g] = [0, 1, 2, 3, 4, 5, 6];
        mesh_of(positions, vec![Vec3::Z; 7], uvs, vec![c, d, e, c, b, d, a, f, b, a, b, c, a, c, g])
    }

    /// A vertex shared by 24 triangles on a bumpy cone, its fan cut twice: by a UV seam at angle 0
    /// (the ring vertex there has two copies, u = 0 and u = 1) and by a mirror at angle π (u runs
    /// back), so three ways of grouping meet at the apex. One ring vertex takes the apex's UV,
    /// leaving its two triangles without UV area; one extra triangle repeats a position (zero
    /// area); one ring vertex has a copy with equal values under a new index, welded by value.
    fn split_fan() -> Mesh {
        let ring = 24;
        let mut positions = vec![Vec3::new(0.0, 0.0, 1.0)];
        let mut uvs = vec![Vec2::new(0.5, 0.0)];
        for k in 0..=ring {
            let angle = k as f32 / ring as f32 * std::f32::consts::TAU;
            let r = 1.0 + 0.3 * (3.0 * angle).sin();
            positions.push(Vec3::new(r * angle.cos(), r * angle.sin(), 0.2 * (5.0 * angle).cos()));
            let u = if k <= ring / 2 { k as f32 / ring as f32 } else { (ring - k) as f32 / ring as f32 };
            uvs.push(Vec2::new(if k == ring { 1.0 } else { u * 2.0 }, 0.8 + 0.2 * r));
        }
        uvs[7] = uvs[0];
        let normals = positions.iter().map(|p| (*p + Vec3::new(0.0, 0.0, 2.0)).normalize()).collect();
        let mut indices: Vec<u32> = (0..ring as u32).flat_map(|k| [0, k + 1, k + 2]).collect();
        let mut mesh = mesh_of(positions, normals, uvs, Vec::new());
        // The copy of ring vertex 10.
        mesh.positions.push(mesh.positions[10]);
        mesh.normals.push(mesh.normals[10]);
        mesh.uvs.push(mesh.uvs[10]);
        let copy = (mesh.positions.len() - 1) as u32;
        indices[9 * 3 + 2] = copy;
        // Zero area: vertex 16's position twice.
        indices.extend([0, 16, 16]);
        mesh.indices = indices;
        mesh
    }

    /// A jittered, non-planar grid with a mirror fold in u, −0 against +0 in one copied vertex, a
    /// quad whose four UVs are equal, a strip of UV-collinear triangles and a triangle with a
    /// repeated corner.
    fn awkward_small_grid() -> Mesh {
        let (w, h) = (8usize, 6usize);
        let mut mesh = mesh_of(Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for y in 0..=h {
            for x in 0..=w {
                let i = (y * (w + 1) + x) as u32;
                let jitter = (i.wrapping_mul(2_654_435_761) >> 8) as f32 / (1u32 << 24) as f32 - 0.5;
                let (fx, fy) = (x as f32 + 0.3 * jitter, y as f32 - 0.2 * jitter);
                mesh.positions.push(Vec3::new(fx, fy, 0.3 * (fx * 0.7).sin() * fy.cos()));
                mesh.normals.push(Vec3::new(-0.2 * fx.cos(), 0.1 * fy.sin(), 1.0).normalize());
                let u = x as f32 / w as f32;
                mesh.uvs.push(Vec2::new(0.5 - (u - 0.5).abs(), y as f32 / h as f32 + 0.05 * jitter));
            }
        }
        let at = |x: usize, y: usize| (y * (w + 1) + x) as u32;
        for y in 0..h {
            for x in 0..w {
                let (a, b, c, d) = (at(x, y), at(x + 1, y), at(x + 1, y + 1), at(x, y + 1));
                mesh.indices.extend([a, b, c, a, c, d]);
            }
        }
        for v in [at(2, 2), at(3, 2), at(3, 3), at(2, 3)] {
            mesh.uvs[v as usize] = Vec2::new(0.25, 0.5);
        }
        for x in 0..=w {
            // Row 5's UVs on one line with row 4's, offset along it: collinear UV triangles.
            let below = mesh.uvs[at(x, 4) as usize];
            mesh.uvs[at(x, 5) as usize] = Vec2::new(below.x, 4.0 / 6.0);
            mesh.uvs[at(x, 4) as usize].y = 4.0 / 6.0;
        }
        mesh.positions[at(5, 1) as usize].z = 0.0;
        let v = at(5, 1) as usize;
        mesh.positions.push(Vec3::new(mesh.positions[v].x, mesh.positions[v].y, -0.0));
        mesh.normals.push(mesh.normals[v]);
        mesh.uvs.push(mesh.uvs[v]);
        let copy = (mesh.positions.len() - 1) as u32;
        let corner = mesh.indices.iter().position(|&i| i == at(5, 1)).unwrap();
        mesh.indices[corner] = copy;
        mesh.indices.extend([at(6, 3), at(6, 3), at(7, 4)]);
        mesh
    }

    fn small_meshes() -> [(&'static str, Mesh); 4] {
        [
            ("group-with-any chain", group_with_any_chain()),
            ("split fan", split_fan()),
            ("awkward grid", awkward_small_grid()),
            ("mirror seam", mirror_seam()),
        ]
    }

    fn own_runs(triangles: usize) -> impl Iterator<Item = std::ops::Range<usize>> {
        let step = triangles.div_ceil(24).max(1);
        (0..triangles).step_by(step).flat_map(move |a| (a + 1..=triangles).step_by(step).map(move |b| a..b))
    }

    #[test]
    fn borrowed_neighbours_are_exactly_the_brute_force_fan_set() {
        for (name, mesh) in small_meshes() {
            let weld = mikk::weld(&mesh);
            let fans = Fans::new(&mesh, &weld);
            let mut grew = false;
            for own in own_runs(mesh.indices.len() / 3) {
                let listed = chunk_triangles(&mesh, &weld.class, &fans, own.clone());
                assert_eq!(listed, brute_force_fan_set(&mesh, own.clone()), "{name}, own {own:?}");
                grew |= listed.len() > own.len();
            }
            assert!(grew, "{name}: no run borrowed anything");
        }
        // The chain reaches past A's and B's fans: triangle 0 touches neither.
        let chain = group_with_any_chain();
        assert_eq!(brute_force_fan_set(&chain, 2..3), vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn a_run_with_its_borrowed_neighbours_gives_its_corners_the_whole_mesh_tangents() {
        for (name, mesh) in small_meshes() {
            let whole = corner_tangents(&mesh, 1).to_options();
            let weld = mikk::weld(&mesh);
            let fans = Fans::new(&mesh, &weld);
            for own in own_runs(mesh.indices.len() / 3) {
                let listed = chunk_triangles(&mesh, &weld.class, &fans, own.clone());
                let corners = mikk::corner_tangents(&mesh, Some(&listed), &weld, false).to_options();
                for (local, &t) in listed.iter().enumerate() {
                    let t = t as usize;
                    if own.contains(&t) {
                        for k in 0..3 {
                            assert_eq!(
                                corners[local * 3 + k],
                                whole[t * 3 + k],
                                "{name}, own {own:?}: triangle {t} corner {k}"
                            );
                        }
                    }
                }
            }
        }
    }
}
