//! `f64::from(x).acos() as f32`, the reference's corner-angle expression, with the C library's
//! bits at half its cost on real meshes, where the library's own range tests are branches the
//! processor cannot predict (on the dragon's cosines glibc 2.36 takes 21 ns a call, 5 ns on
//! uniformly spread ones).
//!
//! The cosines are taken a block at a time: a polynomial accurate to about 2⁻⁴⁵ relative is
//! evaluated over the block in straight loops that the compiler turns into packed arithmetic, and
//! each result is rounded to `f32`. Where it lies so close to the midpoint between two `f32`
//! values that the library (within an ulp of `f64`) might round the other way, the library is asked
//! instead. So the answer is the library's whenever the library is accurate to 2⁻⁴¹, which any is,
//! and the test below that runs every `f32` of [−1, 1] through it found no difference.

/// P(z) ≈ (asin √z − √z) / (z √z) on [0, 1/4], highest power first: a degree-9 Chebyshev fit
/// made with mpmath at 50 digits (`mpmath.chebyfit`; relative error 2⁻⁴¹·⁶ once the coefficients
/// are rounded to `f64`), so asin s = s + s z P(z) for s ≤ 1/2 with z = s². s z P(z) is at most
/// 5 % of the result, so the result is good to about 2⁻⁴⁵.
const P: [f64; 10] = [
    0.0279070314326661,
    -0.0029397929067241963,
    0.015675662527070935,
    0.01318791613675373,
    0.017441495685492855,
    0.02236606593888501,
    0.030382182776212484,
    0.04464285243793872,
    0.07500000003584559,
    0.1666666666666218,
];

/// Cosines per block.
pub(super) const BLOCK: usize = 64;

/// acos of each of `x` (each in [−1, 1], or NaN) to about 2⁻⁴⁵ relative: acos x = π/2 ∓ asin |x|
/// for |x| ≤ 1/2, otherwise 2 asin √((1 − |x|) / 2), or π minus that for x < 0, where 1 − |x| and
/// the halving are exact. Every lane takes both branches' inputs and selects, so nothing branches.
fn approximate(x: &[f64; BLOCK], y: &mut [f64; BLOCK]) {
    use std::f64::consts::{FRAC_PI_2, PI};
    for i in 0..BLOCK {
        let a = x[i].abs();
        let small = a <= 0.5;
        let rest = 0.5 * (1.0 - a);
        let root = rest.sqrt();
        // a is an f32, so a² is exact.
        let z = if small { a * a } else { rest };
        let s = if small { a } else { root };
        let mut p = P[0];
        for &c in &P[1..] {
            p = p * z + c;
        }
        let r = s + s * z * p;
        let negative = x[i] < 0.0;
        let base = if small {
            FRAC_PI_2
        } else if negative {
            PI
        } else {
            0.0
        };
        let k = if small {
            if negative { 1.0 } else { -1.0 }
        } else if negative {
            -2.0
        } else {
            2.0
        };
        y[i] = base + k * r;
    }
}

fn library(x: f32) -> f32 {
    f64::from(x).acos() as f32
}

/// `y` (the approximation for `x`) rounded to `f32`, or the library's answer where that rounding
/// is in doubt: where the 29 bits of `y` that `f32` drops lie within 2¹³ units of halfway (the
/// margin, y × 2⁻⁴⁰, is at most that many units of y's last place), and for NaN. Integer tests
/// only, so nothing here waits on a branch the processor cannot predict.
fn settle(x: f32, y: f64) -> f32 {
    const DROPPED: u64 = (1 << 29) - 1;
    const HALF: u64 = 1 << 28;
    const NEAR: u64 = 1 << 13;
    let low = y.to_bits() & DROPPED;
    if low.wrapping_sub(HALF - NEAR) < 2 * NEAR || y.is_nan() { library(x) } else { y as f32 }
}

/// Replaces the cosine `value(item)` holds in each of `items` by exactly
/// `f64::from(cos).acos() as f32`.
pub(super) fn acos_each<T>(items: &mut [T], value: impl Fn(&mut T) -> &mut f32) {
    let (mut x, mut y) = ([0.0; BLOCK], [0.0; BLOCK]);
    for block in items.chunks_mut(BLOCK) {
        for (x, item) in x.iter_mut().zip(block.iter_mut()) {
            *x = f64::from(*value(item));
        }
        approximate(&x, &mut y);
        for (&y, item) in y.iter().zip(block.iter_mut()) {
            let v = value(item);
            *v = settle(*v, y);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(values: &[f32]) -> Vec<f32> {
        let mut out = values.to_vec();
        acos_each(&mut out, |v| v);
        out
    }

    fn assert_library(values: &[f32]) {
        for (x, got) in values.iter().zip(run(values)) {
            assert_eq!(got.to_bits(), library(*x).to_bits(), "acos({x:e})");
        }
    }

    #[test]
    fn equals_the_library_rounded_across_the_range_and_around_the_branch_points() {
        // Every 2048th f32 of [0, 1], both signs: a million values.
        let mut values: Vec<f32> =
            (0..=1.0f32.to_bits()).step_by(2048).flat_map(|b| [f32::from_bits(b), -f32::from_bits(b)]).collect();
        // Where the branches meet and the ends, 20 000 ulps either side.
        for centre in [0.0f32, 0.5, 1.0, -0.5, -1.0] {
            let (mut down, mut up) = (centre, centre);
            for _ in 0..20_000 {
                values.extend([up.min(1.0), down.max(-1.0)]);
                (up, down) = (up.next_up(), down.next_down());
            }
        }
        values.extend([f32::NAN, 0.0, -0.0]);
        assert!(values.len() > 1_200_000);
        let (nan, finite): (Vec<f32>, Vec<f32>) = values.into_iter().partition(|v| v.is_nan());
        assert_library(&finite);
        assert!(run(&nan).iter().all(|v| v.is_nan()));
    }

    #[test]
    fn the_approximation_alone_is_far_closer_than_an_f32_ulp() {
        // The library is asked rarely only if the approximation is good; a wrong coefficient would
        // still give the right bits through the library, so its error is checked apart.
        let mut worst = 0.0f64;
        let (mut x, mut y) = ([0.0; BLOCK], [0.0; BLOCK]);
        for start in (0u32..=20_000).step_by(BLOCK) {
            for (i, x) in x.iter_mut().enumerate() {
                *x = -1.0 + f64::from((start + i as u32).min(20_000)) / 10_000.0;
            }
            approximate(&x, &mut y);
            for (x, y) in x.iter().zip(&y) {
                let exact = x.acos();
                if exact > 0.0 {
                    worst = worst.max(((y - exact) / exact).abs());
                }
            }
        }
        assert!(worst < 1e-13, "relative error {worst:e}");
    }

    /// The claim of the module, value by value: run it where the C library changes.
    #[test]
    #[ignore = "all 2.1 billion f32 values of [-1, 1], half a minute in release on 2 cores (.ci/run runs it): cargo test --release -p relief-core --lib acos -- --ignored"]
    fn equals_the_library_rounded_on_every_f32_in_range() {
        let threads = crate::parallel::available_threads().max(1);
        let last = 1.0f32.to_bits();
        let wrong: Vec<f32> = crate::parallel::run_chunks(threads, |c| {
            let mut wrong = Vec::new();
            let mut values = Vec::with_capacity(1 << 16);
            let mut bits = (c as u32) << 16;
            while bits <= last {
                values.clear();
                let end = (bits + (1 << 16) - 1).min(last);
                values.extend((bits..=end).flat_map(|b| [f32::from_bits(b), -f32::from_bits(b)]));
                for (x, got) in values.iter().zip(run(&values)) {
                    if got.to_bits() != library(*x).to_bits() && wrong.len() < 10 {
                        wrong.push(*x);
                    }
                }
                bits = match bits.checked_add((threads as u32) << 16) {
                    Some(b) => b,
                    None => break,
                };
            }
            wrong
        })
        .concat();
        assert!(wrong.is_empty(), "differ at {wrong:?}");
    }
}
