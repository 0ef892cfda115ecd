//! Script errors as a user meets them: every one names the file and, where Lua knows it, the line.
//!
//! mlua reports errors raised inside Rust callbacks as `CallbackError` chains whose root cause has
//! no location; this module digs out the root, and takes the location from the message (Lua's own
//! `file:line:` prefix) or, failing that, from the first Lua frame of the traceback.

use std::fmt;
use std::path::PathBuf;

/// Where in a script something happened. `line` is 0 when Lua does not know it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    pub file: String,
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
    Instructions(u64),
    /// Milliseconds of wall time.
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

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ScriptError {
    #[error("{path}: cannot read the script: {message}")]
    Read { path: PathBuf, message: String },
    #[error("{location}: syntax error: {message}")]
    Syntax { location: Location, message: String },
    #[error("{location}: {message}")]
    Runtime { location: Location, message: String },
    #[error("{location}: script stopped: exceeded its budget of {budget} in one callback")]
    Budget { location: Location, budget: BudgetKind },
    #[error("{location}: script stopped: exceeded its memory limit of {limit} bytes ({} MiB)", limit / (1024 * 1024))]
    Memory { location: Location, limit: usize },
    #[error("in the thread started at {spawned_at}: {error}")]
    Thread { spawned_at: Location, error: Box<ScriptError> },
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
        },
        _ => {
            let message = describe(outer);
            // A budget error caught by a script's pcall and re-raised as text keeps its meaning.
            if let Some((loc, rest)) = split_location(&message)
                && rest.starts_with("script stopped: exceeded its memory limit")
            {
                return ScriptError::Memory { location: loc, limit: memory_limit };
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
