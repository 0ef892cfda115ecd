//! Relief's MikkTSpace against `bevy_mikktspace` on every mesh of the corpus: the same vertex
//! splits and bitwise the same tangents, on one thread and on several.

#![allow(clippy::unwrap_used)]

mod common;

use common::files;

use relief_core::Mesh;
use relief_core::tangents::{TangentMethod, generate_tangents_with_threads, reference};

/// Checks that one mesh's tangents equal `bevy_mikktspace`'s bit for bit (the sign of a zero
/// included) and returns how many tangents were compared.
fn compare(name: &str, source: &Mesh) -> usize {
    let mut source = source.clone();
    source.tangents.clear();
    let mut theirs = source.clone();
    reference::generate_tangents_bevy(&mut theirs).unwrap();
    let mut compared = 0;
    for threads in [1, 3] {
        let mut ours = source.clone();
        generate_tangents_with_threads(&mut ours, TangentMethod::MikkTSpace, threads).unwrap();
        assert_eq!(ours.vertex_count(), theirs.vertex_count(), "{name}, {threads} threads: vertex count");
        assert_eq!(ours.indices, theirs.indices, "{name}, {threads} threads: vertex splits");
        assert_eq!(ours.tangents.len(), theirs.tangents.len(), "{name}, {threads} threads: tangent count");
        for (i, (a, b)) in ours.tangents.iter().zip(&theirs.tangents).enumerate() {
            let bits = |t: &glam::Vec4| t.to_array().map(f32::to_bits);
            assert_eq!(bits(a), bits(b), "{name}, {threads} threads: vertex {i}: {a:?} vs {b:?}");
        }
        compared += ours.tangents.len();
    }
    compared
}

#[test]
fn every_corpus_mesh_gets_bevy_mikktspace_tangents() {
    let corpus = common::corpus();
    let mut paths = Vec::new();
    files(&corpus, &["gltf", "glb", "obj"], &mut paths);
    assert!(paths.len() >= 20, "expected the whole corpus, found {} files", paths.len());
    let (mut meshes, mut triangles, mut tangents) = (0, 0, 0);
    for path in &paths {
        let imported = relief_assets::import(path).unwrap_or_else(|e| panic!("{e}"));
        let file = path.strip_prefix(&corpus).unwrap().display().to_string();
        for m in &imported.meshes {
            tangents += compare(&format!("{file}: {}", m.name), &m.mesh);
            meshes += 1;
            triangles += m.mesh.triangle_count();
        }
    }
    assert!(meshes >= 20, "only {meshes} meshes");
    eprintln!("{meshes} meshes, {triangles} triangles: {tangents} tangents bitwise equal to bevy_mikktspace's");
}

/// The 100k-triangle dragon, read through Assimp, with planar UVs from its bounding box (it has
/// none, and without UVs every triangle would be degenerate to MikkTSpace).
#[cfg(feature = "assimp")]
#[test]
fn the_dragon_gets_bevy_mikktspace_tangents() {
    let corpus = common::corpus();
    let imported = relief_assets::import(corpus.join("meshes/dragon_100k_vcg.ply")).unwrap();
    let mut mesh = imported.meshes[0].mesh.clone();
    let (lo, hi) =
        mesh.positions.iter().fold((glam::Vec3::MAX, glam::Vec3::MIN), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    let size = (hi - lo).max(glam::Vec3::splat(1e-6));
    mesh.uvs = mesh.positions.iter().map(|p| ((*p - lo) / size).truncate()).collect();
    assert!(mesh.triangle_count() >= 90_000);
    let tangents = compare("dragon", &mesh);
    eprintln!("dragon: {tangents} tangents bitwise equal to bevy_mikktspace's");
}
