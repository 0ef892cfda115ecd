//! Hot reload by polling modification times: of the script, and of every file it read (textures,
//! models, shaders), so saving any of them re-runs it. No watcher thread or dependency, and a save
//! is seen within one poll interval.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

/// How often the file is looked at.
const POLL: Duration = Duration::from_millis(250);

#[derive(Debug)]
pub struct Watch {
    path: PathBuf,
    seen: Option<SystemTime>,
    /// The files the script read, with the time each was last seen changed.
    others: Vec<(PathBuf, Option<SystemTime>)>,
    next_poll: Instant,
}

fn modified(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

impl Watch {
    pub fn new(path: &Path) -> Self {
        Self { path: path.to_path_buf(), seen: modified(path), others: Vec::new(), next_poll: Instant::now() + POLL }
    }

    /// Also watches `files` (replacing the last list), as they are now.
    pub fn also(&mut self, files: Vec<PathBuf>) {
        self.others =
            files.into_iter().filter(|f| *f != self.path).map(|f| (modified(&f), f)).map(|(t, f)| (f, t)).collect();
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// True once for each change of the modification time seen at a poll after `now`'s interval;
    /// a file being replaced (briefly missing) is not a change until it is back.
    pub fn changed(&mut self, now: Instant) -> bool {
        if now < self.next_poll {
            return false;
        }
        self.next_poll = now + POLL;
        let mut changed = see(&self.path, &mut self.seen);
        for (path, seen) in &mut self.others {
            // Every file is looked at, so one save is not reported again at the next poll.
            changed |= see(path, seen);
        }
        changed
    }
}

/// Whether `path` has a modification time other than `seen`, which it then becomes.
fn see(path: &Path, seen: &mut Option<SystemTime>) -> bool {
    match modified(path) {
        Some(t) if Some(t) != *seen => {
            *seen = Some(t);
            true
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn a_save_is_seen_once() {
        let dir = std::env::temp_dir().join(format!("relief-watch-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("scene.lua");
        std::fs::write(&file, "a").unwrap();
        let mut w = Watch::new(&file);
        let later = Instant::now() + POLL * 2;
        assert!(!w.changed(later));
        let f = std::fs::File::options().write(true).open(&file).unwrap();
        f.set_modified(SystemTime::now() + Duration::from_secs(5)).unwrap();
        assert!(!w.changed(Instant::now()), "before the poll interval");
        assert!(w.changed(later + POLL * 2));
        assert!(!w.changed(later + POLL * 4));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_save_of_a_file_the_script_read_is_seen_once() {
        let dir = std::env::temp_dir().join(format!("relief-watch-also-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (script, shader) = (dir.join("scene.lua"), dir.join("water.wgsl"));
        std::fs::write(&script, "a").unwrap();
        std::fs::write(&shader, "b").unwrap();
        let mut w = Watch::new(&script);
        w.also(vec![shader.clone(), script.clone()]);
        let mut at = Instant::now() + POLL * 2;
        assert!(!w.changed(at));
        let f = std::fs::File::options().write(true).open(&shader).unwrap();
        f.set_modified(SystemTime::now() + Duration::from_secs(5)).unwrap();
        at += POLL * 2;
        assert!(w.changed(at), "the shader's save is seen");
        at += POLL * 2;
        assert!(!w.changed(at), "once");
        w.also(Vec::new());
        let f = std::fs::File::options().write(true).open(&shader).unwrap();
        f.set_modified(SystemTime::now() + Duration::from_secs(10)).unwrap();
        at += POLL * 2;
        assert!(!w.changed(at), "a file no longer read is not watched");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
