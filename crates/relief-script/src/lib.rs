//! Lua scene scripts (mlua, Lua 5.4): the `relief` API over a [`relief_core::world::World`],
//! glam's types with operators, Lua classes that inherit from the engine's entity kinds, threads
//! in their own Lua states sharing the world, and the sandbox with its budgets.
//!
//! This crate owns the script side only: it builds and changes the world; it never renders and
//! never touches the GPU. The reference for script authors is `docs/lua-api.md`.
//!
//! ```no_run
//! use relief_script::{Script, ScriptOptions};
//! let world = relief_core::world::World::new();
//! let mut script = Script::load("examples/demo.lua", world.clone(), ScriptOptions::default())?;
//! script.update(1.0 / 60.0, 0.0)?;
//! let scene = world.snapshot();
//! # Ok::<(), relief_script::ScriptError>(())
//! ```

mod api;
mod assets;
mod class;
mod convert;
mod entity;
mod error;
mod math;
mod sandbox;
mod script;
mod state;
mod thread;

pub use error::{BudgetKind, Location, ScriptError};
pub use script::{Script, ScriptOptions};

/// The innermost frame of user code calling into Rust now: internal chunks (named `=…`, such as
/// mlua's index helpers and the sandbox prelude) and native frames are skipped.
pub(crate) fn caller_location(lua: &mlua::Lua) -> Option<Location> {
    for level in 1..64 {
        let frame = lua.inspect_stack(level, |d| {
            let s = d.source();
            (s.source.map(|x| x.into_owned()), s.short_src.map(|x| x.into_owned()), d.current_line())
        })?;
        if let (Some(source), Some(short), Some(line)) = frame
            && !source.starts_with('=')
        {
            return Some(Location { file: short, line });
        }
    }
    None
}

/// A Lua error carrying the caller's `file:line:`, as Lua's own `error` would.
pub(crate) fn where_error(lua: &mlua::Lua, message: impl std::fmt::Display) -> mlua::Error {
    match caller_location(lua) {
        Some(loc) => mlua::Error::RuntimeError(format!("{loc}: {message}")),
        None => mlua::Error::RuntimeError(message.to_string()),
    }
}
