//! Displacement mapping at draw time: an object whose material says
//! [`SurfaceDetail::Displacement`] is drawn with a refined, displaced copy of its mesh
//! ([`relief_core::displacement`]). The copy is made once per mesh, height texture, scale, level
//! and UV transform, and kept while objects draw it (and [`KEEP_FRAMES`] after). Because it is an
//! ordinary mesh in the frame's scene, every pass that draws geometry draws the moved surface.
//!
//! A material with `displacement_edge_pixels` is refined for the camera instead (finer where the
//! mesh looks coarse), so its copy belongs to one object (by its place in the scene) and is made
//! again when the camera, seen from the object, has moved by more than [`REFINE_AFTER`] of its
//! distance to the object, or the view's scale has changed by as much: refining every frame would
//! cost a frame's time on the CPU, and a tenth of the distance changes how long an edge looks by
//! about a tenth. Seen from the object, so an object that moves or turns is refined again too.

use std::borrow::Cow;
use std::collections::HashMap;
use std::sync::Arc;

use glam::{Mat4, Vec3};
use relief_core::displacement::{ScreenMeasure, displaced_mesh, displaced_mesh_to_screen};
use relief_core::scene::Scene;
use relief_core::{Material, Mesh, SurfaceDetail};

use super::RenderError;

/// How far the camera may move, as a share of its distance to an object refined for it, and how
/// much the view's scale may change, before the object is refined again.
pub(super) const REFINE_AFTER: f32 = 0.1;

/// What a displaced mesh is made from: the source mesh and height texture (by address: an asset
/// that is replaced is a new `Arc`), the scale's bits, the level and the UV transform's bits;
/// refined for the camera, also the edge length's bits and the object's index.
type Key = (usize, usize, u32, u32, [u32; 6], Option<(u32, usize)>);

fn key(mesh: &Arc<Mesh>, texture: &Arc<relief_core::texture::Texture>, m: &Material, object: usize) -> Key {
    let uv = m.height_uv;
    (
        Arc::as_ptr(mesh) as usize,
        Arc::as_ptr(texture) as usize,
        m.height_scale.to_bits(),
        m.displacement_levels,
        [uv.offset.x, uv.offset.y, uv.rotation, uv.scale.x, uv.scale.y, uv.set as f32].map(f32::to_bits),
        (m.displacement_edge_pixels != 0.0).then_some((m.displacement_edge_pixels.to_bits(), object)),
    )
}

/// A displaced mesh with the assets it was made from: holding them keeps their addresses, the
/// key, from being reused by other assets while the entry lives.
#[derive(Debug)]
struct Entry {
    displaced: Arc<Mesh>,
    _sources: (Arc<Mesh>, Arc<relief_core::texture::Texture>),
    /// Refined for the camera: what it was refined from.
    viewpoint: Option<Viewpoint>,
    /// The centre of the source mesh's bounding box, local space: found once, not every frame.
    centre: Vec3,
}

/// The camera as an object refined for it saw it.
#[derive(Clone, Copy, Debug)]
struct Viewpoint {
    /// The eye in the object's local space.
    eye: Vec3,
    /// Pixels a local unit covers at distance 1 (perspective) or anywhere (orthographic), roughly.
    scale: f32,
}

impl Viewpoint {
    fn new(world_from_local: &Mat4, measure: &ScreenMeasure) -> Self {
        let (eye, scale) = measure.viewpoint();
        let axis = |a: glam::Vec4| a.truncate().length();
        let object_scale =
            axis(world_from_local.x_axis).max(axis(world_from_local.y_axis)).max(axis(world_from_local.z_axis));
        Viewpoint { eye: world_from_local.inverse().transform_point3(eye), scale: scale * object_scale }
    }

    /// Whether a mesh centred on `centre` and refined from `self` still fits the view from `now`.
    fn still_fits(&self, now: &Viewpoint, centre: Vec3) -> bool {
        now.eye.distance(self.eye) <= REFINE_AFTER * self.eye.distance(centre)
            && (now.scale / self.scale - 1.0).abs() <= REFINE_AFTER
    }
}

/// The centre of `mesh`'s bounding box.
fn centre(mesh: &Mesh) -> Vec3 {
    let (lo, hi) = mesh.positions.iter().fold((Vec3::MAX, Vec3::MIN), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    if lo.x <= hi.x { (lo + hi) * 0.5 } else { Vec3::ZERO }
}

/// Frames a displaced mesh is kept after the last frame that drew it. Not one: a renderer that
/// draws several scenes in turn (views of one world, the bench's round-robin) would make every
/// mesh again each time its scene came round, which costs more than the frame.
pub(super) const KEEP_FRAMES: u64 = 120;

/// The displaced meshes of the frames so far.
#[derive(Debug, Default)]
pub(super) struct DisplacedMeshes {
    /// Each with the frame that last drew it.
    cache: HashMap<Key, (Entry, u64)>,
    frame: u64,
    /// Refine camera-refined meshes that went out of date on a thread of their own, drawing the
    /// old mesh until the new one is done (see [`super::Renderer::set_background_refinement`]).
    pub(super) background: bool,
    /// Those refinements under way.
    pending: HashMap<Key, Pending>,
}

/// A refinement for the camera running on its own thread, and the view it was started for.
#[derive(Debug)]
struct Pending {
    job: std::thread::JoinHandle<Result<Mesh, relief_core::displacement::DisplacementError>>,
    viewpoint: Viewpoint,
}

impl DisplacedMeshes {
    /// `scene` as drawn on a target `viewport_height` pixels high: unchanged when no object
    /// displaces, otherwise a copy whose displacing objects point at displaced meshes appended
    /// after the scene's own.
    pub(super) fn apply<'a>(&mut self, scene: &'a Scene, viewport_height: u32) -> Result<Cow<'a, Scene>, RenderError> {
        let displaces = |material: usize| {
            scene.materials.get(material).is_some_and(|m| m.effective_surface_detail() == SurfaceDetail::Displacement)
        };
        self.frame += 1;
        let frame = self.frame;
        let Self { cache, pending, background, .. } = self;
        cache.retain(|_, (_, last)| frame - *last <= KEEP_FRAMES);
        // A refinement whose mesh is no longer drawn is left to finish and dropped.
        pending.retain(|key, _| cache.contains_key(key));
        if !scene.objects.iter().any(|o| displaces(o.material)) {
            return Ok(Cow::Borrowed(scene));
        }
        let mut out = scene.clone();
        let mut appended: HashMap<Key, usize> = HashMap::new();
        for (index, object) in out.objects.iter_mut().enumerate() {
            if !displaces(object.material) {
                continue;
            }
            let m = &scene.materials[object.material];
            // Bad indices are left for the scene's validation to report.
            let (Some(mesh), Some(texture)) =
                (scene.meshes.get(object.mesh), m.height_texture.and_then(|t| scene.textures.get(t)))
            else {
                continue;
            };
            let key = key(mesh, texture, m, index);
            if let Some(&index) = appended.get(&key) {
                object.mesh = index;
                continue;
            }
            let adaptive = (m.displacement_edge_pixels != 0.0).then(|| {
                let measure = ScreenMeasure::new(&scene.camera, object.world_from_local, viewport_height as f32);
                (measure, Viewpoint::new(&object.world_from_local, &measure))
            });
            let fits = |entry: &Entry| match (&entry.viewpoint, &adaptive) {
                (Some(then), Some((_, now))) => then.still_fits(now, entry.centre),
                _ => true,
            };
            let error = |e: String| RenderError::Displacement { material: object.material, message: e };
            let moved = match cache.get_mut(&key) {
                Some((entry, last)) if fits(entry) => {
                    *last = frame;
                    entry.displaced.clone()
                }
                Some((entry, last)) if *background && adaptive.is_some() => {
                    *last = frame;
                    match pending.remove(&key) {
                        Some(done) if done.job.is_finished() => {
                            let refined = done
                                .job
                                .join()
                                .map_err(|_| error("the refinement thread panicked".into()))?
                                .map_err(|e| error(e.to_string()))?;
                            entry.displaced = Arc::new(refined);
                            entry.viewpoint = Some(done.viewpoint);
                        }
                        Some(running) => {
                            pending.insert(key, running);
                        }
                        None => {
                            if let Some((measure, viewpoint)) = adaptive {
                                let (mesh, texture) = (mesh.clone(), texture.clone());
                                let (uv, scale, levels, pixels) =
                                    (m.height_uv, m.height_scale, m.displacement_levels, m.displacement_edge_pixels);
                                let job = std::thread::spawn(move || {
                                    let uv_of = |p| uv.apply(p);
                                    displaced_mesh_to_screen(&mesh, &texture, uv_of, scale, (levels, pixels, &measure))
                                });
                                pending.insert(key, Pending { job, viewpoint });
                            }
                        }
                    }
                    entry.displaced.clone()
                }
                _ => {
                    let uv = m.height_uv;
                    let (scale, levels) = (m.height_scale, m.displacement_levels);
                    let moved = match &adaptive {
                        None => displaced_mesh(mesh, texture, |p| uv.apply(p), scale, levels),
                        Some((measure, _)) => displaced_mesh_to_screen(
                            mesh,
                            texture,
                            |p| uv.apply(p),
                            scale,
                            (levels, m.displacement_edge_pixels, measure),
                        ),
                    }
                    .map_err(|e| error(e.to_string()))?;
                    let moved = Arc::new(moved);
                    let viewpoint = adaptive.map(|(_, viewpoint)| viewpoint);
                    let entry = Entry {
                        displaced: moved.clone(),
                        _sources: (mesh.clone(), texture.clone()),
                        viewpoint,
                        centre: centre(mesh),
                    };
                    cache.insert(key, (entry, frame));
                    moved
                }
            };
            out.meshes.push(moved);
            object.mesh = out.meshes.len() - 1;
            appended.insert(key, object.mesh);
        }
        Ok(Cow::Owned(out))
    }
}

#[cfg(test)]
mod tests {
    use glam::Mat4;
    use relief_core::primitives;
    use relief_core::scene::Object;
    use relief_core::texture::{ColorSpace, Texture};

    use super::*;

    fn scene(surface_detail: SurfaceDetail) -> Scene {
        let grey =
            Texture::new(2, 2, [128u8, 0, 0, 255].repeat(4), ColorSpace::Linear).unwrap_or_else(|e| panic!("{e}"));
        let material = Material {
            height_texture: Some(0),
            height_scale: 0.5,
            surface_detail,
            displacement_levels: 1,
            ..Material::default()
        };
        Scene {
            meshes: vec![Arc::new(primitives::quad(1.0, 1.0))],
            textures: vec![Arc::new(grey)],
            materials: vec![material],
            objects: vec![Object::new(0, 0, Mat4::IDENTITY), Object::new(0, 0, Mat4::from_translation(glam::Vec3::X))],
            ..Scene::default()
        }
    }

    #[test]
    fn displaced_meshes_are_made_once_shared_and_remade_when_their_source_changes() {
        let mut displaced = DisplacedMeshes::default();
        assert!(matches!(displaced.apply(&scene(SurfaceDetail::Bump), 600), Ok(Cow::Borrowed(_))), "nothing displaces");

        let original = scene(SurfaceDetail::Displacement);
        let first = displaced.apply(&original, 600).unwrap_or_else(|e| panic!("{e}")).into_owned();
        // Both objects share one appended mesh: 2 triangles split once into 8.
        assert_eq!(first.meshes.len(), 2);
        assert_eq!((first.objects[0].mesh, first.objects[1].mesh), (1, 1));
        assert_eq!(first.meshes[1].indices.len() / 3, 8);
        let again = displaced.apply(&original, 600).unwrap_or_else(|e| panic!("{e}")).into_owned();
        assert!(Arc::ptr_eq(&first.meshes[1], &again.meshes[1]), "the next frame reuses it");

        // A replaced source (a reload makes a new Arc) makes a new displaced mesh.
        let mut reloaded = original.clone();
        reloaded.meshes[0] = Arc::new(primitives::quad(2.0, 2.0));
        let remade = displaced.apply(&reloaded, 600).unwrap_or_else(|e| panic!("{e}")).into_owned();
        assert!(!Arc::ptr_eq(&first.meshes[1], &remade.meshes[1]));
        assert_eq!(displaced.cache.len(), 2, "the first is kept a while");
        for _ in 0..KEEP_FRAMES {
            displaced.apply(&reloaded, 600).unwrap_or_else(|e| panic!("{e}"));
        }
        assert_eq!(displaced.cache.len(), 1, "entries no object has drawn for a while are dropped");
        // Drawing other scenes in between does not lose them.
        let kept = displaced.apply(&reloaded, 600).unwrap_or_else(|e| panic!("{e}")).into_owned();
        displaced.apply(&scene(SurfaceDetail::Bump), 600).unwrap_or_else(|e| panic!("{e}"));
        let back = displaced.apply(&reloaded, 600).unwrap_or_else(|e| panic!("{e}")).into_owned();
        assert!(Arc::ptr_eq(&kept.meshes[1], &back.meshes[1]));
    }

    #[test]
    fn meshes_refined_for_the_camera_are_kept_for_small_moves_and_remade_for_large_ones() {
        let mut adaptive = scene(SurfaceDetail::Displacement);
        adaptive.materials[0].displacement_levels = 6;
        adaptive.materials[0].displacement_edge_pixels = 20.0;
        // The quad at x = 0 seen from close by, the one at x = 1 from a little further.
        adaptive.camera.position = glam::Vec3::new(0.0, 0.0, 1.5);
        let mut displaced = DisplacedMeshes::default();
        let first = displaced.apply(&adaptive, 600).unwrap_or_else(|e| panic!("{e}")).into_owned();
        assert_eq!(first.meshes.len(), 3, "one refinement per object");
        let triangles = |scene: &Scene, object: usize| scene.meshes[scene.objects[object].mesh].indices.len() / 3;
        let (near, far) = (triangles(&first, 0), triangles(&first, 1));
        assert!(near > far && far > 2, "{near} and {far} triangles");
        assert!(near < 2 * 4usize.pow(6), "refined only where needed: {near}");

        // 5 % of the way closer: kept.
        adaptive.camera.position.z = 1.425;
        let kept = displaced.apply(&adaptive, 600).unwrap_or_else(|e| panic!("{e}")).into_owned();
        assert!(Arc::ptr_eq(&first.meshes[2], &kept.meshes[2]));
        // Twice as far: refined again, coarser.
        adaptive.camera.position.z = 3.0;
        let remade = displaced.apply(&adaptive, 600).unwrap_or_else(|e| panic!("{e}")).into_owned();
        assert!(!Arc::ptr_eq(&first.meshes[2], &remade.meshes[2]));
        assert!(triangles(&remade, 0) < near);
        // A target twice as high makes every edge twice as long on screen: refined again, finer.
        let taller = displaced.apply(&adaptive, 1200).unwrap_or_else(|e| panic!("{e}")).into_owned();
        assert!(triangles(&taller, 0) > triangles(&remade, 0));
        // The object moved instead of the camera counts the same.
        adaptive.objects[0].world_from_local = Mat4::from_translation(glam::Vec3::new(0.0, 0.0, 2.0));
        let moved = displaced.apply(&adaptive, 1200).unwrap_or_else(|e| panic!("{e}")).into_owned();
        assert!(triangles(&moved, 0) > triangles(&taller, 0), "nearer now");
        assert!(Arc::ptr_eq(&taller.meshes[2], &moved.meshes[2]), "the other object is kept");

        adaptive.materials[0].displacement_edge_pixels = f32::NAN;
        let Err(err) = displaced.apply(&adaptive, 600) else { panic!("a NaN edge length was accepted") };
        assert!(err.to_string().contains("edge length"), "{err}");
    }

    #[test]
    fn refined_in_the_background_the_old_mesh_is_drawn_until_the_new_one_is_done() {
        let mut adaptive = scene(SurfaceDetail::Displacement);
        adaptive.materials[0].displacement_levels = 6;
        adaptive.materials[0].displacement_edge_pixels = 20.0;
        adaptive.camera.position = glam::Vec3::new(0.0, 0.0, 1.5);
        let mut displaced = DisplacedMeshes { background: true, ..DisplacedMeshes::default() };
        let triangles = |scene: &Scene| scene.meshes[scene.objects[0].mesh].indices.len() / 3;
        // The first refinement is made in the frame: there is nothing else to draw.
        let first = displaced.apply(&adaptive, 600).unwrap_or_else(|e| panic!("{e}")).into_owned();
        adaptive.camera.position.z = 3.0;
        let during = displaced.apply(&adaptive, 600).unwrap_or_else(|e| panic!("{e}")).into_owned();
        assert!(Arc::ptr_eq(&first.meshes[1], &during.meshes[1]), "the old mesh is drawn meanwhile");
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
        let done = loop {
            let now = displaced.apply(&adaptive, 600).unwrap_or_else(|e| panic!("{e}")).into_owned();
            if !Arc::ptr_eq(&first.meshes[1], &now.meshes[1]) {
                break now;
            }
            assert!(std::time::Instant::now() < deadline, "the refinement never arrived");
            std::thread::sleep(std::time::Duration::from_millis(5));
        };
        // It is what refining in the frame makes for the new view.
        let in_frame = DisplacedMeshes::default().apply(&adaptive, 600).unwrap_or_else(|e| panic!("{e}")).into_owned();
        assert!(triangles(&done) < triangles(&first));
        assert_eq!(done.meshes[1].indices, in_frame.meshes[1].indices);
        assert_eq!(done.meshes[1].positions, in_frame.meshes[1].positions);
        let after = displaced.apply(&adaptive, 600).unwrap_or_else(|e| panic!("{e}")).into_owned();
        assert!(Arc::ptr_eq(&done.meshes[1], &after.meshes[1]), "and kept while the view fits");
    }
}
