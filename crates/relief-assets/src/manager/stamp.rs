//! What a file looked like when it was read, so that a later poll can tell it changed on disk.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// What a file looked like when it was read; a difference means it changed on disk.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct FileStamp {
    modified: Option<SystemTime>,
    len: u64,
}

/// One file an asset was made from and how it looked when it was read (`None`: it could not be
/// stat'ed, typically because it does not exist yet).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct Watched {
    pub path: PathBuf,
    stamp: Option<FileStamp>,
}

impl Watched {
    /// `path` as it is now.
    pub fn now(path: &Path) -> Self {
        Self { path: path.to_path_buf(), stamp: file_stamp(path) }
    }

    /// Whether the file looks different now.
    pub fn changed(&self) -> bool {
        file_stamp(&self.path) != self.stamp
    }
}

fn file_stamp(path: &Path) -> Option<FileStamp> {
    let metadata = std::fs::metadata(path).ok()?;
    Some(FileStamp { modified: metadata.modified().ok(), len: metadata.len() })
}
