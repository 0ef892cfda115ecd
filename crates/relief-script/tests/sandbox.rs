//! The sandbox holds: each escape is refused with a message that names the feature and the line,
//! runaway scripts are stopped by their budgets, and bad scripts report file and line.

#![allow(clippy::unwrap_used)]

mod common;

use std::time::{Duration, Instant};

use common::{failure, run, run_with, scratch, small_budget};
use relief_core::world::World;
use relief_script::{BudgetKind, Script, ScriptError, ScriptOptions};

#[test]
fn every_escape_is_refused_with_a_clear_message() {
    let cases: &[(&str, &[&str])] = &[
        ("io.open('/etc/passwd')", &["io.open is not available in Relief scripts", "relief.texture.load"]),
        ("io.write('x')", &["io.write is not available in Relief scripts"]),
        ("os.execute('true')", &["os.execute is not available in Relief scripts"]),
        ("os.remove('scene.lua')", &["os.remove is not available"]),
        ("os.exit(1)", &["os.exit is not available"]),
        ("os.getenv('HOME')", &["os.getenv is not available"]),
        ("require('socket')", &["require is not available in Relief scripts"]),
        ("package.loadlib('x.so', 'f')", &["package.loadlib is not available"]),
        ("dofile('other.lua')", &["dofile is not available"]),
        ("loadfile('other.lua')", &["loadfile is not available"]),
        ("debug.getinfo(1)", &["debug.getinfo is not available"]),
        ("debug.sethook()", &["debug.sethook is not available"]),
        ("string.dump(function() end)", &["string.dump is not available"]),
        ("local s = 'x'; s:dump()", &["string.dump is not available"]),
        ("collectgarbage('stop')", &["collectgarbage(\"stop\") is not available"]),
        ("collectgarbage()", &["collectgarbage(\"collect\") is not available"]),
        ("load('\\27Lua\\84\\0', 'x', 'b')", &["load with mode \"b\" is not available"]),
        ("load('\\27LuaT\\0')", &["load of a binary chunk is not available"]),
    ];
    let mut failures = Vec::new();
    for (i, (code, words)) in cases.iter().enumerate() {
        // Line 3, so the test also checks the line is the caller's.
        let source = format!("local a = 1\nlocal b = 2\n{code}\n");
        let (_, result) = run_with(&format!("escape-{i}"), &source, small_budget());
        let text = match result {
            Ok(_) => {
                failures.push(format!("`{code}` was allowed"));
                continue;
            }
            Err(e) => e.to_string(),
        };
        for w in words.iter().copied().chain(["scene.lua:3:"]) {
            if !text.contains(w) {
                failures.push(format!("`{code}`: message does not contain `{w}`: {text}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn what_scripts_may_use_still_works() {
    let (world, script) = run(
        "allowed",
        r#"
        local t0 = os.clock(); local now = os.time(); local d = os.date("%Y")
        assert(type(t0) == "number" and type(now) == "number" and #d == 4)
        assert(collectgarbage("count") > 0)
        local f = assert(load("return 1 + 2"))
        assert(f() == 3)
        local ok, err = pcall(error, "caught")
        assert(not ok and err:find("caught"))
        local co = coroutine.wrap(function() coroutine.yield(5) end)
        assert(co() == 5)
        assert(string.format("%d", 7) == "7" and table.concat({1, 2}, ",") == "1,2" and math.floor(2.5) == 2)
        relief.root.all_ok = true
        "#,
    );
    let script = script.unwrap();
    assert_eq!(world.get_as::<bool>(world.root(), "all_ok"), Ok(true));
    drop(script);
}

#[test]
fn an_infinite_loop_is_stopped_within_the_budget() {
    let start = Instant::now();
    let (e, text) = failure("loop", "local x = 0\nwhile true do\n  x = x + 1\nend\n");
    assert!(start.elapsed() < Duration::from_secs(5), "took {:?}", start.elapsed());
    assert!(matches!(e, ScriptError::Budget { budget: BudgetKind::Instructions(200_000), .. }), "{e:?}");
    assert!(text.contains("script stopped: exceeded its budget of 200000 instructions"), "{text}");
    let line = e.location().unwrap().line;
    assert!(text.contains("scene.lua:") && (2..=4).contains(&line), "names file and a line of the loop: {text}");
}

#[test]
fn a_budget_stop_cannot_be_swallowed_by_pcall() {
    let start = Instant::now();
    let (e, text) = failure("pcall-loop", "while true do\n  pcall(function() while true do end end)\nend\n");
    assert!(start.elapsed() < Duration::from_secs(5), "took {:?}", start.elapsed());
    assert!(matches!(e, ScriptError::Budget { .. }), "{text}");
}

#[test]
fn the_wall_time_budget_stops_slow_callbacks() {
    let options = ScriptOptions {
        instructions_per_callback: u64::MAX / 2,
        time_per_callback: Duration::from_millis(200),
        ..ScriptOptions::default()
    };
    let start = Instant::now();
    let (_, result) = run_with("time", "local s = 0\nwhile true do s = s + 1 end\n", options);
    let e = result.unwrap_err();
    assert!(start.elapsed() < Duration::from_secs(3), "took {:?}", start.elapsed());
    assert!(matches!(e, ScriptError::Budget { budget: BudgetKind::Time(200), .. }), "{e:?}");
    assert!(e.to_string().contains("scene.lua:2: script stopped: exceeded its budget of 0.200 s"), "{e}");
}

#[test]
fn update_gets_its_own_budget_and_is_stopped_too() {
    let (_, script) = run_with(
        "update-loop",
        "function update(dt, t)\n  if t > 0.5 then\n    while true do end\n  end\nend\n",
        small_budget(),
    );
    let mut script = script.unwrap();
    for i in 0..5 {
        script.update(0.1, i as f32 * 0.1).unwrap();
    }
    let e = script.update(0.1, 1.0).unwrap_err();
    assert!(e.to_string().contains("scene.lua:3: script stopped"), "{e}");
}

#[test]
fn runaway_allocation_hits_the_memory_limit() {
    let (e, text) = failure(
        "memory",
        "local t = {}\nlocal i = 0\nwhile true do\n  i = i + 1\n  t[i] = string.rep('x', 1000) .. i\nend\n",
    );
    assert!(matches!(e, ScriptError::Memory { limit: 16777216, .. }), "{e:?}");
    assert!(
        text.contains("scene.lua") && text.contains("exceeded its memory limit of 16777216 bytes (16 MiB)"),
        "{text}"
    );
}

#[test]
fn syntax_errors_report_file_and_line() {
    let (e, text) = failure("syntax", "local a = 1\n\nlocal b = = 2\n");
    assert!(matches!(e, ScriptError::Syntax { .. }), "{e:?}");
    assert!(text.contains("scene.lua:3:"), "{text}");
    assert_eq!(e.location().map(|l| l.line), Some(3));
}

#[test]
fn runtime_errors_report_file_and_line() {
    let (_, text) = failure("runtime", "local a = 1\nerror('boom')\n");
    assert!(text.contains("scene.lua:2: boom"), "{text}");
    let (_, text) = failure("nil-call", "local a = nil\n\na.b()\n");
    assert!(text.contains("scene.lua:3:") && text.contains("attempt to index"), "{text}");
    let (_, text) = failure("bad-arg", "\nlocal v = vec3('a', 2, 3)\n");
    assert!(text.contains("scene.lua:2:") && text.contains("vec3"), "{text}");
    let (_, text) = failure("unknown-field", "local v = vec3(1, 2, 3)\nv.position = 3\n");
    assert!(text.contains("scene.lua:2: a vec3 has no field `position` to set"), "{text}");
    let (_, text) = failure("bad-method-arg", "local v = vec3(1, 2, 3)\n\nlocal d = v:dot(5)\n");
    assert!(text.contains("scene.lua:3:"), "{text}");
}

#[test]
fn type_mismatches_are_lua_errors_with_the_line() {
    let (_, text) =
        failure("mismatch", "local lamp = relief.point_light{}\nlamp.color = rgb(1, 1, 1)\nlamp.color = 'red'\n");
    assert!(text.contains("scene.lua:3:") && text.contains("`color`") && text.contains("string"), "{text}");
    let (_, text) = failure("mismatch-2", "local e = relief.entity{}\ne.position = 5\n");
    assert!(text.contains("scene.lua:2:") && text.contains("vec3"), "{text}");
    let (_, text) = failure("typo", "relief.point_light{ colour = rgb(1, 0, 0) }\n");
    assert!(text.contains("scene.lua:1:") && text.contains("unknown field `colour`"), "{text}");
}

#[test]
fn texture_paths_outside_the_folder_are_refused() {
    let base = scratch("texture-paths");
    let inner = base.join("scene");
    std::fs::create_dir_all(&inner).unwrap();
    let image = image::RgbaImage::from_pixel(2, 2, image::Rgba([200, 10, 10, 255]));
    image.save(base.join("outside.png")).unwrap();
    image.save(inner.join("inside.png")).unwrap();
    let script = |source: &str, allowed: Vec<std::path::PathBuf>| {
        let path = inner.join("scene.lua");
        std::fs::write(&path, source).unwrap();
        Script::load(&path, World::new(), ScriptOptions { allowed_paths: allowed, ..ScriptOptions::default() })
    };
    let ok = script("local t = relief.texture.load('inside.png')\nassert(tostring(t):find('texture'))\n", vec![]);
    assert!(ok.is_ok(), "{:?}", ok.err());
    for path in ["../outside.png", base.join("outside.png").to_str().unwrap(), "../scene/../outside.png"] {
        let e = script(&format!("\nrelief.texture.load('{path}')\n"), vec![]).unwrap_err().to_string();
        assert!(e.contains("scene.lua:2:") && e.contains("outside the folders this script may read"), "{path}: {e}");
        assert!(e.contains("--allow-path"), "{e}");
    }
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(base.join("outside.png"), inner.join("sneaky.png")).unwrap();
        let e = script("relief.texture.load('sneaky.png')\n", vec![]).unwrap_err().to_string();
        assert!(e.contains("outside the folders"), "a symlink out is refused: {e}");
    }
    let allowed = script("relief.texture.load('../outside.png')\n", vec![base.clone()]);
    assert!(allowed.is_ok(), "--allow-path opens the folder: {:?}", allowed.err());
    let e = script("relief.texture.load('missing.png')\n", vec![]).unwrap_err().to_string();
    assert!(e.contains("cannot open `missing.png`"), "{e}");
    let _ = std::fs::remove_dir_all(&base);
}

/// `relief.shader.load` reads WGSL from the script's folder only, and every file a loader read is
/// listed for a host to watch.
#[test]
fn shaders_load_from_the_folder_and_every_file_read_is_listed() {
    let base = scratch("shader-load");
    let inner = base.join("scene");
    std::fs::create_dir_all(&inner).unwrap();
    let wgsl = "fn custom_shade(color: vec4<f32>, c: CustomInput) -> vec4<f32> { return color * 0.5; }\n";
    std::fs::write(inner.join("half.wgsl"), wgsl).unwrap();
    std::fs::write(base.join("outside.wgsl"), wgsl).unwrap();
    image::RgbaImage::from_pixel(2, 2, image::Rgba([9, 9, 9, 255])).save(inner.join("grey.png")).unwrap();
    std::fs::write(inner.join("not-text.wgsl"), [0xff, 0xfe, 0x00]).unwrap();
    let script = |source: &str| {
        let path = inner.join("scene.lua");
        std::fs::write(&path, source).unwrap();
        Script::load(&path, World::new(), ScriptOptions::default())
    };
    let ok = script(
        "local s = relief.shader.load('half.wgsl')\n\
         assert(s:find('custom_shade'), s)\n\
         local m = relief.material{ shader = s, diffuse_texture = relief.texture.load('grey.png') }\n\
         assert(m.shader == s)\n",
    )
    .unwrap();
    let read: Vec<String> =
        ok.files_read().iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(read, ["half.wgsl", "grey.png"]);
    assert!(ok.files_read().iter().all(|p| p.is_absolute()), "{:?}", ok.files_read());

    let e = script("\nrelief.shader.load('../outside.wgsl')\n").unwrap_err().to_string();
    assert!(e.contains("scene.lua:2:") && e.contains("outside the folders this script may read"), "{e}");
    let e = script("relief.shader.load('missing.wgsl')\n").unwrap_err().to_string();
    assert!(e.contains("relief.shader.load(\"missing.wgsl\")") && e.contains("cannot open"), "{e}");
    let e = script("relief.shader.load('not-text.wgsl')\n").unwrap_err().to_string();
    assert!(e.contains("not UTF-8"), "{e}");
    let e = script("relief.shader.load(3)\n").unwrap_err().to_string();
    assert!(e.contains("needs a path (a string), not a number"), "{e}");
    let _ = std::fs::remove_dir_all(&base);
}
