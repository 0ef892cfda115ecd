//! The GGX/Smith/Schlick terms of `relief_core::shading` checked against oracles that share no code
//! with them: the textbook forms of each term written out here (Walter et al. 2007 for D, Heitz 2014's
//! Λ for the height-correlated Smith term, Schlick 1994), hand-computed values, and integrals whose
//! exact value is known (projected-area normalisation, the masking identity, the white furnace).
//!
//! The relief-render equations test compares the GPU with the CPU mirror; this one is what makes the
//! mirror itself trustworthy.

#![allow(clippy::unwrap_used)]

use std::f64::consts::{FRAC_PI_2, PI};

use glam::Vec3;
use relief_core::shading::{SurfaceParams, fresnel_schlick, ggx_distribution, pbr_terms, smith_visibility};

/// Walter's form of the GGX NDF, `α² / (π cos⁴θ (α² + tan²θ)²)`, algebraically different from the
/// `(n·h)²(α²−1)+1` form the mirror uses, so a slip in either shows up as a disagreement.
fn d_walter(cos_theta: f64, alpha: f64) -> f64 {
    if cos_theta <= 0.0 {
        return 0.0;
    }
    let c2 = cos_theta * cos_theta;
    let tan2 = (1.0 - c2) / c2;
    let s = alpha * alpha + tan2;
    alpha * alpha / (PI * c2 * c2 * s * s)
}

/// Smith's Λ for GGX (Heitz 2014, eq. 72): `(−1 + √(1 + α² tan²θ)) / 2`.
fn lambda(cos_theta: f64, alpha: f64) -> f64 {
    let c2 = cos_theta * cos_theta;
    let tan2 = (1.0 - c2) / c2;
    (-1.0 + (1.0 + alpha * alpha * tan2).sqrt()) / 2.0
}

/// Height-correlated masking-shadowing, `1 / (1 + Λ(l) + Λ(v))`.
fn g2(n_dot_l: f64, n_dot_v: f64, alpha: f64) -> f64 {
    1.0 / (1.0 + lambda(n_dot_l, alpha) + lambda(n_dot_v, alpha))
}

fn g1(n_dot_v: f64, alpha: f64) -> f64 {
    1.0 / (1.0 + lambda(n_dot_v, alpha))
}

/// The visibility term glTF's appendix B calls V: `G2 / (4 (n·l)(n·v))`.
fn visibility_reference(n_dot_l: f64, n_dot_v: f64, alpha: f64) -> f64 {
    g2(n_dot_l, n_dot_v, alpha) / (4.0 * n_dot_l * n_dot_v)
}

fn relative_error(actual: f64, expected: f64) -> f64 {
    (actual - expected).abs() / expected.abs().max(1e-30)
}

/// Quadrature over the hemisphere of microfacet normals around +Z, as (h, dω_h).
///
/// θ_h = atan(α tan ψ) with ψ uniform: a change of variable that puts the nodes where a GGX lobe of
/// width α has its mass (under it ∫ D cosθ dω becomes ∫ sin 2ψ dψ, smooth enough for the midpoint
/// rule), without using D itself, so no term under test shapes the quadrature.
fn microfacet_normals(alpha: f64, steps_psi: usize, steps_phi: usize) -> impl Iterator<Item = (glam::DVec3, f64)> {
    let d_psi = FRAC_PI_2 / steps_psi as f64;
    let d_phi = 2.0 * PI / steps_phi as f64;
    (0..steps_psi).flat_map(move |i| {
        let psi = (i as f64 + 0.5) * d_psi;
        let tan_psi = psi.tan();
        let theta = (alpha * tan_psi).atan();
        let d_theta = alpha * (1.0 + tan_psi * tan_psi) / (1.0 + alpha * alpha * tan_psi * tan_psi) * d_psi;
        let (sin_t, cos_t) = theta.sin_cos();
        (0..steps_phi).map(move |j| {
            let phi = (j as f64 + 0.5) * d_phi;
            let h = glam::DVec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t);
            (h, sin_t * d_theta * d_phi)
        })
    })
}

/// Perceptual roughness values from nearly mirror-like to fully rough. 0.1 is the smoothest at which
/// f32's `1 − (n·h)²` still resolves the lobe (α = 0.01 puts its width near 1e-4 in `(n·h)²`, a
/// thousand times f32's epsilon); below that D itself, not the quadrature, would set the tolerance.
const ROUGHNESS: [f64; 6] = [0.1, 0.2, 0.35, 0.5, 0.75, 1.0];

#[test]
fn ggx_ndf_matches_hand_computed_values() {
    // n·h = 1: D = 1/(π α²). α = 0.5 → 4/π.
    let d = ggx_distribution(1.0, 0.5) as f64;
    assert!(relative_error(d, 4.0 / PI) < 1e-6, "D(1, 0.5) = {d}");
    // α = 1 is the uniform distribution over the hemisphere's projected area: D = 1/π everywhere.
    for n_dot_h in [1.0f32, 0.8, 0.3, 0.01] {
        let d = ggx_distribution(n_dot_h, 1.0) as f64;
        assert!(relative_error(d, 1.0 / PI) < 1e-6, "D({n_dot_h}, 1) = {d}");
    }
    // θ = 45°, α = 0.5: cos⁴θ = 1/4, tan²θ = 1, so D = 0.25 / (π · 0.25 · 1.25²) = 1 / (1.5625 π).
    let d = ggx_distribution(std::f32::consts::FRAC_1_SQRT_2, 0.5) as f64;
    assert!(relative_error(d, 1.0 / (1.5625 * PI)) < 1e-5, "D(45°, 0.5) = {d}");
    // A grazing microfacet normal is all but absent from a smooth surface: θ = 60°, α = 0.1 gives
    // 0.01 / (π · 1/16 · (0.01 + 3)²).
    let d = ggx_distribution(0.5, 0.1) as f64;
    let expected = 0.01 / (PI / 16.0 * 3.01 * 3.01);
    assert!(relative_error(d, expected) < 1e-5, "D(60°, 0.1) = {d} vs {expected}");
}

#[test]
fn ggx_ndf_agrees_with_walters_form_everywhere() {
    for &roughness in &ROUGHNESS {
        let alpha = roughness * roughness;
        for k in 0..=200 {
            let theta = k as f64 / 200.0 * 1.5;
            let cos_theta = theta.cos();
            let actual = ggx_distribution(cos_theta as f32, alpha as f32) as f64;
            let expected = d_walter(cos_theta, alpha);
            // f32 loses 1 − (n·h)² where the lobe is narrowest; 1e-3 still tells α from α².
            assert!(
                relative_error(actual, expected) < 1e-3,
                "α {alpha}, θ {theta}: D = {actual}, Walter's form gives {expected}"
            );
        }
    }
}

#[test]
fn smith_visibility_is_the_height_correlated_g2_over_4_nl_nv() {
    // Head-on, nothing is masked: G2 = 1 and V = 1/4 for every roughness.
    for alpha in [0.01f32, 0.25, 1.0] {
        let v = smith_visibility(1.0, 1.0, alpha);
        assert!((v - 0.25).abs() < 1e-7, "V(1, 1, {alpha}) = {v}");
    }
    // n·l = n·v = 0.5, α = 0.5: Λ = (√1.75 − 1)/2, G2 = 1/√1.75, V = G2 / (4 · 0.25) = 1/√1.75.
    let v = smith_visibility(0.5, 0.5, 0.5) as f64;
    assert!(relative_error(v, 1.0 / 1.75f64.sqrt()) < 1e-6, "V(0.5, 0.5, 0.5) = {v}");
    // The height-correlated form is not the separable G1·G1 one; at a grazing pair they differ by
    // more than the tolerance, so this pins which of the two the mirror implements.
    let (nl, nv, alpha) = (0.2f64, 0.3f64, 0.6f64);
    let separable = g1(nl, alpha) * g1(nv, alpha) / (4.0 * nl * nv);
    let correlated = visibility_reference(nl, nv, alpha);
    assert!(relative_error(separable, correlated) > 0.05);
    let v = smith_visibility(nl as f32, nv as f32, alpha as f32) as f64;
    assert!(relative_error(v, correlated) < 1e-5, "V = {v}, height-correlated {correlated}");
    for &roughness in &ROUGHNESS {
        let alpha = roughness * roughness;
        for i in 1..=20 {
            for j in 1..=20 {
                let (nl, nv) = (i as f64 / 20.0, j as f64 / 20.0);
                let actual = smith_visibility(nl as f32, nv as f32, alpha as f32) as f64;
                let expected = visibility_reference(nl, nv, alpha);
                assert!(
                    relative_error(actual, expected) < 1e-5,
                    "α {alpha}, n·l {nl}, n·v {nv}: V = {actual}, expected {expected}"
                );
            }
        }
    }
}

#[test]
fn schlick_fresnel_is_f0_head_on_and_one_at_grazing() {
    for f0 in [Vec3::splat(0.04), Vec3::new(1.0, 0.78, 0.34), Vec3::ZERO] {
        assert!(fresnel_schlick(f0, 1.0).abs_diff_eq(f0, 1e-7), "0°: {f0}");
        assert!(fresnel_schlick(f0, 0.0).abs_diff_eq(Vec3::ONE, 1e-7), "90°: {f0}");
        // Past grazing (a half vector behind v) the factor stays at its grazing value.
        assert!(fresnel_schlick(f0, -0.3).abs_diff_eq(Vec3::ONE, 1e-7));
    }
    // cos = 0.5: (1 − 0.5)⁵ = 1/32, so 0.04 + 0.96/32 = 0.07.
    let f = fresnel_schlick(Vec3::splat(0.04), 0.5);
    assert!(f.abs_diff_eq(Vec3::splat(0.07), 1e-7), "{f}");
}

#[test]
fn ggx_projected_area_integrates_to_one() {
    // ∫ D(h) (n·h) dω_h = 1: the microfacets' projected area is the macro-surface's.
    for &roughness in &ROUGHNESS {
        let alpha = roughness * roughness;
        let sum: f64 = microfacet_normals(alpha, 4096, 1)
            .map(|(h, d_omega)| ggx_distribution(h.z as f32, alpha as f32) as f64 * h.z * d_omega)
            .sum();
        // The midpoint rule on sin 2ψ errs by ~1e-7 here; what is left is f32 rounding inside D.
        assert!((sum - 1.0).abs() < 1e-3, "roughness {roughness}: ∫ D cosθ dω = {sum}");
    }
}

#[test]
fn masking_identity_holds_for_the_reference_terms() {
    // ∫ G1(v) max(0, v·h) D(h) dω_h = n·v (Heitz 2014, eq. 16), with the mirror's D and the Λ the
    // visibility test above checks V against: D and the Smith term belong to the same microsurface.
    // It also shows the quadrature resolves an oblique, kinked integrand to well within the
    // white-furnace tolerance below.
    for &roughness in &ROUGHNESS {
        let alpha = roughness * roughness;
        for theta_v in [0.0f64, 0.5, 1.0, 1.3] {
            let v = glam::DVec3::new(theta_v.sin(), 0.0, theta_v.cos());
            let sum: f64 = microfacet_normals(alpha, 1024, 256)
                .map(|(h, d_omega)| {
                    let d = ggx_distribution(h.z as f32, alpha as f32) as f64;
                    g1(v.z, alpha) * v.dot(h).max(0.0) * d * d_omega
                })
                .sum();
            assert!(
                relative_error(sum, v.z) < 2e-3,
                "roughness {roughness}, θv {theta_v}: ∫ G1 ⟨v·h⟩ D dω = {sum}, n·v = {}",
                v.z
            );
        }
    }
}

/// Directional albedo of the specular lobe alone with F = 1 (a white metal):
/// `E(v) = ∫ f_spec(l, v) (n·l) dω_l`, integrated over microfacet normals with `dω_l = 4 (v·h) dω_h`.
/// Returns (the mirror's `pbr_terms`, the textbook D·G2/(4 n·l n·v)).
fn white_furnace(roughness: f64, theta_v: f64) -> (f64, f64) {
    let alpha = roughness * roughness;
    let v = glam::DVec3::new(theta_v.sin(), 0.0, theta_v.cos());
    let white_metal = SurfaceParams {
        albedo: Vec3::ONE,
        specular: Vec3::ZERO,
        shininess: 0.0,
        metallic: 1.0,
        roughness: roughness as f32,
    };
    let (mut mirror, mut reference) = (0.0f64, 0.0f64);
    for (h, d_omega_h) in microfacet_normals(alpha, 1024, 256) {
        let v_dot_h = v.dot(h);
        let l = 2.0 * v_dot_h * h - v;
        if v_dot_h <= 0.0 || l.z <= 0.0 {
            continue;
        }
        let d_omega_l = 4.0 * v_dot_h * d_omega_h;
        let (diffuse, specular) = pbr_terms(Vec3::Z, l.as_vec3().normalize(), v.as_vec3(), &white_metal, Vec3::ONE);
        assert_eq!(diffuse, Vec3::ZERO, "a metal has no diffuse lobe");
        // pbr_terms scales the light by π so a white Lambertian lit head-on returns the light's
        // colour; the BRDF is its output over π.
        mirror += specular.x as f64 / PI * d_omega_l;
        let brdf = d_walter(h.z, alpha) * visibility_reference(l.z, v.z, alpha);
        reference += brdf * l.z * d_omega_l;
    }
    (mirror, reference)
}

#[test]
fn white_furnace_single_scattering_ggx() {
    let mut head_on = Vec::new();
    for &roughness in &ROUGHNESS {
        for theta_v in [0.0f64, 0.4, 0.8, 1.2, 1.45] {
            let (mirror, reference) = white_furnace(roughness, theta_v);
            // Single scattering only loses energy (the light masked or shadowed by the microsurface
            // is not bounced again); the quadrature's own error is under 2e-3 (the masking test).
            assert!(mirror <= 1.0 + 2e-3, "roughness {roughness}, θv {theta_v}: E = {mirror} > 1");
            assert!(mirror > 0.2, "roughness {roughness}, θv {theta_v}: E = {mirror}");
            assert!(
                (mirror - reference).abs() < 2e-3,
                "roughness {roughness}, θv {theta_v}: E = {mirror}, textbook GGX gives {reference}"
            );
            if theta_v == 0.0 {
                head_on.push((roughness, mirror));
            }
        }
    }
    // Head-on, a nearly smooth surface loses almost nothing; the loss grows with roughness.
    assert!(head_on[0].1 > 0.995, "roughness 0.1 head-on: E = {}", head_on[0].1);
    for pair in head_on.windows(2) {
        assert!(pair[1].1 < pair[0].1, "E should fall with roughness: {head_on:?}");
    }
    // Fully rough, head-on, in closed form: α = 1 makes D = 1/π and Λ(μ) = (1/μ − 1)/2, only
    // microfacets within 45° of n reflect upwards (θ_l = 2θ_h), and the integral reduces to
    // 2 ∫₀^{π/4} (sin 2θ − tan θ) dθ = 1 − ln 2: single scattering keeps under a third of the energy
    // (what Kulla and Conty's multiple-scattering term puts back).
    let (_, rough) = head_on[head_on.len() - 1];
    let expected = 1.0 - std::f64::consts::LN_2;
    assert!((rough - expected).abs() < 2e-3, "roughness 1 head-on: E = {rough}, 1 − ln 2 = {expected}");
}
