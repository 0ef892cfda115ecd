//! The viewer's panel, help overlay and error banner, as egui code over plain data: what the
//! panel edits are the frame options and the [`Tweaks`]; what it cannot do itself (switching the
//! pipeline, which rebuilds the renderer; choosing a camera) comes back as [`Request`]s.

use std::collections::VecDeque;

use glam::Vec3;
use relief_core::light::LightKind;
use relief_core::material::{ShadingModel, SurfaceDetail};
use relief_core::scene::Scene;
use relief_render::{FrameOptions, NormalPath, Pipeline, ViewMode};

use super::tweaks::{LightSlot, MaterialEdit, Tweaks};

/// Every key and mouse action, for the help overlay (and the README's table, which repeats it).
pub const KEYS: [(&str, &str); 18] = [
    ("left drag", "orbit around the target"),
    ("right or middle drag, shift + left drag", "pan"),
    ("wheel", "zoom (never past the target)"),
    ("F", "frame the whole scene"),
    ("C", "fly mode on/off (W A S D to move, Q E down/up, drag to look)"),
    ("R", "give the camera back to the scene (script or file)"),
    ("P", "screenshot (PNG in --screenshot-dir)"),
    ("F1 or H", "show/hide this help"),
    ("F2", "normal maps on/off"),
    ("F3", "next surface-detail method for height-mapped materials"),
    ("F4", "next debug view (normals, tangents, UV, light heat map, …)"),
    ("F5", "next shading model override"),
    ("F6", "forward / deferred"),
    ("F7", "next camera of the scene"),
    ("F8", "pause/resume time (the script is not updated while paused)"),
    ("Tab", "show/hide the panel"),
    ("drop a file", "open a model (.glb, .gltf, .obj, …) or a scene script (.lua)"),
    ("Esc", "quit"),
];

/// What the panel asks the viewer to do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Request {
    Pipeline(Pipeline),
    Camera(usize),
    ReleaseCamera,
    FrameScene,
}

/// How many frame times the graph shows.
const GRAPH_FRAMES: usize = 240;

#[derive(Debug)]
pub struct PanelState {
    pub shown: bool,
    pub help: bool,
    material: usize,
    times: VecDeque<f32>,
}

impl PanelState {
    pub fn new(shown: bool) -> Self {
        Self { shown, help: false, material: 0, times: VecDeque::with_capacity(GRAPH_FRAMES) }
    }

    /// Records one displayed frame's time, milliseconds.
    pub fn frame_time(&mut self, ms: f32) {
        if self.times.len() == GRAPH_FRAMES {
            self.times.pop_front();
        }
        self.times.push_back(ms);
    }

    fn median_ms(&self) -> f32 {
        let mut t: Vec<f32> = self.times.iter().copied().collect();
        t.sort_by(f32::total_cmp);
        t.get(t.len() / 2).copied().unwrap_or(0.0)
    }
}

/// Counts for the panel, about the frame just drawn.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    pub adapter: String,
    pub size: (u32, u32),
    pub samples: u32,
    pub triangles: u64,
    pub draw_calls: usize,
    pub objects: usize,
    pub lights: usize,
    /// The pipeline that ran, and why it is not the one asked for.
    pub ran: Option<(Pipeline, Option<String>)>,
}

/// What the panel may change.
pub struct Controls<'a> {
    pub options: &'a mut FrameOptions,
    pub tweaks: &'a mut Tweaks,
    pub requests: &'a mut Vec<Request>,
}

/// What the panel shows besides the controls.
pub struct Shown<'a> {
    pub stats: &'a Stats,
    /// The scene as drawn (after the tweaks), and which light each of its lights is.
    pub scene: &'a Scene,
    pub slots: &'a [LightSlot],
    pub cameras: &'a [String],
    pub camera: Option<usize>,
    pub user_camera: bool,
    /// A failed reload or script error, with file and line.
    pub error: Option<&'a str>,
}

pub fn show(ctx: &egui::Context, state: &mut PanelState, c: Controls<'_>, shown: &Shown<'_>) {
    if let Some(error) = shown.error {
        error_banner(ctx, error);
    }
    if state.help {
        help(ctx, &mut state.help);
    }
    if !state.shown {
        return;
    }
    egui::Window::new("Relief")
        .default_pos([8.0, 8.0])
        .default_width(300.0)
        .resizable(true)
        .vscroll(true)
        .show(ctx, |ui| panel(ui, state, c, shown));
}

fn panel(ui: &mut egui::Ui, state: &mut PanelState, c: Controls<'_>, shown: &Shown<'_>) {
    let s = shown.stats;
    let median = state.median_ms();
    ui.label(format!("{} · {}×{} · MSAA {}", s.adapter, s.size.0, s.size.1, s.samples));
    ui.label(format!(
        "{median:.2} ms median ({:.0} fps) · {} triangles · {} draw calls · {} objects · {} lights",
        if median > 0.0 { 1000.0 / median } else { 0.0 },
        s.triangles,
        s.draw_calls,
        s.objects,
        s.lights
    ));
    frame_graph(ui, &state.times);
    if let Some((ran, Some(why))) = &s.ran {
        ui.colored_label(egui::Color32::YELLOW, format!("running {}: {why}", pipeline_name(*ran)));
    }

    egui::CollapsingHeader::new("Rendering").default_open(true).show(ui, |ui| rendering(ui, c.options, c.requests));
    egui::CollapsingHeader::new("Surface detail").default_open(true).show(ui, |ui| surface(ui, c.tweaks));
    egui::CollapsingHeader::new("Camera").default_open(false).show(ui, |ui| camera(ui, shown, c.requests));
    egui::CollapsingHeader::new(format!("Lights ({})", shown.scene.lights.len()))
        .default_open(false)
        .show(ui, |ui| lights(ui, shown, c.tweaks));
    egui::CollapsingHeader::new(format!("Materials ({})", shown.scene.materials.len()))
        .default_open(false)
        .show(ui, |ui| materials(ui, state, shown.scene, c.tweaks));
    ui.separator();
    ui.horizontal(|ui| {
        if ui.button("Help (H)").clicked() {
            state.help = !state.help;
        }
        if ui.button("Hide panel (Tab)").clicked() {
            state.shown = false;
        }
    });
}

fn pipeline_name(p: Pipeline) -> &'static str {
    match p {
        Pipeline::Forward => "forward",
        Pipeline::Deferred => "deferred",
    }
}

fn frame_graph(ui: &mut egui::Ui, times: &VecDeque<f32>) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(ui.available_width(), 48.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, egui::Color32::from_gray(20));
    // The scale grows with the slowest frame but never below 33 ms, so a steady 60 fps sits low.
    let top = times.iter().copied().fold(33.3_f32, f32::max);
    let y = |ms: f32| rect.bottom() - (ms / top).clamp(0.0, 1.0) * rect.height();
    for (ms, colour) in [(16.7, egui::Color32::from_rgb(60, 110, 60)), (33.3, egui::Color32::from_rgb(110, 80, 40))] {
        if ms <= top {
            painter.hline(rect.x_range(), y(ms), egui::Stroke::new(1.0, colour));
        }
    }
    let step = rect.width() / (GRAPH_FRAMES - 1) as f32;
    let points: Vec<egui::Pos2> =
        times.iter().enumerate().map(|(i, &ms)| egui::pos2(rect.left() + i as f32 * step, y(ms))).collect();
    painter.add(egui::Shape::line(points, egui::Stroke::new(1.0, egui::Color32::LIGHT_GREEN)));
    painter.text(
        rect.left_top() + egui::vec2(4.0, 2.0),
        egui::Align2::LEFT_TOP,
        format!("frame time, 0–{top:.0} ms"),
        egui::FontId::proportional(10.0),
        egui::Color32::GRAY,
    );
}

fn rendering(ui: &mut egui::Ui, options: &mut FrameOptions, requests: &mut Vec<Request>) {
    let mut pipeline = options.pipeline;
    egui::ComboBox::from_label("pipeline").selected_text(pipeline_name(pipeline)).show_ui(ui, |ui| {
        ui.selectable_value(&mut pipeline, Pipeline::Forward, "forward");
        ui.selectable_value(&mut pipeline, Pipeline::Deferred, "deferred");
    });
    if pipeline != options.pipeline {
        requests.push(Request::Pipeline(pipeline));
    }
    ui.checkbox(&mut options.culling, "clustered light culling");
    egui::ComboBox::from_label("normal mapping in")
        .selected_text(match options.normal_path {
            NormalPath::TangentSpace => "tangent space",
            NormalPath::WorldSpace => "world space",
        })
        .show_ui(ui, |ui| {
            ui.selectable_value(&mut options.normal_path, NormalPath::TangentSpace, "tangent space");
            ui.selectable_value(&mut options.normal_path, NormalPath::WorldSpace, "world space");
        });
    egui::ComboBox::from_label("shading").selected_text(shading_name(options.shading_override)).show_ui(ui, |ui| {
        for s in SHADING {
            ui.selectable_value(&mut options.shading_override, s, shading_name(s));
        }
    });
    egui::ComboBox::from_label("view").selected_text(view_name(options.view)).show_ui(ui, |ui| {
        for (name, v) in ViewMode::ALL {
            ui.selectable_value(&mut options.view, v, name);
        }
    });
}

/// The shading choices in the order F5 cycles them.
pub const SHADING: [Option<ShadingModel>; 4] =
    [None, Some(ShadingModel::BlinnPhong), Some(ShadingModel::Phong), Some(ShadingModel::Pbr)];

fn shading_name(s: Option<ShadingModel>) -> &'static str {
    match s {
        None => "each material's own",
        Some(ShadingModel::BlinnPhong) => "blinn-phong",
        Some(ShadingModel::Phong) => "phong",
        Some(ShadingModel::Pbr) => "pbr",
    }
}

pub fn view_name(v: ViewMode) -> &'static str {
    ViewMode::ALL.iter().find(|(_, m)| *m == v).map_or("?", |(n, _)| n)
}

fn surface(ui: &mut egui::Ui, tweaks: &mut Tweaks) {
    ui.checkbox(&mut tweaks.normal_maps, "normal maps (F2)");
    let name = tweaks.surface_detail.map_or("each material's own", SurfaceDetail::name);
    egui::ComboBox::from_label("height maps (F3)").selected_text(name).show_ui(ui, |ui| {
        ui.selectable_value(&mut tweaks.surface_detail, None, "each material's own");
        for (name, d) in SurfaceDetail::ALL {
            ui.selectable_value(&mut tweaks.surface_detail, Some(d), name);
        }
    });
}

fn camera(ui: &mut egui::Ui, shown: &Shown<'_>, requests: &mut Vec<Request>) {
    ui.label(if shown.user_camera { "yours (R gives it back)" } else { "the scene's" });
    ui.horizontal(|ui| {
        if ui.button("Frame scene (F)").clicked() {
            requests.push(Request::FrameScene);
        }
        if ui.add_enabled(shown.user_camera, egui::Button::new("Scene's camera (R)")).clicked() {
            requests.push(Request::ReleaseCamera);
        }
    });
    if shown.cameras.is_empty() {
        ui.label("the scene has one camera");
    }
    for (i, name) in shown.cameras.iter().enumerate() {
        if ui.selectable_label(shown.camera == Some(i), name).clicked() {
            requests.push(Request::Camera(i));
        }
    }
}

fn lights(ui: &mut egui::Ui, shown: &Shown<'_>, tweaks: &mut Tweaks) {
    let scene = shown.scene;
    if ui.button("Add a point light at the camera's target").clicked() {
        let reach = (scene.camera.target - scene.camera.position).length().max(1.0) * 2.0;
        tweaks.add_point_light(scene.camera.target + Vec3::new(0.0, reach * 0.25, 0.0), reach);
    }
    let mut remove = None;
    for (n, (light, &slot)) in scene.lights.iter().zip(shown.slots).enumerate() {
        let mut edited = *light;
        ui.push_id(n, |ui| {
            ui.horizontal(|ui| {
                let kind = match edited.kind {
                    LightKind::Point { .. } => "point",
                    LightKind::Directional { .. } => "directional",
                    LightKind::Spot { .. } => "spot",
                };
                let origin = match slot {
                    LightSlot::Source(i) => format!("{kind} {i}"),
                    LightSlot::Added(k) => format!("{kind} (added {k})"),
                };
                ui.label(origin);
                let mut rgb = edited.color.to_array();
                // Colours above 1 (an intensity) are edited as they are; the picker clamps.
                ui.color_edit_button_rgb(&mut rgb);
                edited.color = Vec3::from_array(rgb);
                if ui.small_button("remove").clicked() {
                    remove = Some(slot);
                }
            });
            let v = match &mut edited.kind {
                LightKind::Point { position, .. } | LightKind::Spot { position, .. } => position,
                LightKind::Directional { direction } => direction,
            };
            ui.horizontal(|ui| {
                for (axis, value) in ["x", "y", "z"].into_iter().zip(v.as_mut()) {
                    ui.add(egui::DragValue::new(value).speed(0.05).prefix(format!("{axis} ")));
                }
            });
        });
        if edited != *light {
            tweaks.set_light(slot, edited);
        }
    }
    if let Some(slot) = remove {
        tweaks.remove_light(slot);
    }
}

fn materials(ui: &mut egui::Ui, state: &mut PanelState, scene: &Scene, tweaks: &mut Tweaks) {
    if scene.materials.is_empty() {
        ui.label("no materials");
        return;
    }
    state.material = state.material.min(scene.materials.len() - 1);
    egui::ComboBox::from_label("material").selected_text(format!("{}", state.material)).show_ui(ui, |ui| {
        for i in 0..scene.materials.len() {
            ui.selectable_value(&mut state.material, i, format!("{i}"));
        }
    });
    let i = state.material;
    let Some(m) = scene.materials.get(i) else { return };
    let before = MaterialEdit::of(m);
    let mut e = before;
    let colour = |ui: &mut egui::Ui, label: &str, v: &mut Vec3| {
        ui.horizontal(|ui| {
            let mut rgb = v.to_array();
            ui.color_edit_button_rgb(&mut rgb);
            *v = Vec3::from_array(rgb);
            ui.label(label);
        });
    };
    colour(ui, "diffuse", &mut e.diffuse);
    colour(ui, "specular", &mut e.specular);
    colour(ui, "emissive", &mut e.emissive);
    ui.add(egui::Slider::new(&mut e.shininess, 1.0..=512.0).logarithmic(true).text("shininess"));
    ui.add(egui::Slider::new(&mut e.normal_scale, 0.0..=4.0).text("normal scale"));
    ui.add(egui::Slider::new(&mut e.height_scale, 0.0..=0.5).text("height scale"));
    if m.effective_surface_detail() == SurfaceDetail::Displacement {
        ui.add(
            egui::Slider::new(&mut e.displacement_edge_pixels, 0.0..=16.0).text("displacement edge (px, 0: uniform)"),
        );
    }
    ui.add(egui::Slider::new(&mut e.metallic, 0.0..=1.0).text("metallic (pbr)"));
    ui.add(egui::Slider::new(&mut e.roughness, 0.0..=1.0).text("roughness (pbr)"));
    if e != before {
        tweaks.materials.insert(i, e);
    }
    if tweaks.materials.contains_key(&i) && ui.button("Restore this material").clicked() {
        tweaks.materials.remove(&i);
    }
}

fn help(ctx: &egui::Context, open: &mut bool) {
    egui::Window::new("Keys")
        .open(open)
        .anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0])
        .collapsible(false)
        .resizable(false)
        .show(ctx, |ui| {
            egui::Grid::new("keys").striped(true).show(ui, |ui| {
                for (key, what) in KEYS {
                    ui.strong(key);
                    ui.label(what);
                    ui.end_row();
                }
            });
        });
}

fn error_banner(ctx: &egui::Context, error: &str) {
    egui::Area::new(egui::Id::unique("relief error"))
        .anchor(egui::Align2::LEFT_BOTTOM, [8.0, -8.0])
        .interactable(false)
        .show(ctx, |ui| {
            egui::Frame::popup(ui.style()).fill(egui::Color32::from_rgb(90, 10, 10)).show(ui, |ui| {
                ui.set_max_width(ctx.content_rect().width() - 32.0);
                ui.colored_label(egui::Color32::WHITE, error);
                ui.colored_label(egui::Color32::LIGHT_GRAY, "the last good version keeps running; save to retry");
            });
        });
}
