//! `relief bench`: one module per suite, chosen by `--suite`. The suites share the options
//! ([`args`]) and the statistics ([`stats`]), and nothing else.

mod args;
mod label;
mod lights;
pub mod memory;
mod models;
mod normal_mapping;
mod stats;
mod surface_detail;

pub use args::BenchArgs;
use args::Suite;

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    match args.suite {
        Suite::NormalMapping => normal_mapping::run(args),
        Suite::Lights => lights::run(args),
        Suite::Models => models::run(args),
        Suite::SurfaceDetail => surface_detail::run(args),
    }
}
