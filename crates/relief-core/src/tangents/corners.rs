//! MikkTSpace's result per corner, shared by the algorithm (`mikk`), the threaded split
//! (`chunks`), the vertex splitting (`split`) and the `bevy_mikktspace` reference.

use glam::Vec4;

/// The one marker for an absent `u32` index in `tangents/`: no entry, no neighbour, no copy.
pub(crate) const NONE: u32 = u32::MAX;

/// MikkTSpace's tangent for each corner (xyz, and w = +1 where the UVs are not mirrored, −1
/// where they are), as an index into a table of values: the corners of one vertex group share an
/// entry, so the per-corner list costs 4 bytes a corner instead of a value each.
#[derive(Clone, Debug, Default)]
pub(crate) struct CornerTangents {
    /// Per corner, its entry in `values`, or [`NONE`] where MikkTSpace gives none
    /// (a degenerate triangle with no healthy neighbour, or a corner nothing reached).
    pub(crate) of_corner: Vec<u32>,
    pub(crate) values: Vec<Vec4>,
}

impl CornerTangents {
    /// `corners` corners, none with a tangent yet.
    pub(crate) fn empty(corners: usize) -> Self {
        CornerTangents { of_corner: vec![NONE; corners], values: Vec::new() }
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
    pub(super) fn extend_from(&mut self, part: &CornerTangents, corners: std::ops::Range<usize>) {
        let offset = self.values.len() as u32;
        self.of_corner.extend(part.of_corner[corners].iter().map(|&i| if i == NONE { i } else { i + offset }));
        self.values.extend_from_slice(&part.values);
    }
}
