//! Keeps headless runs from printing a Wayland error that is no error of theirs.
//!
//! Mesa's Vulkan loader installs an implicit layer, `VK_LAYER_MESA_device_select`, that picks the
//! default GPU. When an instance enables `VK_KHR_wayland_surface` (wgpu enables every surface
//! extension the driver has, window or not), the layer asks the Wayland compositor which GPU it
//! draws on by calling `wl_display_connect(NULL)` while it enumerates the devices; on a machine
//! with no `XDG_RUNTIME_DIR` (a headless server, CI) libwayland then prints `error: XDG_RUNTIME_DIR
//! is invalid or not set in the environment.` — once for each of wgpu's two enumerations — and the
//! run goes on to write a correct image. Where there is no runtime directory there is no compositor
//! to ask, so the layer has nothing to find: the program starts itself again with the layer's own
//! off switch, `NODEVICE_SELECT=1`, set (the environment cannot be changed safely in-process).

use std::ffi::OsString;

/// The variable the layer's manifest names as its `disable_environment`.
const LAYER_OFF: &str = "NODEVICE_SELECT";

/// Whether the layer would try Wayland and fail loudly: no runtime directory, no Wayland socket
/// named, and the layer not already switched off.
fn would_probe(runtime_dir: Option<OsString>, wayland_display: Option<OsString>, layer_off: Option<OsString>) -> bool {
    let no_runtime_dir = runtime_dir.is_none_or(|d| !std::path::Path::new(&d).is_dir());
    cfg!(target_os = "linux") && no_runtime_dir && wayland_display.is_none() && layer_off.is_none()
}

/// On a Linux machine without a Wayland runtime directory, replaces this process with itself, the
/// same arguments and `NODEVICE_SELECT=1`; elsewhere, or if that fails, returns and the run goes on
/// (at worst printing libwayland's line).
pub fn restart_without_wayland_probe() {
    if !would_probe(
        std::env::var_os("XDG_RUNTIME_DIR"),
        std::env::var_os("WAYLAND_DISPLAY"),
        std::env::var_os(LAYER_OFF),
    ) {
        return;
    }
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        let Ok(exe) = std::env::current_exe() else { return };
        let mut args = std::env::args_os();
        let arg0 = args.next().unwrap_or_else(|| exe.clone().into_os_string());
        // `exec` returns only when it failed; the error is not the user's, so the run goes on.
        let _ = std::process::Command::new(&exe).arg0(arg0).args(args).env(LAYER_OFF, "1").exec();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_restart_happens_only_where_the_layer_would_probe_wayland_and_fail() {
        let some = |s: &str| Some(OsString::from(s));
        let tmp = std::env::temp_dir().into_os_string();
        assert_eq!(would_probe(None, None, None), cfg!(target_os = "linux"), "headless: restart");
        assert!(!would_probe(Some(tmp.clone()), None, None), "a real runtime directory: the probe is quiet");
        assert_eq!(would_probe(some("/no/such/dir"), None, None), cfg!(target_os = "linux"), "an invalid one");
        assert!(!would_probe(None, some("wayland-0"), None), "a compositor is named: let the layer ask it");
        assert!(!would_probe(None, None, some("1")), "already restarted (or switched off by the user)");
    }
}
