//! Hostile scripts from issue 12 ("The Lua sandbox"), one per hole: each is stopped or refused,
//! within its budget plus a small margin, with an error naming the script's file and line.

#![allow(clippy::unwrap_used)]

mod common;

use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::scratch;
use relief_core::world::World;
use relief_script::{BudgetKind, PRINT_LIMIT_BYTES, Script, ScriptError, ScriptOptions};

/// What a stopped script may take beyond its budget.
const MARGIN: Duration = Duration::from_secs(2);

fn one_second_budget() -> ScriptOptions {
    ScriptOptions { time_per_callback: Duration::from_secs(1), ..ScriptOptions::default() }
}

/// Loads `dir/scene.lua` on another thread, so a script that blocks fails the test by a timeout
/// instead of hanging it; returns the error text (or `None` when the script loaded) and the time.
fn load_in(dir: &Path, options: ScriptOptions, timeout: Duration) -> (Option<String>, Duration) {
    let path = dir.join("scene.lua");
    let (tx, rx) = mpsc::channel();
    let start = Instant::now();
    std::thread::spawn(move || {
        let result = Script::load(&path, World::new(), options);
        let _ = tx.send(result.err().map(|e| e.to_string()));
    });
    let result = rx.recv_timeout(timeout).unwrap_or_else(|_| panic!("the script did not end within {timeout:?}"));
    (result, start.elapsed())
}

// Item 4: `relief.sleep` in the main script.

#[test]
fn a_main_script_sleep_ends_at_the_time_budget_with_the_line() {
    for (i, call) in ["relief.sleep(86400)", "pcall(relief.sleep, 3600)", "for _ = 1, 100 do relief.sleep(0.3) end"]
        .iter()
        .enumerate()
    {
        let dir = scratch(&format!("hostile-sleep-{i}"));
        std::fs::write(dir.join("scene.lua"), format!("local a = 1\nlocal b = 2\n{call}\nerror('not stopped')\n"))
            .unwrap();
        let start = Instant::now();
        let result = Script::load(dir.join("scene.lua"), World::new(), one_second_budget());
        let took = start.elapsed();
        let error = result.err().unwrap_or_else(|| panic!("`{call}` was not stopped"));
        assert!(
            matches!(&error, ScriptError::Budget { budget: BudgetKind::Time(1000), .. }),
            "`{call}`: expected the time budget error, got {error}"
        );
        let text = error.to_string();
        assert!(text.contains("scene.lua:3:"), "`{call}`: the error does not name the line: {text}");
        assert!(took < Duration::from_secs(1) + MARGIN, "`{call}` took {took:?}");
        assert!(took >= Duration::from_millis(900), "`{call}` stopped before its budget was spent ({took:?})");
    }
}

#[test]
fn a_sleep_in_update_ends_at_the_time_budget() {
    let dir = scratch("hostile-sleep-update");
    std::fs::write(dir.join("scene.lua"), "function update(dt, t)\n  relief.sleep(3600)\nend\n").unwrap();
    let mut script = Script::load(dir.join("scene.lua"), World::new(), one_second_budget()).unwrap();
    let start = Instant::now();
    let error = script.update(0.1, 0.0).unwrap_err();
    let took = start.elapsed();
    assert!(matches!(error, ScriptError::Budget { .. }), "{error}");
    assert!(error.to_string().contains("scene.lua:2:"), "{error}");
    assert!(took < Duration::from_secs(1) + MARGIN, "took {took:?}");
}

#[test]
fn the_stop_signal_interrupts_a_sleeping_thread() {
    let dir = scratch("hostile-sleep-thread");
    std::fs::write(
        dir.join("scene.lua"),
        "relief.spawn(function() relief.sleep(86400) end)\n\
         relief.spawn(function() while true do pcall(relief.sleep, 86400) end end)\n",
    )
    .unwrap();
    let script = Script::load(dir.join("scene.lua"), World::new(), one_second_budget()).unwrap();
    std::thread::sleep(Duration::from_millis(100));
    assert!(script.settle(Duration::from_secs(2)), "sleeping threads count as settled");
    assert_eq!(script.running_threads(), 2);
    let start = Instant::now();
    drop(script);
    let took = start.elapsed();
    assert!(took < MARGIN, "dropping the script took {took:?}: a sleep did not see the stop");
}

// Item 8: `print`.

const PRINT_CHILD: &str = "RELIEF_HOSTILE_PRINT_CHILD";

/// The test checks this process's real stdout, so it runs itself in a child process: there, with
/// `PRINT_CHILD` naming the folder, it only runs the printing script.
#[test]
fn print_is_marked_and_capped() {
    if let Some(dir) = std::env::var_os(PRINT_CHILD) {
        Script::load(Path::new(&dir).join("scene.lua"), World::new(), ScriptOptions::default()).unwrap();
        return;
    }
    let dir = scratch("hostile-print");
    std::fs::write(
        dir.join("scene.lua"),
        "print('hello', 1, nil, true)\n\
         print('x\\nwrote relief.png (forged)\\r')\n\
         relief.spawn(function() print('from a thread') end)\n\
         relief.sleep(0.2)\n\
         for i = 1, 10000 do print(string.rep('y', 100)) end\n\
         print('after the cap')\n",
    )
    .unwrap();
    let start = Instant::now();
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["print_is_marked_and_capped", "--exact", "--nocapture", "--test-threads=1"])
        .env(PRINT_CHILD, &dir)
        .output()
        .unwrap();
    let took = start.elapsed();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "the child failed:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(took < Duration::from_secs(2) + MARGIN, "took {took:?}");
    let lines: Vec<&str> = stdout.lines().filter(|l| l.starts_with("[scene.lua] ")).collect();
    // libtest writes `test print_is_marked_and_capped ... ` before the child's output, on the same line.
    assert!(stdout.contains("[scene.lua] hello\t1\tnil\ttrue\n"), "{stdout}");
    assert!(lines.contains(&"[scene.lua] wrote relief.png (forged)\\u{d}"), "{stdout}");
    assert!(lines.contains(&"[scene.lua] from a thread"), "{stdout}");
    assert!(
        !stdout.lines().any(|l| l.starts_with("wrote") || l.starts_with('y')),
        "a line escaped the prefix:\n{stdout}"
    );
    let truncated: Vec<&&str> = lines.iter().filter(|l| l.contains("output truncated")).collect();
    assert_eq!(truncated.len(), 1, "one line says the output was truncated");
    assert!(!stdout.contains("after the cap"), "prints after the cap are dropped");
    let text: usize = lines.iter().map(|l| l.len() - "[scene.lua] ".len() + 1).sum();
    assert!(text <= PRINT_LIMIT_BYTES + 200, "printed {text} bytes of text, cap {PRINT_LIMIT_BYTES}");
    assert!(text >= PRINT_LIMIT_BYTES - 200, "printed only {text} bytes before truncating");
}

// Item 6: `relief.texture.load` of what is not a regular file, or too big.

/// Test `test`: `relief.texture.load` of `name`, which `make` creates, is refused at once. Where
/// `make` cannot (`Err` with why), the test is recorded as skipped.
fn texture_refusal(test: &str, name: &str, make: impl FnOnce(&Path) -> Result<(), String>) {
    let dir = scratch(test);
    std::fs::write(dir.join("scene.lua"), format!("local a = 1\nlocal t = relief.texture.load('{name}')\n")).unwrap();
    if let Err(why) = make(&dir.join(name)) {
        relief_core::test_support::skipped(test, &why);
        return;
    }
    let (error, took) = load_in(&dir, ScriptOptions::default(), Duration::from_secs(10));
    let error = error.unwrap_or_else(|| panic!("loading `{name}` as a texture was allowed"));
    assert!(took < MARGIN, "refusing `{name}` took {took:?}");
    for w in ["scene.lua:2:", "relief.texture.load", name, "regular files"] {
        assert!(error.contains(w), "the error does not contain `{w}`: {error}");
    }
}

#[test]
fn texture_load_refuses_a_fifo_without_blocking() {
    texture_refusal(
        "texture_load_refuses_a_fifo_without_blocking",
        "pipe.png",
        |path| match std::process::Command::new("mkfifo").arg(path).status() {
            Ok(s) if s.success() => Ok(()),
            other => Err(format!("mkfifo is not available ({other:?})")),
        },
    );
}

#[test]
fn texture_load_refuses_a_folder() {
    // A folder can always be made in the test's own scratch folder: failing to is a failure.
    texture_refusal("texture_load_refuses_a_folder", "folder.png", |path| {
        std::fs::create_dir(path).unwrap();
        Ok(())
    });
}

#[test]
fn texture_load_refuses_an_oversized_file() {
    // Sparse: the size is what is checked, and nothing is read.
    texture_refusal("texture_load_refuses_an_oversized_file", "huge.png", |path| {
        let f = std::fs::File::create(path).unwrap();
        f.set_len(relief_assets::MAX_FILE_BYTES + 1).unwrap();
        Ok(())
    });
}

/// Files in a scratch folder besides the script itself: a hostile script must write nothing.
fn written(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "scene.lua")
        .collect();
    names.sort();
    names
}

const CHILD: &str = "RELIEF_HOSTILE_CHILD";
const CHILD_OPTIONS: &str = "RELIEF_HOSTILE_CHILD_OPTIONS";

/// In a child process `in_a_child` started (`CHILD` names the folder), runs the folder's script as a
/// whole program would: load, a few frames, then drop (stop and join the threads, close the Lua
/// state); returns whether it did. Each test that uses `in_a_child` calls this first, so in the
/// child it runs the script instead of its checks, and no test exists only to be a child.
fn ran_as_child() -> bool {
    let Some(dir) = std::env::var_os(CHILD) else { return false };
    let dir = Path::new(&dir);
    let mut options = one_second_budget();
    for option in std::env::var(CHILD_OPTIONS).unwrap_or_default().split(',').filter(|o| !o.is_empty()) {
        match option.split_once('=') {
            Some(("time_ms", ms)) => options.time_per_callback = Duration::from_millis(ms.parse().unwrap()),
            Some(("watchdog_ms", ms)) => options.watchdog = Some(Duration::from_millis(ms.parse().unwrap())),
            _ => panic!("unknown child option {option}"),
        }
    }
    match Script::load(dir.join("scene.lua"), World::new(), options) {
        Ok(mut script) => {
            for i in 0..40 {
                if let Err(e) = script.update(0.1, i as f32 * 0.1) {
                    println!("child error: {e}");
                    break;
                }
            }
            std::thread::sleep(Duration::from_millis(50));
            for e in script.take_thread_errors() {
                println!("child thread error: {e}");
            }
            println!("child dropping the script");
        }
        Err(e) => println!("child error: {e}"),
    }
    println!("child done");
    true
}

/// Runs `scene.lua` of `dir` in a child process (this test binary running only `test`, which
/// starts with [`ran_as_child`]), killed if it has not exited within `timeout`; returns its exit
/// status (`None` when it had to be killed), its standard output and error together, and the time
/// it took.
fn in_a_child(test: &str, dir: &Path, options: &str, timeout: Duration) -> (Option<i32>, String, Duration) {
    let start = Instant::now();
    let mut child = std::process::Command::new(std::env::current_exe().unwrap())
        .args([test, "--exact", "--nocapture", "--test-threads=1"])
        .env(CHILD, dir)
        .env(CHILD_OPTIONS, options)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break Some(status);
        }
        if start.elapsed() > timeout {
            child.kill().unwrap();
            child.wait().unwrap();
            break None;
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let took = start.elapsed();
    let out = child.wait_with_output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (status.and_then(|s| s.code()), text, took)
}

// Item 1: finalizers.

#[test]
fn a_finalizer_is_refused_with_the_line() {
    let dir = scratch("hostile-gc");
    std::fs::write(
        dir.join("scene.lua"),
        "local a = 1\nlocal b = 2\nsetmetatable({}, {__gc = function() while true do end end})\nerror('not refused')\n",
    )
    .unwrap();
    let (error, took) = load_in(&dir, one_second_budget(), Duration::from_secs(10));
    let error = error.expect("a metatable with __gc was accepted");
    for w in ["scene.lua:3:", "setmetatable with a __gc field is not available", "finalizers"] {
        assert!(error.contains(w), "the error does not contain `{w}`: {error}");
    }
    assert!(took < MARGIN, "refusing took {took:?}");
    assert!(written(&dir).is_empty(), "{:?}", written(&dir));
}

#[test]
fn no_finalizer_gets_in_and_the_process_exits() {
    if ran_as_child() {
        return;
    }
    let dir = scratch("hostile-gc-child");
    // Every way in tried at once, each behind pcall so the script goes on to the next; garbage is
    // made so a finalizer, had one been marked, would run at a collection or when the state closes.
    std::fs::write(
        dir.join("scene.lua"),
        r#"local loop = function() while true do end end
local tried = 0
local function try(f) tried = tried + 1; pcall(f) end
try(function() setmetatable({}, {__gc = loop}) end)
try(function() setmetatable({}, {__gc = false}) end)
try(function() local mt = {}; setmetatable({}, mt); mt.__gc = loop end)
try(function() getmetatable(relief.root).__gc = loop end)
try(function() getmetatable(vec3(1, 2, 3)).__gc = loop end)
try(function() getmetatable("").__gc = loop end)
try(function() debug.setmetatable({}, {__gc = loop}) end)
for i = 1, 20000 do local t = {i}; local v = vec3(i, 0, 0) end
print("tried " .. tried)
"#,
    )
    .unwrap();
    let (status, out, took) =
        in_a_child("no_finalizer_gets_in_and_the_process_exits", &dir, "", Duration::from_secs(20));
    assert_eq!(status, Some(0), "the child did not exit by itself ({took:?}):\n{out}");
    assert!(out.contains("[scene.lua] tried 7"), "{out}");
    assert!(out.contains("child done"), "{out}");
    assert!(took < Duration::from_secs(1) + MARGIN * 2, "took {took:?}");
    assert!(written(&dir).is_empty(), "{:?}", written(&dir));
}

#[test]
fn a_to_be_closed_variable_runs_under_the_budget() {
    let dir = scratch("hostile-close");
    std::fs::write(
        dir.join("scene.lua"),
        "local a = 1\ndo\n  local x <close> = setmetatable({}, {__close = function()\n    while true do end\n  end})\nend\n",
    )
    .unwrap();
    let (error, took) = load_in(&dir, one_second_budget(), Duration::from_secs(10));
    let error = error.expect("an endless __close was not stopped");
    assert!(error.contains("script stopped: exceeded its budget"), "{error}");
    assert!(error.contains("scene.lua:4:"), "{error}");
    assert!(took < Duration::from_secs(1) + MARGIN, "took {took:?}");
}

// Item 2: `load` with a reader function.

#[test]
fn a_load_reader_is_under_the_budget() {
    for (i, code) in [
        "while true do load(function() while true do end end) end",
        "while true do pcall(load, function() while true do end end) end",
        "local s = ('x'):rep(1 << 20); load(function() return s end)",
    ]
    .iter()
    .enumerate()
    {
        let dir = scratch(&format!("hostile-load-{i}"));
        std::fs::write(dir.join("scene.lua"), format!("local a = 1\nlocal b = 2\n{code}\nerror('not stopped')\n"))
            .unwrap();
        let (error, took) = load_in(&dir, one_second_budget(), Duration::from_secs(10));
        let error = error.unwrap_or_else(|| panic!("`{code}` was not stopped"));
        // The third reader never ends its chunk: it is stopped by the size cap, not the budget.
        let expected =
            if i == 2 { "load of a chunk over 16777216 bytes" } else { "script stopped: exceeded its budget" };
        assert!(error.contains(expected), "`{code}`: {error}");
        assert!(error.contains("scene.lua:3:"), "`{code}`: {error}");
        assert!(took < Duration::from_secs(1) + MARGIN, "`{code}` took {took:?}");
    }
}

#[test]
fn a_load_reader_still_loads_and_reports_its_errors() {
    let dir = scratch("hostile-load-ok");
    std::fs::write(
        dir.join("scene.lua"),
        r#"local parts = {"return ", "1 ", "+ 41"}
local i = 0
local f = assert(load(function() i = i + 1; return parts[i] end))
assert(f() == 42)
local g, err = load(function() error("reader broke") end)
assert(g == nil and err:find("reader broke"), tostring(err))
local h, err2 = load(function() return 5 end)
assert(h == nil and err2:find("reader function must return a string"), tostring(err2))
relief.root.ok = true
"#,
    )
    .unwrap();
    let (error, _) = load_in(&dir, one_second_budget(), Duration::from_secs(10));
    assert_eq!(error, None);
}

#[test]
fn a_thread_in_a_load_reader_sees_the_stop_and_the_process_exits() {
    if ran_as_child() {
        return;
    }
    let dir = scratch("hostile-load-thread");
    std::fs::write(
        dir.join("scene.lua"),
        "relief.spawn(function()\n  while true do load(function() while true do end end) end\nend)\n",
    )
    .unwrap();
    // A budget far beyond the test, so only the stop signal can end the thread.
    let (status, out, took) = in_a_child(
        "a_thread_in_a_load_reader_sees_the_stop_and_the_process_exits",
        &dir,
        "time_ms=600000",
        Duration::from_secs(20),
    );
    assert_eq!(status, Some(0), "the child did not exit by itself ({took:?}):\n{out}");
    assert!(out.contains("child done"), "{out}");
    assert!(took < MARGIN * 3, "took {took:?}");
    assert!(written(&dir).is_empty(), "{:?}", written(&dir));
}

// Item 3: one long C call.

#[test]
fn a_backtracking_pattern_is_stopped_by_the_budget() {
    let calls = [
        r#"string.find(("a"):rep(200), ("a-"):rep(6) .. "b")"#,
        r#"pcall(string.match, ("a"):rep(200), ("a*"):rep(6) .. "b")"#,
        r#"local s = ("a"):rep(300); s:gsub(("a-"):rep(8) .. "c", "x")"#,
        r#"for _ in ("a"):rep(200):gmatch(("a-"):rep(6) .. "b") do end"#,
        r#"string.find(("a"):rep(1 << 24), ("a"):rep(1 << 20) .. "b", 1, true)"#,
        r#"string.rep("", math.maxinteger); string.rep("", 1e18, ""); table.move({}, 1, 1 << 50, 2)"#,
        r#"table.insert(setmetatable({}, {__len = function() return 1 << 50 end}), 1, 0)"#,
    ];
    for (i, call) in calls.iter().enumerate() {
        let dir = scratch(&format!("hostile-pattern-{i}"));
        std::fs::write(dir.join("scene.lua"), format!("local a = 1\nlocal b = 2\n{call}\nerror('not stopped')\n"))
            .unwrap();
        let (error, took) = load_in(&dir, one_second_budget(), Duration::from_secs(30));
        let error = error.unwrap_or_else(|| panic!("`{call}` was not stopped"));
        assert!(error.contains("script stopped: exceeded its budget"), "`{call}`: {error}");
        assert!(error.contains("scene.lua:3:"), "`{call}`: {error}");
        assert!(took < Duration::from_secs(1) + MARGIN, "`{call}` took {took:?}");
        assert!(written(&dir).is_empty(), "{:?}", written(&dir));
    }
}

#[test]
fn the_watchdog_ends_a_call_that_cannot_be_interrupted() {
    if ran_as_child() {
        return;
    }
    let dir = scratch("hostile-watchdog");
    // table.sort of a big array without a comparator is one C call that is bounded only by the
    // memory limit; the array is built over several frames so no callback but the sort is long.
    std::fs::write(
        dir.join("scene.lua"),
        "local t, n = {}, 0\nfunction update()\n  if n < 4000000 then\n    for i = n + 1, n + 400000 do t[i] = (i * 7919) % 4000037 end\n    n = n + 400000\n  else\n    table.sort(t)\n  end\nend\n",
    )
    .unwrap();
    let (status, out, took) = in_a_child(
        "the_watchdog_ends_a_call_that_cannot_be_interrupted",
        &dir,
        "time_ms=200,watchdog_ms=200",
        Duration::from_secs(60),
    );
    if status == Some(0) && out.contains("child done") {
        // The machine sorted 4 million numbers within the budget: nothing for the watchdog to do.
        relief_core::test_support::skipped(
            "the_watchdog_ends_a_call_that_cannot_be_interrupted",
            "table.sort finished within 0.4 s",
        );
        return;
    }
    assert_eq!(status, Some(relief_script::WATCHDOG_EXIT_CODE), "({took:?}):\n{out}");
    for w in ["scene.lua:", "script stopped by the watchdog", "past the budget of 0.200 s"] {
        assert!(out.contains(w), "the message does not contain `{w}`:\n{out}");
    }
    assert!(!out.contains("child done"), "{out}");
    assert!(written(&dir).is_empty(), "{:?}", written(&dir));
}

// Item 5: memory outside Lua.

#[test]
fn strings_copied_into_properties_count_against_the_memory_limit() {
    let dir = scratch("hostile-memory-properties");
    std::fs::write(
        dir.join("scene.lua"),
        "local s = string.rep('x', 32 * 1024 * 1024)\nrelief.root.same = s\nrelief.root.same = s .. ''\nfor i = 1, 500 do relief.root['p' .. i] = s end\n",
    )
    .unwrap();
    let world = World::new();
    let start = Instant::now();
    let error = Script::load(dir.join("scene.lua"), world.clone(), ScriptOptions::default()).unwrap_err();
    let took = start.elapsed();
    assert!(matches!(error, ScriptError::Memory { limit: 268_435_456, .. }), "{error:?}");
    let text = error.to_string();
    assert!(text.contains("scene.lua:4:") && text.contains("property `p"), "{text}");
    assert!(took < Duration::from_secs(2) + MARGIN, "took {took:?}");
    let root = world.root();
    let held: Vec<usize> =
        (1..=500).filter(|i| world.get_as::<std::sync::Arc<str>>(root, &format!("p{i}")).is_ok()).collect();
    // 256 MiB less Lua's own copy (32 MiB) and `same` (32 MiB, written twice, counted once) leaves
    // room for five more copies of 32 MiB.
    assert_eq!(held, vec![1, 2, 3, 4, 5], "the properties written before the refusal");
    assert!(written(&dir).is_empty(), "{:?}", written(&dir));
}

#[test]
fn entities_meshes_and_spawn_arguments_count_against_the_memory_limit() {
    let small = ScriptOptions { memory_limit_bytes: 16 * 1024 * 1024, ..ScriptOptions::default() };
    let cases = [
        ("for i = 1, 1e7 do relief.entity{ name = 'e' .. i } end", "a new entity"),
        ("for i = 1, 1000 do relief.mesh.sphere(1, 256, 256) end", "a mesh of"),
        (
            "local s = string.rep('x', 4 * 1024 * 1024)\nfor i = 1, 64 do relief.spawn(function(s) relief.sleep(60) end, s) end",
            "arguments to a new thread",
        ),
        ("for i = 1, 1e7 do relief.material{} end", "a new material"),
    ];
    for (i, (code, what)) in cases.iter().enumerate() {
        let dir = scratch(&format!("hostile-memory-{i}"));
        std::fs::write(dir.join("scene.lua"), format!("local a = 1\n{code}\n")).unwrap();
        let (error, took) = load_in(&dir, small.clone(), Duration::from_secs(30));
        let error = error.unwrap_or_else(|| panic!("`{code}` was not refused"));
        assert!(error.contains("exceeded its memory limit of 16777216 bytes"), "`{code}`: {error}");
        assert!(error.contains(what), "`{code}`: {error}");
        let line = if code.contains('\n') { "scene.lua:3:" } else { "scene.lua:2:" };
        assert!(error.contains(line), "`{code}`: {error}");
        assert!(took < Duration::from_secs(1) + MARGIN, "`{code}` took {took:?}");
    }
}

#[test]
fn removed_properties_and_entities_give_their_memory_back() {
    let small = ScriptOptions { memory_limit_bytes: 16 * 1024 * 1024, ..ScriptOptions::default() };
    let dir = scratch("hostile-memory-credit");
    // 100 rounds of 4 MiB written, overwritten, removed: 400 MiB in all, never more than 8 at once.
    std::fs::write(
        dir.join("scene.lua"),
        "local s = string.rep('x', 4 * 1024 * 1024)\nfor i = 1, 100 do\n  local e = relief.entity{}\n  e.big = s\n  e.big = s\n  relief.root.big = s\n  relief.root.big = nil\n  e:remove()\nend\n",
    )
    .unwrap();
    let (error, _) = load_in(&dir, small, Duration::from_secs(30));
    assert_eq!(error, None);
}
