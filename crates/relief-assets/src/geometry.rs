//! Turning the attribute arrays an importer read into a valid `relief_core::Mesh`: range and
//! finiteness checks, missing normals (flat for glTF, as its specification requires; smooth for
//! OBJ), tangents (supplied ones kept as given, MikkTSpace for normal-mapped primitives). The
//! optional attributes (`TEXCOORD_1`, `COLOR_0`) go into the mesh, which keeps them in step when
//! vertices are split or de-indexed.

use glam::{Vec2, Vec3, Vec4};
use relief_core::normals::{flat_normals, smooth_normals};
use std::time::{Duration, Instant};

use relief_core::tangents::{TangentMethod, generate_tangents_with_threads, orthonormal_fallback};
use relief_core::{Mesh, MeshError, OptionalAttributes};

/// A V-up texture coordinate (origin bottom-left: OBJ's `vt`, Assimp's) to Relief's UV (origin
/// top-left, v down). The one place that flip happens, for every importer that needs it.
pub fn v_up_uv_to_relief(uv: glam::Vec2) -> glam::Vec2 {
    glam::Vec2::new(uv.x, 1.0 - uv.y)
}

/// Slope scale, in height units per texel, applied when a grey bump/height image is turned into a
/// normal map (OBJ's `map_Bump`, Assimp's height slot).
pub const BUMP_STRENGTH: f32 = 2.0;

use crate::ImportedMesh;

/// What to do when a primitive has no normals.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MissingNormals {
    /// De-index and give each triangle its face normal (glTF 2.0, "Meshes": flat normals).
    Flat,
    /// Angle-weighted smooth normals over the shared vertices (what OBJ exporters intend).
    Smooth,
}

/// The attributes of one primitive as read, before any of them is trusted.
#[derive(Clone, Debug, Default)]
pub struct RawPrimitive {
    pub name: String,
    pub positions: Vec<Vec3>,
    pub normals: Option<Vec<Vec3>>,
    pub uv0: Option<Vec<Vec2>>,
    pub uv1: Option<Vec<Vec2>>,
    pub colors: Option<Vec<Vec4>>,
    pub tangents: Option<Vec<Vec4>>,
    /// Three per triangle; a non-indexed primitive gets `0..n`.
    pub indices: Vec<u32>,
}

/// How the finished mesh will be shaded, which decides whether tangents are worth generating.
#[derive(Clone, Copy, Debug)]
pub struct Shading {
    pub normal_mapped: bool,
    /// The UV set the normal texture reads; tangents must follow that set's gradients.
    pub normal_uv_set: u32,
    pub missing_normals: MissingNormals,
}

/// Why a primitive cannot be imported.
#[derive(Debug)]
pub enum GeometryError {
    Invalid(String),
    Mesh(MeshError),
}

/// Replaces non-finite entries with `fallback(i)` and returns how many there were.
fn sanitise<T: Copy>(values: &mut [T], finite: impl Fn(&T) -> bool, fallback: impl Fn(usize) -> T) -> usize {
    let mut count = 0;
    for (i, v) in values.iter_mut().enumerate() {
        if !finite(v) {
            *v = fallback(i);
            count += 1;
        }
    }
    count
}

/// Builds the mesh, or says why the primitive is unusable. Non-finite normals, UVs, tangents and
/// colours are sanitised (with a message pushed to `warnings`); non-finite positions and
/// out-of-range indices are errors, because no replacement would put the geometry where the file
/// meant it.
pub fn finish(raw: RawPrimitive, shading: Shading, warnings: &mut Vec<String>) -> Result<ImportedMesh, GeometryError> {
    finish_with_threads(raw, shading, relief_core::parallel::available_threads(), warnings).map(|(mesh, _)| mesh)
}

/// One primitive's result from [`finish_all`]: the mesh or why not, what it survived, and the time
/// its tangent generation took.
pub type Finished = (Result<ImportedMesh, GeometryError>, Vec<String>, Duration);

/// [`finish`] for every primitive of a model, spread over `threads` threads (across primitives,
/// and within any primitive large enough to split its tangent generation). Results come back in
/// the order given.
pub fn finish_all(jobs: Vec<(RawPrimitive, Shading)>, threads: usize) -> Vec<Finished> {
    relief_core::parallel::run_jobs(
        jobs,
        threads,
        relief_core::tangents::parallel_split_at(threads),
        |(raw, _)| raw.indices.len() / 3,
        |(raw, shading), threads| {
            let mut warnings = Vec::new();
            match finish_with_threads(raw, shading, threads, &mut warnings) {
                Ok((mesh, tangent_time)) => (Ok(mesh), warnings, tangent_time),
                Err(e) => (Err(e), warnings, Duration::ZERO),
            }
        },
    )
}

/// [`finish`] with tangent generation on at most `threads` threads; also returns how long that took.
pub fn finish_with_threads(
    raw: RawPrimitive,
    shading: Shading,
    threads: usize,
    warnings: &mut Vec<String>,
) -> Result<(ImportedMesh, Duration), GeometryError> {
    let vertex_count = raw.positions.len();
    if !raw.indices.len().is_multiple_of(3) {
        return Err(GeometryError::Invalid(format!(
            "{} indices is not a whole number of triangles",
            raw.indices.len()
        )));
    }
    if let Some((at, &index)) = raw.indices.iter().enumerate().find(|&(_, &i)| i as usize >= vertex_count) {
        return Err(GeometryError::Invalid(format!(
            "index {index} at position {at} is out of range for {vertex_count} vertices"
        )));
    }
    if let Some(at) = raw.positions.iter().position(|p| !p.is_finite()) {
        return Err(GeometryError::Invalid(format!("vertex {at} has a non-finite position")));
    }
    for (name, len) in [
        ("NORMAL", raw.normals.as_ref().map(Vec::len)),
        ("TEXCOORD_0", raw.uv0.as_ref().map(Vec::len)),
        ("TEXCOORD_1", raw.uv1.as_ref().map(Vec::len)),
        ("COLOR_0", raw.colors.as_ref().map(Vec::len)),
        ("TANGENT", raw.tangents.as_ref().map(Vec::len)),
    ] {
        if let Some(len) = len
            && len != vertex_count
        {
            return Err(GeometryError::Invalid(format!("{name} has {len} entries for {vertex_count} positions")));
        }
    }

    let RawPrimitive { name, positions, mut normals, uv0, mut uv1, mut colors, mut tangents, indices } = raw;
    let mut uvs = uv0.unwrap_or_else(|| vec![Vec2::ZERO; vertex_count]);
    let mut note = |what: &str, count: usize| {
        if count > 0 {
            warnings.push(format!("{name}: {count} {what} replaced"));
        }
    };
    if let Some(n) = normals.as_mut() {
        // Zero-length normals carry no direction either; the shader would normalise them to NaN.
        let usable = |v: &Vec3| v.is_finite() && v.length_squared() > 0.0;
        if !n.iter().all(usable) {
            let smooth = smooth_normals(&positions, &indices);
            note("non-finite normals (by smooth normals)", sanitise(n, |v| v.is_finite(), |i| smooth[i]));
            note("zero-length normals (by smooth normals)", sanitise(n, |v| v.length_squared() > 0.0, |i| smooth[i]));
        }
    }
    note("non-finite UVs (by 0, 0)", sanitise(&mut uvs, |v| v.is_finite(), |_| Vec2::ZERO));
    if let Some(u) = uv1.as_mut() {
        note("non-finite TEXCOORD_1 values (by 0, 0)", sanitise(u, |v| v.is_finite(), |_| Vec2::ZERO));
    }
    if let Some(c) = colors.as_mut() {
        note("non-finite colours (by white)", sanitise(c, |v| v.is_finite(), |_| Vec4::ONE));
    }

    let optional = OptionalAttributes { uv1, colors };
    let mut mesh = Mesh { positions, normals: Vec::new(), uvs, tangents: Vec::new(), indices, optional };
    match normals {
        Some(n) => mesh.normals = n,
        None if shading.missing_normals == MissingNormals::Smooth => {
            mesh.normals = smooth_normals(&mesh.positions, &mesh.indices);
        }
        None => {
            // glTF: "When normals are not specified, client implementations MUST calculate flat
            // normals and the provided tangents (if present) MUST be ignored."
            tangents = None;
            mesh = flat_normals(&mesh);
        }
    }

    let tangents_supplied = tangents.is_some();
    let mut tangent_time = Duration::ZERO;
    match tangents {
        Some(mut t) => {
            // Used exactly as given (handedness included); only unusable values are replaced.
            let normals = &mesh.normals;
            note(
                "non-finite tangents (by an orthonormal fallback)",
                sanitise(&mut t, |v| v.is_finite(), |i| orthonormal_fallback(normals[i])),
            );
            mesh.tangents = t;
        }
        None if shading.normal_mapped => {
            // Tangents follow the gradients of the set the normal map reads: generate them from
            // that set, then put the sets back.
            let set_1 = shading.normal_uv_set == 1;
            let swap_sets = |mesh: &mut Mesh| {
                if set_1 && let Some(u) = mesh.optional.uv1.as_mut() {
                    std::mem::swap(&mut mesh.uvs, u);
                }
            };
            swap_sets(&mut mesh);
            let started = Instant::now();
            let generated = generate_tangents_with_threads(&mut mesh, TangentMethod::MikkTSpace, threads);
            tangent_time = started.elapsed();
            swap_sets(&mut mesh);
            generated.map_err(GeometryError::Mesh)?;
        }
        None => mesh.tangents = mesh.normals.iter().map(|&n| orthonormal_fallback(n)).collect(),
    }
    mesh.validate().map_err(GeometryError::Mesh)?;
    Ok((ImportedMesh { name, mesh, tangents_supplied }, tangent_time))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad() -> RawPrimitive {
        RawPrimitive {
            name: "quad".into(),
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
            uv0: Some(vec![Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.0), Vec2::new(1.0, 0.0), Vec2::ZERO]),
            uv1: Some(vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y]),
            colors: Some(vec![Vec4::X, Vec4::Y, Vec4::Z, Vec4::W]),
            indices: vec![0, 1, 2, 0, 2, 3],
            ..Default::default()
        }
    }

    const GLTF: Shading = Shading { normal_mapped: true, normal_uv_set: 0, missing_normals: MissingNormals::Flat };

    #[test]
    fn flat_normals_keep_extra_attributes_with_their_vertices() {
        let raw = quad();
        let mut warnings = Vec::new();
        let m = finish(raw.clone(), GLTF, &mut warnings).expect("valid");
        assert_eq!(m.mesh.vertex_count(), 6, "de-indexed");
        let uv1 = m.mesh.optional.uv1.as_ref().expect("kept");
        let colors = m.mesh.optional.colors.as_ref().expect("kept");
        for (corner, &v) in m.mesh.indices.iter().enumerate() {
            let source = raw.indices[corner] as usize;
            assert_eq!(m.mesh.positions[v as usize], raw.positions[source]);
            assert_eq!(uv1[v as usize], raw.uv1.as_ref().expect("set")[source]);
            assert_eq!(colors[v as usize], raw.colors.as_ref().expect("set")[source]);
        }
        assert!(m.mesh.normals.iter().all(|&n| n == Vec3::Z));
        // Bitangent up the image: v decreases with +y here, so it is +y.
        for t in &m.mesh.tangents {
            assert!(t.truncate().abs_diff_eq(Vec3::X, 1e-5) && t.w == 1.0, "{t}");
        }
        assert!(warnings.is_empty());
    }

    #[test]
    fn bad_primitives_are_errors_and_bad_attributes_are_sanitised() {
        let mut w = Vec::new();
        let mut raw = quad();
        raw.indices[4] = 9;
        assert!(matches!(finish(raw, GLTF, &mut w), Err(GeometryError::Invalid(m)) if m.contains("out of range")));
        let mut raw = quad();
        raw.positions[2].x = f32::NAN;
        assert!(
            matches!(finish(raw, GLTF, &mut w), Err(GeometryError::Invalid(m)) if m.contains("non-finite position"))
        );
        let mut raw = quad();
        raw.indices.pop();
        assert!(finish(raw, GLTF, &mut w).is_err());
        let mut raw = quad();
        raw.normals = Some(vec![Vec3::Z, Vec3::NAN, Vec3::ZERO, Vec3::Z]);
        raw.uv0.as_mut().expect("set")[3] = Vec2::splat(f32::INFINITY);
        let m = finish(raw, GLTF, &mut w).expect("sanitised");
        assert!(m.mesh.normals.iter().all(|&n| n == Vec3::Z));
        assert_eq!(w.len(), 3, "{w:?}");
    }
}
