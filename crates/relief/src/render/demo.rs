//! The built-in scenes as frame sources: the thesis's cubes with their orbiting light, and the
//! lights room.

use std::borrow::Cow;

use relief_core::demo::{self, DemoOptions, LightsOptions};
use relief_core::scene::Scene;
use relief_core::{LightKind, TangentMethod};
use relief_render::Pipeline;

use super::frames::{Frame, SceneSource};

/// The thesis's Picture 13: built once, its point light moved along the orbit each frame.
#[derive(Debug)]
pub struct Cubes {
    scene: Scene,
}

impl Cubes {
    pub fn new(time: f32, tangents: TangentMethod) -> Self {
        Self { scene: demo::demo_scene(&DemoOptions { time, tangents, ..DemoOptions::default() }) }
    }
}

impl SceneSource for Cubes {
    fn frame(&mut self, _index: u32, t: f32) -> anyhow::Result<Frame<'_>> {
        if let Some(LightKind::Point { position, .. }) = self.scene.lights.first_mut().map(|l| &mut l.kind) {
            *position = demo::light_position(t);
        }
        Ok(Frame { scene: Cow::Borrowed(&self.scene), note: format!("light at t = {t:.3} s") })
    }
}

/// The brick room lit by many moving lights, built anew for each frame's time.
#[derive(Debug)]
pub struct LightsRoom {
    pub lights: u32,
    pub reach: f32,
    /// Only named in the report.
    pub pipeline: Pipeline,
}

impl SceneSource for LightsRoom {
    fn frame(&mut self, _index: u32, t: f32) -> anyhow::Result<Frame<'_>> {
        let lights = self.lights;
        let scene = demo::lights_scene(&LightsOptions { lights, time: t, reach: self.reach });
        Ok(Frame { scene: Cow::Owned(scene), note: format!("{lights} lights, {:?}, t = {t:.3} s", self.pipeline) })
    }
}
