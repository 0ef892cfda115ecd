//! The sandbox's string patterns (a Rust port charged to the budget) give what Lua's own give:
//! the same expressions run in a stock Lua state and in a script, results compared as text.

#![allow(clippy::unwrap_used)]

mod common;

use common::run;

/// Each line is an expression; both sides evaluate it and write its results (or its error, with
/// the location stripped) as text.
const CASES: &str = r#"
string.find("hello world", "o w")
string.find("hello world", "o", 6)
string.find("hello world", "l+")
string.find("hello", "")
string.find("hello", "", 10)
string.find("hello", "", 6)
string.find("hello", "l", -2)
string.find("hello", "l", -100)
string.find("a.b", ".", 1, true)
string.find("a+b", "+", 1, true)
string.find("abc", "(b)(c)")
string.find("abc", "()b()")
string.find("  trim  ", "^%s*(.-)%s*$")
string.match("  trim  ", "^%s*(.-)%s*$")
string.match("key = value", "(%w+)%s*=%s*(%w+)")
string.match("2024-12-16", "(%d+)-(%d+)-(%d+)")
string.match("hello", "^(h?)ell")
string.match("hello", "x*")
string.match("THE (quick) fox", "%((%a+)%)")
string.match("f(a(b)c)d", "%b()")
string.match("THE (quick) fox", "%f[%a]%a+", 5)
string.match("hello", ".-l")
string.match("hello", ".*l")
string.match("hello", "l+$")
string.match("a$b", "a$b")
string.match("aaa", "(a)%1")
string.match("[x]", "[]x[]+")
string.match("a-b", "[a-]+")
string.match("a]b", "[%]]")
string.match("\v\t x", "%s+")
string.match("abc123", "[^%d]+")
string.match("abc", "[b-]")
string.match("x", "[")
string.match("x", "%")
string.match("x", "(x")
string.match("x", "x)")
string.match("x", "%1")
string.match("x", "%b")
string.match("x", "%f")
string.match("hello", "()ll()")
string.gsub("hello world", "o", "0")
string.gsub("hello world", "(%w+)", "<%1>")
string.gsub("hello world", "%w+", "%0 %0", 1)
string.gsub("hello", "", "-")
string.gsub("abc", "%w", "%%")
string.gsub("abc", "%w", "%2")
string.gsub("abc", "%w", "%x")
string.gsub("hello world", "%w+", {hello = "HI", world = false})
string.gsub("hello world", "%w+", function(w) return #w end)
string.gsub("hello world", "(%w)(%w*)", function(a, b) return b .. a end)
string.gsub("abc", "b", function() return {} end)
string.gsub("abc", "^a", "x")
string.gsub("aaa", "^a", "x")
string.gsub("abc", "()", "%1")
string.gsub(12345, 3, 0)
string.gsub("abc", ".", {a = 1, b = true})
string.gsub("abc", "b*", "-")
string.rep("ab", 3, ",")
string.rep("", 5)
string.rep("x", 0)
table.concat({string.byte("hello", 1, -1)}, ",")
"#;

const HARNESS: &str = r#"
local out = {}
for line in CASES:gmatch("[^\n]+") do
  local f = load("return " .. line)
  local r = table.pack(pcall(f))
  local parts = {}
  if r[1] then
    for i = 2, r.n do parts[#parts + 1] = type(r[i]) .. ":" .. tostring(r[i]) end
  else
    -- Errors raised in Rust reach Lua as mlua's error objects: compare their text.
    local msg = tostring(r[2]):gsub("^runtime error: ", "")
    msg = msg:gsub("\nstack traceback:.*", "")
    parts[1] = "error:" .. msg:gsub("^[^:]*:%d+: ", "")
  end
  out[#out + 1] = line .. " => " .. table.concat(parts, " ")
end
local words = {}
for w, n in ("one=1, two=2, three=3"):gmatch("(%a+)=(%d+)") do words[#words + 1] = w .. n end
for w in ("abc"):gmatch("") do words[#words + 1] = "[" .. w .. "]" end
for a, b in ("xyz"):gmatch("()(.)", 2) do words[#words + 1] = a .. b end
out[#out + 1] = table.concat(words, " ")
return table.concat(out, "\n")
"#;

#[test]
fn patterns_match_as_lua_does() {
    let stock = mlua::Lua::new();
    stock.globals().set("CASES", CASES).unwrap();
    let expected: String = stock.load(HARNESS).eval().unwrap();

    let source = format!("CASES = [==[{CASES}]==]\nrelief.root.results = (function()\n{HARNESS}\nend)()\n");
    let (world, script) = run("patterns", &source);
    script.unwrap();
    let got = world.get_as::<std::sync::Arc<str>>(world.root(), "results").unwrap();
    let mut differences = Vec::new();
    for (e, g) in expected.lines().zip(got.lines()) {
        if e != g {
            differences.push(format!("lua:    {e}\nrelief: {g}"));
        }
    }
    assert_eq!(expected.lines().count(), got.lines().count(), "lua:\n{expected}\nrelief:\n{got}");
    assert!(differences.is_empty(), "{}", differences.join("\n"));
    // The cases ran, with results and errors both.
    assert!(expected.contains("number:5 number:7") && expected.contains("error:malformed pattern"), "{expected}");
}
