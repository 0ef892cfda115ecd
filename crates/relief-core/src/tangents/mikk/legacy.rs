//! The one place where the reference's result depends on an accident of its implementation, made
//! to happen here too.
//!
//! The reference pairs edges by sorting them on (lower corner, higher corner, triangle) and
//! walking runs of equal keys, where a corner is named by the first member of its welded vertex
//! in an order its spatial welding leaves behind. Its sort leaves the edges with the largest lower
//! corner out of order (known upstream as mikktspace issue 5; `bevy_mikktspace` keeps it unless
//! built with `corrected-edge-sorting`): they stay as the first, unstable pass left them, so two
//! halves of one edge can end up apart and stay unpaired, or pair in another order. Everywhere
//! else the sort is correct and [`super::neighbours`] gives its pairing without sorting.
//!
//! That last run is found here cheaply in the common case: bounds on each corner's name (the
//! lowest and highest member of its welded vertex) narrow the candidates to a few edges, and
//! when they cannot be paired differently nothing more is done. Otherwise the reference's naming
//! is reproduced (its slabs and splits, for the welded vertices that matter, or for all when the
//! sort must be replayed), then its first sorting pass, followed only into the parts that hold
//! the last run, and the run's edges are paired again as the reference pairs them.

use super::Triangle;
use crate::Mesh;
use crate::tangents::corners::NONE;

/// A triangle with two coinciding positions: no edges, but its corners take part in welding.
pub(super) struct Degenerate {
    pub(super) local: u32,
    pub(super) vertex: [u32; 3],
    pub(super) welded: [u32; 3],
}

/// The corners in the order the reference's welding lists them (healthy triangles first, in
/// order), read where they lie rather than copied: there are three per triangle.
struct Corners<'a> {
    mesh: &'a Mesh,
    triangles: &'a [Triangle],
    degenerate: &'a [Degenerate],
}

impl Corners<'_> {
    fn len(&self) -> usize {
        (self.triangles.len() + self.degenerate.len()) * 3
    }

    /// The triangle's place among those given (its corners' names are 4 × that + corner), its
    /// corner's mesh vertex and welded id.
    fn corner(&self, i: usize) -> (u32, u32, u32) {
        let (t, k) = (i / 3, i % 3);
        match self.triangles.get(t) {
            Some(tri) => (tri.local, tri.vertex[k], tri.welded[k]),
            None => {
                let tri = &self.degenerate[t - self.triangles.len()];
                (tri.local, tri.vertex[k], tri.welded[k])
            }
        }
    }

    /// The reference's name for corner `i` before welding: triangle × 4 + corner.
    fn name(&self, i: usize) -> usize {
        self.corner(i).0 as usize * 4 + i % 3
    }

    fn position(&self, i: usize) -> [f32; 3] {
        self.mesh.positions[self.corner(i).1 as usize].to_array()
    }

    fn welded(&self, i: usize) -> u32 {
        self.corner(i).2
    }
}

/// The welded ids of edge `e` (edge k of triangle e / 3 runs from corner k to k + 1).
fn ends(triangles: &[Triangle], e: usize) -> (u32, u32) {
    let w = triangles[e / 3].welded;
    (w[e % 3], w[(e % 3 + 1) % 3])
}

fn key(triangles: &[Triangle], e: usize) -> (u32, u32) {
    let (a, b) = ends(triangles, e);
    (a.min(b), a.max(b))
}

/// Whether no order of `edges` (all the edges of one lower corner, or a superset closed under
/// sharing a key) can pair them differently from a correct sort: no two share a key, or there
/// are two that share one and nothing else.
fn order_cannot_matter(triangles: &[Triangle], edges: &[u32]) -> bool {
    let mut keys: Vec<(u32, u32)> = edges.iter().map(|&e| key(triangles, e as usize)).collect();
    keys.sort_unstable();
    let distinct = keys.windows(2).all(|w| w[0] != w[1]);
    distinct || (keys.len() <= 2 && keys.first() == keys.last())
}

/// Bounds on the reference's names: a welded vertex's name is one of its corners' (triangle × 4 +
/// corner), so it lies between its first and its last.
///
/// The largest lower name of any edge is at least `floor` (the largest over edges of their ends'
/// lowest possible names), so the reference's last run can only hold edges whose ends can both be
/// named `floor` or above: ends with a corner named `floor` or later, which lie in the last few
/// triangles as a rule.
pub(super) struct Names {
    low: Vec<u32>,
    late: Vec<bool>,
    /// The welded ids marked in `late`, each once.
    late_ids: Vec<u32>,
    /// The corners' bounding box, which the reference's welding starts from.
    bounds: Option<([f32; 3], [f32; 3])>,
}

impl Names {
    /// The names of the healthy `triangles` (with their welded ids `welded`) and `degenerate`
    /// ones, `welded_count` welded ids in all, whose corners lie within `bounds`. Both lists are in
    /// triangle order.
    pub(super) fn new(
        (triangles, welded, degenerate): (&[Triangle], &[[u32; 3]], &[Degenerate]),
        welded_count: usize,
        bounds: Option<([f32; 3], [f32; 3])>,
    ) -> Self {
        let mut low = vec![u32::MAX; welded_count];
        // The lowest name of each vertex, in any order: a minimum does not care.
        let mut see = |local: u32, welded: [u32; 3]| {
            for k in 0..3 {
                let w = &mut low[welded[k] as usize];
                *w = (*w).min(local * 4 + k as u32);
            }
        };
        for (tri, &w) in triangles.iter().zip(welded) {
            see(tri.local, w);
        }
        for tri in degenerate {
            see(tri.local, tri.welded);
        }
        let mut floor = 0;
        for w in welded {
            for k in 0..3 {
                floor = floor.max(low[w[k] as usize].min(low[w[(k + 1) % 3] as usize]));
            }
        }
        // A vertex is late when any corner of it is named `floor` or later: one of the triangles
        // from `floor / 4` on.
        let mut late = vec![false; welded_count];
        let mut late_ids = Vec::new();
        let mut mark = |local: u32, welded: [u32; 3]| {
            for k in 0..3 {
                if local * 4 + k as u32 >= floor && !std::mem::replace(&mut late[welded[k] as usize], true) {
                    late_ids.push(welded[k]);
                }
            }
        };
        let from = triangles.partition_point(|t| t.local < floor / 4);
        for (tri, &w) in triangles[from..].iter().zip(&welded[from..]) {
            mark(tri.local, w);
        }
        let from = degenerate.partition_point(|t| t.local < floor / 4);
        for tri in &degenerate[from..] {
            mark(tri.local, tri.welded);
        }
        Names { low, late, late_ids, bounds }
    }

    /// Whether an edge ending at `welded` may belong to the reference's last run.
    pub(super) fn late(&self, welded: u32) -> bool {
        self.late[welded as usize]
    }

    /// The welded ids for which [`Names::late`] holds.
    pub(super) fn late_ids(&self) -> &[u32] {
        &self.late_ids
    }
}

/// The edges that might form the reference's last run, found by a pass over the triangles (where
/// the edges are not at hand by vertex).
pub(super) fn candidates(triangles: &[Triangle], names: &Names) -> Vec<u32> {
    let mut candidates = Vec::new();
    for (t, tri) in triangles.iter().enumerate() {
        for k in 0..3 {
            if names.late(tri.welded[k]) && names.late(tri.welded[(k + 1) % 3]) {
                candidates.push((t * 3 + k) as u32);
            }
        }
    }
    candidates
}

/// The `candidates` (edge numbers, in any order) sorted, or `None` when however the reference's
/// welding names the vertices, its last, unsorted run cannot be paired differently from a correct
/// sort.
pub(super) fn settle(triangles: &[Triangle], mut candidates: Vec<u32>) -> Option<Vec<u32>> {
    candidates.sort_unstable();
    (!candidates.is_empty() && !order_cannot_matter(triangles, &candidates)).then_some(candidates)
}

/// Pairs the edges of the reference's last, unsorted run as it pairs them, replacing
/// [`super::neighbours`]'s pairing of those edges. `candidates` is [`settle`]'s answer; the
/// triangles are the `listed` ones of `mesh` (all where `None`), healthy and degenerate.
pub(super) fn reproduce_edge_order(
    mesh: &Mesh,
    listed: Option<&[u32]>,
    (triangles, degenerate): (&[Triangle], &[Degenerate]),
    names: &Names,
    candidates: &[u32],
    across: &mut [[u32; 3]],
) {
    let welded_count = names.low.len();
    let edges = triangles.len() * 3;

    // Name the candidates' welded vertices as the reference does, and find the last run.
    let corners = Corners { mesh, triangles, degenerate };
    let mut needed = vec![false; welded_count];
    let mut needed_at = Vec::new();
    for &e in candidates {
        let (t, k) = (e as usize / 3, e as usize % 3);
        for k in [k, (k + 1) % 3] {
            let w = triangles[t].welded[k] as usize;
            if !std::mem::replace(&mut needed[w], true) {
                needed_at.push(mesh.positions[triangles[t].vertex[k] as usize].to_array());
            }
        }
    }
    let names_needed = needed_names(&corners, listed, names.bounds, &needed, &needed_at);
    let lower_name = |e: usize, names: &[usize]| {
        let (a, b) = ends(triangles, e);
        names[a as usize].min(names[b as usize])
    };
    let largest = candidates.iter().map(|&e| lower_name(e as usize, &names_needed)).max().unwrap_or(0);
    let last_run: Vec<u32> =
        candidates.iter().copied().filter(|&e| lower_name(e as usize, &names_needed) == largest).collect();
    if order_cannot_matter(triangles, &last_run) {
        return;
    }

    // Replay the first sorting pass over every edge to learn the order the run is left in.
    let names = reference_names(&corners, welded_count);
    let mut keys: Vec<usize> = (0..edges).map(|e| lower_name(e, &names)).collect();
    let mut ids: Vec<u32> = (0..edges as u32).collect();
    follow_sort(&mut keys, &mut ids, largest, SORT_SEED);
    let run: Vec<u32> = keys.iter().zip(&ids).filter(|&(&k, _)| k == largest).map(|(_, &e)| e).collect();
    let higher_name = |e: u32| {
        let (a, b) = ends(triangles, e as usize);
        names[a as usize].max(names[b as usize])
    };
    // The second pass sorts each stretch of equal higher names by triangle, but for the last.
    let mut stretches: Vec<Vec<u32>> = Vec::new();
    for &e in &run {
        match stretches.last_mut() {
            Some(s) if higher_name(s[0]) == higher_name(e) => s.push(e),
            _ => stretches.push(vec![e]),
        }
    }
    let sorted = stretches.len().saturating_sub(1);
    for s in &mut stretches[..sorted] {
        s.sort_unstable();
    }
    for &e in &run {
        across[e as usize / 3][e as usize % 3] = NONE;
    }
    for s in &stretches {
        for (i, &e) in s.iter().enumerate() {
            let (t, k) = (e as usize / 3, e as usize % 3);
            if across[t][k] != NONE {
                continue;
            }
            let (a, b) = ends(triangles, e as usize);
            for &o in &s[i + 1..] {
                let (u, l) = (o as usize / 3, o as usize % 3);
                if ends(triangles, o as usize) == (b, a) && across[u][l] == NONE {
                    across[t][k] = u as u32;
                    across[u][l] = t as u32;
                    break;
                }
            }
        }
    }
}

/// The reference's quicksort's seed.
const SORT_SEED: u32 = 39_871_946;

/// The reference's first sorting pass (a quicksort on the lower name with a pivot drawn from a
/// rolling seed) over `keys`, with `ids` moved alongside, carried out only in the parts that hold
/// keys equal to `largest`: elsewhere the order is never looked at.
fn follow_sort(keys: &mut [usize], ids: &mut [u32], largest: usize, seed: u32) {
    let len = keys.len();
    if len <= 2 {
        // An insertion sort, which leaves equal keys in place.
        if len == 2 && keys[1] < keys[0] {
            keys.swap(0, 1);
            ids.swap(0, 1);
        }
        return;
    }
    let seed = {
        let t = seed & 31;
        let t = seed.wrapping_shl(t) | seed.wrapping_shr(32u32.wrapping_sub(t));
        seed.wrapping_add(t).wrapping_add(3)
    };
    let pivot = keys[seed.wrapping_rem(len as u32) as usize];
    let (mut a, mut b) = (0usize, len - 1);
    while a <= b {
        let (Some(left), Some(right)) =
            ((a..len).find(|&i| keys[i] >= pivot), (0..=b).rev().find(|&i| keys[i] <= pivot))
        else {
            debug_assert!(false, "the pivot bounds both scans");
            return;
        };
        (a, b) = (left, right);
        if a <= b {
            keys.swap(a, b);
            ids.swap(a, b);
            a = a.saturating_add(1);
            b = b.saturating_sub(1);
        }
    }
    let (lesser_keys, rest_keys) = keys.split_at_mut(b + 1);
    let (lesser_ids, rest_ids) = ids.split_at_mut(b + 1);
    let middle = a - lesser_keys.len();
    if pivot == largest {
        follow_sort(lesser_keys, lesser_ids, largest, seed);
    }
    // Keys above the pivot all go right, so the largest are always there (or in the middle,
    // which is final).
    follow_sort(&mut rest_keys[middle..], &mut rest_ids[middle..], largest, seed);
}

const SLABS: u16 = 2048;

/// The slab of the reference's welding that holds `p`, in a box from `min` spanning `d`.
fn slab(p: [f32; 3], min: [f32; 3], d: [f32; 3], axis: usize) -> u16 {
    let t = (p[axis] - min[axis]) / d[axis];
    ((f32::from(SLABS) * t.clamp(0.0, 1.0)) as u16).clamp(0, SLABS - 1)
}

/// The reference's name for each welded vertex: the first of its corners in the order its
/// spatial welding leaves them.
///
/// That welding cuts the bounding box into 2048 slabs across its longest side, then halves each
/// slab's box across its longest side, again and again, swapping corners from both ends towards
/// the middle, until a box is flat; within it, equal corners take the first one's name.
fn reference_names(corners: &Corners, welded_count: usize) -> Vec<usize> {
    let mut names = vec![usize::MAX; welded_count];
    let Some((min, max)) = bounds((0..corners.len()).map(|i| corners.position(i))) else {
        return names;
    };
    let d = sub3(max, min);
    let axis = longest_axis(d);
    // The corners of each slab, in list order (the reference sorts by slab stably).
    let mut start = vec![0usize; usize::from(SLABS) + 1];
    let slabs: Vec<u16> = (0..corners.len()).map(|i| slab(corners.position(i), min, d, axis)).collect();
    for &s in &slabs {
        start[usize::from(s) + 1] += 1;
    }
    for i in 0..usize::from(SLABS) {
        start[i + 1] += start[i];
    }
    let mut order = vec![0u32; start[usize::from(SLABS)]];
    let mut next = start.clone();
    for (i, &s) in slabs.iter().enumerate() {
        order[next[usize::from(s)]] = i as u32;
        next[usize::from(s)] += 1;
    }
    for s in 0..usize::from(SLABS) {
        split(corners, &mut order[start[s]..start[s + 1]], &mut names, None);
    }
    names
}

/// [`reference_names`] for the welded vertices marked in `needed` (the others get `usize::MAX`),
/// which lie at `needed_at`, with the corners' bounding box known: only the slabs holding a
/// needed vertex are welded, and only the parts of them holding one are split further.
///
/// A corner's slab follows from its mesh vertex, so each vertex is placed once and the corners
/// are looked up through the index buffer, in list order: the healthy triangles' corners, then the
/// degenerate ones'.
fn needed_names(
    corners: &Corners,
    listed: Option<&[u32]>,
    bounds: Option<([f32; 3], [f32; 3])>,
    needed: &[bool],
    needed_at: &[[f32; 3]],
) -> Vec<usize> {
    let mut names = vec![usize::MAX; needed.len()];
    let Some((min, max)) = bounds else { return names };
    let d = sub3(max, min);
    let axis = longest_axis(d);
    let mut wanted = vec![false; usize::from(SLABS)];
    for &p in needed_at {
        wanted[usize::from(slab(p, min, d, axis))] = true;
    }
    let mesh = corners.mesh;
    let vertex_slab: Vec<u16> = mesh
        .positions
        .iter()
        .map(|p| {
            let s = slab(p.to_array(), min, d, axis);
            if wanted[usize::from(s)] { s } else { u16::MAX }
        })
        .collect();
    let (healthy, degenerate) = (corners.triangles.len(), corners.degenerate.len());
    let mut picked: Vec<(u16, u32)> = Vec::new();
    let (mut h, mut g) = (0, 0);
    for local in 0..healthy + degenerate {
        let first = if corners.degenerate.get(g).is_some_and(|tri| tri.local as usize == local) {
            g += 1;
            (healthy + g - 1) * 3
        } else {
            h += 1;
            (h - 1) * 3
        };
        let t = listed.map_or(local, |l| l[local] as usize);
        for k in 0..3 {
            let s = vertex_slab[mesh.indices[t * 3 + k] as usize];
            if s != u16::MAX {
                picked.push((s, (first + k) as u32));
            }
        }
    }
    picked.sort_unstable();
    for run in picked.chunk_by(|a, b| a.0 == b.0) {
        let mut order: Vec<u32> = run.iter().map(|&(_, i)| i).collect();
        split(corners, &mut order, &mut names, Some(needed));
    }
    names
}

fn sub3(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn longest_axis(d: [f32; 3]) -> usize {
    if d[1] > d[0] && d[1] > d[2] {
        1
    } else if d[2] > d[0] {
        2
    } else {
        0
    }
}

fn bounds(mut positions: impl Iterator<Item = [f32; 3]>) -> Option<([f32; 3], [f32; 3])> {
    let first = positions.next()?;
    Some(positions.fold((first, first), |(mut min, mut max), p| {
        for c in 0..3 {
            min[c] = min[c].min(p[c]);
            max[c] = max[c].max(p[c]);
        }
        (min, max)
    }))
}

/// One step of the reference's welding on the corners `order` lists.
fn split(corners: &Corners, order: &mut [u32], names: &mut [usize], needed: Option<&[bool]>) {
    // Only the parts holding a wanted vertex are split further: the others' order is never read.
    if let Some(needed) = needed
        && !order.iter().any(|&i| needed[corners.welded(i as usize) as usize])
    {
        return;
    }
    let name_alone = |names: &mut [usize], i: u32| {
        let w = corners.welded(i as usize) as usize;
        names[w] = names[w].min(corners.name(i as usize));
    };
    if order.len() < 2 {
        for &i in order.iter() {
            name_alone(names, i);
        }
        return;
    }
    let Some((min, max)) = bounds(order.iter().map(|&i| corners.position(i as usize))) else { return };
    let axis = longest_axis(sub3(max, min));
    let middle = 0.5 * (max[axis] + min[axis]);
    if !middle.is_finite() {
        // The reference stops welding here; its names are then its corners' own, which only
        // coordinates past ±1.7e38 can bring about.
        for &i in order.iter() {
            name_alone(names, i);
        }
        return;
    }
    if !(min[axis] < middle && middle < max[axis]) {
        // A flat box: the first corner of each welded vertex names it.
        for &i in order.iter().rev() {
            names[corners.welded(i as usize) as usize] = corners.name(i as usize);
        }
        return;
    }
    let coordinate = |i: u32| corners.position(i as usize)[axis];
    let (mut start, mut end) = (0usize, order.len());
    while end - start >= 2 {
        let mut left = None;
        while start < end {
            start += 1;
            if coordinate(order[start - 1]) >= middle {
                left = Some(start - 1);
                break;
            }
        }
        let mut right = None;
        while start < end {
            end -= 1;
            if coordinate(order[end]) < middle {
                right = Some(end);
                break;
            }
        }
        match (left, right) {
            (Some(l), Some(r)) => {
                order.swap(l, r);
                (start, end) = (l + 1, r);
            }
            (None, Some(r)) => end = r + 1,
            (Some(l), None) => (start, end) = (l, l + 1),
            (None, None) => {}
        }
    }
    let partition = if start < end && coordinate(order[start]) < middle { start + 1 } else { start };
    let (lesser, greater) = order.split_at_mut(partition);
    split(corners, lesser, names, needed);
    split(corners, greater, names, needed);
}
