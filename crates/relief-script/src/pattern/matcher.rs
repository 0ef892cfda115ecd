//! The matcher of Lua 5.4's `lstrlib.c` (`match` and its helpers: classes, sets, repetitions,
//! captures, balances, frontiers), backtracking as Lua's does, with every step charged to a
//! [`Meter`].

use mlua::{Lua, Value as LuaValue};

use crate::error::where_error;
use crate::sandbox::Budget;

const MAX_CAPTURES: usize = 32;
/// Lua's `MAXCCALLS`: how deep the matcher may recurse before "pattern too complex".
const MAX_DEPTH: usize = 200;
pub(super) const ESC: u8 = b'%';
pub(super) const SPECIALS: &[u8] = b"^$*+?.([%-";
/// Steps between two budget checks: a step costs nanoseconds, so this keeps the check cheap and
/// the stop prompt.
pub(super) const CHARGE_EVERY: u64 = 4096;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Cap {
    Unfinished,
    Position,
    Len(usize),
}

/// Charges matcher steps to the budget of the state that called.
pub(super) struct Meter<'a> {
    pub(super) lua: &'a Lua,
    pub(super) budget: &'a Budget,
    pub(super) pending: u64,
}

impl Meter<'_> {
    pub(super) fn step(&mut self, n: u64) -> mlua::Result<()> {
        self.pending += n;
        if self.pending >= CHARGE_EVERY {
            let steps = std::mem::take(&mut self.pending);
            self.budget.charge(self.lua, steps)?;
        }
        Ok(())
    }

    pub(super) fn finish(&mut self) -> mlua::Result<()> {
        let steps = std::mem::take(&mut self.pending);
        if steps > 0 { self.budget.charge(self.lua, steps) } else { Ok(()) }
    }
}

pub(super) struct Matcher<'a, 'm> {
    pub(super) src: &'a [u8],
    pat: &'a [u8],
    level: usize,
    capture: [(usize, Cap); MAX_CAPTURES],
    depth: usize,
    meter: &'m mut Meter<'a>,
}

fn class_matches(c: u8, class: u8) -> bool {
    let res = match class.to_ascii_lowercase() {
        b'a' => c.is_ascii_alphabetic(),
        b'c' => c.is_ascii_control(),
        b'd' => c.is_ascii_digit(),
        b'g' => c.is_ascii_graphic(),
        b'l' => c.is_ascii_lowercase(),
        b'p' => c.is_ascii_punctuation(),
        // C's isspace includes the vertical tab, which Rust's is_ascii_whitespace leaves out.
        b's' => matches!(c, b' ' | b'\t' | b'\n' | 0x0b | 0x0c | b'\r'),
        b'u' => c.is_ascii_uppercase(),
        b'w' => c.is_ascii_alphanumeric(),
        b'x' => c.is_ascii_hexdigit(),
        _ => return class == c,
    };
    if class.is_ascii_uppercase() { !res } else { res }
}

impl<'a> Matcher<'a, '_> {
    pub(super) fn error(&self, message: impl std::fmt::Display) -> mlua::Error {
        where_error(self.meter.lua, message)
    }

    /// Byte `i` of the pattern, or 0 past its end (where C reads the terminating NUL).
    fn p(&self, i: usize) -> u8 {
        self.pat.get(i).copied().unwrap_or(0)
    }

    pub(super) fn reset(&mut self) {
        self.level = 0;
        self.depth = MAX_DEPTH;
    }

    fn class_end(&self, mut p: usize) -> mlua::Result<usize> {
        let c = self.p(p);
        p += 1;
        if c == ESC {
            if p >= self.pat.len() {
                return Err(self.error("malformed pattern (ends with '%')"));
            }
            return Ok(p + 1);
        }
        if c == b'[' {
            if self.p(p) == b'^' {
                p += 1;
            }
            loop {
                if p >= self.pat.len() {
                    return Err(self.error("malformed pattern (missing ']')"));
                }
                let cc = self.pat[p];
                p += 1;
                if cc == ESC && p < self.pat.len() {
                    p += 1;
                }
                if self.p(p) == b']' {
                    break;
                }
            }
            return Ok(p + 1);
        }
        Ok(p)
    }

    /// `[...]` at `p` (the `[`) to `ec` (the `]`).
    fn bracket_matches(&self, c: u8, mut p: usize, ec: usize) -> bool {
        let mut sig = true;
        if self.p(p + 1) == b'^' {
            sig = false;
            p += 1;
        }
        loop {
            p += 1;
            if p >= ec {
                break;
            }
            let pc = self.pat[p];
            if pc == ESC {
                p += 1;
                if class_matches(c, self.p(p)) {
                    return sig;
                }
            } else if self.p(p + 1) == b'-' && p + 2 < ec {
                p += 2;
                if pc <= c && c <= self.pat[p] {
                    return sig;
                }
            } else if pc == c {
                return sig;
            }
        }
        !sig
    }

    fn single_match(&self, s: usize, p: usize, ep: usize) -> bool {
        let Some(&c) = self.src.get(s) else { return false };
        match self.pat[p] {
            b'.' => true,
            ESC => class_matches(c, self.p(p + 1)),
            b'[' => self.bracket_matches(c, p, ep - 1),
            pc => pc == c,
        }
    }

    fn match_balance(&mut self, s: usize, p: usize) -> mlua::Result<Option<usize>> {
        if p + 1 >= self.pat.len() {
            return Err(self.error("malformed pattern (missing arguments to '%b')"));
        }
        if self.src.get(s) != Some(&self.pat[p]) {
            return Ok(None);
        }
        let (b, e) = (self.pat[p], self.pat[p + 1]);
        let mut depth = 1usize;
        let mut i = s + 1;
        while i < self.src.len() {
            self.meter.step(1)?;
            let c = self.src[i];
            if c == e {
                depth -= 1;
                if depth == 0 {
                    return Ok(Some(i + 1));
                }
            } else if c == b {
                depth += 1;
            }
            i += 1;
        }
        Ok(None)
    }

    fn max_expand(&mut self, s: usize, p: usize, ep: usize) -> mlua::Result<Option<usize>> {
        let mut i = 0usize;
        while self.single_match(s + i, p, ep) {
            self.meter.step(1)?;
            i += 1;
        }
        loop {
            if let Some(r) = self.do_match(s + i, ep + 1)? {
                return Ok(Some(r));
            }
            if i == 0 {
                return Ok(None);
            }
            i -= 1;
        }
    }

    fn min_expand(&mut self, mut s: usize, p: usize, ep: usize) -> mlua::Result<Option<usize>> {
        loop {
            if let Some(r) = self.do_match(s, ep + 1)? {
                return Ok(Some(r));
            }
            if self.single_match(s, p, ep) {
                s += 1;
            } else {
                return Ok(None);
            }
        }
    }

    fn start_capture(&mut self, s: usize, p: usize, what: Cap) -> mlua::Result<Option<usize>> {
        if self.level >= MAX_CAPTURES {
            return Err(self.error("too many captures"));
        }
        self.capture[self.level] = (s, what);
        self.level += 1;
        let r = self.do_match(s, p)?;
        if r.is_none() {
            self.level -= 1;
        }
        Ok(r)
    }

    fn end_capture(&mut self, s: usize, p: usize) -> mlua::Result<Option<usize>> {
        let Some(l) = (0..self.level).rev().find(|&l| self.capture[l].1 == Cap::Unfinished) else {
            return Err(self.error("invalid pattern capture"));
        };
        self.capture[l].1 = Cap::Len(s - self.capture[l].0);
        let r = self.do_match(s, p)?;
        if r.is_none() {
            self.capture[l].1 = Cap::Unfinished;
        }
        Ok(r)
    }

    fn match_capture(&mut self, s: usize, digit: u8) -> mlua::Result<Option<usize>> {
        let l = usize::from(digit.wrapping_sub(b'1'));
        if l >= self.level || self.capture[l].1 == Cap::Unfinished {
            return Err(self.error(format!("invalid capture index %{}", l + 1)));
        }
        let (init, Cap::Len(len)) = self.capture[l] else { return Ok(None) };
        self.meter.step(len as u64)?;
        if self.src.len() - s >= len && self.src[init..init + len] == self.src[s..s + len] {
            Ok(Some(s + len))
        } else {
            Ok(None)
        }
    }

    pub(super) fn do_match(&mut self, s: usize, p: usize) -> mlua::Result<Option<usize>> {
        if self.depth == 0 {
            return Err(self.error("pattern too complex"));
        }
        self.depth -= 1;
        let r = self.match_at(s, p);
        self.depth += 1;
        r
    }

    /// The body of `lstrlib.c`'s `match`, its `goto init` as a loop.
    fn match_at(&mut self, mut s: usize, mut p: usize) -> mlua::Result<Option<usize>> {
        loop {
            self.meter.step(1)?;
            if p >= self.pat.len() {
                return Ok(Some(s));
            }
            match self.pat[p] {
                b'(' => {
                    return if self.p(p + 1) == b')' {
                        self.start_capture(s, p + 2, Cap::Position)
                    } else {
                        self.start_capture(s, p + 1, Cap::Unfinished)
                    };
                }
                b')' => return self.end_capture(s, p + 1),
                b'$' if p + 1 == self.pat.len() => return Ok((s == self.src.len()).then_some(s)),
                ESC if self.p(p + 1) == b'b' => match self.match_balance(s, p + 2)? {
                    Some(e) => {
                        s = e;
                        p += 4;
                        continue;
                    }
                    None => return Ok(None),
                },
                ESC if self.p(p + 1) == b'f' => {
                    p += 2;
                    if self.p(p) != b'[' {
                        return Err(self.error("missing '[' after '%f' in pattern"));
                    }
                    let ep = self.class_end(p)?;
                    let previous = if s == 0 { 0 } else { self.src[s - 1] };
                    let current = self.src.get(s).copied().unwrap_or(0);
                    if !self.bracket_matches(previous, p, ep - 1) && self.bracket_matches(current, p, ep - 1) {
                        p = ep;
                        continue;
                    }
                    return Ok(None);
                }
                ESC if self.p(p + 1).is_ascii_digit() => match self.match_capture(s, self.p(p + 1))? {
                    Some(e) => {
                        s = e;
                        p += 2;
                        continue;
                    }
                    None => return Ok(None),
                },
                _ => {
                    let ep = self.class_end(p)?;
                    let next = self.p(ep);
                    if !self.single_match(s, p, ep) {
                        if matches!(next, b'*' | b'?' | b'-') {
                            p = ep + 1;
                            continue;
                        }
                        return Ok(None);
                    }
                    match next {
                        b'?' => {
                            if let Some(r) = self.do_match(s + 1, ep + 1)? {
                                return Ok(Some(r));
                            }
                            p = ep + 1;
                        }
                        b'+' => return self.max_expand(s + 1, p, ep),
                        b'*' => return self.max_expand(s, p, ep),
                        b'-' => return self.min_expand(s, p, ep),
                        _ => {
                            s += 1;
                            p = ep;
                        }
                    }
                }
            }
        }
    }

    pub(super) fn capture_value(&self, lua: &Lua, i: usize, s: usize, e: usize) -> mlua::Result<LuaValue> {
        if i >= self.level {
            if i != 0 {
                return Err(self.error(format!("invalid capture index %{}", i + 1)));
            }
            return Ok(LuaValue::String(lua.create_string(&self.src[s..e])?));
        }
        match self.capture[i] {
            (_, Cap::Unfinished) => Err(self.error("unfinished capture")),
            (init, Cap::Position) => Ok(LuaValue::Integer(init as i64 + 1)),
            (init, Cap::Len(len)) => Ok(LuaValue::String(lua.create_string(&self.src[init..init + len])?)),
        }
    }

    /// The captures, or the whole match `s..e` when the pattern has none and `whole` is set.
    pub(super) fn captures(&self, lua: &Lua, s: usize, e: usize, whole: bool) -> mlua::Result<Vec<LuaValue>> {
        let n = if self.level == 0 && whole { 1 } else { self.level };
        (0..n).map(|i| self.capture_value(lua, i, s, e)).collect()
    }
}

pub(super) fn matcher<'a, 'm>(src: &'a [u8], pat: &'a [u8], meter: &'m mut Meter<'a>) -> Matcher<'a, 'm> {
    Matcher { src, pat, level: 0, capture: [(0, Cap::Unfinished); MAX_CAPTURES], depth: MAX_DEPTH, meter }
}
