//! Input for scripts: the keyboard and mouse state a host sets each frame ([`InputState`], read by
//! `relief.input.key_down` and `relief.input.mouse`) and the events it delivers to the script's
//! `on_key`, `on_mouse_move`, `on_mouse_button` and `on_resize` globals ([`InputEvent`]).
//!
//! A host without a window (`relief render`) never sets a state, so nothing reads as pressed and
//! the mouse is at (0, 0). Spawned threads see the same: input belongs to the main state.
//! Key and button names are lower case (`"w"`, `"space"`, `"left"`); see docs/lua-api.md, "Input".

use std::collections::BTreeSet;

use mlua::{Lua, Table, Value as LuaValue};

/// What is held down and where the mouse is, as the host saw it at the start of this frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InputState {
    keys: BTreeSet<String>,
    buttons: BTreeSet<String>,
    mouse: (f32, f32),
}

impl InputState {
    /// Applies one event: a key or button goes down or up, the mouse moves. Resizes change nothing.
    pub fn apply(&mut self, event: &InputEvent) {
        match event {
            InputEvent::Key { key, pressed } => toggle(&mut self.keys, key, *pressed),
            InputEvent::MouseButton { button, pressed } => toggle(&mut self.buttons, button, *pressed),
            InputEvent::MouseMove { x, y } => self.mouse = (*x, *y),
            InputEvent::Resize { .. } => {}
        }
    }

    /// Whether `key` is held, by its name in any case (`"W"` is `"w"`).
    pub fn key_down(&self, key: &str) -> bool {
        self.keys.contains(&key.to_lowercase())
    }

    /// Whether mouse `button` (`"left"`, `"right"`, `"middle"`, …) is held.
    pub fn button_down(&self, button: &str) -> bool {
        self.buttons.contains(&button.to_lowercase())
    }

    /// The mouse position in pixels, from the window's top-left corner.
    pub fn mouse(&self) -> (f32, f32) {
        self.mouse
    }

    /// Forgets every key and button held, as when the window loses focus (its releases never come).
    pub fn release_all(&mut self) {
        self.keys.clear();
        self.buttons.clear();
    }
}

fn toggle(set: &mut BTreeSet<String>, name: &str, pressed: bool) {
    if pressed {
        set.insert(name.to_lowercase());
    } else {
        set.remove(&name.to_lowercase());
    }
}

/// One input event for the script's globals; positions and sizes are in pixels.
#[derive(Clone, Debug, PartialEq)]
pub enum InputEvent {
    /// `on_key(key, pressed)`. Repeats of a held key are not events.
    Key {
        /// Lower-case name: a character (`"w"`, `"1"`) or a named key (`"space"`, `"left"`).
        key: String,
        /// True when it went down.
        pressed: bool,
    },
    /// `on_mouse_move(x, y)`, from the window's top-left corner.
    MouseMove {
        /// Pixels right of the left edge.
        x: f32,
        /// Pixels below the top edge.
        y: f32,
    },
    /// `on_mouse_button(button, pressed)`.
    MouseButton {
        /// `"left"`, `"right"`, `"middle"`, `"back"`, `"forward"` or `"other"`.
        button: String,
        /// True when it went down.
        pressed: bool,
    },
    /// `on_resize(width, height)`, the window's new inner size.
    Resize {
        /// Pixels.
        width: u32,
        /// Pixels.
        height: u32,
    },
}

impl InputEvent {
    /// The global the event calls.
    pub fn global(&self) -> &'static str {
        match self {
            Self::Key { .. } => "on_key",
            Self::MouseMove { .. } => "on_mouse_move",
            Self::MouseButton { .. } => "on_mouse_button",
            Self::Resize { .. } => "on_resize",
        }
    }
}

/// Installs `relief.input` on the main state (threads get a table that reads as nothing pressed).
pub(crate) fn install(lua: &Lua, relief: &Table) -> mlua::Result<()> {
    let input = lua.create_table()?;
    input.set(
        "key_down",
        lua.create_function(|lua, key: String| Ok(lua.app_data_ref::<InputState>().is_some_and(|s| s.key_down(&key))))?,
    )?;
    input.set(
        "button_down",
        lua.create_function(|lua, button: String| {
            Ok(lua.app_data_ref::<InputState>().is_some_and(|s| s.button_down(&button)))
        })?,
    )?;
    input.set(
        "mouse",
        lua.create_function(|lua, ()| Ok(lua.app_data_ref::<InputState>().map_or((0.0, 0.0), |s| s.mouse())))?,
    )?;
    relief.set("input", input)
}

/// Sets the state the polling functions read for the rest of this frame.
pub(crate) fn set_state(lua: &Lua, state: &InputState) {
    lua.set_app_data(state.clone());
}

/// The global the event calls, if the script defines it, and its arguments called on it.
pub(crate) fn deliver(
    lua: &Lua,
    event: &InputEvent,
    call: impl FnOnce(&mlua::Function, mlua::MultiValue) -> mlua::Result<()>,
) -> mlua::Result<bool> {
    let LuaValue::Function(f) = lua.globals().get::<LuaValue>(event.global())? else {
        return Ok(false);
    };
    let args = match event {
        InputEvent::Key { key, pressed } => (key.as_str(), *pressed).into_lua_multi(lua)?,
        InputEvent::MouseMove { x, y } => (*x, *y).into_lua_multi(lua)?,
        InputEvent::MouseButton { button, pressed } => (button.as_str(), *pressed).into_lua_multi(lua)?,
        InputEvent::Resize { width, height } => (*width, *height).into_lua_multi(lua)?,
    };
    call(&f, args)?;
    Ok(true)
}

use mlua::IntoLuaMulti;

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn key(k: &str, pressed: bool) -> InputEvent {
        InputEvent::Key { key: k.into(), pressed }
    }

    #[test]
    fn keys_are_held_between_press_and_release_in_any_case() {
        let mut s = InputState::default();
        assert!(!s.key_down("w"));
        s.apply(&key("W", true));
        assert!(s.key_down("w") && s.key_down("W"));
        assert!(!s.key_down("a"));
        s.apply(&key("a", true));
        s.apply(&key("w", false));
        assert!(!s.key_down("w"));
        assert!(s.key_down("a"));
        s.release_all();
        assert!(!s.key_down("a"));
    }

    #[test]
    fn mouse_moves_and_buttons() {
        let mut s = InputState::default();
        assert_eq!(s.mouse(), (0.0, 0.0));
        s.apply(&InputEvent::MouseMove { x: 12.5, y: 40.0 });
        s.apply(&InputEvent::MouseButton { button: "left".into(), pressed: true });
        assert_eq!(s.mouse(), (12.5, 40.0));
        assert!(s.button_down("left") && !s.button_down("right"));
        s.apply(&InputEvent::Resize { width: 10, height: 10 });
        assert_eq!(s.mouse(), (12.5, 40.0));
        s.apply(&InputEvent::MouseButton { button: "left".into(), pressed: false });
        assert!(!s.button_down("left"));
    }
}
