//! Indexed triangle meshes: the one vertex layout every importer and primitive produces.

use glam::{Vec2, Vec3, Vec4};

/// An indexed triangle list with one normal, UV and tangent per vertex.
///
/// All four attribute arrays have the same length; `indices` holds three entries per triangle,
/// counter-clockwise when seen from the side the normal points to.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    /// Texture coordinates, (0, 0) at the image's top-left.
    pub uvs: Vec<Vec2>,
    /// xyz along +u, w = ±1; bitangent = cross(normal, xyz) · w points up the image (−v).
    pub tangents: Vec<Vec4>,
    pub indices: Vec<u32>,
}

/// A mesh that breaks the layout contract; produced by [`Mesh::validate`] for data from outside.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    #[error("attribute `{name}` has {len} entries but the mesh has {expected} positions")]
    AttributeLength { name: &'static str, len: usize, expected: usize },
    #[error("index count {0} is not a multiple of 3")]
    IndexCount(usize),
    #[error("index {index} at position {at} is out of range for {vertices} vertices")]
    IndexOutOfRange { at: usize, index: u32, vertices: usize },
    #[error("vertex {at} has a non-finite {name}")]
    NonFinite { name: &'static str, at: usize },
    #[error("tangent generation failed: {0}")]
    Tangents(String),
}

impl Mesh {
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The three vertex indices of each triangle.
    pub fn triangles(&self) -> impl Iterator<Item = [u32; 3]> + '_ {
        self.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]])
    }

    /// Checks the layout contract so the renderer can trust every index and attribute.
    pub fn validate(&self) -> Result<(), MeshError> {
        let expected = self.positions.len();
        for (name, len) in [("normals", self.normals.len()), ("uvs", self.uvs.len()), ("tangents", self.tangents.len())]
        {
            if len != expected {
                return Err(MeshError::AttributeLength { name, len, expected });
            }
        }
        if !self.indices.len().is_multiple_of(3) {
            return Err(MeshError::IndexCount(self.indices.len()));
        }
        if let Some((at, &index)) = self.indices.iter().enumerate().find(|&(_, &i)| i as usize >= expected) {
            return Err(MeshError::IndexOutOfRange { at, index, vertices: expected });
        }
        let non_finite = |name: &'static str, at: Option<usize>| match at {
            Some(at) => Err(MeshError::NonFinite { name, at }),
            None => Ok(()),
        };
        non_finite("position", self.positions.iter().position(|p| !p.is_finite()))?;
        non_finite("normal", self.normals.iter().position(|n| !n.is_finite()))?;
        non_finite("uv", self.uvs.iter().position(|t| !t.is_finite()))?;
        non_finite("tangent", self.tangents.iter().position(|t| !t.is_finite()))?;
        Ok(())
    }

    /// Applies `world_from_local` to positions, its inverse transpose to normals and its upper 3×3 to
    /// tangents (keeping w, and flipping it when the transform mirrors), so a baked mesh shades as the
    /// transformed one would.
    pub fn transformed(&self, world_from_local: glam::Mat4) -> Mesh {
        let linear = glam::Mat3::from_mat4(world_from_local);
        let normal_from_local = linear.inverse().transpose();
        let mirror = if linear.determinant() < 0.0 { -1.0 } else { 1.0 };
        Mesh {
            positions: self.positions.iter().map(|&p| world_from_local.transform_point3(p)).collect(),
            normals: self.normals.iter().map(|&n| (normal_from_local * n).normalize_or_zero()).collect(),
            uvs: self.uvs.clone(),
            tangents: self
                .tangents
                .iter()
                .map(|t| (linear * t.truncate()).normalize_or_zero().extend(t.w * mirror))
                .collect(),
            indices: self.indices.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn triangle() -> Mesh {
        Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            normals: vec![Vec3::Z; 3],
            uvs: vec![Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 0.0)],
            tangents: vec![Vec4::new(1.0, 0.0, 0.0, 1.0); 3],
            indices: vec![0, 1, 2],
        }
    }

    #[test]
    fn validate_accepts_a_well_formed_triangle() {
        assert_eq!(triangle().validate(), Ok(()));
    }

    #[test]
    fn validate_names_what_is_wrong() {
        let mut m = triangle();
        m.indices[2] = 7;
        assert_eq!(m.validate(), Err(MeshError::IndexOutOfRange { at: 2, index: 7, vertices: 3 }));
        let mut m = triangle();
        m.uvs.pop();
        assert_eq!(m.validate(), Err(MeshError::AttributeLength { name: "uvs", len: 2, expected: 3 }));
        let mut m = triangle();
        m.positions[1].y = f32::NAN;
        assert_eq!(m.validate(), Err(MeshError::NonFinite { name: "position", at: 1 }));
        let mut m = triangle();
        m.indices.push(0);
        assert_eq!(m.validate(), Err(MeshError::IndexCount(4)));
    }

    #[test]
    fn transformed_uses_inverse_transpose_for_normals() {
        // A 45° slope stretched 4× along x: the normal must tilt towards +y, not follow the stretch.
        let mut m = triangle();
        m.normals = vec![Vec3::new(1.0, 1.0, 0.0).normalize(); 3];
        let stretched = m.transformed(glam::Mat4::from_scale(Vec3::new(4.0, 1.0, 1.0)));
        let n = stretched.normals[0];
        let expected = Vec3::new(0.25, 1.0, 0.0).normalize();
        assert!((n - expected).length() < 1e-6, "{n} vs {expected}");
        // A mirror flips the handedness sign so bitangents stay on the right side.
        let mirrored = triangle().transformed(glam::Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)));
        assert_eq!(mirrored.tangents[0].w, -1.0);
    }
}
