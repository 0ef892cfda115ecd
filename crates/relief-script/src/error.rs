//! Script errors as a user meets them: every one names the file and, where Lua knows it, the line.
//!
//! mlua reports errors raised inside Rust callbacks as `CallbackError` chains whose root cause has
//! no location; this module digs out the root, and takes the location from the message (Lua's own
//! `file:line:` prefix) or, failing that, from the first Lua frame of the traceback. The other
//! direction is here too: [`where_error`] gives the API's Lua errors the caller's `file:line:`.

use std::fmt;
use std::path::PathBuf;

/// Where in a script something happened; `Display` writes `file:line`, or the file alone when the
/// line is unknown.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The chunk as Lua names it in messages: the script's path as it was given to
    /// [`crate::Script::load`], or the `name` given to [`crate::Script::from_source`].
    pub file: String,
    /// 1-based line number; 0 when Lua does not know it.
    pub line: usize,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 { f.write_str(&self.file) } else { write!(f, "{}:{}", self.file, self.line) }
    }
}

/// Which budget a callback ran out of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BudgetKind {
    /// Lua VM instructions ([`crate::ScriptOptions::instructions_per_callback`]).
    Instructions(u64),
    /// Milliseconds of wall time ([`crate::ScriptOptions::time_per_callback`]).
    Time(u64),
}

impl fmt::Display for BudgetKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Instructions(n) => write!(f, "{n} instructions"),
            Self::Time(ms) => write!(f, "{:.3} s of wall time", *ms as f64 / 1000.0),
        }
    }
}

/// Why a script could not be loaded or stopped running. The `Display` text is the message for the
/// user, location first (`scene.lua:12: …`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ScriptError {
    /// A file could not be read before any Lua ran: the script itself, or its folder or an
    /// [`allowed_paths`](crate::ScriptOptions::allowed_paths) folder, which must exist.
    #[error("{path}: cannot read the script: {message}")]
    Read {
        /// The path as given.
        path: PathBuf,
        /// The operating system's reason.
        message: String,
    },
    /// The script (or a thread's code) is not valid Lua 5.4 text; binary chunks land here too.
    #[error("{location}: syntax error: {message}")]
    Syntax {
        /// Where the parser stopped.
        location: Location,
        /// The parser's message, without the location.
        message: String,
    },
    /// A Lua error: the script's own `error(…)`, or a `relief` call it made wrongly (a bad
    /// argument, an unknown field, a value of the wrong type, a removed entity).
    #[error("{location}: {message}")]
    Runtime {
        /// The innermost line of the script involved.
        location: Location,
        /// What went wrong, without the location.
        message: String,
    },
    /// One callback (the main chunk, one `update`, one event handler) ran past its budget and was
    /// stopped there.
    #[error("{location}: script stopped: exceeded its budget of {budget} in one callback")]
    Budget {
        /// The last line the script was running.
        location: Location,
        /// Which limit it ran out of, with the limit's value.
        budget: BudgetKind,
    },
    /// A Lua state asked for more than [`memory_limit_bytes`](crate::ScriptOptions::memory_limit_bytes),
    /// or a write would have taken what the engine holds outside Lua for the script past it.
    #[error("{location}: script stopped: exceeded its memory limit of {limit} bytes ({} MiB){}", limit / (1024 * 1024), what.as_ref().map(|w| format!(": {w}")).unwrap_or_default())]
    Memory {
        /// The line that allocated, or the last one known.
        location: Location,
        /// The limit, in bytes.
        limit: usize,
        /// What was refused, when it was memory outside Lua (a property value, an entity, a mesh …).
        what: Option<String>,
    },
    /// A thread started with `relief.spawn` failed; threads report through
    /// [`crate::Script::take_thread_errors`] and [`crate::Script::check_threads`].
    #[error("in the thread started at {spawned_at}: {error}")]
    Thread {
        /// The `relief.spawn` call that started the thread.
        spawned_at: Location,
        /// The thread's own error; its location is inside the thread's code.
        error: Box<ScriptError>,
    },
}

impl ScriptError {
    /// The location of the error itself (inside a thread, the thread's).
    pub fn location(&self) -> Option<&Location> {
        match self {
            Self::Read { .. } => None,
            Self::Syntax { location, .. }
            | Self::Runtime { location, .. }
            | Self::Budget { location, .. }
            | Self::Memory { location, .. } => Some(location),
            Self::Thread { error, .. } => error.location(),
        }
    }
}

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
pub(crate) fn where_error(lua: &mlua::Lua, message: impl fmt::Display) -> mlua::Error {
    match caller_location(lua) {
        Some(loc) => mlua::Error::RuntimeError(format!("{loc}: {message}")),
        None => mlua::Error::RuntimeError(message.to_string()),
    }
}

/// Raised by the instruction hook; travels through Lua as an external error so it keeps its kind.
#[derive(Clone, Debug, thiserror::Error)]
#[error("{location}: script stopped: exceeded its budget of {budget} in one callback")]
pub(crate) struct BudgetExceeded {
    pub location: Location,
    pub budget: BudgetKind,
}

/// Raised by the hook when the owning [`crate::Script`] is dropped; not a user error.
#[derive(Clone, Debug, thiserror::Error)]
#[error("script stopped: the scene is shutting down")]
pub(crate) struct Stopped;

/// Splits `file:line: rest` (Lua's message format). The file may itself contain `:`, so the first
/// `:<digits>:` is taken as the separator.
pub(crate) fn split_location(message: &str) -> Option<(Location, &str)> {
    let bytes = message.as_bytes();
    let mut i = 0;
    while let Some(off) = message[i..].find(':') {
        let colon = i + off;
        let digits = bytes[colon + 1..].iter().take_while(|b| b.is_ascii_digit()).count();
        let end = colon + 1 + digits;
        if digits > 0 && bytes.get(end) == Some(&b':') && colon > 0 {
            let line = message[colon + 1..end].parse().ok()?;
            let rest = message[end + 1..].trim_start();
            return Some((Location { file: message[..colon].to_string(), line }, rest));
        }
        i = colon + 1;
    }
    None
}

/// The first frame of a Lua traceback that is user code (not `[C]`, not an internal `=` chunk).
fn traceback_location(traceback: &str) -> Option<Location> {
    traceback.lines().map(str::trim).filter(|l| !l.starts_with("[C]") && !l.starts_with("__mlua")).find_map(|l| {
        let (loc, _) = split_location(l)?;
        (loc.file != "[C]" && !loc.file.starts_with("__mlua") && !loc.file.starts_with("relief")).then_some(loc)
    })
}

/// The root cause of an mlua error and the innermost traceback on the way to it.
fn root(error: &mlua::Error) -> (&mlua::Error, Option<&str>) {
    let mut e = error;
    let mut traceback = None;
    loop {
        match e {
            mlua::Error::CallbackError { cause, traceback: t } => {
                traceback = Some(t.as_str());
                e = cause;
            }
            mlua::Error::WithContext { cause, .. } | mlua::Error::BadArgument { cause, .. } => e = cause,
            _ => return (e, traceback),
        }
    }
}

/// What to call a bad argument: mlua's message without its internal type names.
fn describe(error: &mlua::Error) -> String {
    match error {
        mlua::Error::BadArgument { to, pos, cause, .. } => {
            let (cause, _) = root(cause);
            let cause = describe(cause);
            match to {
                Some(to) => format!("bad argument #{pos} to `{to}`: {cause}"),
                None => format!("bad argument #{pos}: {cause}"),
            }
        }
        mlua::Error::FromLuaConversionError { from, to, message } => {
            let to = to.rsplit("::").next().unwrap_or(to).trim_start_matches('L');
            match message {
                Some(m) => format!("expected a {to}, got a {from} ({m})"),
                None => format!("expected a {to}, got a {from}"),
            }
        }
        mlua::Error::RuntimeError(m) => m.clone(),
        mlua::Error::ExternalError(e) => e.to_string(),
        other => other.to_string().lines().next().unwrap_or_default().to_string(),
    }
}

/// Turns an mlua error into a [`ScriptError`]. `fallback` is where to point when Lua gave no
/// location at all (the script's file, and the last line the budget hook saw, if any).
pub(crate) fn from_lua(error: &mlua::Error, fallback: &Location, memory_limit: usize) -> ScriptError {
    // Bad arguments keep the outer error for their message: the root alone loses the function name.
    let (root_error, traceback) = root(error);
    let mut outer = error;
    while let mlua::Error::CallbackError { cause, .. } | mlua::Error::WithContext { cause, .. } = outer {
        outer = cause;
    }
    let located = |message: &str| -> (Location, String) {
        // Lua appends a traceback to runtime errors; the location already says where.
        let message = message.split("\nstack traceback:").next().unwrap_or(message).trim_end();
        if let Some((loc, rest)) = split_location(message) {
            return (loc, rest.to_string());
        }
        let loc = traceback.and_then(traceback_location).unwrap_or_else(|| fallback.clone());
        (loc, message.to_string())
    };
    match root_error {
        mlua::Error::ExternalError(e) => {
            if let Some(b) = e.downcast_ref::<BudgetExceeded>() {
                return ScriptError::Budget { location: b.location.clone(), budget: b.budget };
            }
            if e.downcast_ref::<Stopped>().is_some() {
                return ScriptError::Runtime { location: fallback.clone(), message: Stopped.to_string() };
            }
            let (location, message) = located(&describe(outer));
            ScriptError::Runtime { location, message }
        }
        mlua::Error::SyntaxError { message, .. } => {
            let (location, message) = located(message);
            ScriptError::Syntax { location, message }
        }
        mlua::Error::MemoryError(_) => ScriptError::Memory {
            location: traceback.and_then(traceback_location).unwrap_or_else(|| fallback.clone()),
            limit: memory_limit,
            what: None,
        },
        _ => {
            let message = describe(outer);
            // A budget error caught by a script's pcall and re-raised as text keeps its meaning.
            if let Some((loc, rest)) = split_location(&message)
                && rest.starts_with("script stopped: exceeded its memory limit")
            {
                let what = rest.split_once(" MiB): ").map(|(_, w)| w.to_string());
                return ScriptError::Memory { location: loc, limit: memory_limit, what };
            }
            let (location, message) = located(&message);
            ScriptError::Runtime { location, message }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locations_split_at_the_first_line_number() {
        let (loc, rest) = split_location("scene.lua:12: boom: 3:4: x").unwrap();
        assert_eq!(loc, Location { file: "scene.lua".into(), line: 12 });
        assert_eq!(rest, "boom: 3:4: x");
        let (loc, _) = split_location("C:/x/scene.lua:7: y").unwrap();
        assert_eq!(loc, Location { file: "C:/x/scene.lua".into(), line: 7 });
        assert!(split_location("no location here").is_none());
        assert_eq!(Location { file: "a.lua".into(), line: 0 }.to_string(), "a.lua");
    }

    #[test]
    fn traceback_skips_native_and_internal_frames() {
        let tb = "stack traceback:\n\t[C]: in ?\n\t[C]: in function 'vec3'\n\tdemo.lua:4: in main chunk\n\t[C]: in ?";
        assert_eq!(traceback_location(tb), Some(Location { file: "demo.lua".into(), line: 4 }));
    }
}
