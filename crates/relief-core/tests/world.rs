//! The entity hierarchy and its thread-safe properties.

#![allow(clippy::unwrap_used)]

use glam::{Mat4, Quat, Vec3};
use relief_core::Material;
use relief_core::primitives;
use relief_core::property::{PropertyError, Value, ValueType};
use relief_core::world::{EntityKind, World, WorldError, props};

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-4
}

/// The thesis's pool table: a table with 15 balls as children.
fn pool_table() -> (World, relief_core::world::EntityId, Vec<relief_core::world::EntityId>) {
    let world = World::new();
    let mesh = world.add_mesh(primitives::uv_sphere(0.1, 8, 4));
    let material = world.add_material(Material::default());
    let table = world.spawn(world.root(), EntityKind::Entity, "table").unwrap();
    world.set(table, props::POSITION, Value::Vec3(Vec3::new(0.0, 1.0, 0.0))).unwrap();
    let balls = (0..15)
        .map(|i| {
            let ball = world.spawn_model(table, &format!("ball {i}"), mesh, material).unwrap();
            let row = i as f32;
            world.set(ball, props::POSITION, Value::Vec3(Vec3::new(0.3 + 0.1 * row, 0.05, -0.2 * row))).unwrap();
            ball
        })
        .collect();
    (world, table, balls)
}

fn world_position(world: &World, id: relief_core::world::EntityId) -> Vec3 {
    world.world_transform(id).unwrap().transform_point3(Vec3::ZERO)
}

#[test]
fn rotating_the_table_moves_the_balls() {
    let (world, table, balls) = pool_table();
    let before: Vec<Vec3> = balls.iter().map(|&b| world_position(&world, b)).collect();
    let turn = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
    world.set(table, props::ROTATION, Value::Quat(turn)).unwrap();
    for (&ball, old) in balls.iter().zip(&before) {
        let expected = Vec3::new(0.0, 1.0, 0.0) + turn * (*old - Vec3::new(0.0, 1.0, 0.0));
        let now = world_position(&world, ball);
        assert!(close(now, expected), "{now} vs {expected}");
    }
    // The snapshot the renderer draws agrees with world_transform.
    let scene = world.snapshot();
    assert_eq!(scene.objects.len(), 15);
    for (object, &ball) in scene.objects.iter().zip(&balls) {
        assert!(object.world_from_local.abs_diff_eq(world.world_transform(ball).unwrap(), 1e-5));
    }
}

#[test]
fn rotating_a_ball_moves_neither_the_table_nor_the_other_balls() {
    let (world, table, balls) = pool_table();
    let table_before = world.world_transform(table).unwrap();
    let before: Vec<Mat4> = balls.iter().map(|&b| world.world_transform(b).unwrap()).collect();
    world.set(balls[3], props::ROTATION, Value::Quat(Quat::from_rotation_x(1.0))).unwrap();
    assert_eq!(world.world_transform(table).unwrap(), table_before);
    for (i, &ball) in balls.iter().enumerate() {
        let now = world.world_transform(ball).unwrap();
        if i == 3 {
            assert_ne!(now, before[i]);
            assert!(close(now.transform_point3(Vec3::ZERO), before[i].transform_point3(Vec3::ZERO)), "spins in place");
        } else {
            assert_eq!(now, before[i], "ball {i} must not move");
        }
    }
}

#[test]
fn type_mismatches_and_missing_entities_are_typed_errors() {
    let world = World::new();
    let e = world.spawn(world.root(), EntityKind::Entity, "crate").unwrap();
    let err = world.set(e, props::POSITION, Value::String("left".into())).unwrap_err();
    assert_eq!(
        err,
        WorldError::Property {
            entity: e.0,
            name: "crate".into(),
            source: PropertyError::TypeMismatch {
                name: "position".into(),
                expected: ValueType::Vec3,
                found: ValueType::String
            },
        }
    );
    assert!(err.to_string().contains("holds a vec3, not a string"), "{err}");
    assert_eq!(world.get_as::<Vec3>(e, props::POSITION), Ok(Vec3::ZERO));
    world.despawn(e).unwrap();
    assert_eq!(world.get(e, props::POSITION), Err(WorldError::NoEntity(e.0)));
    assert_eq!(world.despawn(world.root()), Err(WorldError::Root));
}

#[test]
fn reparenting_refuses_cycles_and_despawn_removes_descendants() {
    let world = World::new();
    let a = world.spawn(world.root(), EntityKind::Entity, "a").unwrap();
    let b = world.spawn(a, EntityKind::Entity, "b").unwrap();
    let c = world.spawn(b, EntityKind::Entity, "c").unwrap();
    assert_eq!(world.reparent(a, c), Err(WorldError::Cycle { child: a.0, parent: c.0 }));
    world.reparent(c, world.root()).unwrap();
    assert_eq!(world.parent(c), Ok(Some(world.root())));
    assert_eq!(world.children(b), Ok(vec![]));
    world.despawn(a).unwrap();
    assert!(!world.exists(a) && !world.exists(b) && world.exists(c));
    assert_eq!(world.depth_first(), vec![world.root(), c]);
}

#[test]
fn builders_make_entities_the_renderer_understands() {
    let world = World::new();
    let cam = world.spawn_camera(world.root(), "cam", Vec3::new(0.0, 2.0, 5.0), Vec3::ZERO, 0.9).unwrap();
    world.spawn_point_light(world.root(), "lamp", Vec3::new(1.0, 2.0, 3.0), Vec3::new(1.0, 0.5, 0.25)).unwrap();
    world.spawn_directional_light(world.root(), "sun", Vec3::new(0.0, -1.0, -1.0), Vec3::ONE).unwrap();
    world.spawn_spot_light(world.root(), "spot", Vec3::Y, Vec3::NEG_Y, Vec3::ONE).unwrap();
    let scene = world.snapshot();
    assert_eq!(world.kind(cam), Ok(EntityKind::Camera));
    assert!(close(scene.camera.position, Vec3::new(0.0, 2.0, 5.0)));
    let forward = (scene.camera.target - scene.camera.position).normalize();
    assert!(close(forward, Vec3::new(0.0, -2.0, -5.0).normalize()), "camera looks at its target: {forward}");
    assert_eq!(scene.lights.len(), 3);
    match scene.lights[0].kind {
        relief_core::LightKind::Point { position, .. } => assert!(close(position, Vec3::new(1.0, 2.0, 3.0))),
        other => panic!("expected a point light, got {other:?}"),
    }
    match scene.lights[1].kind {
        relief_core::LightKind::Directional { direction } => {
            assert!(close(direction, Vec3::new(0.0, -1.0, -1.0).normalize()), "{direction}")
        }
        other => panic!("expected a directional light, got {other:?}"),
    }
    match scene.lights[2].kind {
        relief_core::LightKind::Spot { direction, .. } => assert!(close(direction, Vec3::NEG_Y), "{direction}"),
        other => panic!("expected a spot light, got {other:?}"),
    }
}

#[test]
fn hidden_parents_hide_their_children() {
    let (world, table, _) = pool_table();
    world.set(table, props::VISIBLE, Value::Bool(false)).unwrap();
    assert_eq!(world.snapshot().objects.len(), 0);
}

#[test]
fn watched_entities_report_each_changed_property_once_with_its_first_and_last_value() {
    let world = World::new();
    let e = world.spawn(world.root(), EntityKind::Entity, "door").unwrap();
    let unwatched = world.spawn(world.root(), EntityKind::Entity, "wall").unwrap();
    world.set(e, "open", Value::Bool(false)).unwrap();
    world.set(e, "colour_name", Value::String("red".into())).unwrap();
    world.watch(e, true).unwrap();
    world.set(e, "open", Value::Bool(true)).unwrap();
    for i in 0..1000 {
        world.set(e, "angle", Value::Float(i as f32)).unwrap();
    }
    world.set(e, "open", Value::Bool(false)).unwrap();
    world.set(e, "open", Value::Bool(true)).unwrap();
    // Written and written back: before and after are equal, so it did not change.
    world.set(e, "colour_name", Value::String("blue".into())).unwrap();
    world.set(e, "colour_name", Value::String("red".into())).unwrap();
    world.set(unwatched, "open", Value::Bool(true)).unwrap();
    let changes = world.take_changes();
    let seen: Vec<_> = changes.iter().map(|c| (c.entity, c.name.as_str(), c.old.clone(), c.new.clone())).collect();
    assert_eq!(
        seen,
        [(e, "open", Some(Value::Bool(false)), Value::Bool(true)), (e, "angle", None, Value::Float(999.0)),],
        "one entry per property, in the order of first writes, old from before the first write, new from the last"
    );
    assert!(world.take_changes().is_empty());
    // The next round starts from the value the last round ended with.
    world.set(e, "angle", Value::Float(1.0)).unwrap();
    let next = world.take_changes();
    assert_eq!(next.len(), 1);
    assert_eq!((&next[0].old, &next[0].new), (&Some(Value::Float(999.0)), &Value::Float(1.0)));
}

#[test]
fn removing_the_active_camera_activates_the_first_remaining_one() {
    let world = World::new();
    let rig = world.spawn(world.root(), EntityKind::Entity, "rig").unwrap();
    let first = world.spawn_camera(rig, "first", Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 0.8).unwrap();
    let second = world.spawn_camera(world.root(), "second", Vec3::new(5.0, 0.0, 0.0), Vec3::ZERO, 0.8).unwrap();
    let third = world.spawn_camera(world.root(), "third", Vec3::new(0.0, 5.0, 0.1), Vec3::ZERO, 0.8).unwrap();
    assert_eq!(world.active_camera(), Some(first), "the first camera spawned is active");
    world.set_active_camera(third).unwrap();

    // Removing a camera that is not active changes nothing.
    world.despawn(second).unwrap();
    assert_eq!(world.active_camera(), Some(third));

    // Removing the active one hands over to the remaining camera spawned first (lowest id), even
    // when it sits deeper in the hierarchy than others.
    let fourth = world.spawn_camera(world.root(), "fourth", Vec3::new(-5.0, 0.0, 0.0), Vec3::ZERO, 0.8).unwrap();
    world.despawn(third).unwrap();
    assert_eq!(world.active_camera(), Some(first));
    assert!(close(world.snapshot().camera.position, Vec3::new(0.0, 0.0, 5.0)));

    // Removing it with its parent hands over too; removing the last leaves none, and the next
    // camera spawned becomes active again.
    world.despawn(rig).unwrap();
    assert_eq!(world.active_camera(), Some(fourth));
    assert!(close(world.snapshot().camera.position, Vec3::new(-5.0, 0.0, 0.0)));
    world.despawn(fourth).unwrap();
    assert_eq!(world.active_camera(), None);
    assert_eq!(world.snapshot().camera, relief_core::Camera::default());
    let fifth = world.spawn_camera(world.root(), "fifth", Vec3::ONE, Vec3::ZERO, 0.8).unwrap();
    assert_eq!(world.active_camera(), Some(fifth));
}

#[test]
fn user_uniforms_travel_with_their_objects() {
    let world = World::new();
    let mesh = world.add_mesh(primitives::cube(1.0));
    let material = world.add_material(Material::default());
    let plain = world.spawn_model(world.root(), "plain", mesh, material).unwrap();
    let glowing = world.spawn_model(world.root(), "glowing", mesh, material).unwrap();
    world.set_with_mask(glowing, "glow", Value::Float(0.5), relief_core::property::RenderMask::FORWARD).unwrap();
    world.set(glowing, "private", Value::Float(2.0)).unwrap();
    // Hiding the first object shifts the second to index 0; its uniforms must move with it.
    world.set(plain, props::VISIBLE, Value::Bool(false)).unwrap();
    let scene = world.snapshot();
    assert_eq!(scene.objects.len(), 1);
    let names: Vec<&str> = scene.objects[0].user_uniforms.iter().map(|(n, _)| n.as_ref()).collect();
    assert_eq!(names, ["glow"]);
    assert_eq!(scene.objects[0].user_uniforms[0].1, glam::Vec4::new(0.5, 0.0, 0.0, 0.0));
}

#[test]
fn a_mesh_keeps_its_optional_attributes_through_the_world() {
    let world = World::new();
    let mut cube = primitives::cube(1.0);
    cube.optional.colors = Some(vec![glam::Vec4::new(1.0, 0.0, 0.0, 1.0); cube.vertex_count()]);
    let mesh = world.add_mesh(cube.clone());
    world.spawn_model(world.root(), "red", mesh, world.add_material(Material::default())).unwrap();
    let scene = world.snapshot();
    assert_eq!(scene.meshes[0].optional, cube.optional);
    assert_eq!(scene.validate(), Ok(()));
}
