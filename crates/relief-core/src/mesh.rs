//! Indexed triangle meshes: the one vertex layout every importer and primitive produces, with the
//! attributes only some meshes have ([`OptionalAttributes`]) carried inside the mesh itself.

use glam::{Vec2, Vec3, Vec4};

/// An indexed triangle list with one normal, UV and tangent per vertex.
///
/// All four attribute arrays have the same length, and so has every present optional attribute;
/// `indices` holds three entries per triangle, counter-clockwise when seen from the side the
/// normal points to.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions in the mesh's local space.
    pub positions: Vec<Vec3>,
    /// Unit vertex normals in local space (transform them with the inverse transpose).
    pub normals: Vec<Vec3>,
    /// Texture coordinates, (0, 0) at the image's top-left.
    pub uvs: Vec<Vec2>,
    /// xyz along +u, w = ±1; bitangent = cross(normal, xyz) · w points up the image (−v).
    pub tangents: Vec<Vec4>,
    /// Three vertex indices per triangle.
    pub indices: Vec<u32>,
    /// Per-vertex data beyond the four attributes every mesh has.
    pub optional: OptionalAttributes,
}

/// Vertex attributes that some models carry and others do not. Each, when present, has one entry
/// per vertex of its mesh, and code that adds, splits or reorders vertices keeps it in step
/// ([`OptionalAttributes::gather`], [`OptionalAttributes::push_copies`]).
///
/// Joints and weights, then morph targets, join here the same way: an `Option` field, a line in
/// each method below, a check in [`OptionalAttributes::check`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OptionalAttributes {
    /// A second UV set (glTF's `TEXCOORD_1`, which occlusion maps often use), same convention as
    /// [`Mesh::uvs`].
    pub uv1: Option<Vec<Vec2>>,
    /// Vertex colours (glTF's `COLOR_0`), linear RGBA, multiplying the base colour.
    pub colors: Option<Vec<Vec4>>,
}

/// What a vertex made up from nothing gets: the values that leave shading as without the attribute.
const UV1_FALLBACK: Vec2 = Vec2::ZERO;
const COLOR_FALLBACK: Vec4 = Vec4::ONE;

fn gather_values<T: Copy>(values: &Option<Vec<T>>, source: &[usize], fallback: T) -> Option<Vec<T>> {
    values.as_ref().map(|v| source.iter().map(|&i| v.get(i).copied().unwrap_or(fallback)).collect())
}

fn push_copied<T: Copy>(values: &mut Option<Vec<T>>, source: &[usize], fallback: T) {
    if let Some(v) = values.as_mut() {
        let copies: Vec<T> = source.iter().map(|&i| v.get(i).copied().unwrap_or(fallback)).collect();
        v.extend(copies);
    }
}

impl OptionalAttributes {
    /// True when the mesh has none of the optional attributes.
    pub fn is_empty(&self) -> bool {
        let Self { uv1, colors } = self;
        uv1.is_none() && colors.is_none()
    }

    /// The attributes of a mesh rebuilt from this one, whose vertex `i` is the old vertex
    /// `source[i]` (de-indexing, reordering). An index past the end gets the neutral value.
    pub fn gather(&self, source: &[usize]) -> Self {
        let Self { uv1, colors } = self;
        Self { uv1: gather_values(uv1, source, UV1_FALLBACK), colors: gather_values(colors, source, COLOR_FALLBACK) }
    }

    /// Appends a copy of each vertex in `source`, for vertices split off the mesh's end.
    pub fn push_copies(&mut self, source: &[usize]) {
        let Self { uv1, colors } = self;
        push_copied(uv1, source, UV1_FALLBACK);
        push_copied(colors, source, COLOR_FALLBACK);
    }

    /// Checks that each present attribute has one entry per vertex and only finite values.
    pub fn check(&self, vertices: usize) -> Result<(), MeshError> {
        let Self { uv1, colors } = self;
        for (name, len) in [("uv1", uv1.as_ref().map(Vec::len)), ("colors", colors.as_ref().map(Vec::len))] {
            if let Some(len) = len
                && len != vertices
            {
                return Err(MeshError::AttributeLength { name, len, expected: vertices });
            }
        }
        if let Some(at) = uv1.as_ref().and_then(|v| v.iter().position(|t| !t.is_finite())) {
            return Err(MeshError::NonFinite { name: "uv1", at });
        }
        if let Some(at) = colors.as_ref().and_then(|v| v.iter().position(|c| !c.is_finite())) {
            return Err(MeshError::NonFinite { name: "color", at });
        }
        Ok(())
    }
}

/// A mesh that breaks the layout contract; produced by [`Mesh::validate`] for data from outside.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// An attribute array (or a present optional attribute) does not have one entry per position.
    #[error("attribute `{name}` has {len} entries but the mesh has {expected} positions")]
    AttributeLength {
        /// The field: `normals`, `uvs`, `tangents`, `uv1` or `colors`.
        name: &'static str,
        /// Entries the attribute has.
        len: usize,
        /// Entries it should have: the number of positions.
        expected: usize,
    },
    /// `indices.len()`, which is not a multiple of 3.
    #[error("index count {0} is not a multiple of 3")]
    IndexCount(usize),
    /// A triangle refers to a vertex the mesh does not have.
    #[error("index {index} at position {at} is out of range for {vertices} vertices")]
    IndexOutOfRange {
        /// Where in `indices` the bad index sits.
        at: usize,
        /// The index itself.
        index: u32,
        /// Vertices the mesh has.
        vertices: usize,
    },
    /// An attribute holds a NaN or an infinity.
    #[error("vertex {at} has a non-finite {name}")]
    NonFinite {
        /// The attribute, singular: `position`, `normal`, `uv`, `tangent`, `uv1` or `color`.
        name: &'static str,
        /// The first vertex with a non-finite value.
        at: usize,
    },
    /// Tangent generation could not finish; the text says why. Nothing in this crate produces it
    /// at present (a MikkTSpace failure falls back to per-triangle tangents).
    #[error("tangent generation failed: {0}")]
    Tangents(String),
}

impl Mesh {
    /// Vertices: the length of `positions` (and of every other attribute in a valid mesh).
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Triangles: `indices.len() / 3`, a trailing partial triangle not counted.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The three vertex indices of each triangle.
    pub fn triangles(&self) -> impl Iterator<Item = [u32; 3]> + '_ {
        self.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]])
    }

    /// The attribute lengths (tangents too, `with_tangents`) and the index buffer's shape and
    /// range: what [`validate`](Self::validate) and tangent generation both check first.
    pub(crate) fn check_layout(&self, with_tangents: bool) -> Result<(), MeshError> {
        let expected = self.positions.len();
        let lengths = [("normals", self.normals.len()), ("uvs", self.uvs.len()), ("tangents", self.tangents.len())];
        for &(name, len) in &lengths[..if with_tangents { 3 } else { 2 }] {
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
        Ok(())
    }

    /// Checks the layout contract so the renderer can trust every index and attribute.
    pub fn validate(&self) -> Result<(), MeshError> {
        self.check_layout(true)?;
        let non_finite = |name: &'static str, at: Option<usize>| match at {
            Some(at) => Err(MeshError::NonFinite { name, at }),
            None => Ok(()),
        };
        non_finite("position", self.positions.iter().position(|p| !p.is_finite()))?;
        non_finite("normal", self.normals.iter().position(|n| !n.is_finite()))?;
        non_finite("uv", self.uvs.iter().position(|t| !t.is_finite()))?;
        non_finite("tangent", self.tangents.iter().position(|t| !t.is_finite()))?;
        self.optional.check(self.positions.len())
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
            // UVs and colours do not move with the geometry; morph targets will, when they come.
            optional: self.optional.clone(),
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
            optional: OptionalAttributes::default(),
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
    fn validate_checks_each_present_optional_attribute_by_name() {
        let mut m = triangle();
        m.optional.uv1 = Some(vec![Vec2::ZERO; 3]);
        m.optional.colors = Some(vec![Vec4::ONE; 3]);
        assert_eq!(m.validate(), Ok(()));

        let mut short = m.clone();
        short.optional.uv1 = Some(vec![Vec2::ZERO; 2]);
        let e = short.validate().unwrap_err();
        assert_eq!(e, MeshError::AttributeLength { name: "uv1", len: 2, expected: 3 });
        assert_eq!(e.to_string(), "attribute `uv1` has 2 entries but the mesh has 3 positions");
        let mut long = m.clone();
        long.optional.colors = Some(vec![Vec4::ONE; 4]);
        assert_eq!(long.validate(), Err(MeshError::AttributeLength { name: "colors", len: 4, expected: 3 }));

        let mut nan = m.clone();
        nan.optional.uv1.as_mut().unwrap()[2].x = f32::NAN;
        assert_eq!(nan.validate(), Err(MeshError::NonFinite { name: "uv1", at: 2 }));
        let mut infinite = m.clone();
        infinite.optional.colors.as_mut().unwrap()[0].w = f32::INFINITY;
        let e = infinite.validate().unwrap_err();
        assert_eq!(e, MeshError::NonFinite { name: "color", at: 0 });
        assert_eq!(e.to_string(), "vertex 0 has a non-finite color");

        // An absent attribute is not an empty one: no entries is one entry short per vertex.
        let mut empty = triangle();
        empty.optional.colors = Some(Vec::new());
        assert_eq!(empty.validate(), Err(MeshError::AttributeLength { name: "colors", len: 0, expected: 3 }));
    }

    #[test]
    fn optional_attributes_follow_their_vertices_when_meshes_are_rebuilt() {
        // Two triangles mirrored about x = 0 (u runs towards the seam on both sides), so MikkTSpace
        // must split the two shared vertices; de-indexing moves every vertex.
        let mut m = Mesh {
            positions: vec![Vec3::Y, Vec3::NEG_Y, Vec3::NEG_X, Vec3::X],
            normals: vec![Vec3::Z; 4],
            uvs: vec![Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 0.5), Vec2::new(0.0, 0.5)],
            tangents: Vec::new(),
            indices: vec![2, 1, 0, 3, 0, 1],
            optional: OptionalAttributes {
                uv1: Some((0..4).map(|i| Vec2::splat(i as f32)).collect()),
                colors: Some((0..4).map(|i| Vec4::splat(i as f32 / 4.0)).collect()),
            },
        };
        let source_of = |mesh: &Mesh, v: usize| mesh.optional.uv1.as_ref().unwrap()[v].x as usize;

        let flat = crate::normals::flat_normals(&m);
        assert_eq!(flat.validate(), Ok(()));
        for (corner, &v) in flat.indices.iter().enumerate() {
            assert_eq!(source_of(&flat, v as usize), m.indices[corner] as usize);
        }

        crate::tangents::generate_tangents(&mut m, crate::TangentMethod::MikkTSpace).unwrap();
        assert!(m.vertex_count() > 4, "the mirror seam splits vertices");
        assert_eq!(m.validate(), Ok(()));
        for v in 0..m.vertex_count() {
            let source = source_of(&m, v);
            assert_eq!(m.positions[v], m.positions[source], "vertex {v} keeps the attributes of {source}");
            assert_eq!(m.optional.colors.as_ref().unwrap()[v], Vec4::splat(source as f32 / 4.0));
        }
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
