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
//!
//! # Module layering
//!
//! Lowest layer first. Each module uses only the earlier modules named in its parentheses (every
//! `crate::` path outside its unit tests counts, a folder's submodules with it), so the imports form no circle; `lib.rs` itself
//! only declares modules and re-exports. The two ledgers, `printed` and `outside`, are leaves that
//! know no Lua; `output` and `charge` apply them to a script's states.
//!
//! - `error`: [`ScriptError`] and [`Location`]; mlua errors in, located Lua errors out. (none)
//! - `handle`: the userdata types for world ids: mesh, material, texture, entity. (none)
//! - `input`: [`InputState`] and [`InputEvent`], `relief.input`, the `on_key`… globals. (none)
//! - `printed`: how much a script has printed, capped at [`PRINT_LIMIT_BYTES`]. (none)
//! - `outside`: the ledger of memory held outside Lua for a script, and what objects cost in it.
//!   (none)
//! - `math`: glam's types as Lua values with operators. (error)
//! - `sandbox`: standard libraries allowed, refusals, per-callback budgets. (error)
//! - `state`: [`ScriptOptions`] and what all Lua states of one script share. (error, outside, printed,
//!   sandbox)
//! - `output`: `print`, marked as the script's and capped. (printed, state)
//! - `charge`: writes held outside Lua checked against a state's memory limit, refusals as script
//!   errors. (error, outside, state)
//! - `convert`: property values to Lua and back; what messages call a Lua value. (handle, math)
//! - `entity`: entities as Lua values, their fields and methods. (charge, convert, error, handle, math,
//!   state)
//! - `assets`: meshes, materials, textures, model files. (charge, convert, entity, error, handle, math,
//!   outside, state)
//! - `thread`: `relief.spawn`, a Lua state per OS thread. (charge, convert, entity, error, handle,
//!   outside, sandbox, state)
//! - `api`: the `relief` table and its builders. (assets, charge, convert, entity, error, handle, math,
//!   state, thread)
//! - `class`: `relief.class`, Lua classes over the entity kinds. (api, convert, entity, error, state)
//! - `pattern`: Lua's string patterns, charged to the budget. (charge, convert, error, sandbox)
//! - `watchdog`: ends the process when one call cannot be interrupted. (error, state)
//! - `script`: [`Script`], the main state. (api, class, convert, entity, error, input, math, output,
//!   pattern, sandbox, state, watchdog)

#![warn(missing_docs)]

mod api;
mod assets;
mod charge;
mod class;
mod convert;
mod entity;
mod error;
mod handle;
mod input;
mod math;
mod output;
mod outside;
mod pattern;
mod printed;
mod sandbox;
mod script;
mod state;
mod thread;
mod watchdog;

pub use error::{BudgetKind, Location, ScriptError};
pub use input::{InputEvent, InputState};
pub use printed::PRINT_LIMIT_BYTES;
pub use script::Script;
pub use state::ScriptOptions;
pub use watchdog::WATCHDOG_EXIT_CODE;
