//! Hand-made OBJ and MTL files, written to a temporary folder: MTL fields, the V flip, corner
//! forms, material libraries and the texture paths tried, malformed faces and colours (each an
//! error naming the file and line, never a panic), and unlit materials in both OBJ and glTF.

#![allow(clippy::unwrap_used)]

mod common;

use common::hand_made::{Quad, png, temp_dir, write};
use glam::{Vec2, Vec3};
use relief_assets::{ImportError, import};
use relief_core::texture::ColorSpace;

#[test]
fn unlit_materials_arrive_from_gltf_and_mtl() {
    let dir = temp_dir("unlit");
    let edit = (
        r#""extensions":{"KHR_materials_emissive_strength":{"emissiveStrength":4}}"#.to_string(),
        r#""extensions":{"KHR_materials_emissive_strength":{"emissiveStrength":4},"KHR_materials_unlit":{}}"#
            .to_string(),
    );
    let unlit = Quad { edits: vec![edit], ..Quad::default() };
    assert!(import(unlit.write_gltf(&dir, "unlit.gltf")).unwrap().materials[0].unlit);
    assert!(!import(Quad::default().write_gltf(&dir, "lit.gltf")).unwrap().materials[0].unlit);
    // MTL illumination model 0 is colour without lighting; 2 is the usual lit one.
    let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl flat\nf 1 2 3\nusemtl shiny\nf 1 2 3\n";
    write(&dir, "m.mtl", b"newmtl flat\nKd 1 0 0\nillum 0\nnewmtl shiny\nKd 0 1 0\nillum 2\n");
    let imported = import(write(&dir, "m.obj", obj.as_bytes())).unwrap();
    let by_colour = |kd: Vec3| imported.materials.iter().find(|m| m.diffuse == kd).unwrap().unlit;
    assert!(by_colour(Vec3::X));
    assert!(!by_colour(Vec3::Y));
}

#[test]
fn obj_reads_mtl_fields_flips_v_once_and_survives_bad_files() {
    let dir = temp_dir("obj");
    std::fs::create_dir_all(dir.join("materials")).unwrap();
    write(&dir, "beside.png", &png());
    write(
        &dir,
        "materials/lib.mtl",
        b"newmtl shiny\nKa 0.1 0.2 0.3\nKd 0.4 0.5 0.6\nKs 0.7 0.8 0.9\nNs 64\nTr 0.25\nKe 1 0 0\nmap_Kd C:\\\\Users\\\\someone\\\\beside.png\nmap_Bump -bm 0.5 beside.png\n",
    );
    let obj = b"mtllib materials/lib.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl shiny\nf 1/1 2/2 3/3 4/4\n";
    let path = write(&dir, "quad.obj", obj);
    let imported = import(&path).unwrap();
    assert!(imported.warnings.is_empty(), "{:?}", imported.warnings);
    let m = &imported.materials[0];
    assert_eq!(
        (m.ambient, m.diffuse, m.specular),
        (Vec3::new(0.1, 0.2, 0.3), Vec3::new(0.4, 0.5, 0.6), Vec3::new(0.7, 0.8, 0.9))
    );
    assert_eq!((m.shininess, m.opacity, m.emissive), (64.0, 0.75, Vec3::X));
    assert!(m.is_blended());
    assert_eq!(m.normal_scale, 0.5, "-bm on a colour (normal) map is its scale");
    assert_eq!(imported.textures[m.diffuse_texture.unwrap()].color_space, ColorSpace::Srgb);
    assert_eq!(imported.textures[m.normal_texture.unwrap()].color_space, ColorSpace::Linear);
    let mesh = &imported.meshes[0].mesh;
    assert_eq!(mesh.triangle_count(), 2, "the quad is triangulated");
    // vt (0, 0) is the image's bottom-left: UV (0, 1) here.
    let corner = mesh.positions.iter().position(|&p| p == Vec3::ZERO).unwrap();
    assert_eq!(mesh.uvs[corner], Vec2::new(0.0, 1.0));
    assert!(mesh.normals.iter().all(|&n| n.abs_diff_eq(Vec3::Z, 1e-6)), "smooth normals generated");

    let path = write(&dir, "bad-index.obj", b"v 0 0 0\nv 1 0 0\nf 1 2 7\n");
    let error = import(&path).expect_err("out of range");
    assert!(error.to_string().contains("bad-index.obj"), "{error}");
    let path = write(&dir, "nan.obj", b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
    assert!(import(&path).is_err());
    let path = write(&dir, "missing-mtl.obj", b"mtllib nowhere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let imported = import(&path).unwrap();
    assert!(imported.warnings.iter().any(|w| w.contains("material library")));
}

#[test]
fn obj_faces_may_mix_corner_forms() {
    let dir = temp_dir("obj-mixed");
    // A folded strip: triangles 1-3 lie in z = 0 facing +Z, triangle 4 hangs below the edge 1–2
    // facing −Y. Corners mix v, v/vt, v//vn and v/vt/vn, within faces and across them.
    let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 -1\n\
               vt 0.25 0.75\nvt 1 0\nvt 0.5 0.5\n\
               vn 0.6 0 0.8\n\
               f 1/1/1 2//1 3\n\
               f 1/3 3/2 4\n\
               f 4 -5/-3 3//-1\n\
               f 2/2 1 5\n";
    let path = write(&dir, "mixed.obj", obj.as_bytes());
    let imported = import(&path).unwrap();
    assert!(imported.warnings.is_empty(), "{:?}", imported.warnings);
    assert_eq!(imported.meshes.len(), 1);
    let mesh = &imported.meshes[0].mesh;
    mesh.validate().unwrap();
    assert_eq!(mesh.triangle_count(), 4);
    assert!(mesh.normals.iter().all(|n| n.is_finite() && (n.length() - 1.0).abs() < 1e-5), "{:?}", mesh.normals);
    let corners: Vec<(Vec3, Vec2, Vec3)> = mesh
        .indices
        .iter()
        .map(|&i| (mesh.positions[i as usize], mesh.uvs[i as usize], mesh.normals[i as usize]))
        .collect();
    // The file's own normal is kept where given (f 1/1/1, 2//1, 3//-1).
    let given = Vec3::new(0.6, 0.0, 0.8);
    assert_eq!([corners[0].2, corners[1].2, corners[8].2], [given; 3]);
    // UVs where given, V flipped once: vt (0.25, 0.75) is UV (0.25, 0.25); `-5/-3` is v 1, vt 1.
    assert_eq!((corners[0].0, corners[0].1), (Vec3::ZERO, Vec2::new(0.25, 0.25)));
    assert_eq!((corners[7].0, corners[7].1), (Vec3::ZERO, Vec2::new(0.25, 0.25)));
    assert_eq!(corners[4].1, Vec2::new(1.0, 1.0), "vt 2 = (1, 0) flips to (1, 1)");
    // A corner without vt gets (0, 0), as a mesh without UVs does.
    assert_eq!(corners[1].1, Vec2::ZERO);
    // Corners without vn get the smooth normal of their position, the same on both sides of a UV
    // seam: position 1 appears as `1/3` (face 2) and as `1` (face 4), and both see the +Z faces
    // and the −Y face around it. Position 4 is only in +Z faces.
    let generated = |position: Vec3, uv: Vec2| {
        corners.iter().find(|c| c.0 == position && c.1 == uv).map(|c| c.2).expect("corner present")
    };
    let at_origin = [generated(Vec3::ZERO, Vec2::new(0.5, 0.5)), generated(Vec3::ZERO, Vec2::ZERO)];
    assert_eq!(at_origin[0], at_origin[1], "one smooth normal per position, whatever its UVs");
    assert!(at_origin[0].z > 0.0 && at_origin[0].y < 0.0, "{}", at_origin[0]);
    assert!(generated(Vec3::new(0.0, 1.0, 0.0), Vec2::ZERO).abs_diff_eq(Vec3::Z, 1e-6));
}

#[test]
fn malformed_obj_faces_are_errors_naming_file_and_line() {
    let dir = temp_dir("obj-malformed");
    let header = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n";
    // Line 6 is `o thing`; the body starts on line 7.
    for (name, body, line, needle) in [
        ("letter", "f 1/x/1 2/1/1 3/1/1", 7, "face corner `1/x/1`: texture coordinate index `x` is not a whole number"),
        ("range", "f 1 2 9", 7, "position index 9 is out of range: the file has 3 positions"),
        ("uv-range", "f 1/1 2/5 3/1", 7, "texture coordinate index 5 is out of range"),
        ("normal-range", "f 1//1 2//2 3//1", 7, "normal index 2 is out of range"),
        ("zero", "f 0 1 2", 7, "0 is not an index"),
        ("relative", "f -9 1 2", 7, "-9 reaches back past the first of the 3"),
        ("four-parts", "f 1/1/1/1 2 3", 7, "more than three indices"),
        ("no-position", "f /1 2 3", 7, "no position index"),
        ("short-vertex", "v 1 2\nf 1 2 3", 7, "`v` takes x y z"),
        ("short-normal", "vn 0 1\nf 1 2 3", 7, "`vn` takes x y z"),
        // A position is judged where a face uses it.
        ("nan", "v nan 0 0\nf 4 2 3", 8, "position 4 is [NaN, 0, 0], which is not finite"),
    ] {
        let path = write(&dir, &format!("{name}.obj"), format!("{header}o thing\n{body}\n").as_bytes());
        let error = import(&path).expect_err(name);
        let message = error.to_string();
        assert!(matches!(error, ImportError::ObjLine { line: l, .. } if l == line), "{name}: {error:?}");
        assert!(message.contains(&path.display().to_string()), "{name} names the file: {message}");
        assert!(message.contains(&format!("line {line}: ")), "{name} names line {line}: {message}");
        assert!(message.contains(needle), "{name} says `{needle}`: {message}");
        assert!(message.contains("`thing`"), "{name} names the object: {message}");
    }
}

#[test]
fn obj_lists_its_material_libraries_and_every_texture_path_tried() {
    let dir = temp_dir("obj-dependencies");
    std::fs::create_dir_all(dir.join("materials")).unwrap();
    write(&dir, "materials/lib.mtl", b"newmtl m\nKd 1 1 1\nmap_Kd textures/albedo.png\nnorm C:\\\\art\\\\normal.png\n");
    write(&dir, "normal.png", &png());
    let obj =
        "mtllib materials/lib.mtl\nmtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nusemtl m\nf 1/1 2/1 3/1\n";
    let path = write(&dir, "model.obj", obj.as_bytes());
    let imported = import(&path).unwrap();
    assert_eq!(
        imported.dependencies,
        [
            dir.join("materials/lib.mtl"),
            // Not there, nor is the file of that name beside the model; both are watched.
            dir.join("materials/textures/albedo.png"),
            dir.join("albedo.png"),
            // The foreign path points nowhere; the file beside the model is what was used.
            dir.join("materials/C:/art/normal.png"),
            dir.join("normal.png"),
            dir.join("missing.mtl"),
        ]
    );
    assert!(imported.warnings.iter().any(|w| w.contains("albedo.png")), "{:?}", imported.warnings);
    assert!(imported.warnings.iter().any(|w| w.contains("missing.mtl")), "{:?}", imported.warnings);
}

#[test]
fn mtl_colours_with_fewer_than_three_numbers_are_read_or_refused_without_panicking() {
    let dir = temp_dir("obj-short-colours");
    let obj = b"mtllib colours.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n";
    // The MTL specification lets r stand for all three.
    write(&dir, "colours.mtl", b"newmtl m\nKd 0.5\nKs 0.25\n");
    let imported = import(write(&dir, "grey.obj", obj)).unwrap();
    assert!(imported.warnings.is_empty(), "{:?}", imported.warnings);
    assert_eq!((imported.materials[0].diffuse, imported.materials[0].specular), (Vec3::splat(0.5), Vec3::splat(0.25)));
    // Two numbers made tobj's parser panic; now the library is refused with the line.
    write(&dir, "colours.mtl", b"newmtl m\nKd 1 0\n");
    let imported = import(write(&dir, "broken.obj", obj)).unwrap();
    assert!(
        imported.warnings.iter().any(|w| w.contains("material library") && w.contains("line 2: `Kd` needs r g b")),
        "{:?}",
        imported.warnings
    );
    assert_eq!(imported.meshes[0].mesh.triangle_count(), 1);
}
