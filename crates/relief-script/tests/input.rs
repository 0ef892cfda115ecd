//! What a script sees of the host's input: the polling functions and the `on_*` globals.
#![allow(clippy::unwrap_used)]

use relief_core::world::World;
use relief_script::{InputEvent, InputState, Script, ScriptError, ScriptOptions};

fn script(source: &str) -> (Script, World) {
    let world = World::new();
    let s = Script::from_source(
        "input.lua",
        source.as_bytes(),
        std::path::Path::new("."),
        world.clone(),
        ScriptOptions::default(),
    )
    .unwrap();
    (s, world)
}

fn root_string(world: &World, name: &str) -> String {
    world.get_as::<std::sync::Arc<str>>(world.root(), name).map(|s| s.to_string()).unwrap_or_default()
}

#[test]
fn without_a_host_nothing_is_pressed() {
    let (mut s, world) = script(
        "function update() local x, y = relief.input.mouse(); \
         relief.root.seen = tostring(relief.input.key_down('w')) .. ' ' .. x .. ' ' .. y end",
    );
    s.update(0.1, 0.0).unwrap();
    assert_eq!(root_string(&world, "seen"), "false 0.0 0.0");
}

#[test]
fn polling_reads_the_state_the_host_set() {
    let (mut s, world) = script(
        "function update() local x, y = relief.input.mouse(); \
         relief.root.seen = tostring(relief.input.key_down('W')) .. ' ' .. tostring(relief.input.button_down('left')) .. ' ' .. x .. ' ' .. y end",
    );
    let mut state = InputState::default();
    state.apply(&InputEvent::Key { key: "w".into(), pressed: true });
    state.apply(&InputEvent::MouseButton { button: "left".into(), pressed: true });
    state.apply(&InputEvent::MouseMove { x: 3.0, y: 4.5 });
    s.set_input(&state);
    s.update(0.1, 0.0).unwrap();
    assert_eq!(root_string(&world, "seen"), "true true 3.0 4.5");
    state.apply(&InputEvent::Key { key: "w".into(), pressed: false });
    s.set_input(&state);
    s.update(0.1, 0.1).unwrap();
    assert_eq!(root_string(&world, "seen"), "false true 3.0 4.5");
}

#[test]
fn events_call_the_globals_with_their_arguments() {
    let (mut s, world) = script(
        "log = '' \
         function on_key(k, p) log = log .. 'key ' .. k .. ' ' .. tostring(p) .. ';' relief.root.log = log end \
         function on_mouse_move(x, y) log = log .. 'move ' .. x .. ' ' .. y .. ';' relief.root.log = log end \
         function on_mouse_button(b, p) log = log .. 'button ' .. b .. ' ' .. tostring(p) .. ';' relief.root.log = log end \
         function on_resize(w, h) log = log .. 'resize ' .. w .. ' ' .. h .. ';' relief.root.log = log end",
    );
    for e in [
        InputEvent::Key { key: "space".into(), pressed: true },
        InputEvent::MouseMove { x: 1.0, y: 2.0 },
        InputEvent::MouseButton { button: "right".into(), pressed: false },
        InputEvent::Resize { width: 640, height: 480 },
    ] {
        assert!(s.input_event(&e).unwrap());
    }
    assert_eq!(root_string(&world, "log"), "key space true;move 1.0 2.0;button right false;resize 640 480;");
}

#[test]
fn a_missing_global_is_no_call_and_a_failing_one_names_its_line() {
    let (mut s, _) = script("x = 1\nfunction on_key(k, p)\n  error('boom ' .. k)\nend");
    assert!(!s.input_event(&InputEvent::Resize { width: 1, height: 1 }).unwrap());
    let e = s.input_event(&InputEvent::Key { key: "q".into(), pressed: true }).unwrap_err();
    let text = e.to_string();
    assert!(text.contains("input.lua:3") && text.contains("boom q"), "{text}");
    assert!(!matches!(e, ScriptError::Read { .. }), "{e:?}");
}
