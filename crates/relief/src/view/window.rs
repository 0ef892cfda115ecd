//! What opening a window takes: the libraries winit loads at run time, a first size that fits the
//! screen, and the GPU on the window — an instance that knows the display (the GL backend creates
//! its EGL display from it), a surface, and an adapter that can present to it, tried per backend in
//! the order `--backend` gives.

use std::sync::Arc;

use anyhow::{Context, bail};
use relief_render::{BackendChoice, GpuContext, SurfaceTarget};
use winit::dpi::PhysicalSize;
use winit::event_loop::ActiveEventLoop;
use winit::window::Window;

fn candidates(choice: BackendChoice) -> &'static [wgpu::Backends] {
    match choice {
        BackendChoice::Auto => &[wgpu::Backends::VULKAN, wgpu::Backends::GL],
        BackendChoice::Gl => &[wgpu::Backends::GL],
        BackendChoice::Vulkan => &[wgpu::Backends::VULKAN],
    }
}

/// The device and the window's target.
pub fn open(
    event_loop: &ActiveEventLoop,
    window: &Arc<Window>,
    choice: BackendChoice,
    samples: u32,
    vsync: bool,
) -> anyhow::Result<(GpuContext, SurfaceTarget)> {
    let mut tried = Vec::new();
    for &backends in candidates(choice) {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends,
            display: Some(Box::new(event_loop.owned_display_handle())),
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let surface = match instance.create_surface(Arc::clone(window)) {
            Ok(s) => s,
            Err(e) => {
                tried.push(format!("{backends:?}: no surface: {e}"));
                continue;
            }
        };
        let options = wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: Some(&surface),
            apply_limit_buckets: false,
        };
        let adapter = match pollster::block_on(instance.request_adapter(&options)) {
            Ok(a) => a,
            Err(e) => {
                tried.push(format!("{backends:?}: {e}"));
                continue;
            }
        };
        let ctx = GpuContext::from_adapter(instance, adapter)?;
        let size = window.inner_size();
        let target = SurfaceTarget::new(&ctx, surface, size.width, size.height, samples, vsync)
            .with_context(|| format!("--msaa {samples} on a {}×{} window", size.width, size.height))?;
        return Ok((ctx, target));
    }
    bail!("no GPU adapter can draw to this window ({}); try --backend gl or --backend vulkan", tried.join("; "))
}

/// The window's size when `--width` and `--height` are not given, if the screen has room.
const DEFAULT_SIZE: (u32, u32) = (1920, 1080);

/// The share of the screen's width and height a window of the default size may take, leaving
/// room for the window's frame and the desktop's bars.
const SCREEN_SHARE: f64 = 0.9;

/// The window's first size: the sides given, and the others from [`DEFAULT_SIZE`] shrunk (keeping
/// its shape) to fit [`SCREEN_SHARE`] of `screen` where one is known.
pub fn first_size((width, height): (Option<u32>, Option<u32>), screen: Option<PhysicalSize<u32>>) -> PhysicalSize<u32> {
    let (w, h) = DEFAULT_SIZE;
    let scale = screen.map_or(1.0, |s| {
        let fit = |side: u32, default: u32| SCREEN_SHARE * f64::from(side) / f64::from(default);
        fit(s.width, w).min(fit(s.height, h)).min(1.0)
    });
    let fitted = |default: u32| ((f64::from(default) * scale).round() as u32).max(1);
    PhysicalSize::new(width.unwrap_or_else(|| fitted(w)), height.unwrap_or_else(|| fitted(h)))
}

/// The library winit reads the keyboard's layout through on X11, loaded when the event loop is
/// made, and the Debian and Ubuntu package that has it.
#[cfg(target_os = "linux")]
const XKBCOMMON_X11: (&str, &str) = ("libxkbcommon-x11.so.0", "libxkbcommon-x11-0");

/// Fails, naming the package to install, where a library winit loads at run time is missing:
/// winit itself panics inside the event loop's creation. The probe is winit's own loader (the
/// same crate, the same sonames, the same cached handle), so it cannot disagree with it.
pub fn check_libraries() -> anyhow::Result<()> {
    #[cfg(target_os = "linux")]
    if xkbcommon_dl::x11::xkbcommon_x11_option().is_none() {
        let (soname, package) = XKBCOMMON_X11;
        bail!(
            "cannot open a window: {soname} could not be loaded (winit reads the keyboard through it); install \
             the package {package} (`apt-get install {package}` on Debian and Ubuntu)"
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_size_fits_the_screen_and_given_sides_stay() {
        let small = Some(PhysicalSize::new(1280, 800));
        assert_eq!(first_size((None, None), small), PhysicalSize::new(1152, 648));
        assert_eq!(first_size((None, None), Some(PhysicalSize::new(3840, 2160))), PhysicalSize::new(1920, 1080));
        assert_eq!(first_size((None, None), None), PhysicalSize::new(1920, 1080));
        // A tall screen: the width decides.
        assert_eq!(first_size((None, None), Some(PhysicalSize::new(800, 1280))), PhysicalSize::new(720, 405));
        assert_eq!(first_size((Some(2000), Some(1500)), small), PhysicalSize::new(2000, 1500));
        assert_eq!(first_size((Some(640), None), small), PhysicalSize::new(640, 648));
    }
}
