//! Relief's MikkTSpace against `bevy_mikktspace` on every mesh of the shared corpus: the same
//! vertex splits and tangents within 1e-6, on one thread and on several.

#![allow(clippy::unwrap_used)]

mod common;

use common::files;

use relief_core::Mesh;
use relief_core::tangents::{TangentMethod, generate_tangents_with_threads, reference};

/// Checks one mesh and returns the largest tangent difference from `bevy_mikktspace`.
fn compare(name: &str, source: &Mesh) -> f32 {
    let mut source = source.clone();
    source.tangents.clear();
    let mut theirs = source.clone();
    reference::generate_tangents_bevy(&mut theirs).unwrap();
    let mut worst = 0.0f32;
    for threads in [1, 3] {
        let mut ours = source.clone();
        generate_tangents_with_threads(&mut ours, TangentMethod::MikkTSpace, threads).unwrap();
        assert_eq!(ours.vertex_count(), theirs.vertex_count(), "{name}, {threads} threads: vertex count");
        assert_eq!(ours.indices, theirs.indices, "{name}, {threads} threads: vertex splits");
        for (i, (a, b)) in ours.tangents.iter().zip(&theirs.tangents).enumerate() {
            assert_eq!(a.w, b.w, "{name}, {threads} threads: vertex {i} handedness");
            let d = (*a - *b).abs().max_element();
            assert!(d <= 1e-6, "{name}, {threads} threads: vertex {i}: {a} vs {b}");
            worst = worst.max(d);
        }
    }
    worst
}

#[test]
fn every_corpus_mesh_gets_bevy_mikktspace_tangents() {
    let Some(corpus) = common::corpus() else { return };
    let mut paths = Vec::new();
    files(&corpus, &["gltf", "glb", "obj"], &mut paths);
    assert!(paths.len() >= 20, "expected the whole corpus, found {} files", paths.len());
    let (mut meshes, mut triangles, mut worst) = (0, 0, 0.0f32);
    for path in &paths {
        let imported = relief_assets::import(path).unwrap_or_else(|e| panic!("{e}"));
        let file = path.strip_prefix(&corpus).unwrap().display().to_string();
        for m in &imported.meshes {
            worst = worst.max(compare(&format!("{file}: {}", m.name), &m.mesh));
            meshes += 1;
            triangles += m.mesh.triangle_count();
        }
    }
    assert!(meshes >= 20, "only {meshes} meshes");
    eprintln!("{meshes} meshes, {triangles} triangles: largest difference from bevy_mikktspace {worst:e}");
}

/// The 100k-triangle dragon, read through Assimp, with planar UVs from its bounding box (it has
/// none, and without UVs every triangle would be degenerate to MikkTSpace).
#[cfg(feature = "assimp")]
#[test]
fn the_dragon_gets_bevy_mikktspace_tangents() {
    let Some(corpus) = common::corpus() else { return };
    let imported = relief_assets::import(corpus.join("meshes/dragon_100k_vcg.ply")).unwrap();
    let mut mesh = imported.meshes[0].mesh.clone();
    let (lo, hi) =
        mesh.positions.iter().fold((glam::Vec3::MAX, glam::Vec3::MIN), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    let size = (hi - lo).max(glam::Vec3::splat(1e-6));
    mesh.uvs = mesh.positions.iter().map(|p| ((*p - lo) / size).truncate()).collect();
    assert!(mesh.triangle_count() >= 90_000);
    let worst = compare("dragon", &mesh);
    eprintln!("dragon: largest difference from bevy_mikktspace {worst:e}");
}
