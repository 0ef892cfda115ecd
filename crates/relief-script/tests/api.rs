//! The `relief` API as a scene script uses it: properties through assignment, math, classes,
//! threads and property-change events.

#![allow(clippy::unwrap_used)]

mod common;

use std::time::Duration;

use common::{failure, run};
use glam::{Quat, Vec3, Vec4};
use relief_core::world::{EntityKind, props};

#[test]
fn properties_are_set_and_read_by_assignment() {
    let (world, script) = run(
        "props",
        r#"
        local cube = relief.model{ name = "cube", mesh = relief.mesh.cube(1) }
        cube.position = vec3(0, 1, 0)
        cube.my_uniform = 0.5
        cube.count = 3
        cube.label = "door"
        local lamp = relief.point_light{ name = "lamp" }
        lamp.color = rgb(1, 0.9, 0.8)
        lamp.intensity = 2          -- an integer into a float property
        assert(cube.position == vec3(0, 1, 0))
        assert(cube.position.y == 1 and cube.my_uniform == 0.5 and cube.label == "door")
        assert(cube.kind == "model" and cube.name == "cube" and type(cube.id) == "number")
        assert(relief.find("lamp") == lamp and relief.find("nobody") == nil)
        local p = cube.position; p.x = 7            -- a copy: the entity is unchanged
        assert(cube.position.x == 0)
        cube:set_mask("my_uniform", "forward")
        local seen = cube:properties()
        assert(seen.my_uniform == 0.5 and seen.count == 3)
        "#,
    );
    let _script = script.unwrap();
    let cube = world.depth_first().into_iter().find(|&id| world.name(id).unwrap() == "cube").unwrap();
    assert_eq!(world.get_as::<Vec3>(cube, props::POSITION), Ok(Vec3::Y));
    assert_eq!(world.get_as::<f32>(cube, "my_uniform"), Ok(0.5));
    assert_eq!(world.get_as::<i64>(cube, "count"), Ok(3));
    let mask = world.with_properties(cube, |p| p.mask("my_uniform")).unwrap();
    assert_eq!(mask, Some(relief_core::property::RenderMask::FORWARD));
    let lamp = world.depth_first().into_iter().find(|&id| world.name(id).unwrap() == "lamp").unwrap();
    assert_eq!(world.kind(lamp), Ok(EntityKind::Light));
    let color = world.with_properties(lamp, |p| p.get_color(props::COLOR)).unwrap().unwrap();
    assert_eq!(color, Vec4::new(1.0, 0.9, 0.8, 1.0));
    assert_eq!(world.get_as::<f32>(lamp, props::INTENSITY), Ok(2.0));
    let scene = world.snapshot();
    assert_eq!(scene.objects.len(), 1);
    assert_eq!(scene.lights.len(), 1);
}

#[test]
fn an_unknown_light_type_is_a_lua_error_naming_the_property_and_the_choices() {
    let (world, script) = run(
        "light-type",
        r#"
        lamp = relief.point_light{ name = "lamp" }
        lamp.light_type = "spot"
        assert(lamp.light_type == "spot")
        local ok, err = pcall(function() lamp.light_type = "laser" end)
        assert(not ok, "an unknown light type must be refused")
        assert(tostring(err):find("light_type", 1, true), tostring(err))
        assert(tostring(err):find("point, directional, spot", 1, true), tostring(err))
        assert(lamp.light_type == "spot", "a refused write changes nothing")
        "#,
    );
    let _script = script.unwrap();
    let scene = world.snapshot();
    assert!(matches!(scene.lights[..], [relief_core::Light { kind: relief_core::LightKind::Spot { .. }, .. }]));

    let (_, text) = failure("light-type-uncaught", "local lamp = relief.point_light{}\nlamp.light_type = 'laser'\n");
    assert!(text.contains("scene.lua:2:") && text.contains("`laser`") && text.contains("`light_type`"), "{text}");
    assert!(text.contains("point, directional, spot"), "{text}");
}

#[test]
fn the_deferred_render_mask_is_refused_since_no_deferred_pass_reads_properties() {
    let (world, script) = run(
        "mask-deferred",
        r#"
        local cube = relief.model{ name = "cube", mesh = relief.mesh.cube(1) }
        cube.tint = 0.5
        local ok, err = pcall(function() cube:set_mask("tint", "deferred") end)
        assert(not ok, "the deferred mask must be refused")
        assert(tostring(err):find("reaches no pass", 1, true), tostring(err))
        assert(tostring(err):find('use "forward"', 1, true), tostring(err))
        local ok, err = pcall(function() cube:set_mask("tint", "sideways") end)
        assert(not ok and tostring(err):find("forward, all, none", 1, true), tostring(err))
        "#,
    );
    let _script = script.unwrap();
    let cube = world.depth_first().into_iter().find(|&id| world.name(id).unwrap() == "cube").unwrap();
    let mask = world.with_properties(cube, |p| p.mask("tint")).unwrap();
    assert_eq!(mask, Some(relief_core::property::RenderMask::NONE), "a refused mask changes nothing");

    let (_, text) = failure(
        "mask-deferred-uncaught",
        "local c = relief.model{ mesh = relief.mesh.cube(1) }\nc.x = 1\nc:set_mask('x', 'deferred')\n",
    );
    assert!(text.contains("scene.lua:3:") && text.contains("reaches no pass"), "{text}");
}

#[test]
fn math_types_have_operators_and_methods() {
    let (world, script) = run(
        "math",
        r#"
        local a, b = vec3(1, 2, 3), vec3(4, 5, 6)
        assert(a + b == vec3(5, 7, 9) and b - a == vec3(3, 3, 3))
        assert(a * 2 == vec3(2, 4, 6) and 2 * a == vec3(2, 4, 6) and -a == vec3(-1, -2, -3))
        assert(a:dot(b) == 32 and vec3(1, 0, 0):cross(vec3(0, 1, 0)) == vec3(0, 0, 1))
        assert(math.abs(vec3(3, 4, 0):length() - 5) < 1e-6 and math.abs(vec3(0, 0, 9):normalize().z - 1) < 1e-6)
        local q = quat.from_axis_angle(vec3(0, 1, 0), math.pi / 2)
        local r = q * vec3(1, 0, 0)
        assert(math.abs(r.z + 1) < 1e-6, tostring(r))
        local qq = q * q
        assert(math.abs((qq * vec3(1, 0, 0)).x + 1) < 1e-6)
        local m = mat4.translation(vec3(1, 2, 3)) * mat4.scale(vec3(2, 2, 2))
        local v = m * vec4(1, 1, 1, 1)
        assert(v == vec4(3, 4, 5, 1), tostring(v))
        assert(tostring(vec2(1, 0.5)) == "vec2(1, 0.5)", tostring(vec2(1, 0.5)))
        local c = rgb(1, 0.5, 0.25) * 2
        assert(c.r == 2 and c.g == 1 and c.b == 0.5 and c.a == 2)
        local e = quat.from_euler(0.1, 0.2, 0.3)
        local f = quat.from_axis_angle(vec3(1,0,0), 0.1) * quat.from_axis_angle(vec3(0,1,0), 0.2) * quat.from_axis_angle(vec3(0,0,1), 0.3)
        assert(math.abs(e:dot(f)) > 0.99999)
        relief.root.result = q
        "#,
    );
    let _script = script.unwrap();
    let q = world.get_as::<Quat>(world.root(), "result").unwrap();
    assert!(q.abs_diff_eq(Quat::from_rotation_y(std::f32::consts::FRAC_PI_2), 1e-6));
    let (_, text) = failure("bad-op", "local v = vec3(1, 2, 3)\nlocal w = v * quat()\n");
    assert!(text.contains("scene.lua:2:") && text.contains("cannot multiply a vec3 and a quat"), "{text}");
}

#[test]
fn hierarchy_methods_move_and_remove_entities() {
    let (world, script) = run(
        "hierarchy",
        r#"
        local table_ = relief.entity{ name = "table" }
        local ball = relief.model{ name = "ball", mesh = relief.mesh.sphere(0.1), parent = table_, position = vec3(1, 0, 0) }
        assert(ball:parent() == table_ and #table_:children() == 1 and table_:children()[1] == ball)
        local other = relief.entity{ name = "other" }
        other:add_child(ball)
        assert(ball:parent() == other and #table_:children() == 0)
        table_.position = vec3(0, 5, 0)
        other.position = vec3(0, 0, 2)
        local cam = relief.camera{ position = vec3(0, 0, 5) }
        cam:look_at(ball)
        local fwd = cam.rotation * vec3(0, 0, -1)
        local want = (ball:world_position() - vec3(0, 0, 5)):normalize()
        assert((fwd - want):length() < 1e-4, tostring(fwd) .. " vs " .. tostring(want))
        table_:remove()
        assert(not table_:exists() and ball:exists())
        "#,
    );
    let _script = script.unwrap();
    let names: Vec<String> = world.depth_first().into_iter().map(|id| world.name(id).unwrap()).collect();
    assert!(!names.contains(&"table".to_string()) && names.contains(&"ball".to_string()), "{names:?}");
}

#[test]
fn a_two_level_class_hierarchy_overrides_update_and_calls_its_base() {
    let (world, script) = run(
        "classes",
        r#"
        local Door = relief.class(relief.Model, "Door")
        function Door:init(args)
          self.log = "init(" .. tostring(args.width) .. ")"
          self.helpers = { opened = 0 }       -- a Lua table: kept per instance, not a property
        end
        function Door:update(dt)
          self.log = self.log .. " door"
          relief.Model.update(self, dt)
        end
        function Door:open() self.helpers.opened = self.helpers.opened + 1 end

        local SlidingDoor = relief.class(Door, "SlidingDoor")
        function SlidingDoor:update(dt)
          self.log = self.log .. " sliding"
          SlidingDoor.super.update(self, dt)
          self.log = self.log .. " after"
        end

        door = SlidingDoor.new{ name = "door", mesh = relief.mesh.cube(1), width = 2 }
        plain = Door{ name = "plain", mesh = relief.mesh.cube(1) }
        door:open(); door:open()
        assert(door.helpers.opened == 2 and door.kind == "model")
        assert(relief.find("door") == door)
        "#,
    );
    let mut script = script.unwrap();
    script.update(0.1, 0.0).unwrap();
    let find = |name: &str| world.depth_first().into_iter().find(|&id| world.name(id).unwrap() == name).unwrap();
    let door = find("door");
    assert_eq!(world.kind(door), Ok(EntityKind::Model), "instances are real entities of the base kind");
    assert_eq!(world.get_as::<std::sync::Arc<str>>(door, "log").unwrap().as_ref(), "init(2) sliding door after");
    assert_eq!(world.get_as::<std::sync::Arc<str>>(find("plain"), "log").unwrap().as_ref(), "init(nil) door");
    assert!(world.with_properties(door, |p| !p.contains("helpers")).unwrap(), "tables stay in Lua");
    assert_eq!(world.snapshot().objects.len(), 2);
}

#[test]
fn on_property_changed_fires_with_old_and_new_values() {
    let (world, script) = run(
        "events",
        r#"
        local Lamp = relief.class(relief.Light)
        function Lamp:init() self.seen = "" end
        function Lamp:on_property_changed(name, old, new)
          if name ~= "seen" then
            self.seen = self.seen .. name .. ":" .. tostring(old) .. "->" .. tostring(new) .. ";"
          end
        end
        lamp = Lamp.new{ name = "lamp" }
        lamp.intensity = 3
        lamp.mood = "calm"
        "#,
    );
    let mut script = script.unwrap();
    script.update(0.0, 0.0).unwrap();
    let lamp = world.depth_first().into_iter().find(|&id| world.name(id).unwrap() == "lamp").unwrap();
    let seen = world.get_as::<std::sync::Arc<str>>(lamp, "seen").unwrap();
    assert_eq!(seen.as_ref(), "intensity:1.0->3.0;mood:nil->calm;");
    // A change made from Rust (as another thread would) arrives the same way.
    world.set(lamp, "intensity", relief_core::property::Value::Float(0.5)).unwrap();
    script.update(0.0, 0.0).unwrap();
    let seen = world.get_as::<std::sync::Arc<str>>(lamp, "seen").unwrap();
    assert!(seen.ends_with("intensity:3.0->0.5;"), "{seen}");
}

#[test]
fn on_property_changed_fires_once_per_changed_property_per_frame() {
    let (world, script) = run(
        "events_per_frame",
        r#"
        local Door = relief.class(relief.Entity)
        function Door:init() self.log = "" end
        function Door:update(dt)
          for i = 1, 5 do self.angle = self.angle + 1 end   -- five writes, one change
          self.colour_name = "blue"; self.colour_name = "red" -- written back: no change
        end
        function Door:on_property_changed(name, old, new)
          if name ~= "log" then self.log = self.log .. name .. ":" .. tostring(old) .. "->" .. tostring(new) .. ";" end
        end
        door = Door.new{ name = "door" }
        door.angle = 0
        door.colour_name = "red"
        "#,
    );
    let mut script = script.unwrap();
    let door = world.depth_first().into_iter().find(|&id| world.name(id).unwrap() == "door").unwrap();
    let log = |world: &relief_core::world::World| world.get_as::<std::sync::Arc<str>>(door, "log").unwrap();
    // The first frame reports what the main chunk created, folded with the frame's own writes:
    // `colour_name` was created red and is red after the frame, so old is nil.
    script.update(1.0 / 60.0, 0.0).unwrap();
    assert_eq!(log(&world).as_ref(), "angle:nil->5;colour_name:nil->red;");
    // Five writes, one report; written and written back, none.
    script.update(1.0 / 60.0, 1.0 / 60.0).unwrap();
    assert_eq!(log(&world).as_ref(), "angle:nil->5;colour_name:nil->red;angle:5->10;");
    // Rust writes between frames fold in with the frame's own: before the first, after the last.
    world.set(door, "angle", relief_core::property::Value::Int(100)).unwrap();
    script.update(1.0 / 60.0, 2.0 / 60.0).unwrap();
    assert_eq!(log(&world).as_ref(), "angle:nil->5;colour_name:nil->red;angle:5->10;angle:10->105;");
}

#[test]
fn relief_atomic_writes_reach_frames_together_and_refuses_a_sleep() {
    let (world, script) = run(
        "atomic",
        r#"
        local left = relief.model{ name = "left", mesh = relief.mesh.cube(1) }
        local right = relief.model{ name = "right", mesh = relief.mesh.cube(1) }
        relief.spawn(function(l, r)
          for i = 1, 4000 do
            relief.atomic(function(v)
              l.position = vec3(v, 0, 0)
              for _ = 1, 50 do end          -- time between the halves, so a torn frame would show
              r.position = vec3(-v, 0, 0)
            end, i)
          end
          l.done = true
        end, left, right)
        assert(relief.atomic(function(a, b) return a + b, "two" end, 1, 2) == 3)
        local ok, err = pcall(relief.atomic, function() relief.sleep(0.01) end)
        assert(not ok and tostring(err):find("relief.sleep cannot be called inside relief.atomic", 1, true), tostring(err))
        "#,
    );
    let script = script.unwrap();
    let left = world.depth_first().into_iter().find(|&id| world.name(id).unwrap() == "left").unwrap();
    let (mut frames, mut states) = (0, std::collections::BTreeSet::new());
    let started = std::time::Instant::now();
    while world.get(left, "done").is_err() {
        let scene = world.snapshot();
        let (l, r) = (scene.objects[0].world_from_local.w_axis.x, scene.objects[1].world_from_local.w_axis.x);
        assert_eq!(l, -r, "frame {frames} saw half of an atomic function: {l} and {r}");
        states.insert(l as i64);
        frames += 1;
        assert!(started.elapsed() < Duration::from_secs(60), "the thread did not finish");
    }
    assert!(script.settle(Duration::from_secs(10)));
    script.check_threads().unwrap();
    assert!(states.len() >= 2, "{frames} frames saw only {states:?}: frames and the thread did not overlap");
}

#[test]
fn a_spawned_thread_sets_properties_the_next_frame_sees() {
    let (world, script) = run(
        "threads",
        r#"
        local cube = relief.model{ name = "cube", mesh = relief.mesh.cube(1) }
        relief.spawn(function(target, offset, note)
          -- a new Lua state: the API is there, the script's locals are not
          local mesh = relief.mesh.sphere(0.5)
          target.position = offset
          target.note = note.text
          relief.model{ name = "made in a thread", mesh = mesh }
        end, cube, vec3(3, 2, 1), { text = "hello" })
        "#,
    );
    let mut script = script.unwrap();
    assert!(script.settle(Duration::from_secs(10)), "the thread finished");
    script.update(1.0 / 60.0, 0.0).unwrap();
    script.check_threads().unwrap();
    let scene = world.snapshot();
    assert_eq!(scene.objects.len(), 2, "the thread's model is in the frame");
    let cube = scene.objects.iter().find(|o| o.mesh == 0).unwrap();
    assert_eq!(cube.world_from_local.transform_point3(Vec3::ZERO), Vec3::new(3.0, 2.0, 1.0));
    let id = world.depth_first().into_iter().find(|&id| world.name(id).unwrap() == "cube").unwrap();
    assert_eq!(world.get_as::<std::sync::Arc<str>>(id, "note").unwrap().as_ref(), "hello");
}

#[test]
fn thread_errors_name_file_and_line_and_upvalues_are_refused() {
    let (_, script) =
        run("thread-error", "relief.spawn(function()\n  local x = 1\n  error('inside the thread')\nend)\n");
    let script = script.unwrap();
    assert!(script.settle(Duration::from_secs(10)));
    let e = script.check_threads().unwrap_err().to_string();
    assert!(
        e.contains("scene.lua:3: inside the thread")
            && e.contains("thread started at ")
            && e.contains("scene.lua:1: ")
            && !e.contains("traceback"),
        "{e}"
    );

    let (_, text) = failure("upvalue", "local speed = 2\n\nrelief.spawn(function() print(speed) end)\n");
    assert!(text.contains("scene.lua:3:") && text.contains("local variable(s) of the code around it"), "{text}");
    let (_, text) = failure("bad-arg", "relief.spawn(function() end, function() end)\n");
    assert!(text.contains("cannot be passed to a thread"), "{text}");
}

#[test]
fn dropping_the_script_stops_a_looping_thread() {
    let (world, script) = run(
        "thread-stop",
        r#"
        relief.spawn(function()
          local n = 0
          while true do n = n + 1; relief.root.ticks = n; relief.sleep(0.001) end
        end)
        "#,
    );
    let script = script.unwrap();
    std::thread::sleep(Duration::from_millis(100));
    assert!(script.settle(Duration::from_secs(5)), "a sleeping thread counts as settled");
    assert_eq!(script.running_threads(), 1);
    let start = std::time::Instant::now();
    drop(script);
    assert!(start.elapsed() < Duration::from_secs(3), "drop joined quickly: {:?}", start.elapsed());
    let ticks = world.get_as::<i64>(world.root(), "ticks").unwrap();
    assert!(ticks > 0);
}

#[test]
fn materials_are_handles_edited_in_place() {
    let (world, script) = run(
        "materials",
        r#"
        local m = relief.material{ diffuse = rgb(1, 0, 0), normal_texture = relief.texture.brick_normal() }
        assert(m.normal_mode == "tangent", "a normal texture defaults to tangent space")
        m.diffuse = rgb(0, 1, 0)
        m.shininess = 8
        m.normal_mode = "object"
        assert(m.unlit == false)
        m.unlit = true
        relief.model{ mesh = relief.mesh.cube(1), material = m }
        assert(m.diffuse == rgb(0, 1, 0) and m.unlit)
        "#,
    );
    let _script = script.unwrap();
    let scene = world.snapshot();
    let m = &scene.materials[scene.objects[0].material];
    assert_eq!(m.diffuse, Vec3::Y);
    assert_eq!(m.shininess, 8.0);
    assert_eq!(m.normal_mode, relief_core::NormalMapMode::ObjectSpace);
    assert!(m.unlit);
    let (_, text) = failure("bad-material", "local m = relief.material{}\nm.normal_mode = 'sideways'\n");
    assert!(text.contains("scene.lua:2:") && text.contains("tangent, object, none"), "{text}");
    let (_, text) = failure("bad-unlit", "relief.material{ unlit = 1 }\n");
    assert!(text.contains("scene.lua:1:") && text.contains("`unlit` must be true or false"), "{text}");
}

#[test]
fn a_forward_masked_property_reaches_the_material_shader() {
    let (world, script) = common::run(
        "custom-shader",
        r#"
        local glow = relief.material{ shader = [[
            fn custom_shade(color: vec4<f32>, c: CustomInput) -> vec4<f32> {
                return vec4<f32>(color.rgb + c.user[0].xyz, color.a);
            }
        ]] }
        cube = relief.model{ mesh = relief.mesh.cube(1), material = glow }
        cube.tint = vec3(0.25, 0.5, 0.0)
        cube:set_mask("tint", "forward")
        cube.private = 3.0
        assert(glow.shader:find("custom_shade"))
        "#,
    );
    script.unwrap();
    let scene = world.snapshot();
    assert_eq!(scene.objects.len(), 1);
    let user = &scene.objects[0].user_uniforms;
    let names: Vec<&str> = user.iter().map(|(n, _)| n.as_ref()).collect();
    assert_eq!(names, ["tint"], "only forward-masked properties reach the shader");
    assert_eq!(user[0].1, glam::Vec4::new(0.25, 0.5, 0.0, 0.0));
    assert!(scene.materials[0].custom_shader.as_deref().is_some_and(|s| s.contains("c.user[0]")));
}

#[test]
fn models_load_into_the_hierarchy_from_the_scripts_folder() {
    let dir = common::scratch("load-model");
    // A unit quad as OBJ (V up, as OBJ has it), beside the script.
    std::fs::write(
        dir.join("tile.obj"),
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1 4/4/1\n",
    )
    .unwrap();
    let script = dir.join("scene.lua");
    std::fs::write(
        &script,
        "local holder = relief.entity{ name = \"holder\", position = vec3(0, 2, 0) }\n\
         tile = relief.load_model(\"tile.obj\", holder)\n\
         assert(tile.name == \"tile\")\n\
         assert(tile:parent().name == \"holder\")\n",
    )
    .unwrap();
    let world = relief_core::world::World::new();
    relief_script::Script::load(&script, world.clone(), relief_script::ScriptOptions::default()).unwrap();
    let scene = world.snapshot();
    assert_eq!(scene.objects.len(), 1, "the OBJ's one mesh became a model");
    assert_eq!(scene.meshes.last().map(|m| m.triangle_count()), Some(2), "the quad was triangulated");
    let y = scene.objects[0].world_from_local.transform_point3(glam::Vec3::ZERO).y;
    assert!((y - 2.0).abs() < 1e-5, "it sits under its parent ({y})");

    std::fs::write(&script, "relief.load_model(\"../outside.obj\")\n").unwrap();
    let Err(err) =
        relief_script::Script::load(&script, relief_core::world::World::new(), relief_script::ScriptOptions::default())
    else {
        panic!("a model outside the folder is refused");
    };
    let err = err.to_string();
    assert!(err.contains("scene.lua:1") && err.contains("outside"), "{err}");
}

#[test]
fn a_model_inside_the_folder_may_not_read_textures_outside_it() {
    let base = common::scratch("model-escape");
    let scene_dir = base.join("scene");
    std::fs::create_dir_all(&scene_dir).unwrap();
    let png = |path: &std::path::Path| {
        image::RgbaImage::from_pixel(2, 2, image::Rgba([200, 10, 10, 255])).save(path).unwrap();
    };
    png(&base.join("secret.png"));
    png(&scene_dir.join("inside.png"));
    let obj = "mtllib tile.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\nusemtl m\nf 1/1/1 2/2/1 3/3/1\n";
    std::fs::write(scene_dir.join("tile.obj"), obj).unwrap();
    let script = scene_dir.join("scene.lua");
    std::fs::write(&script, "relief.load_model(\"tile.obj\")\n").unwrap();
    let load = || {
        relief_script::Script::load(&script, relief_core::world::World::new(), relief_script::ScriptOptions::default())
    };

    std::fs::write(scene_dir.join("tile.mtl"), "newmtl m\nmap_Kd ../secret.png\n").unwrap();
    let Err(err) = load() else { panic!("a texture outside the script's folder is refused") };
    let err = err.to_string();
    assert!(err.contains("scene.lua:1") && err.contains("secret.png") && err.contains("outside"), "{err}");

    // An absolute path works no better.
    let absolute = base.join("secret.png").canonicalize().unwrap();
    std::fs::write(scene_dir.join("tile.mtl"), format!("newmtl m\nmap_Kd {}\n", absolute.display())).unwrap();
    assert!(load().is_err(), "an absolute texture path outside the folder is refused");

    // The same model with its texture beside it loads.
    std::fs::write(scene_dir.join("tile.mtl"), "newmtl m\nmap_Kd inside.png\n").unwrap();
    load().unwrap();
}
