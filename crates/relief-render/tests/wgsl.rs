//! The WGSL sources and their Rust twins, checked without a GPU: every composed module must pass
//! naga's validator, and every `#[repr(C)]` struct must match naga's layout of its WGSL struct byte
//! for byte, since a silent mismatch shows up only as wrong lighting.

#![allow(clippy::unwrap_used)]

use std::mem::{offset_of, size_of};

use naga::valid::{Capabilities, ValidationFlags, Validator};
use relief_render::testing::forward;
use relief_render::testing::gpu_types::{FrameRaw, LightRaw, MaterialRaw, ObjectRaw, VertexRaw};

fn parse(name: &str, source: &str) -> naga::Module {
    naga::front::wgsl::parse_str(source)
        .unwrap_or_else(|e| panic!("WGSL module `{name}` does not parse:\n{}", e.emit_to_string(source)))
}

fn forward_module() -> naga::Module {
    parse("forward", &forward::forward_source(8, &forward::ShaderVariant::default()))
}

/// A Rust struct's layout: its size and `(field name, offset)` in declaration order.
struct RustLayout {
    name: &'static str,
    size: usize,
    fields: Vec<(&'static str, usize)>,
}

macro_rules! rust_layout {
    ($ty:ty { $($field:ident),* $(,)? }) => {
        RustLayout {
            name: stringify!($ty),
            size: size_of::<$ty>(),
            fields: vec![$((stringify!($field), offset_of!($ty, $field))),*],
        }
    };
}

/// Compares the WGSL struct `wgsl_name` in `module` with `rust`. Member names must equal Rust field
/// names, in the same order, so a reordered or renamed field is reported rather than compared
/// against the wrong member.
fn compare_layout(module: &naga::Module, wgsl_name: &str, rust: &RustLayout) -> Result<(), String> {
    let (members, span) = module
        .types
        .iter()
        .find_map(|(_, ty)| match &ty.inner {
            naga::TypeInner::Struct { members, span } if ty.name.as_deref() == Some(wgsl_name) => {
                Some((members, *span))
            }
            _ => None,
        })
        .ok_or_else(|| format!("no WGSL struct named {wgsl_name}"))?;
    let mut problems = Vec::new();
    if span as usize != rust.size {
        problems.push(format!("size: WGSL {span}, Rust {}", rust.size));
    }
    if members.len() != rust.fields.len() {
        problems.push(format!("member count: WGSL {}, Rust {}", members.len(), rust.fields.len()));
    }
    for (i, (member, &(field, offset))) in members.iter().zip(&rust.fields).enumerate() {
        let member_name = member.name.as_deref().unwrap_or("<unnamed>");
        if member_name != field {
            problems.push(format!("member {i}: WGSL `{member_name}`, Rust `{field}`"));
        }
        if member.offset as usize != offset {
            problems.push(format!("`{field}` offset: WGSL {}, Rust {offset}", member.offset));
        }
    }
    if problems.is_empty() { Ok(()) } else { Err(format!("{wgsl_name} ↔ {}: {}", rust.name, problems.join("; "))) }
}

fn frame_layout() -> RustLayout {
    rust_layout!(FrameRaw {
        clip_from_world,
        view_from_world,
        world_from_clip,
        camera_position,
        ambient,
        light_count,
        view_mode,
        shading_override,
        culled,
        cluster_tiles,
        cluster_slices,
        tile_px,
        cluster_near,
        cluster_far,
        slice_scale,
        time,
        target_size,
        _pad0,
        first_lights
    })
}

fn light_layout() -> RustLayout {
    rust_layout!(LightRaw {
        position,
        color,
        attenuation,
        range,
        spot_direction,
        spot_cos_inner,
        spot_cos_outer,
        light_kind,
        _pad0,
        _pad1
    })
}

fn material_layout() -> RustLayout {
    rust_layout!(MaterialRaw {
        diffuse,
        opacity,
        ambient,
        alpha_cutoff,
        specular,
        shininess,
        emissive,
        normal_scale,
        normal_mode,
        green_down,
        shading_model,
        alpha_mode,
        metallic,
        roughness,
        occlusion_strength,
        unlit,
        uv,
        converted_roughness,
        converted_shininess,
        height_scale,
        _pad0
    })
}

fn object_layout() -> RustLayout {
    rust_layout!(ObjectRaw { world_from_local, normal_from_local, mirror_sign, scale, _pad1, _pad2, user })
}

#[test]
fn every_module_parses_and_validates() {
    let modules = relief_render::testing::shader_modules();
    assert!(!modules.is_empty(), "shader_modules() lists nothing to validate");
    for (name, source) in &modules {
        let module = parse(name, source);
        Validator::new(ValidationFlags::all(), Capabilities::default())
            .validate(&module)
            .unwrap_or_else(|e| panic!("WGSL module `{name}` fails validation:\n{}", e.emit_to_string(source)));
        // The renderer asks for these entry points by name; a rename would only fail at pipeline creation.
        let entries: &[&str] = if name.starts_with("forward") {
            &[
                "vs_tangent",
                "fs_tangent",
                "vs_world",
                "fs_world",
                "fs_gbuffer",
                "fs_tangent_depth",
                "fs_world_depth",
                "fs_gbuffer_depth",
            ]
        } else if name.starts_with("deferred") {
            &["vs_fullscreen", "fs_deferred"]
        } else {
            &[]
        };
        for entry in entries {
            assert!(module.entry_points.iter().any(|ep| ep.name == *entry), "module {name} lacks entry point {entry}");
        }
    }
}

#[test]
fn gpu_structs_match_their_wgsl_twins() {
    let module = forward_module();
    let pairs = [
        ("Frame", frame_layout()),
        ("Light", light_layout()),
        ("Material", material_layout()),
        ("Object", object_layout()),
    ];
    let failures: Vec<String> =
        pairs.iter().filter_map(|(wgsl, rust)| compare_layout(&module, wgsl, rust).err()).collect();
    assert!(failures.is_empty(), "layout mismatches:\n{}", failures.join("\n"));

    // Known values, so a change that moved both sides in step (e.g. a new field) is still noticed.
    let sizes: Vec<usize> = pairs.iter().map(|(_, r)| r.size).collect();
    assert_eq!(sizes, [928, 80, 304, 256]);
    assert_eq!(offset_of!(ObjectRaw, mirror_sign), 112, "mat3x3 columns are padded to 16 bytes");

    // The comparison must catch a reordered field: swap two offsets and it has to complain.
    let mut swapped = light_layout();
    let (a, b) = (swapped.fields[1].1, swapped.fields[2].1);
    swapped.fields[1].1 = b;
    swapped.fields[2].1 = a;
    let err = compare_layout(&module, "Light", &swapped).expect_err("swapped offsets must be detected");
    assert!(err.contains("`color` offset") && err.contains("`attenuation` offset"), "{err}");

    // …and a reordered field whose name no longer lines up, a wrong size, and a missing struct.
    let mut renamed = material_layout();
    renamed.fields.swap(0, 1);
    assert!(compare_layout(&module, "Material", &renamed).is_err());
    let mut grown = frame_layout();
    grown.size += 16;
    assert!(compare_layout(&module, "Frame", &grown).unwrap_err().contains("size"));
    assert!(compare_layout(&module, "NoSuchStruct", &frame_layout()).is_err());
    // A struct compared against another's layout differs too.
    assert!(compare_layout(&module, "Light", &material_layout()).is_err());
}

#[test]
fn vertex_layout_matches_struct_and_shader_inputs() {
    assert_eq!(size_of::<VertexRaw>(), 72);
    let layout = VertexRaw::layout();
    assert_eq!(layout.array_stride, 72);
    assert_eq!(layout.step_mode, wgpu::VertexStepMode::Vertex);

    let fields = [
        ("position", offset_of!(VertexRaw, position), wgpu::VertexFormat::Float32x3),
        ("normal", offset_of!(VertexRaw, normal), wgpu::VertexFormat::Float32x3),
        ("uv", offset_of!(VertexRaw, uv), wgpu::VertexFormat::Float32x2),
        ("tangent", offset_of!(VertexRaw, tangent), wgpu::VertexFormat::Float32x4),
        ("uv1", offset_of!(VertexRaw, uv1), wgpu::VertexFormat::Float32x2),
        ("color", offset_of!(VertexRaw, color), wgpu::VertexFormat::Float32x4),
    ];
    let offsets: Vec<usize> = fields.iter().map(|f| f.1).collect();
    assert_eq!(offsets, [0, 12, 24, 32, 48, 56]);
    assert_eq!(VertexRaw::ATTRIBUTES.len(), fields.len());
    for (i, (attr, (name, offset, format))) in VertexRaw::ATTRIBUTES.iter().zip(fields).enumerate() {
        assert_eq!(attr.offset as usize, offset, "attribute {i} ({name}) offset");
        assert_eq!(attr.format, format, "attribute {i} ({name}) format");
        assert_eq!(attr.shader_location as usize, i, "attribute {i} ({name}) location");
    }

    // The shader's VertexIn must read the same locations under the same names.
    let module = forward_module();
    let members = module
        .types
        .iter()
        .find_map(|(_, ty)| match &ty.inner {
            naga::TypeInner::Struct { members, .. } if ty.name.as_deref() == Some("VertexIn") => Some(members.clone()),
            _ => None,
        })
        .expect("forward.wgsl declares VertexIn");
    let inputs: Vec<(String, u32)> = members
        .iter()
        .map(|m| match m.binding {
            Some(naga::Binding::Location { location, .. }) => (m.name.clone().unwrap_or_default(), location),
            ref other => panic!("VertexIn member {:?} has binding {other:?}, not a location", m.name),
        })
        .collect();
    let expected: Vec<(String, u32)> = fields.iter().enumerate().map(|(i, f)| (f.0.to_string(), i as u32)).collect();
    assert_eq!(inputs, expected);
}

/// The material bind group is described once, by `MATERIAL_TEXTURES`, which makes its layout and
/// every bind group; the WGSL's group 1 must declare exactly those bindings under those names.
#[test]
fn material_bindings_match_the_binding_table() {
    use relief_render::testing::MATERIAL_TEXTURES;
    let module = forward_module();
    let mut declared: Vec<(u32, String)> = module
        .global_variables
        .iter()
        .filter_map(|(_, var)| {
            let binding = var.binding.as_ref()?;
            (binding.group == 1).then(|| (binding.binding, var.name.clone().unwrap_or_default()))
        })
        .collect();
    declared.sort();
    let mut expected = vec![(0, "material".to_string())];
    for slot in &MATERIAL_TEXTURES {
        expected.push((slot.binding, format!("{}_texture", slot.name)));
        expected.push((slot.binding + 1, format!("{}_sampler", slot.name)));
    }
    expected.sort();
    assert_eq!(declared, expected, "forward.wgsl's group 1 and renderer::sync::MATERIAL_TEXTURES disagree");
}

#[test]
fn the_culling_uniforms_match_their_wgsl_twin() {
    use relief_render::testing::cull::CullRaw;
    let module = parse("cluster_cull", &relief_render::testing::cull::cull_source());
    let rust = rust_layout!(CullRaw {
        view_from_world,
        clip_from_view,
        grid,
        near,
        far,
        slice_scale,
        _pad0,
        viewport,
        _pad1,
        light_count,
        cluster_count,
        capacity,
        _pad2
    });
    assert_eq!(rust.size, 192);
    compare_layout(&module, "Cull", &rust).unwrap();
}

/// Every code constant of the WGSL (`VIEW_*`, `MODEL_*`, `ALPHA_*`, `NORMAL_*`, `LIGHT_*`) equals the
/// code Rust writes for its enum value, and every enum value has its constant.
#[test]
fn wgsl_code_constants_equal_their_rust_enums() {
    use relief_core::{AlphaMode, LightKind, NormalMapMode, ShadingModel, SurfaceDetail};
    use relief_render::ViewMode;
    use relief_render::testing::gpu_types::{
        MODEL_FROM_MATERIAL, MODEL_UNLIT, alpha_mode_code, light_kind_code, normal_mode_code, shading_model_code,
        surface_detail_code,
    };
    let module = forward_module();
    let value = |name: &str| -> u32 {
        let (_, constant) = module
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("the WGSL has no constant {name}"));
        match module.global_expressions[constant.init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => v,
            ref other => panic!("{name} is not a u32 literal: {other:?}"),
        }
    };
    let mut expected: Vec<(String, u32)> = ViewMode::ALL
        .iter()
        .map(|(name, mode)| (format!("VIEW_{}", name.replace('-', "_").to_uppercase()), mode.code()))
        .collect();
    for (name, model) in
        [("BLINN_PHONG", ShadingModel::BlinnPhong), ("PHONG", ShadingModel::Phong), ("PBR", ShadingModel::Pbr)]
    {
        expected.push((format!("MODEL_{name}"), shading_model_code(model)));
    }
    expected.push(("MODEL_UNLIT".into(), MODEL_UNLIT));
    expected.push(("MODEL_FROM_MATERIAL".into(), MODEL_FROM_MATERIAL));
    for (name, mode) in [("OPAQUE", AlphaMode::Opaque), ("MASK", AlphaMode::Mask), ("BLEND", AlphaMode::Blend)] {
        expected.push((format!("ALPHA_{name}"), alpha_mode_code(mode)));
    }
    for (name, mode) in [
        ("NONE", NormalMapMode::None),
        ("TANGENT", NormalMapMode::TangentSpace),
        ("OBJECT", NormalMapMode::ObjectSpace),
    ] {
        expected.push((format!("NORMAL_{name}"), normal_mode_code(mode)));
    }
    for (name, detail) in SurfaceDetail::ALL {
        expected.push((format!("DETAIL_{}", name.replace('-', "_").to_uppercase()), surface_detail_code(detail)));
    }
    let point = relief_core::Light::point(glam::Vec3::ZERO, glam::Vec3::ONE);
    let sun = relief_core::Light::directional(glam::Vec3::NEG_Y, glam::Vec3::ONE);
    let spot = LightKind::Spot {
        position: glam::Vec3::ZERO,
        direction: glam::Vec3::NEG_Z,
        attenuation: relief_core::Attenuation::NONE,
        inner_angle: 0.1,
        outer_angle: 0.2,
    };
    expected.push(("LIGHT_POINT".into(), light_kind_code(&point.kind)));
    expected.push(("LIGHT_DIRECTIONAL".into(), light_kind_code(&sun.kind)));
    expected.push(("LIGHT_SPOT".into(), light_kind_code(&spot)));
    let mismatches: Vec<String> = expected
        .iter()
        .filter(|(name, code)| value(name) != *code)
        .map(|(name, code)| format!("{name}: WGSL {}, Rust {code}", value(name)))
        .collect();
    assert!(mismatches.is_empty(), "{}", mismatches.join("; "));
    // And no WGSL code constant is left without a Rust twin.
    let prefixes = ["VIEW_", "MODEL_", "ALPHA_", "NORMAL_", "DETAIL_", "LIGHT_"];
    for (_, c) in module.constants.iter() {
        let name = c.name.as_deref().unwrap_or_default();
        // Variant constants (NORMAL_MODE, ALPHA_TEST, …) hold codes or flags; they are not codes.
        let variant = forward::VARIANT_CONSTANTS.contains(&name);
        if !variant && prefixes.iter().any(|p| name.starts_with(p)) {
            assert!(expected.iter().any(|(e, _)| e == name), "WGSL constant {name} has no Rust enum code");
        }
    }
}
