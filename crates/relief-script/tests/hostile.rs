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

/// Runs the printing script when started by `print_is_marked_and_capped` (it checks this process's
/// real stdout); does nothing otherwise.
#[test]
fn print_child() {
    let Some(dir) = std::env::var_os(PRINT_CHILD) else { return };
    let dir = Path::new(&dir);
    Script::load(dir.join("scene.lua"), World::new(), ScriptOptions::default()).unwrap();
}

#[test]
fn print_is_marked_and_capped() {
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
        .args(["print_child", "--exact", "--nocapture", "--test-threads=1"])
        .env(PRINT_CHILD, &dir)
        .output()
        .unwrap();
    let took = start.elapsed();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "the child failed:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(took < Duration::from_secs(2) + MARGIN, "took {took:?}");
    let lines: Vec<&str> = stdout.lines().filter(|l| l.starts_with("[scene.lua] ")).collect();
    // libtest writes `test print_child ... ` before the child's output, on the same line.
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

fn texture_refusal(test: &str, name: &str, make: impl FnOnce(&Path) -> bool) {
    let dir = scratch(test);
    std::fs::write(dir.join("scene.lua"), format!("local a = 1\nlocal t = relief.texture.load('{name}')\n")).unwrap();
    if !make(&dir.join(name)) {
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
    texture_refusal("hostile-fifo", "pipe.png", |path| match std::process::Command::new("mkfifo").arg(path).status() {
        Ok(s) if s.success() => true,
        other => {
            relief_core::test_support::skipped(
                "texture_load_refuses_a_fifo_without_blocking",
                &format!("mkfifo is not available ({other:?})"),
            );
            false
        }
    });
}

#[test]
fn texture_load_refuses_a_folder() {
    texture_refusal("hostile-folder", "folder.png", |path| std::fs::create_dir(path).is_ok());
}

#[test]
fn texture_load_refuses_an_oversized_file() {
    // Sparse: the size is what is checked, and nothing is read.
    texture_refusal("hostile-huge", "huge.png", |path| {
        let f = std::fs::File::create(path).unwrap();
        f.set_len(relief_assets::MAX_FILE_BYTES + 1).unwrap();
        true
    });
}
