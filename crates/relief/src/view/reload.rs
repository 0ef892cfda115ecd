//! Hot reload by polling a file's modification time: no watcher thread or dependency, and a save
//! is seen within one poll interval.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

/// How often the file is looked at.
const POLL: Duration = Duration::from_millis(250);

#[derive(Debug)]
pub struct Watch {
    path: PathBuf,
    seen: Option<SystemTime>,
    next_poll: Instant,
}

fn modified(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

impl Watch {
    pub fn new(path: &Path) -> Self {
        Self { path: path.to_path_buf(), seen: modified(path), next_poll: Instant::now() + POLL }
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
        match modified(&self.path) {
            Some(t) if Some(t) != self.seen => {
                self.seen = Some(t);
                true
            }
            _ => false,
        }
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
}
