//! Per-vertex tangent generation: MikkTSpace (the default, what normal-map bakers assume) and the
//! per-triangle accumulation of the thesis's equation 23, both producing tangents in the crate's
//! convention (xyz along +u, bitangent = cross(n, t.xyz) · w pointing up the image).

use glam::{Vec2, Vec3, Vec4};

use crate::{Mesh, MeshError};

mod mikk;
#[cfg(any(test, feature = "bevy-reference"))]
pub mod reference;

use mikk::mikk_uv;

/// MikkTSpace's tangent for each corner (xyz, and w = +1 where the UVs are not mirrored, −1
/// where they are), as an index into a table of values: the corners of one vertex group share an
/// entry, so the per-corner list costs 4 bytes a corner instead of a value each.
#[derive(Clone, Debug, Default)]
pub(crate) struct CornerTangents {
    /// Per corner, its entry in `values`, or [`CornerTangents::NONE`] where MikkTSpace gives none
    /// (a degenerate triangle with no healthy neighbour, or a corner nothing reached).
    pub(crate) of_corner: Vec<u32>,
    pub(crate) values: Vec<Vec4>,
}

impl CornerTangents {
    pub(crate) const NONE: u32 = u32::MAX;

    /// `corners` corners, none with a tangent yet.
    pub(crate) fn empty(corners: usize) -> Self {
        CornerTangents { of_corner: vec![Self::NONE; corners], values: Vec::new() }
    }

    #[cfg(test)]
    pub(crate) fn get(&self, corner: usize) -> Option<Vec4> {
        self.values.get(self.of_corner[corner] as usize).copied()
    }

    #[cfg(test)]
    pub(crate) fn to_options(&self) -> Vec<Option<Vec4>> {
        (0..self.of_corner.len()).map(|c| self.get(c)).collect()
    }

    /// Gives `corner` the tangent `value` as a new entry.
    pub(crate) fn set(&mut self, corner: usize, value: Vec4) {
        self.of_corner[corner] = self.values.len() as u32;
        self.values.push(value);
    }

    /// Appends the tangents of `part`'s corners `range` (an own run of a threaded split).
    fn extend_from(&mut self, part: &CornerTangents, corners: std::ops::Range<usize>) {
        let offset = self.values.len() as u32;
        self.of_corner.extend(part.of_corner[corners].iter().map(|&i| if i == Self::NONE { i } else { i + offset }));
        self.values.extend_from_slice(&part.values);
    }
}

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
fn orthogonalise_four(four: &[(Vec3, Vec4)], out: &mut [Vec4; 4]) {
    // (x, y, z) lanes of four vectors, normalised or zero as `Vec3::normalize_or_zero` does.
    struct Lanes([Vec4; 3]);
    impl Lanes {
        fn dot(&self, b: &Lanes) -> Vec4 {
            self.0[0] * b.0[0] + self.0[1] * b.0[1] + self.0[2] * b.0[2]
        }
        fn scaled(&self, k: Vec4) -> Lanes {
            Lanes(self.0.map(|c| c * k))
        }
        fn normalize_or_zero(&self) -> Lanes {
            let rcp = Vec4::ONE / self.dot(self).sqrt();
            let keep = rcp.is_finite_mask() & rcp.cmpgt(Vec4::ZERO);
            Lanes(self.0.map(|c| Vec4::select(keep, c * rcp, Vec4::ZERO)))
        }
    }
    {
        // Component c of input i at [c][i]; lanes past the inputs stay zero.
        let mut columns = [[0.0f32; 4]; 6];
        for (i, (n, t)) in four.iter().enumerate() {
            (columns[0][i], columns[1][i], columns[2][i]) = (n.x, n.y, n.z);
            (columns[3][i], columns[4][i], columns[5][i]) = (t.x, t.y, t.z);
        }
        let lane = |c: usize| Vec4::from_array(columns[c]);
        let n = Lanes([lane(0), lane(1), lane(2)]).normalize_or_zero();
        let t_hat = Lanes([lane(3), lane(4), lane(5)]).normalize_or_zero();
        let d = n.dot(&t_hat);
        let t_perp = Lanes([0, 1, 2].map(|c| t_hat.0[c] - n.0[c] * d));
        let length_squared = t_perp.dot(&t_perp);
        let unit = t_perp.scaled(Vec4::ONE / length_squared.sqrt());
        for (i, &(normal, t)) in four.iter().enumerate() {
            let n_zero = n.0.iter().all(|c| c[i] == 0.0);
            let finite = t_perp.0.iter().all(|c| c[i].is_finite());
            out[i] = if n_zero || !finite || length_squared[i] < 1e-8 {
                orthogonalise(normal, t.truncate(), t.w)
            } else {
                Vec4::new(unit.0[0][i], unit.0[1][i], unit.0[2][i], if t.w < 0.0 { -1.0 } else { 1.0 })
            };
        }
    }
}

/// Gram–Schmidt `t` against `n`, falling back when `t` carries no direction off the normal.
fn orthogonalise(n: Vec3, t: Vec3, w: f32) -> Vec4 {
    let n = n.normalize_or_zero();
    // Normalising first makes the "parallel to n" test independent of the mesh's scale.
    let t_hat = t.normalize_or_zero();
    let t_perp = t_hat - n * n.dot(t_hat);
    if n == Vec3::ZERO || !t_perp.is_finite() || t_perp.length_squared() < 1e-8 {
        return orthonormal_fallback(n);
    }
    t_perp.normalize().extend(if w < 0.0 { -1.0 } else { 1.0 })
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
/// UV area, the fans that decide its handedness; see `chunk_triangles`). The result equals the
/// single-threaded one (MikkTSpace's tangent at a vertex depends only on the triangles around it;
/// the tests compare the two).
pub fn generate_tangents_with_threads(mesh: &mut Mesh, method: TangentMethod, threads: usize) -> Result<(), MeshError> {
    check_inputs(mesh)?;
    match method {
        TangentMethod::MikkTSpace => mikktspace(mesh, threads),
        TangentMethod::PerTriangle => mesh.tangents = per_triangle(mesh),
    }
    Ok(())
}

/// Tangents are about to be replaced, so their length is not checked.
fn check_inputs(mesh: &Mesh) -> Result<(), MeshError> {
    mesh.check_layout(false)
}

/// UV with v turned to point up the image, so +V is the bitangent direction of the convention.
fn uv_up(uv: Vec2) -> Vec2 {
    Vec2::new(uv.x, -uv.y)
}

/// Equation 23 accumulated per vertex; expects validated input.
fn per_triangle(mesh: &Mesh) -> Vec<Vec4> {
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

/// Two corner tangents this close are the same tangent (MikkTSpace gives bitwise-equal results
/// within one vertex group, so only genuinely different groups exceed it).
fn same_tangent(a: Vec4, b: Vec4) -> bool {
    a.w == b.w && a.truncate().abs_diff_eq(b.truncate(), 1e-5)
}

/// MikkTSpace's tangent for every corner, as [`mikk::corner_tangents`] gives it.
fn corner_tangents(mesh: &Mesh, threads: usize) -> CornerTangents {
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

fn mikktspace(mesh: &mut Mesh, threads: usize) {
    let corners = corner_tangents(mesh, threads);
    split_vertices(mesh, &corners);
}

/// Gives each vertex the tangent of its corners, after [`orthogonalise`] against its normal, and
/// splits it where its corners disagree.
fn split_vertices(mesh: &mut Mesh, corners: &CornerTangents) {
    const NONE: u32 = u32::MAX;
    let original = mesh.positions.len();
    let mut tangents = vec![Vec4::ZERO; original];
    // The entry of MikkTSpace's values each vertex (and then each copy) took its value from,
    // before orthogonalising: the corners of one group share an entry, so most corners are
    // settled by comparing two indices, and a value is read only where they differ.
    let mut entry_of = vec![CornerTangents::NONE; original];
    // The copies made of each original vertex, oldest first, as lists threaded through
    // `next_copy` (one entry per copy): no allocation per vertex, and none at all until a
    // vertex splits.
    let (mut first_copy, mut last_copy): (Vec<u32>, Vec<u32>) = (Vec::new(), Vec::new());
    let mut next_copy: Vec<u32> = Vec::new();
    let mut split_from: Vec<usize> = Vec::new();
    let value = |entry: u32| corners.values[entry as usize];
    // First the corners whose tangent must be orthogonalised (a vertex's first, and any whose value
    // differs from that one's), then all of those at once, then the splitting, in corner order.
    let mut jobs: Vec<(u32, bool)> = Vec::with_capacity(original);
    for (corner, &entry) in corners.of_corner.iter().enumerate() {
        // A corner MikkTSpace left without a value takes whatever its vertex gets from the others.
        if entry == CornerTangents::NONE {
            continue;
        }
        let v = mesh.indices[corner] as usize;
        let first = entry_of[v] == CornerTangents::NONE;
        if first {
            entry_of[v] = entry;
        } else if entry_of[v] == entry || value(entry_of[v]) == value(entry) {
            continue;
        }
        jobs.push((corner as u32, first));
    }
    let entry_at = |corner: u32| corners.of_corner[corner as usize];
    let (mut inputs, mut orthogonal) = ([(Vec3::ZERO, Vec4::ZERO); 4], [Vec4::ZERO; 4]);
    for four in jobs.chunks(4) {
        for (input, &(c, _)) in inputs.iter_mut().zip(four) {
            *input = (mesh.normals[mesh.indices[c as usize] as usize], value(entry_at(c)));
        }
        orthogonalise_four(&inputs[..four.len()], &mut orthogonal);
        for (&(corner, first), &tangent) in four.iter().zip(&orthogonal) {
            let v = mesh.indices[corner as usize] as usize;
            if first {
                tangents[v] = tangent;
                continue;
            }
            if same_tangent(tangents[v], tangent) {
                continue;
            }
            let (entry, raw) = (entry_at(corner), value(entry_at(corner)));
            if first_copy.is_empty() {
                (first_copy, last_copy) = (vec![NONE; original], vec![NONE; original]);
            }
            let mut copy = first_copy[v];
            while copy != NONE
                && value(entry_of[copy as usize]) != raw
                && !same_tangent(tangents[copy as usize], tangent)
            {
                copy = next_copy[copy as usize - original];
            }
            if copy == NONE {
                copy = tangents.len() as u32;
                tangents.push(tangent);
                entry_of.push(entry);
                split_from.push(v);
                next_copy.push(NONE);
                match last_copy[v] {
                    NONE => first_copy[v] = copy,
                    last => next_copy[last as usize - original] = copy,
                }
                last_copy[v] = copy;
            }
            mesh.indices[corner as usize] = copy;
        }
    }
    for (v, tangent) in tangents.iter_mut().enumerate().take(original) {
        if entry_of[v] == CornerTangents::NONE {
            *tangent = orthonormal_fallback(mesh.normals[v]);
        }
    }
    for &v in &split_from {
        mesh.positions.push(mesh.positions[v]);
        mesh.normals.push(mesh.normals[v]);
        mesh.uvs.push(mesh.uvs[v]);
    }
    mesh.optional.push_copies(&split_from);
    mesh.tangents = tangents;
}

#[cfg(test)]
mod tests {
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
    fn fallback_is_unit_and_perpendicular_even_for_bad_normals() {
        for n in [Vec3::Z, Vec3::new(0.3, -2.0, 0.1), Vec3::ZERO, Vec3::NAN] {
            let t = orthonormal_fallback(n);
            assert!(t.is_finite());
            assert!((t.truncate().length() - 1.0).abs() < 1e-6);
            assert!(t.truncate().dot(n.normalize_or_zero()).abs() < 1e-6);
            assert_eq!(t.w, 1.0);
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
    fn mirror_seam() -> Mesh {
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
            let worst = split
                .tangents
                .iter()
                .zip(&single.tangents)
                .map(|(a, b)| {
                    assert_eq!(a.w, b.w);
                    (*a - *b).abs().max_element()
                })
                .fold(0.0f32, f32::max);
            assert!(worst <= 1e-6, "{threads} threads: tangents differ by {worst}");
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
