//! Lua 5.4's string patterns (`string.find`, `string.match`, `string.gmatch`, `string.gsub`),
//! ported from `lstrlib.c` so that matching is charged to the callback's budget.
//!
//! Lua's own matcher backtracks inside one C call, where the instruction hook never runs:
//! `string.find(("a"):rep(200), ("a-"):rep(6) .. "b")` takes minutes and no budget can stop it.
//! This port behaves as Lua's (same results, same errors) but counts one instruction per matcher
//! step and checks the budget every [`CHARGE_EVERY`] steps, so a runaway pattern is stopped with
//! the budget error at the caller's line like any runaway loop. Plain `find` (substring search) is
//! charged the same way, since its naive search is quadratic too. The output of `gsub` lives on
//! the Rust heap until it becomes a Lua string, so it is held to the state's memory limit as it
//! grows.

use std::sync::{Arc, Mutex};

use mlua::{Function, Lua, LuaString, MultiValue, Table, Value as LuaValue, Variadic};

use crate::charge;
use crate::convert::type_name;
use crate::error::where_error;
use crate::sandbox::Budget;

const MAX_CAPTURES: usize = 32;
/// Lua's `MAXCCALLS`: how deep the matcher may recurse before "pattern too complex".
const MAX_DEPTH: usize = 200;
const ESC: u8 = b'%';
const SPECIALS: &[u8] = b"^$*+?.([%-";
/// Steps between two budget checks: a step costs nanoseconds, so this keeps the check cheap and
/// the stop prompt.
const CHARGE_EVERY: u64 = 4096;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Cap {
    Unfinished,
    Position,
    Len(usize),
}

/// Charges matcher steps to the budget of the state that called.
struct Meter<'a> {
    lua: &'a Lua,
    budget: &'a Budget,
    pending: u64,
}

impl Meter<'_> {
    fn step(&mut self, n: u64) -> mlua::Result<()> {
        self.pending += n;
        if self.pending >= CHARGE_EVERY {
            let steps = std::mem::take(&mut self.pending);
            self.budget.charge(self.lua, steps)?;
        }
        Ok(())
    }

    fn finish(&mut self) -> mlua::Result<()> {
        let steps = std::mem::take(&mut self.pending);
        if steps > 0 { self.budget.charge(self.lua, steps) } else { Ok(()) }
    }
}

struct Matcher<'a, 'm> {
    src: &'a [u8],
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
    fn error(&self, message: impl std::fmt::Display) -> mlua::Error {
        where_error(self.meter.lua, message)
    }

    /// Byte `i` of the pattern, or 0 past its end (where C reads the terminating NUL).
    fn p(&self, i: usize) -> u8 {
        self.pat.get(i).copied().unwrap_or(0)
    }

    fn reset(&mut self) {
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

    fn do_match(&mut self, s: usize, p: usize) -> mlua::Result<Option<usize>> {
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

    fn capture_value(&self, lua: &Lua, i: usize, s: usize, e: usize) -> mlua::Result<LuaValue> {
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
    fn captures(&self, lua: &Lua, s: usize, e: usize, whole: bool) -> mlua::Result<Vec<LuaValue>> {
        let n = if self.level == 0 && whole { 1 } else { self.level };
        (0..n).map(|i| self.capture_value(lua, i, s, e)).collect()
    }
}

fn matcher<'a, 'm>(src: &'a [u8], pat: &'a [u8], meter: &'m mut Meter<'a>) -> Matcher<'a, 'm> {
    Matcher { src, pat, level: 0, capture: [(0, Cap::Unfinished); MAX_CAPTURES], depth: MAX_DEPTH, meter }
}

/// Lua's `posrelatI`: a 1-based start position, negative from the end, clamped below at 1.
fn start_position(init: Option<i64>, len: usize) -> usize {
    match init.unwrap_or(1) {
        i if i > 0 => usize::try_from(i).unwrap_or(usize::MAX),
        0 => 1,
        i if i.unsigned_abs() > len as u64 => 1,
        i => len - i.unsigned_abs() as usize + 1,
    }
}

fn truthy(v: &LuaValue) -> bool {
    !matches!(v, LuaValue::Nil | LuaValue::Boolean(false))
}

/// Naive substring search, as Lua's `lmemfind`, charged one step per byte compared.
fn find_plain(meter: &mut Meter<'_>, s: &[u8], p: &[u8]) -> mlua::Result<Option<usize>> {
    if p.is_empty() {
        return Ok(Some(0));
    }
    if p.len() > s.len() {
        return Ok(None);
    }
    for start in 0..=s.len() - p.len() {
        meter.step(1)?;
        if s[start] != p[0] {
            continue;
        }
        let same = s[start..start + p.len()].iter().zip(p).take_while(|(a, b)| a == b).count();
        meter.step(same as u64)?;
        if same == p.len() {
            return Ok(Some(start));
        }
    }
    Ok(None)
}

fn find_aux(
    lua: &Lua,
    budget: &Budget,
    (s, p, init, plain): (LuaString, LuaString, Option<i64>, LuaValue),
    find: bool,
) -> mlua::Result<MultiValue> {
    let (s, p) = (s.as_bytes(), p.as_bytes());
    let (s, p): (&[u8], &[u8]) = (&s, &p);
    let mut meter = Meter { lua, budget, pending: 0 };
    let init = start_position(init, s.len()) - 1;
    if init > s.len() {
        return Ok(MultiValue::from_iter([LuaValue::Nil]));
    }
    let mut out = Vec::new();
    if find && (truthy(&plain) || !p.iter().any(|c| SPECIALS.contains(c))) {
        if let Some(at) = find_plain(&mut meter, &s[init..], p)? {
            let at = init + at;
            out.push(LuaValue::Integer(at as i64 + 1));
            out.push(LuaValue::Integer((at + p.len()) as i64));
        }
    } else {
        let anchor = p.first() == Some(&b'^');
        let pat = if anchor { &p[1..] } else { p };
        let mut m = matcher(s, pat, &mut meter);
        let mut s1 = init;
        loop {
            m.reset();
            if let Some(e) = m.do_match(s1, 0)? {
                if find {
                    out.push(LuaValue::Integer(s1 as i64 + 1));
                    out.push(LuaValue::Integer(e as i64));
                    out.extend(m.captures(lua, s1, e, false)?);
                } else {
                    out = m.captures(lua, s1, e, true)?;
                }
                break;
            }
            s1 += 1;
            if s1 > s.len() || anchor {
                break;
            }
        }
    }
    meter.finish()?;
    if out.is_empty() {
        out.push(LuaValue::Nil);
    }
    Ok(MultiValue::from_iter(out))
}

struct GmatchState {
    pos: usize,
    last: Option<usize>,
}

fn gmatch(lua: &Lua, budget: Arc<Budget>, (s, p, init): (LuaString, LuaString, Option<i64>)) -> mlua::Result<Function> {
    let len = s.as_bytes().len();
    let init = (start_position(init, len) - 1).min(len + 1);
    let state = Mutex::new(GmatchState { pos: init, last: None });
    lua.create_function(move |lua, ()| {
        let (src, pat) = (s.as_bytes(), p.as_bytes());
        let (src, pat): (&[u8], &[u8]) = (&src, &pat);
        let mut st = state.lock().unwrap_or_else(|e| e.into_inner());
        let mut meter = Meter { lua, budget: &budget, pending: 0 };
        let mut m = matcher(src, pat, &mut meter);
        let mut at = st.pos;
        let mut found = None;
        while at <= src.len() {
            m.reset();
            if let Some(e) = m.do_match(at, 0)?
                && Some(e) != st.last
            {
                found = Some((at, e, m.captures(lua, at, e, true)?));
                break;
            }
            at += 1;
        }
        meter.finish()?;
        match found {
            Some((_, e, values)) => {
                st.pos = e;
                st.last = Some(e);
                Ok(MultiValue::from_iter(values))
            }
            None => {
                st.pos = src.len() + 1;
                Ok(MultiValue::new())
            }
        }
    })
}

/// Replacement text for one match with a string `repl` (`%0`–`%9`, `%%`).
fn add_string(m: &Matcher<'_, '_>, lua: &Lua, out: &mut Vec<u8>, repl: &[u8], s: usize, e: usize) -> mlua::Result<()> {
    let mut i = 0;
    while i < repl.len() {
        let c = repl[i];
        i += 1;
        if c != ESC {
            out.push(c);
            continue;
        }
        let d = repl.get(i).copied().unwrap_or(0);
        i += 1;
        if d == ESC {
            out.push(ESC);
        } else if d == b'0' {
            out.extend_from_slice(&m.src[s..e]);
        } else if d.is_ascii_digit() {
            match m.capture_value(lua, usize::from(d - b'1'), s, e)? {
                LuaValue::String(v) => out.extend_from_slice(&v.as_bytes()),
                LuaValue::Integer(n) => out.extend_from_slice(n.to_string().as_bytes()),
                _ => {}
            }
        } else {
            return Err(m.error("invalid use of '%' in replacement string"));
        }
    }
    Ok(())
}

enum Repl {
    Text(Vec<u8>),
    Table(Table),
    Function(Function),
}

fn gsub(
    lua: &Lua,
    budget: &Budget,
    (s, p, repl, max_n): (LuaString, LuaString, LuaValue, Option<i64>),
) -> mlua::Result<(LuaValue, i64)> {
    let repl = match repl {
        LuaValue::String(r) => Repl::Text(r.as_bytes().to_vec()),
        LuaValue::Integer(_) | LuaValue::Number(_) => match lua.coerce_string(repl)? {
            Some(r) => Repl::Text(r.as_bytes().to_vec()),
            None => Repl::Text(Vec::new()),
        },
        LuaValue::Table(t) => Repl::Table(t),
        LuaValue::Function(f) => Repl::Function(f),
        other => {
            return Err(where_error(
                lua,
                format!("bad argument #3 to 'gsub' (string/function/table expected, got {})", type_name(&other)),
            ));
        }
    };
    let (src_bytes, pat_bytes) = (s.as_bytes(), p.as_bytes());
    let (src, p_all): (&[u8], &[u8]) = (&src_bytes, &pat_bytes);
    let max_n = max_n.unwrap_or(src.len() as i64 + 1);
    let anchor = p_all.first() == Some(&b'^');
    let pat = if anchor { &p_all[1..] } else { p_all };
    // What the output may still grow to: the state's limit less what Lua already holds.
    let room = charge::room(lua)?;
    let mut meter = Meter { lua, budget, pending: 0 };
    let mut m = matcher(src, pat, &mut meter);
    let mut out: Vec<u8> = Vec::new();
    let (mut at, mut last, mut n, mut changed) = (0usize, None, 0i64, false);
    while n < max_n {
        m.reset();
        match m.do_match(at, 0)? {
            Some(e) if Some(e) != last => {
                n += 1;
                let value = match &repl {
                    Repl::Text(r) => {
                        add_string(&m, lua, &mut out, r, at, e)?;
                        changed = true;
                        None
                    }
                    Repl::Table(t) => Some(t.get::<LuaValue>(m.capture_value(lua, 0, at, e)?)?),
                    Repl::Function(f) => Some(f.call::<LuaValue>(Variadic::from_iter(m.captures(lua, at, e, true)?))?),
                };
                match value {
                    None => {}
                    Some(LuaValue::Nil | LuaValue::Boolean(false)) => out.extend_from_slice(&src[at..e]),
                    Some(v @ (LuaValue::String(_) | LuaValue::Integer(_) | LuaValue::Number(_))) => {
                        if let Some(text) = lua.coerce_string(v)? {
                            out.extend_from_slice(&text.as_bytes());
                        }
                        changed = true;
                    }
                    Some(other) => {
                        return Err(m.error(format!("invalid replacement value (a {})", other.type_name())));
                    }
                }
                at = e;
                last = Some(e);
            }
            _ if at < src.len() => {
                out.push(src[at]);
                at += 1;
            }
            _ => break,
        }
        if out.len() > room {
            return Err(mlua::Error::MemoryError("not enough memory".into()));
        }
        if anchor {
            break;
        }
    }
    meter.finish()?;
    if !changed {
        return Ok((LuaValue::String(s.clone()), n));
    }
    out.extend_from_slice(&src[at..]);
    Ok((LuaValue::String(lua.create_string(&out)?), n))
}

/// Replaces the `string` library's matchers with the budgeted ones.
pub(crate) fn install(lua: &Lua, budget: &Arc<Budget>) -> mlua::Result<()> {
    let string: Table = lua.globals().get("string")?;
    let b = budget.clone();
    string.set("find", lua.create_function(move |lua, args| find_aux(lua, &b, args, true))?)?;
    let b = budget.clone();
    string.set(
        "match",
        lua.create_function(move |lua, (s, p, init)| find_aux(lua, &b, (s, p, init, LuaValue::Nil), false))?,
    )?;
    let b = budget.clone();
    string.set("gmatch", lua.create_function(move |lua, args| gmatch(lua, b.clone(), args))?)?;
    let b = budget.clone();
    string.set("gsub", lua.create_function(move |lua, args| gsub(lua, &b, args))?)?;
    Ok(())
}
