//! Relief's own implementation of Mikkelsen's MikkTSpace, written from the algorithm's
//! description (his thesis and the behaviour of the reference implementation) to give the same
//! per-corner tangents as `bevy_mikktspace` at several times its speed.
//!
//! The steps are the reference's: weld corners with equal position, normal and UV; give every
//! non-degenerate triangle its first-order tangent and bitangent; join triangles across shared
//! edges; grow, around each welded vertex, groups of triangles of one handedness; average each
//! group's tangents, weighted by the corner angle; let triangles whose positions coincide borrow
//! from a neighbour. What differs is the structure: welding by hashing (through a table, or for
//! large meshes by sorting the hashes) instead of spatial partitioning, adjacency in flat
//! compressed rows instead of a sorted edge list, each corner's
//! projected tangent and angle computed in the one pass over the triangles (a triangle's three
//! corners side by side in packed lanes) rather than per group member, fans walked over compact
//! arrays, no per-corner callbacks and no allocation per group, a group's average computed once
//! when (as almost always) every member shares it, and corner results stored once per group.
//!
//! Every floating-point expression that reaches a result is evaluated in the reference's order,
//! with `f32` throughout and the angle with the bits of `f64::acos` (`acos.rs`), so results are
//! bitwise equal where the two see the same representative values (welded values differ at most in
//! the sign of a zero). The packed lanes are `super::lanes`'s. The module owns only the per-corner
//! computation, with its welding in `weld.rs`; splitting vertices (`super::split`) and the
//! orthogonalisation (`super::orthogonal`) are the parent's.

use glam::Vec4;

use super::corners::{CornerTangents, NONE};
use super::lanes::{Lanes, V3};
use crate::Mesh;

mod acos;
mod legacy;
mod weld;

pub(crate) use weld::{Weld, weld};

/// Marks an edge entry whose edge runs from the lower welded id to the higher one.
const RISING: u32 = 1 << 31;

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn dot(a: V3, b: V3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn scale(k: f32, a: V3) -> V3 {
    [k * a[0], k * a[1], k * a[2]]
}

/// The reference's test for "not zero": subnormals count as zero.
fn not_zero(x: f32) -> bool {
    x.abs() > f32::MIN_POSITIVE
}

/// Scales by the reciprocal of the length (not a division per component, which rounds
/// differently) unless every component is zero or subnormal.
fn normalized_unless_tiny(a: V3) -> V3 {
    if not_zero(a[0]) || not_zero(a[1]) || not_zero(a[2]) { scale(dot(a, a).sqrt().recip(), a) } else { a }
}

/// The UV as MikkTSpace must see it: v flipped, so its bitangent (+v) points up the image.
pub(crate) fn mikk_uv(uv: glam::Vec2) -> [f32; 2] {
    [uv.x, 1.0 - uv.y]
}

/// What the fan walk reads of a triangle, in a byte: bit k, corner k already belongs to a group;
/// then whether it groups with any and whether it preserves orientation (which the walk sets for a
/// triangle that groups with any). With the welded ids and the neighbours, a fan is walked over
/// compact arrays only.
const ANY: u8 = 1 << 3;
const PRESERVING: u8 = 1 << 4;
const ASSIGNED: u8 = 0b111;

/// A triangle whose positions are pairwise distinct.
#[derive(Clone, Copy)]
struct Triangle {
    /// Mesh vertex of each corner.
    vertex: [u32; 3],
    /// Welded id of each corner (pairwise distinct, since positions are).
    welded: [u32; 3],
    /// Position among the triangles given, whose three output slots start at 3 × `local`.
    local: u32,
    /// The UVs wind counter-clockwise; for a triangle that groups with any, the first group
    /// to reach it decides.
    preserving: bool,
    /// No tangent direction of its own (no UV area or a vanishing gradient): it joins whatever
    /// group reaches it and contributes nothing to the average.
    group_with_any: bool,
}

/// Which of a triangle's corners, with welded ids `welded`, is welded vertex `vertex`.
fn corner_of(welded: [u32; 3], vertex: u32) -> usize {
    debug_assert!(welded.contains(&vertex), "a fan reached a triangle without its vertex");
    if welded[0] == vertex {
        0
    } else if welded[1] == vertex {
        1
    } else {
        2
    }
}

/// What a corner of a healthy triangle brings to the group around its vertex, in that vertex's
/// tangent plane (its own normal, as the reference takes it): the triangle's tangent and
/// bitangent projected and normalised, and the corner's angle between its projected edges.
///
/// Computed for every corner in one pass over the triangles, where a triangle's positions and
/// normals are at hand once for its three corners, rather than per group member, where each member
/// is a fetch from elsewhere in the mesh. Left zero on a triangle that groups with any: nothing
/// reads them there. Kept to these 28 bytes: on a 2M-triangle mesh the array is 170 MB, and
/// first touching fresh memory is much of its cost.
#[derive(Clone, Copy, Default)]
struct Corner {
    s: V3,
    t: V3,
    angle: f32,
}

/// [`Corner`]s of a healthy triangle whose corners lie at `p` with normals `n`, with unit
/// first-order tangent `s` (along +u) and bitangent `t` (along +v), both negated where its UVs are
/// mirrored.
fn corners(tri: &Triangle, [s, t]: [V3; 2], p: [V3; 3], n: [V3; 3]) -> [Corner; 3] {
    let mut out = [Corner::default(); 3];
    if tri.group_with_any {
        return out;
    }
    let n = Lanes::of(n);
    // Corner k's edges run to corners k + 1 and k + 2.
    let here = Lanes::of(p);
    let e0 = here.rotated::<1>().sub(here).project(n).normalized_unless_tiny();
    let e1 = here.rotated::<2>().sub(here).project(n).normalized_unless_tiny();
    let cos = e0.dot(e1);
    let s = Lanes::splat(s).project(n).normalized_unless_tiny();
    let t = Lanes::splat(t).project(n).normalized_unless_tiny();
    for (k, corner) in out.iter_mut().enumerate() {
        let cos = cos[k].clamp(-1.0, 1.0);
        // The cosine for now: `prepare` turns every corner's into its angle in one pass.
        (corner.s, corner.t, corner.angle) = (s.lane(k), t.lane(k), cos);
    }
    out
}

/// The triangle with corners `vertex` and, `with_corners`, its [`Corner`]s, or `None` where two of
/// its positions coincide.
fn triangle(
    mesh: &Mesh,
    vertex: [u32; 3],
    welded: [u32; 3],
    local: u32,
    with_corners: bool,
) -> Option<(Triangle, [Corner; 3])> {
    // Arrays are built element by element here and below: `[T; N]::map` with a closure that may
    // panic (an index) was left as an out-of-line call, a tenth of a whole run.
    let p =
        [mesh.positions[vertex[0] as usize], mesh.positions[vertex[1] as usize], mesh.positions[vertex[2] as usize]];
    if p[0] == p[1] || p[1] == p[2] || p[2] == p[0] {
        return None;
    }
    let p = [p[0].to_array(), p[1].to_array(), p[2].to_array()];
    let uv = [
        mikk_uv(mesh.uvs[vertex[0] as usize]),
        mikk_uv(mesh.uvs[vertex[1] as usize]),
        mikk_uv(mesh.uvs[vertex[2] as usize]),
    ];
    let d_uv = [[uv[1][0] - uv[0][0], uv[1][1] - uv[0][1]], [uv[2][0] - uv[0][0], uv[2][1] - uv[0][1]]];
    let d_p = [sub(p[1], p[0]), sub(p[2], p[0])];
    let signed_area = d_uv[0][0] * d_uv[1][1] - d_uv[0][1] * d_uv[1][0];
    let area = signed_area.abs();
    let s = sub(scale(d_uv[1][1], d_p[0]), scale(d_uv[0][1], d_p[1]));
    let t = add(scale(-d_uv[1][0], d_p[0]), scale(d_uv[0][0], d_p[1]));
    let preserving = signed_area > 0.0;
    let mut tri = Triangle { vertex, welded, local, preserving, group_with_any: true };
    let mut first_order = [[0.0; 3]; 2];
    if not_zero(area) {
        // A multiplication by ±1 rather than a negation, so a NaN keeps the reference's bits.
        let sign = if preserving { 1.0 } else { -1.0 };
        first_order = [scale(sign, normalized_unless_tiny(s)), scale(sign, normalized_unless_tiny(t))];
        let s_magnitude = dot(s, s).sqrt() / area;
        let t_magnitude = dot(t, t).sqrt() / area;
        tri.group_with_any = !(not_zero(s_magnitude) && not_zero(t_magnitude));
    }
    if !with_corners {
        return Some((tri, [Corner::default(); 3]));
    }
    let n = |k: usize| mesh.normals[vertex[k] as usize].to_array();
    Some((tri, corners(&tri, first_order, p, [n(0), n(1), n(2)])))
}

/// For each triangle edge (three per triangle, edge k from corner k to k + 1), the triangle across
/// it.
///
/// Edges are matched per unordered pair of welded ids, in triangle order: each edge not yet
/// matched takes the first later edge of the pair that runs the other way and is free too. That
/// is the reference's rule, so non-manifold edges and flipped triangles pair up as they do there.
///
/// With `names`, also the edges whose ends are both [`legacy::Names::late`], read from the rows
/// of the late vertices only.
fn neighbours(welded: &[[u32; 3]], welded_count: usize, names: Option<&legacy::Names>) -> (Vec<[u32; 3]>, Vec<u32>) {
    let mut start = vec![0u32; welded_count + 1];
    for w in welded {
        for k in 0..3 {
            start[w[k].min(w[(k + 1) % 3]) as usize + 1] += 1;
        }
    }
    for i in 0..welded_count {
        start[i + 1] += start[i];
    }
    // Per lower id: (higher id, edge number | RISING), in triangle order.
    let mut entries = vec![(0u32, 0u32); welded.len() * 3];
    let mut next = start.clone();
    for (t, w) in welded.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (w[k], w[(k + 1) % 3]);
            let (low, high, rising) = if a < b { (a, b, RISING) } else { (b, a, 0) };
            let at = &mut next[low as usize];
            entries[*at as usize] = (high, (t * 3 + k) as u32 | rising);
            *at += 1;
        }
    }
    let mut across = vec![[NONE; 3]; welded.len()];
    for row in start.windows(2) {
        let row = &entries[row[0] as usize..row[1] as usize];
        for (i, &(high, edge)) in row.iter().enumerate() {
            let (t, k) = (((edge & !RISING) / 3) as usize, ((edge & !RISING) % 3) as usize);
            if across[t][k] != NONE {
                continue;
            }
            for &(other_high, other) in &row[i + 1..] {
                if other_high != high || (other & RISING) == (edge & RISING) {
                    continue;
                }
                let (u, l) = (((other & !RISING) / 3) as usize, ((other & !RISING) % 3) as usize);
                if across[u][l] == NONE {
                    across[t][k] = u as u32;
                    across[u][l] = t as u32;
                    break;
                }
            }
        }
    }
    let mut candidates = Vec::new();
    if let Some(names) = names {
        // An edge between two late vertices lies in the row of its lower one, a late vertex too.
        for &low in names.late_ids() {
            let row = &entries[start[low as usize] as usize..start[low as usize + 1] as usize];
            candidates.extend(row.iter().filter(|&&(high, _)| names.late(high)).map(|&(_, edge)| edge & !RISING));
        }
    }
    (across, candidates)
}

/// The bounding box of some positions as the reference takes it, `f32::min` and `max` from the
/// first position on: NaN components are passed over, and a component is NaN only where every
/// one was. In packed lanes, which pass over NaN only when it is the first operand, so each
/// position goes first against the box so far.
struct Bounds {
    min: Vec4,
    max: Vec4,
    empty: bool,
}

impl Bounds {
    fn new() -> Self {
        Bounds { min: Vec4::INFINITY, max: Vec4::NEG_INFINITY, empty: true }
    }

    fn add(&mut self, p: glam::Vec3) {
        self.empty = false;
        let p = p.extend(0.0);
        self.min = p.min(self.min);
        self.max = p.max(self.max);
    }

    /// None where nothing was added. The sign of a zero bound may differ from a fold in another
    /// order; nothing the reference computes from the box tells them apart.
    fn get(&self) -> Option<([f32; 3], [f32; 3])> {
        if self.empty {
            return None;
        }
        let (min, max) = (self.min.truncate().to_array(), self.max.truncate().to_array());
        // Only a component that was NaN everywhere ends with its lower bound above its upper.
        let fix = |a: f32, b: f32, v: f32| if a > b { f32::NAN } else { v };
        Some((
            [fix(min[0], max[0], min[0]), fix(min[1], max[1], min[1]), fix(min[2], max[2], min[2])],
            [fix(min[0], max[0], max[0]), fix(min[1], max[1], max[1]), fix(min[2], max[2], max[2])],
        ))
    }
}

/// Scratch buffers reused by every group.
#[derive(Default)]
struct Scratch {
    stack: Vec<u32>,
    members: Vec<u32>,
}

/// The given triangles split into healthy and degenerate ones, the number of welded ids (the
/// weld's, plus one per corner that stands alone), and, with `names`, the bounds the edge-sort
/// quirk starts from.
struct Prepared {
    triangles: Vec<Triangle>,
    degenerate: Vec<legacy::Degenerate>,
    welded_count: usize,
    /// The healthy triangles' welded ids again, packed, for the passes that read nothing else.
    welded: Vec<[u32; 3]>,
    /// Three per healthy triangle (none without `with_corners`).
    corners: Vec<Corner>,
    names: Option<legacy::Names>,
}

fn prepare(mesh: &Mesh, listed: Option<&[u32]>, weld: &Weld, names: bool, with_corners: bool) -> Prepared {
    let count = listed.map_or(mesh.indices.len() / 3, <[u32]>::len);
    debug_assert!(count * 3 < RISING as usize, "edge numbers need their top bit free");
    // Ids past the weld's, one per corner, for corners that stand alone.
    let welded_count = if weld.alone.is_empty() { weld.count } else { weld.count + count * 3 };
    let mut triangles = Vec::with_capacity(count);
    let mut packed = Vec::with_capacity(count);
    let mut corner_data = Vec::with_capacity(count * 3);
    // The corners before `angled` hold their angle, the rest still their cosine. The arc cosines are
    // taken in blocks the compiler can pack (acos.rs): one at a time with the C library, a
    // corner's angle cost as much as the rest of its corner on a real mesh.
    let mut angled = 0;
    let mut degenerate = Vec::new();
    let mut bounds = Bounds::new();
    for local in 0..count {
        let t = listed.map_or(local, |l| l[local] as usize);
        let vertex = [mesh.indices[t * 3], mesh.indices[t * 3 + 1], mesh.indices[t * 3 + 2]];
        if names {
            for &v in &vertex {
                bounds.add(mesh.positions[v as usize]);
            }
        }
        let mut welded =
            [weld.class[vertex[0] as usize], weld.class[vertex[1] as usize], weld.class[vertex[2] as usize]];
        if !weld.alone.is_empty() {
            for k in 0..3 {
                if weld.alone[vertex[k] as usize] {
                    welded[k] = (weld.count + local * 3 + k) as u32;
                }
            }
        }
        match triangle(mesh, vertex, welded, local as u32, with_corners) {
            Some((tri, corners)) => {
                if with_corners {
                    corner_data.extend(corners);
                    // The angles a block at a time while the block is still in cache.
                    if corner_data.len() - angled >= acos::BLOCK {
                        acos::acos_each(&mut corner_data[angled..], |c| &mut c.angle);
                        angled = corner_data.len();
                    }
                }
                triangles.push(tri);
                packed.push(welded);
            }
            None => degenerate.push(legacy::Degenerate { local: local as u32, vertex, welded }),
        }
    }
    acos::acos_each(&mut corner_data[angled..], |c| &mut c.angle);
    let names = names.then(|| legacy::Names::new((&triangles, &packed, &degenerate), welded_count, bounds.get()));
    Prepared { triangles, degenerate, welded_count, welded: packed, corners: corner_data, names }
}

/// Whether the reference's edge-sort quirk might change a pairing on the whole of `mesh`. Where it
/// cannot, runs over parts of the mesh (with [`corner_tangents`]'s `quirk` off) give exactly the
/// whole mesh's tangents; where it might, only a whole-mesh run does.
pub(crate) fn edge_order_may_matter(mesh: &Mesh, weld: &Weld) -> bool {
    let prepared = prepare(mesh, None, weld, true, false);
    let Some(names) = &prepared.names else { return true };
    legacy::settle(&prepared.triangles, legacy::candidates(&prepared.triangles, names)).is_some()
}

/// Per corner of the given triangles (all of `mesh`'s, or the `listed` ones in that order), the
/// MikkTSpace tangent as xyz and w = +1 where the UVs are not mirrored, −1 where they are; none
/// where MikkTSpace finds none (a degenerate triangle with no healthy neighbour, or a corner
/// nothing reached). Indices must be in range; `weld` must be [`weld`] of `mesh`. With `quirk`,
/// edges are paired as the reference pairs them when given exactly these triangles (see
/// [`legacy`]); without, as a correct sort would.
pub(crate) fn corner_tangents(mesh: &Mesh, listed: Option<&[u32]>, weld: &Weld, quirk: bool) -> CornerTangents {
    let count = listed.map_or(mesh.indices.len() / 3, <[u32]>::len);
    let Prepared { triangles, degenerate, welded_count, welded, corners, names } =
        prepare(mesh, listed, weld, quirk, true);
    let (mut across, candidates) = neighbours(&welded, welded_count, names.as_ref());
    if let Some(names) = &names
        && let Some(candidates) = legacy::settle(&triangles, candidates)
    {
        legacy::reproduce_edge_order(mesh, listed, (&triangles, &degenerate), names, &candidates, &mut across);
    }

    let mut out = CornerTangents::empty(count * 3);
    // About one group per welded vertex: growing the table by doubling copied it a dozen times.
    out.values.reserve(welded_count);
    let mut state: Vec<u8> = triangles
        .iter()
        .map(|t| if t.group_with_any { ANY } else { 0 } | if t.preserving { PRESERVING } else { 0 })
        .collect();
    let mut scratch = Scratch::default();
    // Where no triangle was left out as degenerate, a triangle's place is its position among the
    // given ones, and a corner's output slot needs no lookup.
    let locals = (!degenerate.is_empty()).then_some(&triangles[..]);
    for first in 0..triangles.len() {
        for corner in 0..3 {
            if state[first] & (ANY | 1 << corner) != 0 {
                continue;
            }
            let vertex = welded[first][corner];
            let preserving = state[first] & PRESERVING;
            state[first] |= 1 << corner;
            scratch.members.clear();
            // Corners as triangle × 3 + corner, which sorts by triangle.
            scratch.members.push((first * 3 + corner) as u32);
            // Depth first around the vertex, through the two edges that meet at it, in the
            // reference's order: the first to reach a triangle that groups with any sets its
            // handedness, so the order is part of the result. A triangle is judged when taken
            // off the stack, as a recursive call would judge it.
            let push = |stack: &mut Vec<u32>, t: usize, k: usize| {
                for edge in [k, (k + 2) % 3] {
                    if across[t][edge] != NONE {
                        stack.push(across[t][edge]);
                    }
                }
            };
            scratch.stack.clear();
            push(&mut scratch.stack, first, corner);
            while let Some(t) = scratch.stack.pop() {
                let t = t as usize;
                let k = corner_of(welded[t], vertex);
                if state[t] & (1 << k) != 0 {
                    continue;
                }
                if state[t] & (ANY | ASSIGNED) == ANY {
                    state[t] = state[t] & !PRESERVING | preserving;
                }
                if state[t] & PRESERVING != preserving {
                    continue;
                }
                state[t] |= 1 << k;
                scratch.members.push((t * 3 + k) as u32);
                push(&mut scratch.stack, t, k);
            }
            average_group((locals, &state, &corners), preserving != 0, &mut scratch, &mut out);
        }
    }

    if !degenerate.is_empty() {
        // A corner of a degenerate triangle copies the first healthy corner, in triangle order,
        // of its welded vertex.
        let mut source = vec![NONE; welded_count];
        for tri in &triangles {
            for k in 0..3 {
                let s = &mut source[tri.welded[k] as usize];
                if *s == NONE {
                    *s = tri.local * 3 + k as u32;
                }
            }
        }
        for tri in degenerate {
            for k in 0..3 {
                let s = source[tri.welded[k] as usize];
                if s != NONE {
                    out.of_corner[tri.local as usize * 3 + k] = out.of_corner[s as usize];
                }
            }
        }
    }
    out
}

/// The tangent of each member's corner of one group (corners as triangle × 3 + corner, with
/// their [`Corner`]s), written to `out` at the slots of the triangles' places `locals` gives
/// (none: their positions).
///
/// A member's tangent averages (weighted by corner angle, in triangle order) the members whose
/// projected tangent and bitangent both lie within the threshold of its own, which with the
/// threshold MikkTSpace uses (cosines above −1) is all of them except exact opposites; members
/// that group with any take everyone and are taken by everyone.
fn average_group(
    (locals, state, corners): (Option<&[Triangle]>, &[u8], &[Corner]),
    preserving: bool,
    scratch: &mut Scratch,
    out: &mut CornerTangents,
) {
    let members = &mut scratch.members;
    members.sort_unstable();
    let any = |m: u32| state[m as usize / 3] & ANY != 0;
    let slot = |m: u32| match locals {
        Some(triangles) => triangles[m as usize / 3].local as usize * 3 + m as usize % 3,
        None => m as usize,
    };
    let joins = |a: u32, b: u32| {
        let (ca, cb) = (&corners[a as usize], &corners[b as usize]);
        any(a) || any(b) || a / 3 == b / 3 || (dot(ca.s, cb.s) > -1.0 && dot(ca.t, cb.t) > -1.0)
    };
    // `joins` is symmetric, so each pair is looked at once.
    let everyone = members.iter().enumerate().all(|(i, &a)| members[i + 1..].iter().all(|&b| joins(a, b)));
    // Generic rather than a closure over `dyn Iterator`, whose every step was an indirect call.
    fn average(of: impl Iterator<Item = u32>, any: impl Fn(u32) -> bool, corners: &[Corner], w: f32) -> Vec4 {
        // Members that group with any add nothing, not even the sign of a zero.
        let total = of
            .filter(|&m| !any(m))
            .map(|m| &corners[m as usize])
            .fold([0.0; 3], |total, c| add(total, scale(c.angle, c.s)));
        let [x, y, z] = normalized_unless_tiny(total);
        Vec4::new(x, y, z, w)
    }
    let w = if preserving { 1.0 } else { -1.0 };
    if everyone {
        let entry = out.values.len() as u32;
        out.values.push(average(members.iter().copied(), any, corners, w));
        for &m in members.iter() {
            out.of_corner[slot(m)] = entry;
        }
    } else {
        for &a in members.iter() {
            let value = average(members.iter().copied().filter(|&b| joins(a, b)), any, corners, w);
            out.set(slot(a), value);
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::{Vec2, Vec3};

    use super::*;
    use crate::primitives;
    use crate::tangents::{TangentMethod, generate_tangents_with_threads, reference};

    /// Checks that two corner tangent lists have a tangent at the same corners, bit for bit the
    /// same, and returns the largest per-component difference (0 when they pass).
    fn corner_difference(name: &str, mesh: &Mesh) -> f32 {
        let ours = corner_tangents(mesh, None, &weld(mesh), true).to_options();
        let theirs = reference::corner_tangents(mesh, None).to_options();
        assert_eq!(ours.len(), theirs.len(), "{name}");
        let mut worst = 0.0f32;
        for (corner, (a, b)) in ours.iter().zip(&theirs).enumerate() {
            match (a, b) {
                (Some(a), Some(b)) => {
                    assert_eq!(a.w, b.w, "{name}: corner {corner} handedness ({a} vs {b})");
                    assert_eq!(bits(a), bits(b), "{name}: corner {corner}: {a:?} vs {b:?}");
                    worst = worst.max((*a - *b).abs().max_element());
                }
                (None, None) => {}
                _ => panic!("{name}: corner {corner}: {a:?} vs {b:?}"),
            }
        }
        worst
    }

    /// A tangent's bits, so that equality means the same floats, the sign of a zero included.
    fn bits(t: &glam::Vec4) -> [u32; 4] {
        t.to_array().map(f32::to_bits)
    }

    /// Relief's whole MikkTSpace path against the same path with `bevy_mikktspace` inside: same
    /// index buffer, same vertex count, bitwise the same tangents. Returns the largest difference
    /// (0 when they pass).
    pub(super) fn assert_matches_bevy(name: &str, mesh: &Mesh) -> f32 {
        let corner_worst = corner_difference(name, mesh);
        let mut ours = mesh.clone();
        generate_tangents_with_threads(&mut ours, TangentMethod::MikkTSpace, 1).expect("valid mesh");
        let mut theirs = mesh.clone();
        reference::generate_tangents_bevy(&mut theirs).expect("valid mesh");
        assert_eq!(ours.vertex_count(), theirs.vertex_count(), "{name}: vertex count");
        assert_eq!(ours.indices, theirs.indices, "{name}: vertex splits");
        assert_eq!(ours.positions, theirs.positions, "{name}");
        let mut worst = corner_worst;
        for (i, (a, b)) in ours.tangents.iter().zip(&theirs.tangents).enumerate() {
            assert_eq!(bits(a), bits(b), "{name}: vertex {i}: {a:?} vs {b:?}");
            worst = worst.max((*a - *b).abs().max_element());
        }
        worst
    }

    /// A small deterministic generator (SplitMix64), so a failing seed can be rerun.
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        }
        fn below(&mut self, n: usize) -> usize {
            (self.next() % n as u64) as usize
        }
        fn unit(&mut self) -> f32 {
            (self.next() >> 40) as f32 / (1u64 << 24) as f32
        }
        fn chance(&mut self, p: f32) -> bool {
            self.unit() < p
        }
        fn signed(&mut self) -> f32 {
            self.unit() * 2.0 - 1.0
        }
    }

    pub(super) fn mesh_of(positions: Vec<Vec3>, normals: Vec<Vec3>, uvs: Vec<Vec2>, indices: Vec<u32>) -> Mesh {
        Mesh { positions, normals, uvs, tangents: Vec::new(), indices, optional: Default::default() }
    }

    /// Appends a copy of vertex `v` under a new index, with −0 for any zero coordinate when
    /// `negative_zero`, and returns its index: MikkTSpace must weld it with the original.
    pub(super) fn copy_vertex(mesh: &mut Mesh, v: usize, negative_zero: bool) -> u32 {
        let flip = |x: f32| if negative_zero && x == 0.0 { -x } else { x };
        let (p, n, uv) = (mesh.positions[v], mesh.normals[v], mesh.uvs[v]);
        mesh.positions.push(Vec3::new(flip(p.x), flip(p.y), flip(p.z)));
        mesh.normals.push(Vec3::new(flip(n.x), flip(n.y), flip(n.z)));
        mesh.uvs.push(Vec2::new(flip(uv.x), flip(uv.y)));
        (mesh.positions.len() - 1) as u32
    }

    /// A bumpy, jittered grid with everything that changes MikkTSpace's grouping thrown in at
    /// random: mirror folds in u, seams (vertices duplicated with other UVs), welded duplicates
    /// (some with −0), triangles with repeated corners or positions, zero and collinear UV area,
    /// flipped and duplicated triangles (non-manifold edges) and a shuffled triangle order.
    pub(super) fn random_grid(seed: u64) -> Mesh {
        let mut rng = Rng(seed);
        let (w, h) = (2 + rng.below(12), 2 + rng.below(10));
        let at = |x: usize, y: usize| (y * (w + 1) + x) as u32;
        let mut mesh = mesh_of(Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let fold = rng.chance(0.5);
        let quantise = rng.chance(0.3);
        for y in 0..=h {
            for x in 0..=w {
                let (fx, fy) = (x as f32 + 0.3 * rng.signed(), y as f32 + 0.3 * rng.signed());
                let z = if rng.chance(0.2) { 0.0 } else { 0.4 * (fx * 0.9).sin() * (fy * 0.7).cos() };
                mesh.positions.push(Vec3::new(fx, fy, z));
                let n = Vec3::new(0.3 * rng.signed(), 0.3 * rng.signed(), 1.0).normalize();
                mesh.normals.push(if rng.chance(0.1) { Vec3::Z } else { n });
                let mut u = x as f32 / w as f32 + 0.02 * rng.signed();
                if fold {
                    u = 0.5 - (u - 0.5).abs();
                }
                let mut v = y as f32 / h as f32 + 0.02 * rng.signed();
                if quantise {
                    // Coarse UVs: many equal values, so zero and collinear UV triangles.
                    (u, v) = ((u * 4.0).round() / 4.0, (v * 3.0).round() / 3.0);
                }
                mesh.uvs.push(Vec2::new(u, v));
            }
        }
        let mut triangles: Vec<[u32; 3]> = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let (a, b, c, d) = (at(x, y), at(x + 1, y), at(x + 1, y + 1), at(x, y + 1));
                if rng.chance(0.5) {
                    triangles.extend([[a, b, c], [a, c, d]]);
                } else {
                    triangles.extend([[a, b, d], [b, c, d]]);
                }
            }
        }
        let vertices = mesh.positions.len();
        for _ in 0..rng.below(6) {
            // A UV seam: a vertex's copy with other UVs, used by some of its triangles.
            let v = rng.below(vertices);
            let copy = copy_vertex(&mut mesh, v, false);
            mesh.uvs[copy as usize] += Vec2::new(0.5, 0.25);
            for t in triangles.iter_mut().filter(|t| t.contains(&(v as u32))) {
                if rng.chance(0.5) {
                    t.iter_mut().filter(|i| **i == v as u32).for_each(|i| *i = copy);
                }
            }
        }
        for _ in 0..rng.below(8) {
            let t = rng.below(triangles.len());
            let k = rng.below(3);
            let copy = copy_vertex(&mut mesh, triangles[t][k] as usize, rng.chance(0.5));
            triangles[t][k] = copy;
        }
        for _ in 0..rng.below(4) {
            let t = triangles[rng.below(triangles.len())];
            match rng.below(5) {
                0 => triangles.push([t[0], t[0], t[1]]),
                1 => {
                    let copy = copy_vertex(&mut mesh, t[1] as usize, true);
                    triangles.push([t[0], t[1], copy]);
                }
                2 => triangles.push([t[0], t[2], t[1]]),
                3 => triangles.push(t),
                _ => {
                    // Collinear UVs on a triangle with area.
                    for (k, &i) in t.iter().enumerate() {
                        mesh.uvs[i as usize] = Vec2::new(0.1 + 0.2 * k as f32, 0.3 + 0.1 * k as f32);
                    }
                }
            }
        }
        for i in (1..triangles.len()).rev() {
            if rng.chance(0.3) {
                triangles.swap(i, rng.below(i + 1));
            }
        }
        mesh.indices = triangles.concat();
        mesh
    }

    /// Triangles drawn at random from a small pool of vertices: edges shared by many triangles,
    /// both windings, repeated corners, a pool holding duplicates by value.
    pub(super) fn random_soup(seed: u64) -> Mesh {
        let mut rng = Rng(seed);
        let pool = 4 + rng.below(12);
        let mut mesh = mesh_of(Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for _ in 0..pool {
            mesh.positions.push(Vec3::new(rng.signed(), rng.signed(), rng.signed()));
            mesh.normals.push(Vec3::new(rng.signed(), rng.signed(), 1.5).normalize());
            mesh.uvs.push(Vec2::new(rng.unit(), rng.unit()));
        }
        for _ in 0..rng.below(4) {
            copy_vertex(&mut mesh, rng.below(pool), rng.chance(0.5));
        }
        let vertices = mesh.positions.len();
        for _ in 0..3 * (1 + rng.below(30)) {
            mesh.indices.push(rng.below(vertices) as u32);
        }
        mesh
    }

    #[test]
    fn primitives_match_bevy_mikktspace() {
        let mut mirrored = primitives::uv_sphere(1.0, 24, 12);
        for uv in &mut mirrored.uvs {
            uv.x = 0.5 - (uv.x - 0.5).abs();
        }
        for (name, mesh) in [
            ("cube", primitives::cube(2.0)),
            ("quad", primitives::quad(2.0, 1.0)),
            ("plane", primitives::plane(3.0, 2.0)),
            ("sphere", primitives::uv_sphere(1.0, 32, 16)),
            ("coarse sphere", primitives::uv_sphere(0.5, 3, 2)),
            ("torus", primitives::torus(2.0, 0.5, 48, 24)),
            ("mirrored sphere", mirrored),
        ] {
            assert_matches_bevy(name, &mesh);
        }
    }

    #[test]
    fn mirror_seams_and_degenerate_triangles_match_bevy_mikktspace() {
        let p = |x: f32, y: f32| Vec3::new(x, y, 0.0);
        let seam = mesh_of(
            vec![p(0.0, 1.0), p(0.0, -1.0), p(-1.0, 0.0), p(1.0, 0.0)],
            vec![Vec3::Z; 4],
            vec![Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 0.5), Vec2::new(0.0, 0.5)],
            vec![2, 1, 0, 3, 0, 1],
        );
        let mut degenerate = seam.clone();
        // Zero area (a repeated vertex, then a repeated position), equal UVs, collinear UVs.
        degenerate.indices.extend([0, 0, 3, 0, 1, 1]);
        degenerate.positions.push(p(-1.0, 0.0));
        degenerate.normals.push(Vec3::Z);
        degenerate.uvs.push(Vec2::new(0.3, 0.3));
        degenerate.indices.extend([2, 4, 1]);
        degenerate.positions.push(p(-0.5, 1.5));
        degenerate.normals.push(Vec3::Z);
        degenerate.uvs.push(Vec2::new(1.0, 0.0));
        degenerate.indices.extend([2, 0, 5]);
        degenerate.positions.push(p(-1.5, -0.5));
        degenerate.normals.push(Vec3::Z);
        degenerate.uvs.push(Vec2::new(-1.0, 1.5));
        degenerate.indices.extend([6, 1, 2]);
        let only_degenerate =
            mesh_of(vec![Vec3::ONE; 3], vec![Vec3::Y; 3], vec![Vec2::ZERO, Vec2::X, Vec2::Y], vec![0, 1, 2]);
        let equal_uvs =
            mesh_of(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![Vec3::Z; 3], vec![Vec2::splat(0.5); 3], vec![0, 1, 2]);
        let empty = mesh_of(Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (name, mesh) in [
            ("mirror seam", seam),
            ("seam with degenerate triangles", degenerate),
            ("only a degenerate triangle", only_degenerate),
            ("equal UVs", equal_uvs),
            ("empty", empty),
        ] {
            assert_matches_bevy(name, &mesh);
        }
    }

    #[test]
    fn random_meshes_match_bevy_mikktspace() {
        let mut worst = 0.0f32;
        let mut split = 0;
        for seed in 0..400 {
            for (kind, mesh) in [("grid", random_grid(seed)), ("soup", random_soup(seed))] {
                worst = worst.max(assert_matches_bevy(&format!("{kind} seed {seed}"), &mesh));
                let mut generated = mesh.clone();
                generate_tangents_with_threads(&mut generated, TangentMethod::MikkTSpace, 1).expect("valid mesh");
                split += usize::from(generated.vertex_count() > mesh.vertex_count());
            }
        }
        // The meshes are only a test of the splits if many of them split.
        assert!(split > 200, "only {split} meshes split vertices");
        eprintln!("random meshes: worst difference {worst:e}");
    }

    #[test]
    fn big_meshes_where_the_edge_order_matters_still_match_on_every_thread_count() {
        // Soups where the reference's unsorted last run changes a pairing, placed last (where that
        // run is) behind a torus big enough to be split over threads.
        let mut tested = 0;
        for seed in [19, 20, 81, 124, 130, 164, 182] {
            let soup = random_soup(seed);
            let mut mesh = primitives::torus(2.0, 0.7, 96, 48);
            assert!(mesh.indices.len() / 3 >= 2 * crate::tangents::PARALLEL_MIN_TRIANGLES);
            let offset = mesh.positions.len() as u32;
            mesh.positions.extend(soup.positions.iter().map(|p| *p + Vec3::splat(5.0)));
            mesh.normals.extend(&soup.normals);
            mesh.uvs.extend(&soup.uvs);
            mesh.indices.extend(soup.indices.iter().map(|i| i + offset));
            let weld = weld(&mesh);
            if !edge_order_may_matter(&mesh, &weld) {
                continue;
            }
            tested += 1;
            assert_matches_bevy(&format!("torus and soup {seed}"), &mesh);
            let mut single = mesh.clone();
            generate_tangents_with_threads(&mut single, TangentMethod::MikkTSpace, 1).expect("valid mesh");
            for threads in [2, 3] {
                let mut split = mesh.clone();
                generate_tangents_with_threads(&mut split, TangentMethod::MikkTSpace, threads).expect("valid mesh");
                assert_eq!(split.indices, single.indices, "seed {seed}, {threads} threads");
                assert_eq!(split.tangents, single.tangents, "seed {seed}, {threads} threads");
            }
        }
        assert!(tested >= 3, "only {tested} meshes needed the reference's edge order");
    }
}
