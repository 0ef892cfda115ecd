//! Helpers for the script tests: scripts written to a scratch folder of their own.

#![allow(dead_code, clippy::unwrap_used)]

use std::path::PathBuf;
use std::time::Duration;

use relief_core::world::World;
use relief_script::{Script, ScriptError, ScriptOptions};

/// A fresh folder for one test, so parallel tests cannot see each other's files.
pub fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("relief-script-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `source` to `scene.lua` in a scratch folder and loads it.
pub fn run_with(test: &str, source: &str, options: ScriptOptions) -> (World, Result<Script, ScriptError>) {
    let dir = scratch(test);
    let path = dir.join("scene.lua");
    std::fs::write(&path, source).unwrap();
    let world = World::new();
    let script = Script::load(&path, world.clone(), options);
    (world, script)
}

pub fn run(test: &str, source: &str) -> (World, Result<Script, ScriptError>) {
    run_with(test, source, ScriptOptions::default())
}

pub fn small_budget() -> ScriptOptions {
    ScriptOptions {
        instructions_per_callback: 200_000,
        time_per_callback: Duration::from_secs(5),
        memory_limit_bytes: 16 * 1024 * 1024,
        ..ScriptOptions::default()
    }
}

/// The error a script must fail with, as text.
pub fn failure(test: &str, source: &str) -> (ScriptError, String) {
    let (_, result) = run_with(test, source, small_budget());
    match result {
        Ok(_) => panic!("script was expected to fail:\n{source}"),
        Err(e) => {
            let text = e.to_string();
            (e, text)
        }
    }
}
