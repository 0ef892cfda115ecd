//! What the panel and the keys change on top of the scene a source gives each frame: normal maps
//! off, one surface-detail method for every height-mapped material, edited materials, and lights
//! added, moved or removed. The source is never changed, so a reload or a script's next frame
//! comes back with the same edits applied, and turning an edit off restores the source's value.
//!
//! Materials and lights are named by their index in the frame's scene, the only identity a frame
//! has; a script that adds or removes lights while they are edited shifts what an index names.

use std::collections::{BTreeMap, BTreeSet};

use glam::Vec3;
use relief_core::light::{Attenuation, Light, LightKind};
use relief_core::material::{Material, SurfaceDetail};
use relief_core::scene::Scene;

/// The material values the panel edits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialEdit {
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub emissive: Vec3,
    pub shininess: f32,
    pub normal_scale: f32,
    pub height_scale: f32,
    /// 0 refines a displacement uniformly; above, by screen-space edge length.
    pub displacement_edge_pixels: f32,
    pub metallic: f32,
    pub roughness: f32,
}

impl MaterialEdit {
    pub fn of(m: &Material) -> Self {
        Self {
            diffuse: m.diffuse,
            specular: m.specular,
            emissive: m.emissive,
            shininess: m.shininess,
            normal_scale: m.normal_scale,
            height_scale: m.height_scale,
            displacement_edge_pixels: m.displacement_edge_pixels,
            metallic: m.metallic,
            roughness: m.roughness,
        }
    }

    fn apply(&self, m: &mut Material) {
        m.diffuse = self.diffuse;
        m.specular = self.specular;
        m.emissive = self.emissive;
        m.shininess = self.shininess;
        m.normal_scale = self.normal_scale;
        m.height_scale = self.height_scale;
        m.displacement_edge_pixels = self.displacement_edge_pixels;
        m.metallic = self.metallic;
        m.roughness = self.roughness;
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Tweaks {
    /// Off: every material is drawn as if it had no normal map.
    pub normal_maps: bool,
    /// One method for every material that has a height map; `None` keeps each material's own.
    pub surface_detail: Option<SurfaceDetail>,
    /// Edited materials, by index in the scene.
    pub materials: BTreeMap<usize, MaterialEdit>,
    /// The source's lights replaced by an edited copy, by index.
    pub edited_lights: BTreeMap<usize, Light>,
    /// The source's lights not drawn, by index.
    pub removed_lights: BTreeSet<usize>,
    /// Lights the panel added, after the source's.
    pub added_lights: Vec<Light>,
}

impl Default for Tweaks {
    fn default() -> Self {
        Self {
            normal_maps: true,
            surface_detail: None,
            materials: BTreeMap::new(),
            edited_lights: BTreeMap::new(),
            removed_lights: BTreeSet::new(),
            added_lights: Vec::new(),
        }
    }
}

/// Where a light of the drawn scene comes from, so an edit goes back to the right place.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightSlot {
    /// The source's light at this index.
    Source(usize),
    /// The panel's added light at this index.
    Added(usize),
}

impl Tweaks {
    /// `scene` (the source's frame) as the edits say it should be drawn. Returns which light each
    /// of the result's lights is.
    pub fn apply(&self, scene: &mut Scene) -> Vec<LightSlot> {
        for (i, m) in scene.materials.iter_mut().enumerate() {
            if let Some(edit) = self.materials.get(&i) {
                edit.apply(m);
            }
            if !self.normal_maps {
                m.normal_texture = None;
            }
            if let Some(method) = self.surface_detail
                && m.height_texture.is_some()
            {
                m.surface_detail = method;
            }
        }
        let source = std::mem::take(&mut scene.lights);
        let mut slots = Vec::with_capacity(source.len() + self.added_lights.len());
        for (i, light) in source.into_iter().enumerate() {
            if self.removed_lights.contains(&i) {
                continue;
            }
            scene.lights.push(self.edited_lights.get(&i).copied().unwrap_or(light));
            slots.push(LightSlot::Source(i));
        }
        for (k, light) in self.added_lights.iter().enumerate() {
            scene.lights.push(*light);
            slots.push(LightSlot::Added(k));
        }
        slots
    }

    /// Replaces the light in `slot` by `light` from the next frame on.
    pub fn set_light(&mut self, slot: LightSlot, light: Light) {
        match slot {
            LightSlot::Source(i) => {
                self.edited_lights.insert(i, light);
            }
            LightSlot::Added(k) => {
                if let Some(l) = self.added_lights.get_mut(k) {
                    *l = light;
                }
            }
        }
    }

    pub fn remove_light(&mut self, slot: LightSlot) {
        match slot {
            LightSlot::Source(i) => {
                self.removed_lights.insert(i);
                self.edited_lights.remove(&i);
            }
            LightSlot::Added(k) => {
                if k < self.added_lights.len() {
                    self.added_lights.remove(k);
                }
            }
        }
    }

    /// Adds a white point light at `position` reaching about `range`.
    pub fn add_point_light(&mut self, position: Vec3, range: f32) {
        self.added_lights.push(Light {
            kind: LightKind::Point { position, attenuation: Attenuation::default() },
            color: Vec3::ONE,
            ambient: 0.0,
            range: Some(range.max(1e-3)),
        });
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn scene() -> Scene {
        let mut mapped = Material { normal_texture: Some(0), ..Material::default() };
        mapped.height_texture = Some(1);
        let plain = Material { diffuse: Vec3::new(0.2, 0.4, 0.6), ..Material::default() };
        let light = |x: f32| Light {
            kind: LightKind::Point { position: Vec3::new(x, 0.0, 0.0), attenuation: Attenuation::default() },
            color: Vec3::ONE,
            ambient: 0.0,
            range: None,
        };
        Scene { materials: vec![mapped, plain], lights: vec![light(0.0), light(1.0), light(2.0)], ..Scene::default() }
    }

    fn x(light: &Light) -> f32 {
        match light.kind {
            LightKind::Point { position, .. } => position.x,
            _ => f32::NAN,
        }
    }

    #[test]
    fn no_edits_change_nothing() {
        let mut s = scene();
        let slots = Tweaks::default().apply(&mut s);
        assert_eq!(s.materials, scene().materials);
        assert_eq!(s.lights, scene().lights);
        assert_eq!(slots, [LightSlot::Source(0), LightSlot::Source(1), LightSlot::Source(2)]);
    }

    #[test]
    fn normal_maps_off_drops_only_the_normal_texture() {
        let mut s = scene();
        Tweaks { normal_maps: false, ..Tweaks::default() }.apply(&mut s);
        assert_eq!(s.materials[0].normal_texture, None);
        assert_eq!(s.materials[0].height_texture, Some(1));
        assert_eq!(s.materials[1], scene().materials[1]);
    }

    #[test]
    fn a_surface_detail_method_reaches_only_height_mapped_materials() {
        let mut s = scene();
        Tweaks { surface_detail: Some(SurfaceDetail::Relief), ..Tweaks::default() }.apply(&mut s);
        assert_eq!(s.materials[0].surface_detail, SurfaceDetail::Relief);
        assert_eq!(s.materials[1].surface_detail, SurfaceDetail::None);
    }

    #[test]
    fn material_edits_apply_by_index_and_survive_the_next_frame() {
        let mut tweaks = Tweaks::default();
        let mut edit = MaterialEdit::of(&scene().materials[1]);
        edit.shininess = 200.0;
        edit.diffuse = Vec3::X;
        edit.displacement_edge_pixels = 4.0;
        tweaks.materials.insert(1, edit);
        for _ in 0..2 {
            let mut s = scene();
            tweaks.apply(&mut s);
            assert_eq!(s.materials[1].shininess, 200.0);
            assert_eq!(s.materials[1].diffuse, Vec3::X);
            assert_eq!(s.materials[1].displacement_edge_pixels, 4.0);
            assert_eq!(s.materials[0], scene().materials[0]);
        }
    }

    #[test]
    fn lights_are_removed_edited_and_added_and_slots_say_which_is_which() {
        let mut tweaks = Tweaks::default();
        tweaks.remove_light(LightSlot::Source(0));
        let mut moved = scene().lights[2];
        moved.kind = LightKind::Point { position: Vec3::new(9.0, 0.0, 0.0), attenuation: Attenuation::default() };
        tweaks.set_light(LightSlot::Source(2), moved);
        tweaks.add_point_light(Vec3::new(5.0, 0.0, 0.0), 4.0);
        let mut s = scene();
        let slots = tweaks.apply(&mut s);
        assert_eq!(s.lights.iter().map(x).collect::<Vec<_>>(), [1.0, 9.0, 5.0]);
        assert_eq!(slots, [LightSlot::Source(1), LightSlot::Source(2), LightSlot::Added(0)]);
        assert_eq!(s.lights[2].range, Some(4.0));

        tweaks.remove_light(LightSlot::Added(0));
        tweaks.remove_light(LightSlot::Added(7));
        let mut s = scene();
        tweaks.apply(&mut s);
        assert_eq!(s.lights.iter().map(x).collect::<Vec<_>>(), [1.0, 9.0]);
    }
}
