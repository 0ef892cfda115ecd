//! `bevy_mikktspace` (a port of Mikkelsen's mikktspace.c) behind the same interface as Relief's
//! own MikkTSpace, so tests and `relief bench` can check the two agree and time them side by side.
//! Built for this crate's tests and with the `bevy-reference` feature; the engine never calls it.

use glam::Vec4;

use super::corners::{CornerTangents, NONE};
use super::mikk::mikk_uv;
use crate::{Mesh, MeshError};

/// [`generate_tangents`](super::generate_tangents) with [`MikkTSpace`](super::TangentMethod::MikkTSpace)
/// on one thread, with `bevy_mikktspace` computing the corner tangents: the same checks, the same
/// orthogonalisation and the same vertex splits, so the results can be compared value for value.
pub fn generate_tangents_bevy(mesh: &mut Mesh) -> Result<(), MeshError> {
    super::check_inputs(mesh)?;
    let corners = corner_tangents(mesh, None);
    super::split::split_vertices(mesh, &corners);
    Ok(())
}

/// `bevy_mikktspace`'s tangent for each corner of the given triangles (all, or the `listed` ones
/// in that order), encoded as [`super::mikk::corner_tangents`] encodes its own.
pub(crate) fn corner_tangents(mesh: &Mesh, listed: Option<&[u32]>) -> CornerTangents {
    let count = listed.map_or(mesh.indices.len() / 3, <[u32]>::len);
    let mut tangents = CornerTangents::empty(count * 3);
    tangents.values.reserve_exact(count * 3);
    let mut corners = Corners { mesh, listed, tangents };
    // Its error type has no variants: it cannot fail.
    if bevy_mikktspace::generate_tangents(&mut corners).is_err() {
        return CornerTangents::empty(count * 3);
    }
    corners.tangents
}

/// Feeds `bevy_mikktspace` one entry per triangle corner and records what it returns per corner.
struct Corners<'a> {
    mesh: &'a Mesh,
    listed: Option<&'a [u32]>,
    tangents: CornerTangents,
}

impl Corners<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        let triangle = self.listed.map_or(face, |t| t[face] as usize);
        self.mesh.indices[triangle * 3 + vert] as usize
    }
}

impl bevy_mikktspace::Geometry for Corners<'_> {
    fn num_faces(&self) -> usize {
        self.listed.map_or(self.mesh.indices.len() / 3, <[u32]>::len)
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.vertex(face, vert)].to_array()
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.normals[self.vertex(face, vert)].to_array()
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        mikk_uv(self.mesh.uvs[self.vertex(face, vert)])
    }

    fn set_tangent(&mut self, tangent_space: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
        // Called once per corner: each gets an entry of its own.
        match tangent_space {
            Some(ts) => self.tangents.set(face * 3 + vert, Vec4::from_array(ts.tangent_encoded())),
            None => self.tangents.of_corner[face * 3 + vert] = NONE,
        }
    }
}
