//! CPU mirrors of the shading equations that `relief-render`'s WGSL evaluates, term by term, so the
//! thesis's worked examples and analytic invariants can be tested without a GPU and the GPU image can be
//! compared pixel by pixel with them. Any change here must be made in `lighting.wgsl` too.
//!
//! All colours are linear RGB. Vectors are unit length and in one common space (world or tangent);
//! `l` points from the surface to the light, `v` from the surface to the camera.

use glam::{Mat3, Vec3, Vec4};

use crate::colour::srgb_to_linear;
use crate::texture::{ColorSpace, Texture, Wrap};
use crate::{Light, LightKind, Material, ShadingModel};

/// Equation 16: `coefficient · light ⊙ surface` (the material's ambient colour tints it).
pub fn ambient(light_color: Vec3, albedo: Vec3, material_ambient: Vec3, coefficient: f32) -> Vec3 {
    coefficient * light_color * albedo * material_ambient
}

/// Equation 17: `max(0, n·l) · light ⊙ surface`.
pub fn diffuse(n: Vec3, l: Vec3, light_color: Vec3, albedo: Vec3) -> Vec3 {
    n.dot(l).max(0.0) * light_color * albedo
}

/// Equation 18's coefficient: `max(0, v·r)^shininess` with `r` the mirror of the incoming ray.
/// Zero when the light is behind the surface, so no highlight leaks through it.
pub fn specular_coefficient_phong(n: Vec3, l: Vec3, v: Vec3, shininess: f32) -> f32 {
    if n.dot(l) <= 0.0 {
        return 0.0;
    }
    let r = reflect(-l, n);
    pow_positive(v.dot(r), shininess)
}

/// Equation 19's coefficient: `max(0, n·h)^shininess`, `h = normalize(v + l)`.
pub fn specular_coefficient_blinn_phong(n: Vec3, l: Vec3, v: Vec3, shininess: f32) -> f32 {
    if n.dot(l) <= 0.0 {
        return 0.0;
    }
    let h = (v + l).normalize_or_zero();
    pow_positive(n.dot(h), shininess)
}

/// `max(0, x)^e`, defined as 0 at x ≤ 0 so GPUs (which compute pow as exp2(e·log2 x)) agree.
pub fn pow_positive(x: f32, e: f32) -> f32 {
    if x <= 0.0 { 0.0 } else { x.powf(e) }
}

/// GLSL/WGSL `reflect`: `i − 2 (n·i) n`.
pub fn reflect(i: Vec3, n: Vec3) -> Vec3 {
    i - 2.0 * n.dot(i) * n
}

/// Equation 22 inverted, plus the material's scale and convention: a texel in 0..1 becomes a unit
/// tangent-space normal. `green_down` flips Y for DirectX-convention maps.
pub fn decode_tangent_normal(texel: Vec3, scale: f32, green_down: bool) -> Vec3 {
    let mut n = texel * 2.0 - Vec3::ONE;
    if green_down {
        n.y = -n.y;
    }
    n.x *= scale;
    n.y *= scale;
    n.normalize_or(Vec3::Z)
}

/// A two-channel map's texel (x, y in 0..1, as BC5 stores them) decoded as the WGSL's
/// `decode_tangent_normal` with `two_channel` does: x and y to −1..1 first, then
/// z = √(saturate(1 − x² − y²)), then the convention and the scale. The clamp keeps filtered or
/// quantised texels whose x² + y² passes 1 from making a NaN (they lie in the surface's plane).
pub fn decode_two_channel_normal(texel: glam::Vec2, scale: f32, green_down: bool) -> Vec3 {
    let xy = texel * 2.0 - glam::Vec2::ONE;
    let z = (1.0 - xy.length_squared()).clamp(0.0, 1.0).sqrt();
    decode_tangent_normal(Vec3::new(texel.x, texel.y, z * 0.5 + 0.5), scale, green_down)
}

/// The orthonormal tangent-to-world basis (equation 24, corrected): `t` is Gram–Schmidt
/// orthogonalised against `n`, and the bitangent is `cross(n, t) · w`, so mirrored UVs keep their
/// relief the right way round. Columns are (T, B, N).
pub fn tbn(n: Vec3, tangent: Vec4) -> Mat3 {
    let n = n.normalize_or(Vec3::Z);
    let t = tangent.truncate();
    let t = (t - n * n.dot(t)).normalize_or(n.any_orthonormal_vector());
    let w = if tangent.w < 0.0 { -1.0 } else { 1.0 };
    let b = n.cross(t) * w;
    Mat3::from_cols(t, b, n)
}

/// Spot cone factor: 1 inside the inner half-angle, 0 outside the outer, smoothstep between.
pub fn spot_factor(cos_angle: f32, cos_inner: f32, cos_outer: f32) -> f32 {
    smoothstep(cos_outer, cos_inner, cos_angle)
}

/// WGSL `smoothstep`, with a hard step when the edges meet.
pub fn smoothstep(edge0: f32, edge1: f32, x: f32) -> f32 {
    if edge1 <= edge0 {
        return if x >= edge0 { 1.0 } else { 0.0 };
    }
    let t = ((x - edge0) / (edge1 - edge0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Blinn-Phong exponent with the lobe width of a GGX lobe of perceptual `roughness` (α = r²):
/// `2/α² − 2`, clamped to 1..4096. Used when a metallic-roughness material is drawn with
/// Blinn-Phong or Phong.
pub fn roughness_to_shininess(roughness: f32) -> f32 {
    let a = (roughness * roughness).max(1e-3);
    (2.0 / (a * a) - 2.0).clamp(1.0, 4096.0)
}

/// Inverse of [`roughness_to_shininess`]: the perceptual roughness whose GGX lobe matches a
/// Blinn-Phong exponent, for Blinn-Phong materials drawn with the PBR model.
pub fn shininess_to_roughness(shininess: f32) -> f32 {
    (2.0 / (shininess.max(0.0) + 2.0)).sqrt().sqrt().clamp(0.03, 1.0)
}

/// The parameters one reflection model needs at a surface point, after converting a material
/// authored for another model (the conversions are documented in `docs/lighting.md`):
/// - metallic-roughness → Blinn-Phong/Phong: diffuse = base × (1 − metallic), specular =
///   lerp(0.04, base, metallic), shininess = [`roughness_to_shininess`];
/// - Blinn-Phong/Phong → PBR: base = diffuse, metallic = 0, roughness = [`shininess_to_roughness`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceParams {
    /// Diffuse colour (Blinn-Phong, Phong) or base colour (PBR), linear.
    pub albedo: Vec3,
    /// Linear RGB highlight colour (Blinn-Phong, Phong).
    pub specular: Vec3,
    /// The Blinn-Phong/Phong exponent.
    pub shininess: f32,
    /// 0..1 (PBR).
    pub metallic: f32,
    /// Perceptual roughness, 0..1 (PBR).
    pub roughness: f32,
}

/// `albedo` is the textured diffuse/base colour; `authored` the model the material was made for.
pub fn surface_params(material: &Material, albedo: Vec3, model: ShadingModel) -> SurfaceParams {
    let authored_pbr = material.shading == ShadingModel::Pbr;
    let (metallic, roughness) = (material.metallic.clamp(0.0, 1.0), material.roughness.clamp(0.0, 1.0));
    match (model, authored_pbr) {
        (ShadingModel::Pbr, true) => {
            SurfaceParams { albedo, specular: Vec3::ZERO, shininess: 0.0, metallic, roughness }
        }
        (ShadingModel::Pbr, false) => SurfaceParams {
            albedo,
            specular: Vec3::ZERO,
            shininess: 0.0,
            metallic: 0.0,
            roughness: shininess_to_roughness(material.shininess),
        },
        (_, true) => SurfaceParams {
            albedo: albedo * (1.0 - metallic),
            specular: Vec3::splat(0.04).lerp(albedo, metallic),
            shininess: roughness_to_shininess(roughness),
            metallic,
            roughness,
        },
        (_, false) => SurfaceParams {
            albedo,
            specular: material.specular,
            shininess: material.shininess,
            metallic: 0.0,
            roughness: 0.0,
        },
    }
}

/// The colour the ambient term lights. Under PBR ambient stands for a uniform environment, which a
/// surface reflects as its diffuse colour plus its specular F0, so metals are not black where no
/// light reaches.
pub fn ambient_albedo(model: ShadingModel, p: &SurfaceParams) -> Vec3 {
    match model {
        ShadingModel::Pbr => p.albedo * (1.0 - p.metallic) + Vec3::splat(0.04).lerp(p.albedo, p.metallic),
        ShadingModel::BlinnPhong | ShadingModel::Phong => p.albedo,
    }
}

/// The GGX normal distribution for α = roughness².
pub fn ggx_distribution(n_dot_h: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let d = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    a2 / (std::f32::consts::PI * d * d)
}

/// Height-correlated Smith visibility, `G / (4 |n·l| |n·v|)`, as glTF's appendix B has it.
pub fn smith_visibility(n_dot_l: f32, n_dot_v: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let gv = n_dot_l * (n_dot_v * n_dot_v * (1.0 - a2) + a2).sqrt();
    let gl = n_dot_v * (n_dot_l * n_dot_l * (1.0 - a2) + a2).sqrt();
    let sum = gv + gl;
    if sum > 0.0 { 0.5 / sum } else { 0.0 }
}

/// Schlick's Fresnel.
pub fn fresnel_schlick(f0: Vec3, v_dot_h: f32) -> Vec3 {
    f0 + (Vec3::ONE - f0) * (1.0 - v_dot_h.clamp(0.0, 1.0)).powi(5)
}

/// Cook-Torrance diffuse and specular for one light of `light_color` (glTF appendix B). Light
/// colours are scaled by π so that a white Lambertian surface lit head-on reflects exactly the
/// light's colour, as it does under Blinn-Phong; the two models then agree on diffuse brightness.
pub fn pbr_terms(n: Vec3, l: Vec3, v: Vec3, p: &SurfaceParams, light_color: Vec3) -> (Vec3, Vec3) {
    let n_dot_l = n.dot(l);
    if n_dot_l <= 0.0 {
        return (Vec3::ZERO, Vec3::ZERO);
    }
    let n_dot_v = n.dot(v).abs().max(1e-4);
    let h = (v + l).normalize_or_zero();
    let alpha = (p.roughness * p.roughness).max(1e-3);
    let f0 = Vec3::splat(0.04).lerp(p.albedo, p.metallic);
    let f = fresnel_schlick(f0, v.dot(h));
    let c_diff = p.albedo * (1.0 - p.metallic);
    let diffuse = (Vec3::ONE - f) * c_diff * light_color * n_dot_l;
    let specular = std::f32::consts::PI
        * f
        * ggx_distribution(n.dot(h).max(0.0), alpha)
        * smith_visibility(n_dot_l, n_dot_v, alpha)
        * light_color
        * n_dot_l;
    (diffuse, specular)
}

/// What one surface point looks like to the lighting code.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// World space.
    pub position: Vec3,
    /// Shading normal (after normal mapping), unit.
    pub normal: Vec3,
    /// Linear RGB from the diffuse texture times the material's diffuse colour.
    pub albedo: Vec3,
}

/// The per-term sums of equation 20 over all lights, kept apart for the debug views.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Shaded {
    /// Σ over lights of ambient coefficient × light colour × ambient albedo × material ambient.
    pub ambient: Vec3,
    /// Σ of the attenuated diffuse terms.
    pub diffuse: Vec3,
    /// Σ of the attenuated specular terms.
    pub specular: Vec3,
    /// The material's emission, once (not per light).
    pub emissive: Vec3,
}

impl Shaded {
    /// Equation 20: the final colour.
    pub fn color(&self) -> Vec3 {
        self.emissive + self.ambient + self.diffuse + self.specular
    }
}

/// Direction to the light (unit), and the attenuation × cone factor, for a surface at `position`.
pub fn light_incidence(light: &Light, position: Vec3) -> (Vec3, f32) {
    match light.kind {
        LightKind::Point { position: p, attenuation } => {
            let to_light = p - position;
            let d = to_light.length();
            (to_light.normalize_or_zero(), attenuation.factor(d) * window(light, d))
        }
        LightKind::Directional { direction } => (-direction.normalize_or_zero(), 1.0),
        LightKind::Spot { position: p, direction, attenuation, inner_angle, outer_angle } => {
            let to_light = p - position;
            let d = to_light.length();
            let l = to_light.normalize_or_zero();
            let cone = spot_factor((-l).dot(direction.normalize_or_zero()), inner_angle.cos(), outer_angle.cos());
            (l, attenuation.factor(d) * cone * window(light, d))
        }
    }
}

/// The range window of an attenuated light at distance `d` (1 for lights without a range).
fn window(light: &Light, d: f32) -> f32 {
    light.range().map_or(1.0, |r| crate::light::range_window(d, r))
}

/// Equations 16–21 for every light: `Σ ambient + att · (diffuse + specular)`, plus emission,
/// seen from `eye`, the camera's eye as a homogeneous point ([`Camera::eye`](crate::Camera::eye)).
pub fn shade(surface: &Surface, material: &Material, model: ShadingModel, eye: Vec4, lights: &[Light]) -> Shaded {
    let v = (eye.truncate() - surface.position * eye.w).normalize_or_zero();
    let n = surface.normal;
    let p = surface_params(material, surface.albedo, model);
    let mut out = Shaded { emissive: material.emissive, ..Shaded::default() };
    for light in lights {
        let (l, factor) = light_incidence(light, surface.position);
        out.ambient += ambient(light.color, ambient_albedo(model, &p), material.ambient, light.ambient);
        match model {
            ShadingModel::Pbr => {
                let (d, s) = pbr_terms(n, l, v, &p, light.color);
                out.diffuse += factor * d;
                out.specular += factor * s;
            }
            ShadingModel::BlinnPhong | ShadingModel::Phong => {
                out.diffuse += factor * diffuse(n, l, light.color, p.albedo);
                let s = if model == ShadingModel::Phong {
                    specular_coefficient_phong(n, l, v, p.shininess)
                } else {
                    specular_coefficient_blinn_phong(n, l, v, p.shininess)
                };
                out.specular += factor * s * p.specular * light.color;
            }
        }
    }
    out
}

/// Octahedral encoding of a unit vector into [-1, 1]² (Cigolle et al., "A Survey of Efficient
/// Representations for Independent Unit Vectors", JCGT 2014): the G-buffer's normal format. The
/// WGSL twin is `oct_encode` in relief-render's `shader/normals.wgsl`.
pub fn oct_encode(n: Vec3) -> glam::Vec2 {
    let p = glam::Vec2::new(n.x, n.y) / (n.x.abs() + n.y.abs() + n.z.abs());
    if n.z >= 0.0 { p } else { oct_wrap(p) }
}

fn oct_wrap(v: glam::Vec2) -> glam::Vec2 {
    let sign = |x: f32| if x >= 0.0 { 1.0 } else { -1.0 };
    glam::Vec2::new((1.0 - v.y.abs()) * sign(v.x), (1.0 - v.x.abs()) * sign(v.y))
}

/// Inverse of [`oct_encode`].
pub fn oct_decode(e: glam::Vec2) -> Vec3 {
    let mut n = Vec3::new(e.x, e.y, 1.0 - e.x.abs() - e.y.abs());
    let t = (-n.z).max(0.0);
    n.x += if n.x >= 0.0 { -t } else { t };
    n.y += if n.y >= 0.0 { -t } else { t };
    n.normalize()
}

/// Rounds to the nearest IEEE half float (normal range), as a 16-bit float render target stores.
pub fn quantize_f16(x: f32) -> f32 {
    let bits = x.to_bits();
    // Keep 10 of the 23 mantissa bits, rounding to nearest (ties away, close enough for a bound).
    f32::from_bits((bits + 0x1000) & !0x1fff)
}

fn texel_linear(texture: &Texture, x: u32, y: u32) -> Vec4 {
    let [r, g, b, a] = texture.texel(x, y).map(|c| c as f32 / 255.0);
    match texture.color_space {
        ColorSpace::Srgb => Vec4::new(srgb_to_linear(r), srgb_to_linear(g), srgb_to_linear(b), a),
        ColorSpace::Linear => Vec4::new(r, g, b, a),
    }
}

fn wrap_index(i: i64, size: u32, wrap: Wrap) -> u32 {
    let n = size as i64;
    match wrap {
        Wrap::Repeat => i.rem_euclid(n) as u32,
        Wrap::ClampToEdge => i.clamp(0, n - 1) as u32,
        Wrap::MirroredRepeat => {
            let period = i.rem_euclid(2 * n);
            (if period < n { period } else { 2 * n - 1 - period }) as u32
        }
    }
}

/// What a nearest-filtering sampler returns at `uv` (decoded to linear for sRGB textures).
pub fn sample_nearest(texture: &Texture, uv: glam::Vec2) -> Vec4 {
    let x = (uv.x * texture.width as f32).floor() as i64;
    let y = (uv.y * texture.height as f32).floor() as i64;
    texel_linear(texture, wrap_index(x, texture.width, texture.wrap_u), wrap_index(y, texture.height, texture.wrap_v))
}

/// What a bilinear sampler returns at `uv` from mip level 0; sRGB texels are decoded before
/// filtering, as GPUs do.
pub fn sample_bilinear(texture: &Texture, uv: glam::Vec2) -> Vec4 {
    let fx = uv.x * texture.width as f32 - 0.5;
    let fy = uv.y * texture.height as f32 - 0.5;
    let (x0, y0) = (fx.floor(), fy.floor());
    let (tx, ty) = (fx - x0, fy - y0);
    let (x0, y0) = (x0 as i64, y0 as i64);
    let at = |x: i64, y: i64| {
        texel_linear(
            texture,
            wrap_index(x, texture.width, texture.wrap_u),
            wrap_index(y, texture.height, texture.wrap_v),
        )
    };
    let top = at(x0, y0).lerp(at(x0 + 1, y0), tx);
    let bottom = at(x0, y0 + 1).lerp(at(x0 + 1, y0 + 1), tx);
    top.lerp(bottom, ty)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::Attenuation;
    use glam::Vec3Swizzles;

    const RED: Vec3 = Vec3::new(1.0, 0.0, 0.0);

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).abs().max_element() < 1e-6
    }

    #[test]
    fn each_axis_wraps_by_its_own_mode() {
        // 2×2 texels with distinct red levels; row 0 is 0 and 1, row 1 is 2 and 3 (×60).
        let rgba8 = (0..4u8).flat_map(|i| [i * 60, 0, 0, 255]).collect();
        let mut t = Texture::new(2, 2, rgba8, ColorSpace::Linear).unwrap();
        t.wrap_u = Wrap::ClampToEdge;
        t.wrap_v = Wrap::Repeat;
        let red = |t: &Texture, u: f32, v: f32| (sample_nearest(t, glam::Vec2::new(u, v)).x * 255.0).round() as u8;
        // u = 1.75 clamps to the last column; v = 1.25 repeats to row 0.
        assert_eq!(red(&t, 1.75, 1.25), 60);
        // v = -0.25 repeats to row 1; u = -3 clamps to column 0.
        assert_eq!(red(&t, -3.0, -0.25), 120);
        t.wrap_v = Wrap::MirroredRepeat;
        // Mirrored: v in 1..2 runs backwards, so 1.25 reads row 1.
        assert_eq!(red(&t, 0.25, 1.25), 120);
        t.wrap_u = Wrap::Repeat;
        assert_eq!(red(&t, 1.25, 0.25), 0);
    }

    #[test]
    fn equation_14_white_light_on_red_reflects_red() {
        // Head-on light: the diffuse term is the component-wise product of equation 14.
        assert_eq!(diffuse(Vec3::Z, Vec3::Z, Vec3::ONE, RED), Vec3::new(1.0, 0.0, 0.0));
    }

    #[test]
    fn equation_15_cyan_light_on_red_reflects_nothing() {
        assert_eq!(diffuse(Vec3::Z, Vec3::Z, Vec3::new(0.0, 1.0, 1.0), RED), Vec3::ZERO);
    }

    #[test]
    fn equation_16_ambient_point_one_gives_dim_red() {
        assert!(close(ambient(Vec3::ONE, RED, Vec3::ONE, 0.1), Vec3::new(0.1, 0.0, 0.0)));
    }

    #[test]
    fn equation_17_diffuse_follows_the_cosine_and_never_goes_negative() {
        let l45 = Vec3::new(0.0, 1.0, 1.0).normalize();
        assert!((diffuse(Vec3::Z, l45, Vec3::ONE, Vec3::ONE).x - 0.70710677).abs() < 1e-6);
        let l120 = Vec3::new(0.0, (120f32).to_radians().sin(), (120f32).to_radians().cos());
        assert_eq!(diffuse(Vec3::Z, l120, Vec3::ONE, Vec3::ONE), Vec3::ZERO);
    }

    #[test]
    fn phong_and_blinn_phong_peak_at_the_mirror_direction() {
        let l = Vec3::new(1.0, 0.0, 1.0).normalize();
        let v = Vec3::new(-1.0, 0.0, 1.0).normalize();
        assert!((specular_coefficient_phong(Vec3::Z, l, v, 16.0) - 1.0).abs() < 1e-6);
        assert!((specular_coefficient_blinn_phong(Vec3::Z, l, v, 16.0) - 1.0).abs() < 1e-6);
        // Off the mirror direction: Phong's angle is twice Blinn's, so its lobe falls faster.
        let v2 = Vec3::new(-0.5, 0.0, 1.0).normalize();
        let phong = specular_coefficient_phong(Vec3::Z, l, v2, 16.0);
        let blinn = specular_coefficient_blinn_phong(Vec3::Z, l, v2, 16.0);
        assert!(phong < blinn && phong > 0.0, "phong {phong} blinn {blinn}");
        // Exact: v·r = cos(45° − atan(0.5)) for Phong.
        let angle = 45f32.to_radians() - 0.5f32.atan();
        assert!((phong - angle.cos().powf(16.0)).abs() < 1e-5);
    }

    #[test]
    fn equation_21_attenuation() {
        let a = Attenuation { constant: 1.0, linear: 0.5, quadratic: 0.25 };
        assert_eq!(a.factor(0.0), 1.0);
        assert!((a.factor(2.0) - 1.0 / 3.0).abs() < 1e-7);
        assert_eq!(Attenuation { constant: 0.0, linear: 0.0, quadratic: 0.0 }.factor(3.0), 1.0);
    }

    #[test]
    fn final_colour_is_ambient_plus_attenuated_diffuse_and_specular() {
        let material = Material { diffuse: Vec3::ONE, specular: Vec3::ONE, shininess: 8.0, ..Material::default() };
        let light = Light {
            kind: LightKind::Point {
                position: Vec3::new(0.0, 0.0, 2.0),
                attenuation: Attenuation { constant: 1.0, linear: 0.5, quadratic: 0.0 },
            },
            color: Vec3::ONE,
            ambient: 0.1,
            range: None,
        };
        let surface = Surface { position: Vec3::ZERO, normal: Vec3::Z, albedo: RED };
        let out = shade(&surface, &material, ShadingModel::BlinnPhong, Vec3::new(0.0, 0.0, 4.0).extend(1.0), &[light]);
        // d = 2: att = 1/2; head-on diffuse = red; camera on the normal: specular coefficient 1.
        assert!(close(out.ambient, Vec3::new(0.1, 0.0, 0.0)));
        assert!(close(out.diffuse, Vec3::new(0.5, 0.0, 0.0)));
        assert!(close(out.specular, Vec3::splat(0.5)));
        assert!(close(out.color(), Vec3::new(1.1, 0.5, 0.5)));
    }

    #[test]
    fn light_behind_the_surface_gives_ambient_only() {
        let material = Material { specular: Vec3::ONE, ..Material::default() };
        let surface = Surface { position: Vec3::ZERO, normal: Vec3::Z, albedo: Vec3::ONE };
        let light = Light::point(Vec3::new(0.3, 0.0, -1.0), Vec3::ONE).with_ambient(0.2);
        for model in [ShadingModel::BlinnPhong, ShadingModel::Phong] {
            let out = shade(&surface, &material, model, Vec3::new(0.0, 0.0, -3.0).extend(1.0), &[light]);
            assert_eq!(out.diffuse, Vec3::ZERO);
            assert_eq!(out.specular, Vec3::ZERO);
            assert!(close(out.color(), Vec3::splat(0.2)));
        }
    }

    #[test]
    fn no_negative_light_over_a_sweep_of_directions() {
        let material = Material { specular: Vec3::ONE, shininess: 3.0, ..Material::default() };
        for i in 0..40 {
            for j in 0..40 {
                let theta = i as f32 / 39.0 * std::f32::consts::PI;
                let phi = j as f32 / 39.0 * std::f32::consts::TAU;
                let dir = Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
                let surface = Surface { position: Vec3::ZERO, normal: Vec3::Z, albedo: Vec3::ONE };
                let light = Light::point(dir * 2.0, Vec3::ONE);
                let out = shade(&surface, &material, ShadingModel::Phong, (-dir.yzx() * 3.0).extend(1.0), &[light]);
                assert!(out.color().min_element() >= 0.0, "{:?}", out);
            }
        }
    }

    #[test]
    fn flat_normal_map_reproduces_the_geometric_normal() {
        let flat = decode_tangent_normal(Vec3::new(0.5, 0.5, 1.0), 1.0, false);
        assert!(close(flat, Vec3::Z));
        let n = Vec3::new(0.3, -0.4, 0.8).normalize();
        let t = Vec4::new(0.7, 0.2, 0.1, -1.0);
        assert!(close(tbn(n, t) * flat, n));
    }

    #[test]
    fn tbn_is_orthonormal_and_honours_handedness() {
        let basis = tbn(Vec3::Z, Vec4::new(1.0, 0.0, 0.2, 1.0));
        assert!(close(basis.x_axis, Vec3::X));
        assert!(close(basis.y_axis, Vec3::Y));
        assert!(close(basis.z_axis, Vec3::Z));
        let mirrored = tbn(Vec3::Z, Vec4::new(-1.0, 0.0, 0.0, -1.0));
        assert!(close(mirrored.y_axis, Vec3::Y), "mirrored UVs keep the bitangent up the image");
        assert!((basis.determinant() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn normal_decode_applies_scale_and_directx_flip() {
        let texel = Vec3::new(0.5, 0.75, 0.9);
        let gl = decode_tangent_normal(texel, 1.0, false);
        let dx = decode_tangent_normal(texel, 1.0, true);
        assert!(gl.y > 0.0 && (dx.y + gl.y).abs() < 1e-6);
        let flattened = decode_tangent_normal(texel, 0.0, false);
        assert!(close(flattened, Vec3::Z));
    }

    #[test]
    fn octahedral_normals_round_trip_within_1e3_at_half_precision() {
        let mut worst = 0.0f32;
        for i in 0..200 {
            for j in 0..400 {
                let theta = (i as f32 + 0.5) / 200.0 * std::f32::consts::PI;
                let phi = j as f32 / 400.0 * std::f32::consts::TAU;
                let n = Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
                let e = oct_encode(n);
                assert!(e.abs().max_element() <= 1.0 + 1e-6);
                let exact = oct_decode(e);
                assert!((exact - n).abs().max_element() < 1e-5, "lossless before quantising: {n} → {exact}");
                let stored = glam::Vec2::new(quantize_f16(e.x), quantize_f16(e.y));
                worst = worst.max((oct_decode(stored) - n).abs().max_element());
            }
        }
        // The poles and axes, where the fold and the signs meet.
        for n in [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z] {
            assert!((oct_decode(oct_encode(n)) - n).length() < 1e-6, "{n}");
        }
        assert!(worst < 1e-3, "worst component error {worst}");
    }

    #[test]
    fn ggx_is_normalised_over_the_hemisphere() {
        // ∫ D(h) (n·h) dω = 1 for every roughness: the distribution conserves microfacet area.
        for roughness in [0.2f32, 0.5, 0.9] {
            let alpha = roughness * roughness;
            let (steps_t, steps_p) = (2000, 16);
            let mut sum = 0.0f64;
            for i in 0..steps_t {
                let theta = (i as f32 + 0.5) / steps_t as f32 * std::f32::consts::FRAC_PI_2;
                let d_omega = theta.sin() * (std::f32::consts::FRAC_PI_2 / steps_t as f32) * std::f32::consts::TAU;
                sum += (ggx_distribution(theta.cos(), alpha) * theta.cos() * d_omega) as f64 / steps_p as f64
                    * steps_p as f64;
            }
            assert!((sum - 1.0).abs() < 0.01, "roughness {roughness}: ∫ D cosθ dω = {sum}");
        }
    }

    #[test]
    fn pbr_fresnel_metals_and_the_light_behind() {
        let dielectric =
            SurfaceParams { albedo: Vec3::ONE, specular: Vec3::ZERO, shininess: 0.0, metallic: 0.0, roughness: 0.5 };
        // Head-on: F = F0 = 0.04, so the diffuse is 96 % of the Lambertian colour.
        let (d, _) = pbr_terms(Vec3::Z, Vec3::Z, Vec3::Z, &dielectric, Vec3::ONE);
        assert!((d.x - 0.96).abs() < 1e-5, "{d}");
        let metal = SurfaceParams { metallic: 1.0, albedo: Vec3::new(1.0, 0.8, 0.3), ..dielectric };
        let (d, s) = pbr_terms(Vec3::Z, Vec3::Z, Vec3::Z, &metal, Vec3::ONE);
        assert_eq!(d, Vec3::ZERO, "metals have no diffuse");
        assert!(s.y < s.x && s.z < s.y, "a gold-coloured metal reflects gold: {s}");
        let (d, s) = pbr_terms(Vec3::Z, Vec3::new(0.0, 0.3, -1.0).normalize(), Vec3::Z, &metal, Vec3::ONE);
        assert_eq!((d, s), (Vec3::ZERO, Vec3::ZERO), "light behind the surface adds nothing");
    }

    #[test]
    fn model_conversions_round_trip() {
        for r in [0.2f32, 0.3, 0.6, 0.8] {
            let back = shininess_to_roughness(roughness_to_shininess(r));
            assert!((back - r).abs() < 1e-3, "{r} → {back}");
        }
        let gold = Material { shading: ShadingModel::Pbr, metallic: 1.0, roughness: 0.4, ..Material::default() };
        let base = Vec3::new(1.0, 0.8, 0.3);
        let as_blinn = surface_params(&gold, base, ShadingModel::BlinnPhong);
        assert_eq!(as_blinn.albedo, Vec3::ZERO);
        assert_eq!(as_blinn.specular, base);
        assert!((as_blinn.shininess - roughness_to_shininess(0.4)).abs() < 1e-4);
        let plastic = Material { shininess: 64.0, ..Material::default() };
        let as_pbr = surface_params(&plastic, Vec3::ONE, ShadingModel::Pbr);
        assert_eq!(as_pbr.metallic, 0.0);
        assert!((as_pbr.roughness - shininess_to_roughness(64.0)).abs() < 1e-6);
    }

    #[test]
    fn an_explicit_range_ends_the_light_there() {
        let material = Material::default();
        let surface = Surface { position: Vec3::ZERO, normal: Vec3::Z, albedo: Vec3::ONE };
        let far = Light { range: Some(1.0), ..Light::point(Vec3::new(0.0, 0.0, 1.5), Vec3::ONE) };
        let near = Light { range: Some(2.0), ..far };
        assert_eq!(
            shade(&surface, &material, ShadingModel::Pbr, Vec4::new(0.0, 0.0, 1.0, 1.0), &[far]).diffuse,
            Vec3::ZERO
        );
        assert!(shade(&surface, &material, ShadingModel::Pbr, Vec4::new(0.0, 0.0, 1.0, 1.0), &[near]).diffuse.x > 0.0);
    }

    #[test]
    fn spot_cone_is_smooth_between_the_angles() {
        assert_eq!(spot_factor(1.0, 0.9, 0.8), 1.0);
        assert_eq!(spot_factor(0.7, 0.9, 0.8), 0.0);
        assert!((spot_factor(0.85, 0.9, 0.8) - 0.5).abs() < 1e-5);
    }

    #[test]
    fn two_channel_normals_rebuild_z_after_the_decode_and_clamp_outside_the_disc() {
        let n = Vec3::new(0.36, -0.48, 0.8);
        let texel = n * 0.5 + Vec3::splat(0.5);
        let rg = decode_two_channel_normal(texel.truncate(), 1.0, false);
        assert!((rg - n).length() < 1e-6, "{rg}");
        assert!((rg - decode_tangent_normal(texel, 1.0, false)).length() < 1e-6);
        // Rebuilt in 0..1 (the mistake) z would be √(1 − 0.68² − 0.26²) ≈ 0.686, not 0.8.
        assert!((rg.z - 0.8).abs() < 1e-6);
        // Outside the unit disc: z is 0, never NaN, and the vector stays unit length.
        let edge = decode_two_channel_normal(glam::Vec2::new(1.0, 1.0), 1.0, false);
        assert!(edge.is_finite() && edge.z == 0.0 && (edge.length() - 1.0).abs() < 1e-6, "{edge}");
        let dx = decode_two_channel_normal(texel.truncate(), 1.0, true);
        assert!((dx - Vec3::new(n.x, -n.y, n.z)).length() < 1e-6);
    }
}
