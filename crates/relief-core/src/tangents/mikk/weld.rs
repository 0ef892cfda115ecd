//! MikkTSpace's first step: which vertices are one vertex to it (equal position, normal and UV),
//! found by hashing their values, through a table or, for large meshes, by sorting the hashes.

use super::mikk_uv;
use crate::Mesh;
use crate::tangents::corners::NONE;

/// For each vertex, the id shared by every vertex MikkTSpace welds with it: equal position,
/// normal and UV as it sees them, by IEEE equality (so −0 welds with +0 and NaN with nothing).
#[derive(Debug)]
pub(crate) struct Weld {
    pub(crate) class: Vec<u32>,
    pub(crate) count: usize,
    /// Vertices holding a NaN (empty when there are none): each of their corners stands alone,
    /// even beside another corner of the same vertex.
    pub(super) alone: Vec<bool>,
}

fn weld_key(mesh: &Mesh, v: usize) -> [f32; 8] {
    let (p, n, [u, w]) = (mesh.positions[v], mesh.normals[v], mikk_uv(mesh.uvs[v]));
    [p.x, p.y, p.z, n.x, n.y, n.z, u, w]
}

/// The hash of a weld key: equal keys (by IEEE equality) hash equal.
fn weld_hash(key: &[f32; 8]) -> u64 {
    let mut h: u64 = 0;
    for pair in key.chunks_exact(2) {
        // Adding +0 turns −0 into +0, so values that compare equal hash equal. Two values a
        // step halves the chain of dependent multiplications, which was the loop's latency.
        let word = u64::from((pair[0] + 0.0).to_bits()) << 32 | u64::from((pair[1] + 0.0).to_bits());
        h = (h.rotate_left(26) ^ word).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
    h ^ (h >> 32)
}

/// Meshes with more vertices than this are welded by sorting rather than through a hash table:
/// past about a megabyte the table's probes are cache misses, one per vertex, and sorting's passes
/// run through memory in order.
const WELD_BY_SORTING: usize = 1 << 17;

/// The reference gets its classes by cutting space into slabs and sorting within them; here
/// vertices are matched by the hash of their values, and ids are handed out in vertex order, so
/// either way of matching gives the same classes.
pub(crate) fn weld(mesh: &Mesh) -> Weld {
    if mesh.positions.len() > WELD_BY_SORTING { weld_by_sorting(mesh) } else { weld_by_table(mesh) }
}

/// Welding through one open-addressing table of ids, probed linearly.
fn weld_by_table(mesh: &Mesh) -> Weld {
    let vertices = mesh.positions.len();
    let bits = (vertices.max(1) * 2).next_power_of_two().trailing_zeros();
    let mask = (1usize << bits) - 1;
    let mut table = vec![NONE; mask + 1];
    // The first vertex of each id, whose values the others are compared with.
    let mut first: Vec<u32> = Vec::with_capacity(vertices);
    let mut class = Vec::with_capacity(vertices);
    let mut alone = Vec::new();
    for v in 0..vertices {
        let key = weld_key(mesh, v);
        if key.iter().any(|x| x.is_nan()) {
            // NaN equals nothing, not even itself.
            alone.resize(vertices, false);
            alone[v] = true;
            class.push(first.len() as u32);
            first.push(v as u32);
            continue;
        }
        let mut slot = (weld_hash(&key) as usize) & mask;
        let id = loop {
            let id = table[slot];
            if id == NONE {
                let id = first.len() as u32;
                table[slot] = id;
                first.push(v as u32);
                break id;
            }
            if weld_key(mesh, first[id as usize] as usize) == key {
                break id;
            }
            slot = (slot + 1) & mask;
        };
        class.push(id);
    }
    Weld { class, count: first.len(), alone }
}

/// Welding by sorting the vertices on the low 32 bits of their hash (three stable radix passes of
/// 11 bits), then matching values within each run of equal bits: the earliest vertex of a match is
/// its representative, and ids go to representatives in vertex order.
fn weld_by_sorting(mesh: &Mesh) -> Weld {
    const BITS: u32 = 11;
    let vertices = mesh.positions.len();
    let mut alone = Vec::new();
    // (hash bits, vertex), NaN keys left out.
    let mut order: Vec<(u32, u32)> = Vec::with_capacity(vertices);
    for v in 0..vertices {
        let key = weld_key(mesh, v);
        if key.iter().any(|x| x.is_nan()) {
            alone.resize(vertices, false);
            alone[v] = true;
        } else {
            order.push((weld_hash(&key) as u32, v as u32));
        }
    }
    let mut spare = vec![(0u32, 0u32); order.len()];
    for pass in 0..3 {
        let digit = |h: u32| ((h >> (pass * BITS)) & ((1 << BITS) - 1)) as usize;
        let mut start = vec![0usize; (1 << BITS) + 1];
        for &(h, _) in &order {
            start[digit(h) + 1] += 1;
        }
        for d in 0..1 << BITS {
            start[d + 1] += start[d];
        }
        for &entry in &order {
            let at = &mut start[digit(entry.0)];
            spare[*at] = entry;
            *at += 1;
        }
        std::mem::swap(&mut order, &mut spare);
    }
    // Within a run of equal (sorted) hash bits, vertices stay in vertex order: each takes the
    // first earlier one with equal values as its representative.
    let mut representative: Vec<u32> = (0..vertices as u32).collect();
    let mut run = 0;
    while run < order.len() {
        let end = run + order[run..].iter().take_while(|e| e.0 == order[run].0).count();
        if end - run > 1 {
            for i in run + 1..end {
                let v = order[i].1;
                let key = weld_key(mesh, v as usize);
                if let Some(&(_, w)) = order[run..i]
                    .iter()
                    .find(|&&(_, w)| representative[w as usize] == w && weld_key(mesh, w as usize) == key)
                {
                    representative[v as usize] = w;
                }
            }
        }
        run = end;
    }
    let mut class = Vec::with_capacity(vertices);
    let mut count = 0u32;
    for (v, &r) in representative.iter().enumerate() {
        let r = r as usize;
        if r == v {
            class.push(count);
            count += 1;
        } else {
            class.push(class[r]);
        }
    }
    Weld { class, count: count as usize, alone }
}

#[cfg(test)]
mod tests {
    use glam::{Vec2, Vec3};

    use super::*;
    use crate::primitives;
    use crate::tangents::mikk::tests::{copy_vertex, mesh_of, random_grid, random_soup};

    #[test]
    fn welding_by_sorting_gives_the_tables_classes() {
        let same = |name: &str, mesh: &Mesh| {
            let (a, b) = (weld_by_table(mesh), weld_by_sorting(mesh));
            assert_eq!(a.class, b.class, "{name}");
            assert_eq!((a.count, &a.alone), (b.count, &b.alone), "{name}");
            a.count
        };
        let mut merged = 0;
        for seed in 0..300 {
            for (kind, mesh) in [("grid", random_grid(seed)), ("soup", random_soup(seed))] {
                merged += mesh.positions.len() - same(&format!("{kind} {seed}"), &mesh);
            }
        }
        // The meshes test the matching only if many of their vertices weld.
        assert!(merged > 500, "only {merged} vertices welded");
        let mut sphere = primitives::uv_sphere(1.0, 96, 48);
        sphere.positions[5] = Vec3::NAN;
        for v in [7, 5, 300, 7, 0] {
            copy_vertex(&mut sphere, v, v == 300);
        }
        // Four of the five copies weld (not the NaN's).
        assert_eq!(same("sphere with copies and a NaN", &sphere), sphere.positions.len() - 4);
        // Everything equal: one class, whatever the order.
        let copies = mesh_of(vec![Vec3::ONE; 1000], vec![Vec3::Z; 1000], vec![Vec2::ZERO; 1000], Vec::new());
        assert_eq!(same("copies", &copies), 1);
        // The engine's own choice of path: past the threshold, sorting.
        let big = primitives::uv_sphere(1.0, 400, 400);
        assert!(big.positions.len() > WELD_BY_SORTING);
        assert_eq!(weld(&big).class, weld_by_table(&big).class);
    }

    #[test]
    fn welding_joins_equal_values_including_signed_zeros_and_never_nan() {
        let mut mesh = mesh_of(vec![Vec3::ZERO, Vec3::X], vec![Vec3::Z; 2], vec![Vec2::ZERO, Vec2::X], Vec::new());
        let zero_copy = copy_vertex(&mut mesh, 0, true);
        assert_eq!(mesh.positions[zero_copy as usize].x.to_bits(), (-0.0f32).to_bits());
        let other_copy = copy_vertex(&mut mesh, 1, false);
        mesh.positions.push(Vec3::NAN);
        mesh.normals.push(Vec3::Z);
        mesh.uvs.push(Vec2::ZERO);
        copy_vertex(&mut mesh, 4, false);
        // Differs only in the UV's v, by less than 1 − v can hold: welds as MikkTSpace sees it.
        mesh.positions.push(Vec3::X);
        mesh.normals.push(Vec3::Z);
        mesh.uvs.push(Vec2::new(1.0, 1e-9));
        let weld = weld(&mesh);
        let c = &weld.class;
        assert_eq!(c[zero_copy as usize], c[0]);
        assert_eq!(c[other_copy as usize], c[1]);
        assert_ne!(c[0], c[1]);
        assert_ne!(c[4], c[5], "NaN welds with nothing");
        assert_eq!(c[6], c[1]);
        assert_eq!(weld.count, 4);
    }
}
