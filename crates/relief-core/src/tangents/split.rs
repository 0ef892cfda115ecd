//! MikkTSpace's per-corner tangents turned into per-vertex ones: each vertex takes its corners'
//! tangent, orthogonalised against its normal, and is split into copies where its corners disagree
//! (a UV mirror seam, a change of handedness) rather than averaging the tangents away.

use glam::{Vec3, Vec4};

use super::corners::{CornerTangents, NONE};
use super::orthogonal::{orthogonalise_four, orthonormal_fallback};
use crate::Mesh;

/// Two corner tangents this close are the same tangent (MikkTSpace gives bitwise-equal results
/// within one vertex group, so only genuinely different groups exceed it).
fn same_tangent(a: Vec4, b: Vec4) -> bool {
    a.w == b.w && a.truncate().abs_diff_eq(b.truncate(), 1e-5)
}

/// Gives each vertex the tangent of its corners, after `orthogonalise` against its normal, and
/// splits it where its corners disagree.
pub(super) fn split_vertices(mesh: &mut Mesh, corners: &CornerTangents) {
    let original = mesh.positions.len();
    let mut tangents = vec![Vec4::ZERO; original];
    // The entry of MikkTSpace's values each vertex (and then each copy) took its value from,
    // before orthogonalising: the corners of one group share an entry, so most corners are
    // settled by comparing two indices, and a value is read only where they differ.
    let mut entry_of = vec![NONE; original];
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
        if entry == NONE {
            continue;
        }
        let v = mesh.indices[corner] as usize;
        let first = entry_of[v] == NONE;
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
        if entry_of[v] == NONE {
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
