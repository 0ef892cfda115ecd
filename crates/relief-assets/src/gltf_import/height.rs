//! Height maps from a material's `extras`. glTF has no height slot (the proposed
//! `KHR_parallax_mapping` was closed), so Relief reads one written as
//!
//! ```json
//! "extras": { "relief_height": { "index": 3, "scale": 0.02, "method": "parallax-occlusion",
//!                                 "shadows": true, "depth_offset": true,
//!                                 "levels": 5, "edge_pixels": 4 } }
//! ```
//!
//! `index` is a texture of the file (read linear, red channel, white high); `scale` is the height of
//! white above black in the mesh's units (default 0.05); `method` is a
//! [`SurfaceDetail`] name (default `"parallax-occlusion"`); `shadows` and `depth_offset` (booleans,
//! default false) are [`relief_core::Material::parallax_shadows`] and
//! [`relief_core::Material::parallax_depth_offset`]; for `"displacement"`, `levels` (a whole
//! number 0 to 8, default 4) and `edge_pixels` (0 or more, default 0: uniform) are
//! [`relief_core::Material::displacement_levels`] and
//! [`relief_core::Material::displacement_edge_pixels`]. Anything malformed is a warning and the
//! height map (or the malformed member alone, where the rest is usable) is ignored: a model always
//! imports, as it would without the extra.

use gltf::json::Value;
use relief_core::SurfaceDetail;

/// The member of `extras` Relief reads.
pub(super) const KEY: &str = "relief_height";

/// A well-formed `relief_height`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct HeightExtra {
    /// Index into the file's `textures`.
    pub texture: usize,
    pub scale: f32,
    pub method: SurfaceDetail,
    /// Parallax self-shadowing.
    pub shadows: bool,
    /// Parallax depth offset.
    pub depth_offset: bool,
    /// Displacement's refinement: the most levels, and the screen-space edge length (0: uniform).
    pub levels: u32,
    pub edge_pixels: f32,
}

/// The members of `relief_height`.
const MEMBERS: [&str; 7] = ["index", "scale", "method", "shadows", "depth_offset", "levels", "edge_pixels"];

/// The material's `relief_height`, if it has a usable one, and a warning for each thing wrong with
/// it (`what` names the material in them). `texture_count` is the file's number of textures.
pub(super) fn parse(extras: Option<&str>, texture_count: usize, what: &str) -> (Option<HeightExtra>, Vec<String>) {
    let mut warnings = Vec::new();
    let Some(raw) = extras else { return (None, warnings) };
    let value: Value = match gltf::json::deserialize::from_str(raw) {
        Ok(v) => v,
        // The JSON parser already accepted the file, so this is unreachable in practice; an extra
        // that is not Relief's business is never an error.
        Err(_) => return (None, warnings),
    };
    let Some(entry) = value.as_object().and_then(|o| o.get(KEY)) else { return (None, warnings) };
    let Some(entry) = entry.as_object() else {
        warnings.push(format!("{what}: extras.{KEY} must be an object {{\"index\": N, \"scale\": S}}; ignored"));
        return (None, warnings);
    };
    for key in entry.keys().filter(|k| !MEMBERS.contains(&k.as_str())) {
        warnings
            .push(format!("{what}: extras.{KEY}.{key} is not a member Relief reads ({}); ignored", MEMBERS.join(", ")));
    }
    let texture = match entry.get("index").map(|i| (i, i.as_u64())) {
        Some((_, Some(i))) if (i as usize) < texture_count => i as usize,
        Some((_, Some(i))) => {
            warnings.push(format!(
                "{what}: extras.{KEY}.index {i} names no texture (the file has {texture_count}); height map ignored"
            ));
            return (None, warnings);
        }
        Some((other, None)) => {
            warnings.push(format!(
                "{what}: extras.{KEY}.index must be a texture index (a whole number ≥ 0), not {other}; height map ignored"
            ));
            return (None, warnings);
        }
        None => {
            warnings.push(format!("{what}: extras.{KEY} has no index; height map ignored"));
            return (None, warnings);
        }
    };
    let scale = match entry.get("scale") {
        None => relief_core::Material::default().height_scale,
        Some(s) => match s.as_f64().map(|s| s as f32).filter(|s| s.is_finite()) {
            Some(s) => s,
            None => {
                let fallback = relief_core::Material::default().height_scale;
                warnings
                    .push(format!("{what}: extras.{KEY}.scale must be a finite number, not {s}; {fallback} is used"));
                fallback
            }
        },
    };
    let method = match entry.get("method") {
        None => SurfaceDetail::ParallaxOcclusion,
        Some(m) => match m.as_str().and_then(SurfaceDetail::parse) {
            Some(d) => d,
            None => {
                let names: Vec<&str> = SurfaceDetail::ALL.iter().map(|(n, _)| *n).collect();
                warnings.push(format!(
                    "{what}: extras.{KEY}.method {m} is not one of {}; parallax-occlusion is used",
                    names.join(", ")
                ));
                SurfaceDetail::ParallaxOcclusion
            }
        },
    };
    let mut flag = |name: &str| match entry.get(name) {
        None => false,
        Some(Value::Bool(b)) => *b,
        Some(other) => {
            warnings.push(format!("{what}: extras.{KEY}.{name} must be true or false, not {other}; false is used"));
            false
        }
    };
    let (shadows, depth_offset) = (flag("shadows"), flag("depth_offset"));
    let defaults = relief_core::Material::default();
    let levels = match entry.get("levels") {
        None => defaults.displacement_levels,
        Some(l) => match l.as_u64().filter(|&l| l <= 8) {
            Some(l) => l as u32,
            None => {
                let fallback = defaults.displacement_levels;
                warnings.push(format!(
                    "{what}: extras.{KEY}.levels must be a whole number from 0 to 8, not {l}; {fallback} is used"
                ));
                fallback
            }
        },
    };
    let edge_pixels = match entry.get("edge_pixels") {
        None => defaults.displacement_edge_pixels,
        Some(e) => match e.as_f64().map(|e| e as f32).filter(|e| e.is_finite() && *e >= 0.0) {
            Some(e) => e,
            None => {
                warnings.push(format!(
                    "{what}: extras.{KEY}.edge_pixels must be a number of pixels, 0 or more, not {e}; 0 (uniform) is used"
                ));
                0.0
            }
        },
    };
    (Some(HeightExtra { texture, scale, method, shadows, depth_offset, levels, edge_pixels }), warnings)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn extra(texture: usize, scale: f32, method: SurfaceDetail) -> HeightExtra {
        HeightExtra { texture, scale, method, shadows: false, depth_offset: false, levels: 4, edge_pixels: 0.0 }
    }

    fn p(json: &str) -> (Option<HeightExtra>, Vec<String>) {
        parse(Some(json), 4, "m.gltf: material `wall`")
    }

    #[test]
    fn a_well_formed_extra_gives_its_texture_scale_and_method() {
        let (h, w) = p(r#"{"relief_height": {"index": 2, "scale": 0.125, "method": "relief"}}"#);
        assert_eq!(h, Some(extra(2, 0.125, SurfaceDetail::Relief)));
        assert!(w.is_empty(), "{w:?}");
        let (h, w) = p(r#"{"relief_height": {"index": 0}, "other_tool": 7}"#);
        assert_eq!(h, Some(extra(0, 0.05, SurfaceDetail::ParallaxOcclusion)));
        assert!(w.is_empty(), "{w:?}");
        let (h, w) = p(r#"{"relief_height": {"index": 1, "shadows": true, "depth_offset": true}}"#);
        let both =
            HeightExtra { shadows: true, depth_offset: true, ..extra(1, 0.05, SurfaceDetail::ParallaxOcclusion) };
        assert_eq!(h, Some(both));
        assert!(w.is_empty(), "{w:?}");
        let (h, w) = p(r#"{"relief_height": {"index": 3, "method": "displacement", "levels": 6, "edge_pixels": 2.5}}"#);
        let refined = HeightExtra { levels: 6, edge_pixels: 2.5, ..extra(3, 0.05, SurfaceDetail::Displacement) };
        assert_eq!(h, Some(refined));
        assert!(w.is_empty(), "{w:?}");
    }

    #[test]
    fn no_extras_or_foreign_extras_say_nothing() {
        assert_eq!(parse(None, 4, "x"), (None, vec![]));
        assert_eq!(p(r#"{"author": "someone"}"#), (None, vec![]));
        assert_eq!(p(r#"[1, 2]"#), (None, vec![]));
    }

    #[test]
    fn malformed_extras_warn_and_keep_what_is_usable() {
        let cases: [(&str, Option<HeightExtra>, &str); 12] = [
            (
                r#"{"relief_height": {"index": 1, "levels": 9}}"#,
                Some(extra(1, 0.05, SurfaceDetail::ParallaxOcclusion)),
                "levels must be a whole number from 0 to 8, not 9; 4 is used",
            ),
            (
                r#"{"relief_height": {"index": 1, "levels": 2.5}}"#,
                Some(extra(1, 0.05, SurfaceDetail::ParallaxOcclusion)),
                "levels must be a whole number from 0 to 8, not 2.5",
            ),
            (
                r#"{"relief_height": {"index": 1, "edge_pixels": -3}}"#,
                Some(extra(1, 0.05, SurfaceDetail::ParallaxOcclusion)),
                "edge_pixels must be a number of pixels, 0 or more, not -3; 0 (uniform) is used",
            ),
            (r#"{"relief_height": 3}"#, None, "must be an object"),
            (r#"{"relief_height": {"scale": 1}}"#, None, "has no index"),
            (r#"{"relief_height": {"index": 4}}"#, None, "index 4 names no texture (the file has 4)"),
            (r#"{"relief_height": {"index": -1}}"#, None, "index must be a texture index"),
            (r#"{"relief_height": {"index": 1.5}}"#, None, "index must be a texture index"),
            (
                r#"{"relief_height": {"index": 1, "scale": "big"}}"#,
                Some(extra(1, 0.05, SurfaceDetail::ParallaxOcclusion)),
                "scale must be a finite number",
            ),
            (
                r#"{"relief_height": {"index": 1, "method": "pom", "size": 2}}"#,
                Some(extra(1, 0.05, SurfaceDetail::ParallaxOcclusion)),
                "method \"pom\" is not one of none, bump",
            ),
            (
                r#"{"relief_height": {"index": 1, "shadows": "yes", "depth_offset": true}}"#,
                Some(HeightExtra { depth_offset: true, ..extra(1, 0.05, SurfaceDetail::ParallaxOcclusion) }),
                "shadows must be true or false, not \"yes\"; false is used",
            ),
            (
                r#"{"relief_height": {"index": 1, "depth_offset": 1}}"#,
                Some(extra(1, 0.05, SurfaceDetail::ParallaxOcclusion)),
                "depth_offset must be true or false, not 1",
            ),
        ];
        for (json, expected, needle) in cases {
            let (h, w) = p(json);
            assert_eq!(h, expected, "{json}");
            assert!(w.iter().any(|w| w.contains(needle) && w.starts_with("m.gltf: material `wall`")), "{json}: {w:?}");
        }
        let (_, w) = p(r#"{"relief_height": {"index": 1, "method": "pom", "size": 2}}"#);
        assert_eq!(w.len(), 2, "the unknown member and the method: {w:?}");
    }
}
