//! Light sources as scene data. The GPU twin (`LightRaw` in `relief-render`) is built from these.

use glam::Vec3;

/// The thesis's equation 21: `1 / (constant + linear·d + quadratic·d²)`.
#[derive(Clone, Copy, Debug, PartialEq)]
/// `d` is the distance to the light in scene units. With the default (1, 0.09, 0.032) a light of
/// colour 1 falls to [`LIGHT_CUTOFF`] at about 88 units.
pub struct Attenuation {
    /// Term independent of distance; 1 keeps the light at full strength at its own position.
    pub constant: f32,
    /// Coefficient of `d`, per scene unit.
    pub linear: f32,
    /// Coefficient of `d²`, per scene unit squared.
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

    /// The fraction of the light left at `distance` scene units. All three terms zero (or a
    /// denominator that is not positive) gives 1 rather than infinite light.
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
    Point {
        /// World space.
        position: Vec3,
        /// Fall-off with distance from `position`.
        attenuation: Attenuation,
    },
    /// Parallel light (the `w = 0` case the thesis cannot express). Not attenuated.
    Directional {
        /// World-space direction the light travels (from the light towards the scene); need not
        /// be normalised, and a zero vector is read as straight down.
        direction: Vec3,
    },
    /// A point light restricted to a cone around `direction`; full intensity inside `inner_angle`,
    /// none outside `outer_angle`, smooth in between.
    Spot {
        /// World space.
        position: Vec3,
        /// World-space axis of the cone, the way the light travels; need not be normalised, and a
        /// zero vector is read as −Z.
        direction: Vec3,
        /// Fall-off with distance from `position`.
        attenuation: Attenuation,
        /// Half-angle of the fully lit core, radians from the axis.
        inner_angle: f32,
        /// Half-angle beyond which nothing is lit, radians from the axis; at least `inner_angle`.
        outer_angle: f32,
    },
}

impl LightKind {
    /// Which kind this is, without its data.
    pub fn light_type(&self) -> LightType {
        match self {
            Self::Point { .. } => LightType::Point,
            Self::Directional { .. } => LightType::Directional,
            Self::Spot { .. } => LightType::Spot,
        }
    }
}

/// A [`LightKind`] by name only: what a light entity's `light_type` property holds (as the string
/// [`LightType::name`] gives), and what scripts write.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LightType {
    /// [`LightKind::Point`], named `"point"`.
    Point,
    /// [`LightKind::Directional`], named `"directional"`.
    Directional,
    /// [`LightKind::Spot`], named `"spot"`.
    Spot,
}

impl LightType {
    /// Every light type, in the order of [`LightType::NAMES`].
    pub const ALL: [Self; 3] = [Self::Point, Self::Directional, Self::Spot];
    /// The names [`LightType::parse`] accepts, for messages.
    pub const NAMES: &'static str = "point, directional, spot";

    /// The lower-case name scripts and the `light_type` property use.
    pub fn name(self) -> &'static str {
        match self {
            Self::Point => "point",
            Self::Directional => "directional",
            Self::Spot => "spot",
        }
    }

    /// The type [`LightType::name`] gives `name` for (exact, case-sensitive); `None` for any other
    /// string.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.name() == name)
    }
}

/// The fraction of a light's full intensity below which it is treated as out of reach: the cut-off
/// that gives every attenuated light a finite range for light culling.
pub const LIGHT_CUTOFF: f32 = 1.0 / 256.0;

/// Smooth window that takes a light's attenuated contribution to exactly zero at `range`:
/// `clamp(1 − (d/range)⁴, 0, 1)²` (as Frostbite and Unreal do). Within the range it changes the
/// light by at most the cut-off's fraction, and it makes culled and unculled images identical.
pub fn range_window(distance: f32, range: f32) -> f32 {
    let x = distance / range;
    let t = (1.0 - x * x * x * x).clamp(0.0, 1.0);
    t * t
}

/// A light source as scene data, in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// What kind of light it is, with its position, direction and fall-off.
    pub kind: LightKind,
    /// Linear RGB, already multiplied by any intensity.
    pub color: Vec3,
    /// The thesis's ambient coefficient: this light adds `ambient · color · albedo` everywhere.
    pub ambient: f32,
    /// Where the light is cut off (with the smooth window), as glTF's `range` sets it; `None`
    /// derives it from the attenuation and [`LIGHT_CUTOFF`].
    pub range: Option<f32>,
}

impl Light {
    /// Distance at which the light falls to [`LIGHT_CUTOFF`] of its brightest channel, or `None`
    /// when it never does (directional lights, and lights without linear or quadratic terms).
    pub fn range(&self) -> Option<f32> {
        if let (Some(r), LightKind::Point { .. } | LightKind::Spot { .. }) = (self.range, self.kind) {
            return Some(r.max(0.0));
        }
        let attenuation = match self.kind {
            LightKind::Directional { .. } => return None,
            LightKind::Point { attenuation, .. } | LightKind::Spot { attenuation, .. } => attenuation,
        };
        let peak = self.color.max_element();
        if peak <= 0.0 {
            return Some(0.0);
        }
        // Solve peak / (c + l·d + q·d²) = cutoff for d ≥ 0.
        let rhs = peak / LIGHT_CUTOFF - attenuation.constant;
        if rhs <= 0.0 {
            return Some(0.0);
        }
        let (l, q) = (attenuation.linear, attenuation.quadratic);
        if q > 0.0 {
            Some((-l + (l * l + 4.0 * q * rhs).sqrt()) / (2.0 * q))
        } else if l > 0.0 {
            Some(rhs / l)
        } else {
            None
        }
    }

    /// A point light at `position` (world space) with linear-RGB `color`, the default
    /// [`Attenuation`], no ambient term and a range derived from the attenuation.
    pub fn point(position: Vec3, color: Vec3) -> Self {
        Self {
            kind: LightKind::Point { position, attenuation: Attenuation::default() },
            color,
            ambient: 0.0,
            range: None,
        }
    }

    /// A directional light travelling along `direction` (world space; normalised here, a zero
    /// vector becomes straight down) with linear-RGB `color` and no ambient term.
    pub fn directional(direction: Vec3, color: Vec3) -> Self {
        Self {
            kind: LightKind::Directional { direction: direction.normalize_or(Vec3::NEG_Y) },
            color,
            ambient: 0.0,
            range: None,
        }
    }

    /// The same light with the ambient coefficient set (see [`Light::ambient`]).
    pub fn with_ambient(mut self, ambient: f32) -> Self {
        self.ambient = ambient;
        self
    }

    /// The same light with its fall-off replaced; a directional light is returned unchanged.
    pub fn with_attenuation(mut self, value: Attenuation) -> Self {
        match &mut self.kind {
            LightKind::Point { attenuation, .. } | LightKind::Spot { attenuation, .. } => *attenuation = value,
            LightKind::Directional { .. } => {}
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_is_where_the_light_falls_to_the_cutoff() {
        let light = Light::point(Vec3::ZERO, Vec3::new(2.0, 1.0, 0.5)).with_attenuation(Attenuation {
            constant: 1.0,
            linear: 0.1,
            quadratic: 0.05,
        });
        let r = light.range().expect("attenuated light has a range");
        let a = Attenuation { constant: 1.0, linear: 0.1, quadratic: 0.05 }.factor(r);
        assert!(
            (2.0 * a - LIGHT_CUTOFF).abs() < 1e-6,
            "at the range the brightest channel is the cut-off: {}",
            2.0 * a
        );
        let linear_only = light.with_attenuation(Attenuation { constant: 1.0, linear: 0.5, quadratic: 0.0 });
        assert!((linear_only.range().unwrap() - (2.0 * 256.0 - 1.0) / 0.5).abs() < 1e-3);
        assert_eq!(light.with_attenuation(Attenuation::NONE).range(), None);
        assert_eq!(Light::directional(Vec3::NEG_Y, Vec3::ONE).range(), None);
        assert_eq!(Light::point(Vec3::ZERO, Vec3::ZERO).range(), Some(0.0));
        let explicit = Light { range: Some(4.5), ..light };
        assert_eq!(explicit.range(), Some(4.5), "glTF's range overrides the cut-off");
        assert_eq!(Light { range: Some(4.5), ..Light::directional(Vec3::NEG_Y, Vec3::ONE) }.range(), None);
    }

    #[test]
    fn light_types_round_trip_through_their_names() {
        for t in LightType::ALL {
            assert_eq!(LightType::parse(t.name()), Some(t));
            assert!(LightType::NAMES.contains(t.name()));
        }
        assert_eq!(LightType::parse("laser"), None);
        assert_eq!(LightType::parse("Point"), None, "names are lower case, as scripts write them");
        assert_eq!(Light::directional(Vec3::NEG_Y, Vec3::ONE).kind.light_type(), LightType::Directional);
    }

    #[test]
    fn window_is_one_near_and_zero_at_the_range() {
        assert_eq!(range_window(0.0, 10.0), 1.0);
        assert_eq!(range_window(10.0, 10.0), 0.0);
        assert_eq!(range_window(12.0, 10.0), 0.0);
        assert!(range_window(2.0, 10.0) > 0.996);
    }
}
