//! `relief`: the command-line program. `render` draws a built-in demo, a model file or a Lua scene
//! script to PNGs; `view` shows one in a window, live; `bench` measures frame and load times;
//! `texture` runs the texture tools; `bake` bakes a detailed mesh into maps for a simpler one.
//!
//! The modules depend one way: `gpu` (the options every command shares, and opening the device)
//! and `progress` (the loading bar, drawn from the asset manager's progress) at the bottom; `bench`
//! on `gpu` (its options in `bench::args`), `texture` and `bake` (on nothing but the libraries);
//! `cli` (the command line) on those; `render` on `cli`, `gpu` and `progress`; `view` (the window)
//! on `render`'s scene sources; `quiet` (the headless restart that keeps Mesa's Vulkan layer from
//! probing Wayland) on nothing; this file on all.

mod bake;
mod bench;
mod cli;
mod gpu;
mod progress;
mod quiet;
mod render;
mod texture;
mod view;

use std::process::ExitCode;

use clap::Parser;

use cli::{Cli, Command};

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Offscreen commands only: a window belongs to a display server, whose GPU the layer should ask.
    if !matches!(cli.command, Command::View(_)) {
        quiet::restart_without_wayland_probe();
    }
    let result = match &cli.command {
        Command::Render(args) => render::run(args),
        Command::View(args) => view::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Texture(args) => texture::run(args),
        Command::Bake(args) => bake::run(args),
    };
    bench::memory::report_own_peak_if_asked();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("relief: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
