//! Light sources as scene data. The GPU twin (`LightRaw` in `relief-render`) is built from these.

use glam::Vec3;

/// The thesis's equation 21: `1 / (constant + linear·d + quadratic·d²)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attenuation {
    pub constant: f32,
    pub linear: f32,
    pub quadratic: f32,
}

impl Default for Attenuation {
    fn default() -> Self {
        Self { constant: 1.0, linear: 0.09, quadratic: 0.032 }
    }
}

impl Attenuation {
    /// No fall-off at all: used by tests that want the bare reflection terms.
    pub const NONE: Self = Self { constant: 1.0, linear: 0.0, quadratic: 0.0 };

    pub fn factor(&self, distance: f32) -> f32 {
        let denominator = self.constant + self.linear * distance + self.quadratic * distance * distance;
        // A user may set all three terms to zero; infinite light is never what they meant.
        if denominator > f32::EPSILON { 1.0 / denominator } else { 1.0 }
    }
}

/// The closed set of light kinds the shaders understand.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// Emits in all directions from `position` (the thesis's only kind, `position.w = 1`).
    Point { position: Vec3, attenuation: Attenuation },
    /// Parallel light; `direction` is where the light travels (the `w = 0` case the thesis cannot
    /// express). Not attenuated.
    Directional { direction: Vec3 },
    /// A point light restricted to a cone around `direction`; full intensity inside `inner_angle`,
    /// none outside `outer_angle` (half-angles, radians), smooth in between.
    Spot { position: Vec3, direction: Vec3, attenuation: Attenuation, inner_angle: f32, outer_angle: f32 },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    /// Linear RGB, already multiplied by any intensity.
    pub color: Vec3,
    /// The thesis's ambient coefficient: this light adds `ambient · color · albedo` everywhere.
    pub ambient: f32,
}

impl Light {
    pub fn point(position: Vec3, color: Vec3) -> Self {
        Self { kind: LightKind::Point { position, attenuation: Attenuation::default() }, color, ambient: 0.0 }
    }

    pub fn directional(direction: Vec3, color: Vec3) -> Self {
        Self { kind: LightKind::Directional { direction: direction.normalize_or(Vec3::NEG_Y) }, color, ambient: 0.0 }
    }

    pub fn with_ambient(mut self, ambient: f32) -> Self {
        self.ambient = ambient;
        self
    }

    pub fn with_attenuation(mut self, value: Attenuation) -> Self {
        match &mut self.kind {
            LightKind::Point { attenuation, .. } | LightKind::Spot { attenuation, .. } => *attenuation = value,
            LightKind::Directional { .. } => {}
        }
        self
    }
}
