//! Lua 5.4's string patterns (`string.find`, `string.match`, `string.gmatch`, `string.gsub`),
//! ported from `lstrlib.c` so that matching is charged to the callback's budget.
//!
//! Lua's own matcher backtracks inside one C call, where the instruction hook never runs:
//! `string.find(("a"):rep(200), ("a-"):rep(6) .. "b")` takes minutes and no budget can stop it.
//! This port behaves as Lua's (same results, same errors) but counts one instruction per matcher
//! step and checks the budget every [`CHARGE_EVERY`](matcher::CHARGE_EVERY) steps, so a runaway pattern is stopped with
//! the budget error at the caller's line like any runaway loop. Plain `find` (substring search) is
//! charged the same way, since its naive search is quadratic too. The output of `gsub` lives on
//! the Rust heap until it becomes a Lua string, so it is held to the state's memory limit as it
//! grows.

use std::sync::{Arc, Mutex};

use mlua::{Function, Lua, LuaString, MultiValue, Table, Value as LuaValue, Variadic};

mod matcher;

use matcher::{ESC, Matcher, Meter, SPECIALS, matcher};

use crate::charge;
use crate::convert::type_name;
use crate::error::where_error;
use crate::sandbox::Budget;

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
