//! The command line's loading bar: the asset manager reports how far its loads have come
//! ([`AssetManager::progress`]), and this draws it on stderr with indicatif.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::{self, JoinHandle};
use std::time::Duration;

use relief_assets::AssetManager;

/// Loading shorter than this shows no bar, so quick loads do not flicker one on stderr.
pub const LOAD_BAR_DELAY: Duration = Duration::from_millis(300);
/// How often the bar reads the manager's progress.
const REFRESH: Duration = Duration::from_millis(50);

/// A bar over the manager's current burst of loads, kept up to date by a thread of its own. It
/// stays hidden until the burst has taken [`LOAD_BAR_DELAY`], and clears itself when the burst is
/// over or when this is dropped.
#[derive(Debug)]
pub struct LoadBar {
    bar: indicatif::ProgressBar,
    stop: Arc<AtomicBool>,
    updater: Option<JoinHandle<()>>,
}

impl LoadBar {
    /// A bar for `manager`'s loads, or `None` when nothing is loading (or no thread could be
    /// started to keep it moving: better none than a frozen one).
    pub fn start(manager: &AssetManager) -> Option<Self> {
        let progress = manager.progress();
        if !progress.is_loading() {
            return None;
        }
        let bar =
            indicatif::ProgressBar::with_draw_target(Some(progress.total), indicatif::ProgressDrawTarget::hidden());
        bar.set_style(
            indicatif::ProgressStyle::with_template("loading assets {bar:30} {pos}/{len} {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        let stop = Arc::new(AtomicBool::new(false));
        let (manager, updater, stopped) = (manager.clone(), bar.clone(), Arc::clone(&stop));
        let spawned = thread::Builder::new().name("relief-load-bar".into()).spawn(move || {
            let mut shown = false;
            loop {
                let progress = manager.progress();
                if stopped.load(Ordering::SeqCst) {
                    return;
                }
                if !progress.is_loading() {
                    updater.finish_and_clear();
                    return;
                }
                if !shown && progress.elapsed >= LOAD_BAR_DELAY {
                    updater.set_draw_target(indicatif::ProgressDrawTarget::stderr());
                    shown = true;
                }
                updater.set_length(progress.total);
                updater.set_position(progress.loaded);
                thread::sleep(REFRESH);
            }
        });
        spawned.ok().map(|updater| Self { bar, stop, updater: Some(updater) })
    }

    /// The indicatif bar drawn.
    #[cfg(test)]
    fn bar(&self) -> &indicatif::ProgressBar {
        &self.bar
    }
}

impl Drop for LoadBar {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(updater) = self.updater.take() {
            // It stops within one refresh; a panic in it has nothing left to clean up.
            let _ = updater.join();
        }
        self.bar.finish_and_clear();
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;
    use std::time::Instant;

    use relief_core::texture::{ColorSpace, Texture};

    use super::*;

    #[test]
    fn a_bar_exists_only_while_loading_and_clears_itself() {
        let loader: relief_assets::manager::TextureLoader = Arc::new(|_: &Path, color_space: ColorSpace| {
            thread::sleep(Duration::from_millis(400));
            Texture::new(1, 1, vec![255; 4], color_space).map_err(|e| e.to_string())
        });
        let manager = AssetManager::builder().texture_loader(loader).build().expect("manager");
        let handle = manager.load_texture("slow.png", ColorSpace::Srgb);
        let bar = LoadBar::start(&manager).expect("a bar while loading");
        assert_eq!(bar.bar().length(), Some(1));
        assert!(handle.wait(Duration::from_secs(10)).ready().is_some());
        let deadline = Instant::now() + Duration::from_secs(5);
        while !bar.bar().is_finished() && Instant::now() < deadline {
            thread::sleep(Duration::from_millis(10));
        }
        assert!(bar.bar().is_finished(), "the updater clears the bar when the queue runs dry");
        assert!(LoadBar::start(&manager).is_none());
    }
}
