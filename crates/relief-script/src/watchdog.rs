//! The watchdog: the last line of defence for a call the budgets cannot interrupt.
//!
//! Budgets are checked by the instruction hook and by the engine's own long calls (pattern
//! matching, `relief.sleep`); Lua's C library still has loops no hook sees (`table.sort` of a big
//! array without a comparator, the parser on a big chunk), each bounded by the memory limit but
//! not by the time budget. When [`crate::ScriptOptions::watchdog`] is set, a thread looks at every
//! Lua state of the script; a callback still running `grace` past its time budget is stuck in such
//! a call, and since a Lua state cannot be stopped from another thread, the watchdog ends the
//! process with a message naming the script, the last line the hook saw and what happened. It is
//! off by default: a library must not end its host's process unless the host asks for it (the
//! `relief` program does).

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::thread::JoinHandle;
use std::time::Duration;

use crate::error::Location;
use crate::state::Shared;

/// The exit status of a process the watchdog ended.
pub const WATCHDOG_EXIT_CODE: i32 = 3;

/// How often the watchdog looks.
const PERIOD: Duration = Duration::from_millis(20);

/// The message the watchdog writes before it ends the process.
fn message(location: &Location, budget: Duration, overrun: Duration) -> String {
    format!(
        "{location}: script stopped by the watchdog: one call ran {:.3} s past the budget of {:.3} s of wall time in one callback without returning to Lua, where a budget could stop it; {location} is the last line the script was seen running. A call that cannot be interrupted can only be ended with the program (exit status {WATCHDOG_EXIT_CODE})",
        overrun.as_secs_f64(),
        budget.as_secs_f64()
    )
}

/// Starts the watchdog thread of `shared`; it ends once `shared.ended` is set.
pub(crate) fn start(shared: Arc<Shared>, grace: Duration) -> std::io::Result<JoinHandle<()>> {
    std::thread::Builder::new().name("relief-script-watchdog".into()).spawn(move || {
        while !shared.ended.load(Ordering::SeqCst) {
            std::thread::sleep(PERIOD);
            let budgets: Vec<_> = {
                let mut list = shared.budgets.lock().unwrap_or_else(|e| e.into_inner());
                list.retain(|b| b.strong_count() > 0);
                list.iter().filter_map(std::sync::Weak::upgrade).collect()
            };
            for budget in budgets {
                let Some(overrun) = budget.overrun() else { continue };
                if overrun < grace {
                    continue;
                }
                let location =
                    budget.last_seen().unwrap_or_else(|| Location { file: shared.chunk_file.clone(), line: 0 });
                eprintln!("relief: error: {}", message(&location, budget.time(), overrun));
                std::process::exit(WATCHDOG_EXIT_CODE);
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_message_says_where_and_what_happened() {
        let text = message(
            &Location { file: "scene.lua".into(), line: 7 },
            Duration::from_secs(2),
            Duration::from_millis(1500),
        );
        assert!(text.starts_with("scene.lua:7: script stopped by the watchdog"), "{text}");
        assert!(text.contains("1.500 s past the budget of 2.000 s"), "{text}");
        assert!(text.contains("exit status 3"), "{text}");
    }
}
