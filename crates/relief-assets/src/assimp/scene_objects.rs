//! Cameras and lights of an Assimp scene: unit conversions (full angles to Relief's, attenuation
//! kept), placement in their node's space, and attachment to the node that shares their name.

use super::*;

/// A camera or light with where it sits in its node's space.
#[derive(Debug)]
struct Placed<T> {
    value: T,
    translation: Vec3,
    rotation: Quat,
}

/// What a camera or light node carries.
#[derive(Debug)]
enum Attachment {
    Camera(ImportedCamera),
    Light(ImportedLight),
}

/// The rotation that turns Relief's camera frame (looking down −Z, +Y up) to look along `forward`
/// with `up` as near as it can be (its part along `forward` removed); `None` when `forward` has no
/// direction. An `up` along `forward` (or zero) is replaced by +Y, or +Z when looking along ±Y,
/// with a note.
fn look_rotation(forward: Vec3, up: Vec3, label: &str, notes: &mut Vec<String>) -> Option<Quat> {
    let f = forward.try_normalize()?;
    let u = match (up - f * f.dot(up)).try_normalize() {
        Some(u) => u,
        None => {
            notes.push(format!("{label}: its up vector {up} is zero or along its view direction; +Y up is assumed"));
            (Vec3::Y - f * f.y).try_normalize().or_else(|| (Vec3::Z - f * f.z).try_normalize())?
        }
    };
    // Right-handed: screen right is forward × up, and the frame's +Z points backwards.
    let right = f.cross(u);
    Some(Quat::from_mat3(&Mat3::from_cols(right, u, -f)).normalize())
}

/// An Assimp camera as a Relief perspective camera, placed in its node's space.
///
/// Field of view: `aiCamera::mHorizontalFOV` is documented in Assimp 5.2's `camera.h` as "the angle
/// between the center line of the screen and the left or right border", a half angle, but Assimp
/// 5.2's importers store the FULL horizontal angle: COLLADA's `xfov` and FBX's `FieldOfView` are
/// copied unchanged (assimp/assimp#2256 and #5691; FBX was halved only after 5.2). The test
/// fixtures confirm it: COLLADA `xfov` 60° arrives as 1.0472 rad, and the corpus spider's Blender
/// camera (35 mm lens, 32 mm sensor, 49.1° across) as 0.8576 rad. It is read as the full angle.
/// Relief's projection wants the full vertical angle; it is `2·atan(tan(fov_x / 2) / aspect)`
/// with the authored aspect. When the file gives none (`mAspect` 0 means unknown) a square frame
/// is assumed, so the vertical angle equals the horizontal one: a landscape viewport then shows at
/// least the authored width, and more above and below than a wide authored frame had.
///
/// A horizontal angle of 0 is how Assimp marks an orthographic camera, whose width russimp 3.2 does
/// not expose; such a camera, any non-finite value and any angle outside (0, π) are notes and no
/// camera. A near plane ≤ 0 becomes Assimp's default 0.1 and a far plane not beyond it
/// `max(1000, 2·near)`, with notes.
fn camera(c: &AiCamera, notes: &mut Vec<String>) -> Option<Placed<ImportedCamera>> {
    let label = format!("camera `{}`", c.name);
    let (position, look_at, up) = (v3(&c.position), v3(&c.look_at), v3(&c.up));
    let scalars = [c.aspect, c.clip_plane_far, c.clip_plane_near, c.horizontal_fov];
    if !(scalars.iter().all(|x| x.is_finite()) && position.is_finite() && look_at.is_finite() && up.is_finite()) {
        notes.push(format!("{label} has a non-finite value; skipped"));
        return None;
    }
    let fov_x = c.horizontal_fov;
    if fov_x == 0.0 {
        notes.push(format!(
            "{label} has a horizontal field of view of 0, Assimp's mark of an orthographic camera, \
             whose width the Assimp binding does not expose; skipped"
        ));
        return None;
    }
    let aspect = (c.aspect > 0.0).then_some(c.aspect);
    let fov_y = match aspect {
        Some(a) => 2.0 * ((fov_x * 0.5).tan() / a).atan(),
        None => fov_x,
    };
    if !(fov_x > 0.0 && fov_x < std::f32::consts::PI && fov_y > 0.0 && fov_y < std::f32::consts::PI) {
        notes.push(format!(
            "{label}: horizontal field of view {fov_x} rad with aspect {} gives no usable perspective; skipped",
            c.aspect
        ));
        return None;
    }
    let mut near = c.clip_plane_near;
    if near <= 0.0 {
        notes.push(format!("{label}: near plane {near} is not positive; 0.1 used"));
        near = 0.1;
    }
    let mut far = c.clip_plane_far;
    if far <= near {
        let fallback = (near * 2.0).max(1000.0);
        notes.push(format!("{label}: far plane {far} is not beyond the near plane {near}; {fallback} used"));
        far = fallback;
    }
    let rotation = look_rotation(look_at, up, &label, notes).unwrap_or_else(|| {
        notes.push(format!("{label}: its look-at vector is zero; it looks down −Z"));
        Quat::IDENTITY
    });
    Some(Placed {
        value: ImportedCamera {
            name: c.name.clone(),
            projection: Projection::Perspective { fov_y, near, far },
            aspect_ratio: aspect,
        },
        translation: position,
        rotation,
    })
}

/// An Assimp point, spot or directional light as an [`ImportedLight`], placed in its node's space.
///
/// Colour and intensity: Assimp folds the file's intensity into `mColorDiffuse` (COLLADA's colour
/// × intensity, FBX's colour × intensity / 100); `mColorSpecular` is not used (Relief's lights
/// have one colour) and `mColorAmbient` neither. The diffuse colour is split into a colour whose
/// brightest channel is 1 and an intensity, so their product is what Assimp gives.
///
/// Fall-off: Assimp gives `1 / (constant + linear·d + quadratic·d²)`, which is the thesis's
/// attenuation and Relief's own, so the terms are kept as given, with one change: a constant below
/// 1 is raised to 1, because FBX's decay arrives as `(0, 0, 2/decay²)` (or `(0, linear, 0)`), which
/// is infinite at the light; with 1 the light is as bright as its colour at its centre and the
/// same as the file's far from it. `range` stays `None`: Relief derives the cut-off from the
/// attenuation (where it falls to 1/256). Directional lights have no fall-off.
///
/// Cones: `mAngleInnerCone` and `mAngleOuterCone` are FULL angles (2π for a point light; COLLADA's
/// `falloff_angle` and FBX's cone angles are copied to them in radians), and glTF's and Relief's
/// are half angles: they are halved, the outer one kept within π/2 and the inner one within the
/// outer, with a note when that changes them.
///
/// Ambient, area and untyped lights (FBX area and volume lights arrive untyped), black lights and
/// lights with non-finite values are notes and no light.
fn light(l: &AiLight, notes: &mut Vec<String>) -> Option<Placed<ImportedLight>> {
    let label = format!("light `{}`", l.name);
    let skip = |notes: &mut Vec<String>, why: &str| {
        notes.push(format!("{label} {why}; skipped"));
        None
    };
    let is_directional = match l.light_source_type {
        LightSourceType::Point | LightSourceType::Spot => false,
        LightSourceType::Directional => true,
        LightSourceType::Ambient => return skip(notes, "is an ambient light, which Relief does not import"),
        LightSourceType::Area => return skip(notes, "is an area light, which Relief does not have"),
        LightSourceType::Undefined => return skip(notes, "has no light type (Assimp could not convert it)"),
    };
    let diffuse = Vec3::new(l.color_diffuse.r, l.color_diffuse.g, l.color_diffuse.b);
    let (position, direction) = (v3(&l.pos), v3(&l.direction));
    let attenuation = [l.attenuation_constant, l.attenuation_linear, l.attenuation_quadratic];
    let cones = [l.angle_inner_cone, l.angle_outer_cone];
    let spot = l.light_source_type == LightSourceType::Spot;
    let finite = diffuse.is_finite()
        && (is_directional || (position.is_finite() && attenuation.iter().all(|x| x.is_finite())))
        && (!(is_directional || spot) || direction.is_finite())
        && (!spot || cones.iter().all(|x| x.is_finite()));
    if !finite {
        return skip(notes, "has a non-finite value");
    }
    let diffuse = diffuse.max(Vec3::ZERO);
    let peak = diffuse.max_element();
    if peak <= 0.0 {
        return skip(notes, "is black");
    }
    let color = diffuse / peak;
    let intensity = peak;
    let attenuation = (!is_directional).then(|| {
        let [constant, linear, quadratic] = attenuation.map(|x| x.max(0.0));
        if constant < 1.0 {
            notes.push(format!(
                "{label}: attenuation constant {constant} raised to 1, so the light is finite at its centre"
            ));
        }
        relief_core::Attenuation { constant: constant.max(1.0), linear, quadratic }
    });
    if !(intensity.is_finite() && intensity > 0.0) {
        return skip(notes, "has an intensity Relief cannot use");
    }
    let kind = if is_directional {
        ImportedLightKind::Directional
    } else if spot {
        let [inner_full, outer_full] = cones;
        if outer_full <= 0.0 {
            return skip(notes, "is a spot light with no cone");
        }
        let outer_angle = (outer_full * 0.5).min(std::f32::consts::FRAC_PI_2);
        let inner_angle = (inner_full * 0.5).clamp(0.0, outer_angle);
        if outer_angle != outer_full * 0.5 || inner_angle != inner_full * 0.5 {
            notes.push(format!(
                "{label}: cone {inner_full}..{outer_full} rad (full angles) kept to half angles \
                 {inner_angle}..{outer_angle}"
            ));
        }
        ImportedLightKind::Spot { inner_angle, outer_angle }
    } else {
        ImportedLightKind::Point
    };
    let rotation = if is_directional || spot {
        direction.try_normalize().map_or_else(
            || {
                notes.push(format!("{label}: its direction is zero; it shines down −Z"));
                Quat::IDENTITY
            },
            |d| Quat::from_rotation_arc(Vec3::NEG_Z, d),
        )
    } else {
        Quat::IDENTITY
    };
    // Assimp leaves a directional light's position undefined.
    let translation = if is_directional { Vec3::ZERO } else { position };
    Some(Placed {
        value: ImportedLight { name: l.name.clone(), kind, color, intensity, range: None, attenuation },
        translation,
        rotation,
    })
}

/// Attaches the placed camera or light to the node named `name` (the root, with a note, when none
/// is), through a child node named `"{name} (camera)"` or `"{name} (light)"` carrying the
/// placement when it is not the identity or the node already has one of its kind. Children are
/// appended, so parents stay before children.
fn attach(
    nodes: &mut Vec<ImportedNode>,
    by_name: &HashMap<String, usize>,
    name: &str,
    placed: Placed<Attachment>,
    notes: &mut Vec<String>,
) {
    let kind = match placed.value {
        Attachment::Camera(_) => "camera",
        Attachment::Light(_) => "light",
    };
    let Some(root) = nodes.first() else { return };
    let target = match by_name.get(name).filter(|_| !name.is_empty()) {
        Some(&i) => i,
        None => {
            notes.push(format!("{kind} `{name}` names no node; attached at the root `{}`", root.name));
            0
        }
    };
    let occupied = match placed.value {
        Attachment::Camera(_) => nodes[target].camera.is_some(),
        Attachment::Light(_) => nodes[target].light.is_some(),
    };
    // Compare the rotation's axis part, so that even a tiny turn is kept.
    let identity = placed.translation == Vec3::ZERO && placed.rotation.xyz().length() < 1e-7;
    let index = if identity && !occupied {
        target
    } else {
        let mut child = ImportedNode::new(format!("{name} ({kind})"), Some(target));
        (child.translation, child.rotation) = (placed.translation, placed.rotation);
        nodes.push(child);
        nodes.len() - 1
    };
    match placed.value {
        Attachment::Camera(c) => nodes[index].camera = Some(c),
        Attachment::Light(l) => nodes[index].light = Some(l),
    }
}

/// Converts and attaches every camera and light of the scene (see [`camera`], [`light`] and
/// [`attach`]); what it could not use is returned as notes.
pub(super) fn attach_cameras_and_lights(
    nodes: &mut Vec<ImportedNode>,
    cameras: &[AiCamera],
    lights: &[AiLight],
) -> Vec<String> {
    let mut by_name = HashMap::new();
    for (i, node) in nodes.iter().enumerate() {
        by_name.entry(node.name.clone()).or_insert(i);
    }
    let mut notes = Vec::new();
    for c in cameras {
        if let Some(p) = camera(c, &mut notes) {
            let placed =
                Placed { value: Attachment::Camera(p.value), translation: p.translation, rotation: p.rotation };
            attach(nodes, &by_name, &c.name, placed, &mut notes);
        }
    }
    for l in lights {
        if let Some(p) = light(l, &mut notes) {
            let placed = Placed { value: Attachment::Light(p.value), translation: p.translation, rotation: p.rotation };
            attach(nodes, &by_name, &l.name, placed, &mut notes);
        }
    }
    notes
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ai(v: Vec3) -> russimp::Vector3D {
        russimp::Vector3D { x: v.x, y: v.y, z: v.z }
    }

    fn ai_camera(name: &str) -> AiCamera {
        AiCamera {
            name: name.into(),
            aspect: 2.0,
            clip_plane_far: 100.0,
            clip_plane_near: 0.25,
            horizontal_fov: std::f32::consts::FRAC_PI_2,
            look_at: ai(Vec3::NEG_Z),
            position: ai(Vec3::ZERO),
            up: ai(Vec3::Y),
        }
    }

    fn ai_light(name: &str, kind: LightSourceType) -> AiLight {
        AiLight {
            up: ai(Vec3::Y),
            pos: ai(Vec3::ZERO),
            name: name.into(),
            angle_inner_cone: 1.0,
            angle_outer_cone: 2.0,
            attenuation_linear: 0.0,
            attenuation_quadratic: 0.5,
            attenuation_constant: 1.0,
            color_ambient: russimp::Color3D::default(),
            color_specular: russimp::Color3D { r: 2.0, g: 1.0, b: 0.0 },
            color_diffuse: russimp::Color3D { r: 2.0, g: 1.0, b: 0.0 },
            direction: ai(Vec3::NEG_Z),
            size: russimp::Vector2D::default(),
            light_source_type: kind,
        }
    }

    /// A root and a node `Holder` at (10, 0, 0) turned 90° about +Y.
    fn two_nodes() -> Vec<ImportedNode> {
        let mut holder = ImportedNode::new("Holder".into(), Some(0));
        holder.translation = Vec3::new(10.0, 0.0, 0.0);
        holder.rotation = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
        vec![ImportedNode::new("root".into(), None), holder]
    }

    fn world(nodes: Vec<ImportedNode>) -> Imported {
        Imported { nodes, ..Imported::default() }
    }

    #[test]
    fn a_placed_camera_gets_a_child_node_with_its_exact_world_frame() {
        let mut nodes = two_nodes();
        let camera = AiCamera {
            position: ai(Vec3::new(1.0, 2.0, 3.0)),
            look_at: ai(Vec3::new(2.0, 0.0, 0.0)),
            up: ai(Vec3::new(0.0, 3.0, 1.0)),
            ..ai_camera("Holder")
        };
        let notes = attach_cameras_and_lights(&mut nodes, &[camera, ai_camera("Holder")], &[]);
        assert!(notes.is_empty(), "{notes:?}");
        // The default-placed second camera would fit on the node itself, but the first took a
        // child node, so the node's own slot is the second's.
        assert_eq!(nodes.len(), 3);
        assert_eq!((nodes[2].name.as_str(), nodes[2].parent), ("Holder (camera)", Some(1)));
        assert!(nodes[1].camera.is_some() && nodes[2].camera.is_some());
        let imported = world(nodes);
        let m = imported.world_from_nodes()[2];
        let holder = imported.world_from_nodes()[1];
        assert!(m.transform_point3(Vec3::ZERO).abs_diff_eq(holder.transform_point3(Vec3::new(1.0, 2.0, 3.0)), 1e-5));
        let forward = m.transform_vector3(Vec3::NEG_Z);
        assert!(forward.abs_diff_eq(holder.transform_vector3(Vec3::X), 1e-6), "{forward}");
        // Up keeps its part across the view direction: (0, 3, 1) minus nothing along X.
        let up = m.transform_vector3(Vec3::Y);
        assert!(up.abs_diff_eq(holder.transform_vector3(Vec3::new(0.0, 3.0, 1.0).normalize()), 1e-6), "{up}");
        let Some(ImportedCamera { projection: Projection::Perspective { fov_y, near, far }, aspect_ratio, .. }) =
            &imported.nodes[2].camera
        else {
            panic!("no perspective camera");
        };
        // 90° across at 2:1 is 2·atan(1/2) = 53.13° tall.
        assert!((fov_y - 2.0 * 0.5f32.atan()).abs() < 1e-6, "{fov_y}");
        assert_eq!((*near, *far, *aspect_ratio), (0.25, 100.0, Some(2.0)));
    }

    #[test]
    fn unknown_aspect_keeps_the_angle_and_a_zero_angle_is_orthographic() {
        let mut notes = Vec::new();
        let square = camera(&AiCamera { aspect: 0.0, ..ai_camera("c") }, &mut notes).expect("camera");
        assert_eq!(square.value.aspect_ratio, None);
        let right_angle = std::f32::consts::FRAC_PI_2;
        assert!(matches!(square.value.projection, Projection::Perspective { fov_y, .. } if fov_y == right_angle));
        assert!(notes.is_empty());
        assert!(camera(&AiCamera { horizontal_fov: 0.0, ..ai_camera("o") }, &mut notes).is_none());
        assert!(notes.last().is_some_and(|n| n.contains("orthographic")), "{notes:?}");
        assert!(camera(&AiCamera { horizontal_fov: 4.0, ..ai_camera("wide") }, &mut notes).is_none());
        let fixed = camera(&AiCamera { clip_plane_near: 0.0, clip_plane_far: -1.0, ..ai_camera("clip") }, &mut notes);
        assert!(matches!(fixed.unwrap().value.projection, Projection::Perspective { near: 0.1, far: 1000.0, .. }));
    }

    #[test]
    fn spot_cones_are_halved_and_the_fall_off_is_kept() {
        let mut nodes = two_nodes();
        let spot = AiLight {
            pos: ai(Vec3::new(0.0, 1.0, 0.0)),
            direction: ai(Vec3::new(0.0, 0.0, 5.0)),
            ..ai_light("Holder", LightSourceType::Spot)
        };
        let notes = attach_cameras_and_lights(&mut nodes, &[], &[spot]);
        assert!(notes.is_empty(), "{notes:?}");
        let spot = nodes[2].light.clone().expect("the spot on a child node");
        assert_eq!(spot.kind, ImportedLightKind::Spot { inner_angle: 0.5, outer_angle: 1.0 });
        // Diffuse (2, 1, 0): colour (1, ½, 0) at 2, with the file's fall-off.
        assert_eq!((spot.color, spot.intensity, spot.range), (Vec3::new(1.0, 0.5, 0.0), 2.0, None));
        let expected = relief_core::Attenuation { constant: 1.0, linear: 0.0, quadratic: 0.5 };
        assert_eq!(spot.attenuation, Some(expected));
        let imported = world(nodes);
        let (m, holder) = (imported.world_from_nodes()[2], imported.world_from_nodes()[1]);
        // Shining along the node's +Z (antiparallel to Relief's −Z) from (0, 1, 0) in its space.
        assert!(m.transform_vector3(Vec3::NEG_Z).abs_diff_eq(holder.transform_vector3(Vec3::Z), 1e-6));
        assert!(m.transform_point3(Vec3::ZERO).abs_diff_eq(Vec3::new(10.0, 1.0, 0.0), 1e-5));

        // Over-wide cones are kept within a hemisphere, inner within outer.
        let mut notes = Vec::new();
        let wide = AiLight { angle_inner_cone: 7.0, angle_outer_cone: 4.0, ..ai_light("w", LightSourceType::Spot) };
        let wide = light(&wide, &mut notes).expect("light");
        let half_pi = std::f32::consts::FRAC_PI_2;
        assert_eq!(wide.value.kind, ImportedLightKind::Spot { inner_angle: half_pi, outer_angle: half_pi });
        assert_eq!(notes.len(), 1, "{notes:?}");

        // FBX's quadratic decay (0, 0, q) is infinite at the light: the constant becomes 1.
        let fbx = AiLight {
            attenuation_constant: 0.0,
            attenuation_quadratic: 2e-7,
            ..ai_light("fbx", LightSourceType::Point)
        };
        let fbx = light(&fbx, &mut notes).expect("light");
        assert_eq!((fbx.value.intensity, fbx.translation, fbx.rotation), (2.0, Vec3::ZERO, Quat::IDENTITY));
        let expected = relief_core::Attenuation { constant: 1.0, linear: 0.0, quadratic: 2e-7 };
        assert_eq!(fbx.value.attenuation, Some(expected));
        assert!(notes.last().is_some_and(|n| n.contains("constant 0 raised to 1")), "{notes:?}");
        // Directional lights have none.
        let sun = light(&ai_light("sun", LightSourceType::Directional), &mut notes).expect("light");
        assert_eq!(sun.value.attenuation, None);
    }

    #[test]
    fn default_placed_lights_stay_on_their_node_and_directional_lights_ignore_position() {
        let mut nodes = two_nodes();
        let sun = AiLight { pos: ai(Vec3::new(5.0, 5.0, 5.0)), ..ai_light("Holder", LightSourceType::Directional) };
        assert!(attach_cameras_and_lights(&mut nodes, &[], &[sun]).is_empty());
        assert_eq!(nodes.len(), 2);
        let light = nodes[1].light.as_ref().expect("on the node");
        // A directional light keeps the diffuse colour's brightness and has no fall-off.
        assert_eq!((light.kind, light.intensity), (ImportedLightKind::Directional, 2.0));
    }

    #[test]
    fn cameras_and_lights_naming_no_node_attach_at_the_root() {
        let mut nodes = two_nodes();
        let notes = attach_cameras_and_lights(
            &mut nodes,
            &[ai_camera("Nowhere")],
            &[ai_light("", LightSourceType::Point), ai_light("Holder", LightSourceType::Point)],
        );
        assert_eq!(notes.len(), 2, "{notes:?}");
        assert!(notes.iter().all(|n| n.contains("names no node") && n.contains("`root`")), "{notes:?}");
        assert!(nodes[0].camera.is_some() && nodes[0].light.is_some() && nodes[1].light.is_some());
    }

    #[test]
    fn non_finite_and_unsupported_cameras_and_lights_are_notes_not_panics() {
        let nan = f32::NAN;
        let cameras = [
            AiCamera { horizontal_fov: nan, ..ai_camera("Holder") },
            AiCamera { position: ai(Vec3::new(0.0, nan, 0.0)), ..ai_camera("Holder") },
            AiCamera { aspect: f32::INFINITY, ..ai_camera("Holder") },
            AiCamera { clip_plane_near: nan, ..ai_camera("Holder") },
        ];
        let lights = [
            AiLight {
                color_diffuse: russimp::Color3D { r: nan, g: 0.0, b: 0.0 },
                ..ai_light("Holder", LightSourceType::Point)
            },
            AiLight { angle_outer_cone: nan, ..ai_light("Holder", LightSourceType::Spot) },
            AiLight { attenuation_quadratic: f32::INFINITY, ..ai_light("Holder", LightSourceType::Point) },
            AiLight { direction: ai(Vec3::splat(nan)), ..ai_light("Holder", LightSourceType::Directional) },
            AiLight { color_diffuse: russimp::Color3D::default(), ..ai_light("Holder", LightSourceType::Point) },
            ai_light("Holder", LightSourceType::Ambient),
            ai_light("Holder", LightSourceType::Area),
            ai_light("Holder", LightSourceType::Undefined),
        ];
        let mut nodes = two_nodes();
        let notes = attach_cameras_and_lights(&mut nodes, &cameras, &lights);
        assert_eq!(notes.len(), cameras.len() + lights.len(), "{notes:?}");
        assert!(notes.iter().all(|n| n.ends_with("skipped")), "{notes:?}");
        assert_eq!(nodes, two_nodes());
        // A NaN in a direction that does not count (a point light's) is harmless.
        let point = AiLight { direction: ai(Vec3::splat(nan)), ..ai_light("p", LightSourceType::Point) };
        assert!(light(&point, &mut Vec::new()).is_some());
    }

    #[test]
    fn look_rotation_builds_a_right_handed_frame() {
        let mut notes = Vec::new();
        // Looking down −Z with +Y up is no rotation at all.
        let q = look_rotation(Vec3::new(0.0, 0.0, -3.0), Vec3::new(0.0, 2.0, 0.0), "c", &mut notes).unwrap();
        assert!(q.abs_diff_eq(Quat::IDENTITY, 1e-6), "{q}");
        // Looking along +X with +Y up: screen right is +Z.
        let q = look_rotation(Vec3::X, Vec3::Y, "c", &mut notes).unwrap();
        assert!((q * Vec3::X).abs_diff_eq(Vec3::Z, 1e-6));
        assert!(notes.is_empty());
        // Up along the view direction is replaced by a perpendicular one, with a note.
        let q = look_rotation(Vec3::NEG_Y, Vec3::Y, "c", &mut notes).unwrap();
        assert!((q * Vec3::NEG_Z).abs_diff_eq(Vec3::NEG_Y, 1e-6));
        assert!((q * Vec3::Y).dot(Vec3::NEG_Y).abs() < 1e-6);
        assert_eq!(notes.len(), 1);
        assert!(look_rotation(Vec3::ZERO, Vec3::Y, "c", &mut notes).is_none());
    }
}
