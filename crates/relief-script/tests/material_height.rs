//! The height-map fields of a material (issue 13), set and read from Lua.

#![allow(clippy::unwrap_used)]

mod common;

use common::{failure, run};
use relief_core::SurfaceDetail;

#[test]
fn height_fields_are_set_and_read_and_bad_values_name_the_choices() {
    let (world, script) = run(
        "material-height",
        r#"
        local h = relief.texture.brick_normal()
        local m = relief.material{ height_texture = h, height_scale = 0.02, surface_detail = "relief" }
        assert(m.surface_detail == "relief" and math.abs(m.height_scale - 0.02) < 1e-6)
        assert(m.height_texture ~= nil and m.normal_two_channel == false)
        assert(m.parallax_shadows == false and m.parallax_depth_offset == false, "both off by default")
        local both = relief.material{ height_texture = h, surface_detail = "relief", parallax_shadows = true }
        both.parallax_depth_offset = true
        assert(both.parallax_shadows and both.parallax_depth_offset)
        m.surface_detail = "bump"
        m.normal_two_channel = true
        relief.model{ mesh = relief.mesh.cube(1), material = m }
        relief.model{ mesh = relief.mesh.cube(1), material = both }
        "#,
    );
    let _script = script.unwrap();
    let scene = world.snapshot();
    let m = &scene.materials[scene.objects[0].material];
    assert_eq!(m.surface_detail, SurfaceDetail::Bump);
    assert!((m.height_scale - 0.02).abs() < 1e-6 && m.normal_two_channel && m.height_texture.is_some());
    assert!(!m.parallax_shadows && !m.parallax_depth_offset);
    let both = &scene.materials[scene.objects[1].material];
    assert!(both.parallax_shadows && both.parallax_depth_offset && both.surface_detail == SurfaceDetail::Relief);
    let (_, text) = failure("bad-shadows", "relief.material{ parallax_shadows = 1 }\n");
    assert!(text.contains("scene.lua:1:") && text.contains("`parallax_shadows` must be true or false"), "{text}");
    let (_, text) = failure("bad-detail", "local m = relief.material{}\nm.surface_detail = 'pom'\n");
    assert!(
        text.contains("scene.lua:2:")
            && text.contains("none, bump, parallax-offset, parallax-occlusion, relief, displacement"),
        "{text}"
    );
    let (_, text) = failure("bad-scale", "relief.material{ height_scale = 0/0 }\n");
    assert!(text.contains("scene.lua:1:") && text.contains("`height_scale` must be finite"), "{text}");
}

#[test]
fn displacement_its_level_and_edge_length_are_set_and_read_and_bad_values_refused() {
    let (world, script) = run(
        "material-displacement",
        r#"
        local m = relief.material{ height_texture = relief.texture.brick_normal(), surface_detail = "displacement" }
        assert(m.displacement_levels == 4, "the default level")
        m.displacement_levels = 2
        assert(m.surface_detail == "displacement" and m.displacement_levels == 2)
        assert(m.displacement_edge_pixels == 0, "uniform by default")
        m.displacement_edge_pixels = 6
        assert(m.displacement_edge_pixels == 6)
        relief.model{ mesh = relief.mesh.quad(1, 1), material = m }
        "#,
    );
    let _script = script.unwrap();
    let scene = world.snapshot();
    let m = &scene.materials[scene.objects[0].material];
    assert_eq!((m.surface_detail, m.displacement_levels), (SurfaceDetail::Displacement, 2));
    assert_eq!(m.displacement_edge_pixels, 6.0);
    let (_, text) = failure("bad-edge", "relief.material{ displacement_edge_pixels = -1 }\n");
    assert!(text.contains("scene.lua:1:") && text.contains("0 or more (0 refines uniformly), not -1"), "{text}");
    for bad in ["2.5", "9", "-1"] {
        let (_, text) = failure("bad-level", &format!("relief.material{{ displacement_levels = {bad} }}\n"));
        assert!(text.contains("scene.lua:1:") && text.contains("whole number from 0 to 8"), "{bad}: {text}");
    }
}
