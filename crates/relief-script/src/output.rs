//! `print` for scripts: every line the script prints is marked as the script's (`[scene.lua] …`),
//! control characters are written as escapes, and the total is capped at [`PRINT_LIMIT_BYTES`] per
//! script (main state and spawned threads together, counted by `printed`), so a script can
//! neither flood the output nor forge lines that look like the program's own.

use std::io::Write;
use std::path::Path;

use mlua::Lua;

use crate::printed::{Admitted, PRINT_LIMIT_BYTES};
use crate::state::shared;

/// The `[file] ` prefix: the script's file name without its folders.
fn prefix(chunk_file: &str) -> String {
    let name = Path::new(chunk_file).file_name().map_or_else(|| chunk_file.into(), |n| n.to_string_lossy());
    format!("[{name}] ")
}

/// `text` as output lines, each starting with `prefix`; control characters other than tab are
/// written as `\u{…}` escapes, so a `\r` or a terminal escape cannot rewrite a line either.
pub(crate) fn format_lines(prefix: &str, text: &str) -> String {
    let mut out = String::with_capacity(text.len() + prefix.len() + 1);
    for line in text.split('\n') {
        out.push_str(prefix);
        for c in line.chars() {
            if c.is_control() && c != '\t' {
                out.push_str(&format!("\\u{{{:x}}}", u32::from(c)));
            } else {
                out.push(c);
            }
        }
        out.push('\n');
    }
    out
}

/// The part of `text` that fits in `room` bytes, cut at a character boundary.
fn fitting(text: &str, room: usize) -> &str {
    if text.len() <= room {
        return text;
    }
    let mut end = room;
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    &text[..end]
}

fn emit(lua: &Lua, text: &[u8]) -> mlua::Result<()> {
    let shared = shared(lua)?;
    let text = String::from_utf8_lossy(text);
    let prefix = prefix(&shared.chunk_file);
    let mut printed = shared.printed.lock().unwrap_or_else(|e| e.into_inner());
    let out = match printed.admit(text.len()) {
        Admitted::Nothing => return Ok(()),
        Admitted::All => format_lines(&prefix, &text),
        Admitted::Cut { room } => {
            let part = fitting(&text, room);
            let mut out = if part.is_empty() { String::new() } else { format_lines(&prefix, part) };
            out.push_str(&format!(
                "{prefix}(output truncated: the script printed {PRINT_LIMIT_BYTES} bytes, the most a script may print; later prints are dropped)\n"
            ));
            out
        }
    };
    // Under the lock, so lines of threads printing at once do not interleave. A closed stdout is
    // not the script's fault and must not stop it.
    let mut stdout = std::io::stdout().lock();
    let _ = stdout.write_all(out.as_bytes());
    let _ = stdout.flush();
    Ok(())
}

/// Replaces the global `print` of `lua` with the marked, capped one.
pub(crate) fn install(lua: &Lua) -> mlua::Result<()> {
    let emit = lua.create_function(|lua, text: mlua::LuaString| emit(lua, &text.as_bytes()))?;
    lua.load(
        r##"
local emit, tostring, select, concat = ...
print = function(...)
  local n = select("#", ...)
  local parts = {}
  for i = 1, n do parts[i] = tostring((select(i, ...))) end
  emit(concat(parts, "\t"))
end
"##,
    )
    .set_name("=relief print")
    .call::<()>((
        emit,
        lua.globals().get::<mlua::Function>("tostring")?,
        lua.globals().get::<mlua::Function>("select")?,
        lua.globals().get::<mlua::Table>("table")?.get::<mlua::Function>("concat")?,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_line_is_prefixed_and_controls_are_escaped() {
        assert_eq!(format_lines("[a.lua] ", "hi"), "[a.lua] hi\n");
        assert_eq!(format_lines("[a.lua] ", "x\nwrote relief.png"), "[a.lua] x\n[a.lua] wrote relief.png\n");
        assert_eq!(format_lines("[a.lua] ", "a\rb\u{1b}[2K"), "[a.lua] a\\u{d}b\\u{1b}[2K\n");
        assert_eq!(prefix("some/dir/scene.lua"), "[scene.lua] ");
        assert_eq!(fitting("héllo", 2), "h");
    }
}
