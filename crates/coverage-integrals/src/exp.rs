//! The exponential of the integrator's inner loop, inlined.
//!
//! Two exponentials per bump and quadrature node are most of a cell's cost
//! with many bumps; libm's `exp` is a call through its error-reporting
//! wrapper. This is Tang's table method: `x = k ln2/128 + r` with
//! `|r| ≤ ln2/256`, `exp(x) = 2^(k/128) exp(r)`, the power from a table of
//! 128 correctly rounded values (`scripts/math-tables`) and `exp(r)` from
//! its Taylor polynomial of degree 5 (remainder below 6e-19). Its error is
//! within 2 ulp (the tests compare it with the platform's `exp`).

use crate::exp_table::{POW2, STEPS, STEPS_PER_LN2, STEP_HI, STEP_LO};

/// Arguments in `[FAST_MIN, FAST_MAX]` take the table path, whose result is
/// a normal number; the others (underflow to subnormal or zero, overflow,
/// NaN) go to the platform's `exp`.
const FAST_MIN: f64 = -708.0;
const FAST_MAX: f64 = 709.0;

/// Adding it to `y` with `|y| < 2^50` rounds `y` to an integer `k` (in the
/// default rounding mode) and leaves `k + 2^51` in the low bits of the
/// sum, which saves a conversion and its saturation.
const ROUND_SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52

/// `e^x`.
#[inline]
pub(crate) fn exp(x: f64) -> f64 {
    if !(FAST_MIN..=FAST_MAX).contains(&x) {
        return x.exp();
    }
    let shifted = x * STEPS_PER_LN2 + ROUND_SHIFT;
    let kf = shifted - ROUND_SHIFT;
    // k in two's complement (|k| < 2^18 on this path).
    let k = shifted.to_bits().wrapping_sub(ROUND_SHIFT.to_bits()) as i64;
    let r = (x - kf * STEP_HI) - kf * STEP_LO;
    let q = r * (1.0 + r * (0.5 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0)))));
    let t = POW2[(k & (STEPS as i64 - 1)) as usize];
    let e = k >> STEPS.trailing_zeros();
    // 2^e, with e in [-1022, 1023] on this path.
    let scale = f64::from_bits(((e + 1023) as u64) << 52);
    (t + t * q) * scale
}

#[cfg(test)]
mod tests {
    use super::exp;

    /// Within `ulps` of the platform's `exp` (itself within 1 ulp).
    fn close(x: f64, ulps: f64) {
        let (ours, theirs) = (exp(x), x.exp());
        if ours == theirs {
            return;
        }
        let tol = ulps * f64::EPSILON * theirs;
        assert!(
            (ours - theirs).abs() <= tol,
            "exp({x}) = {ours:e} against {theirs:e}"
        );
    }

    #[test]
    fn matches_the_platform_over_the_range() {
        // Seeded points over [-745, 709.7] (splitmix64), and a fine grid near 0.
        let mut s = 0x5EED_u64;
        for _ in 0..200_000 {
            s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            let u = ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64;
            close(-745.0 + 1454.7 * u, 2.0);
        }
        for k in -20_000..=20_000 {
            close(k as f64 * 1e-3, 2.0);
        }
    }

    #[test]
    fn ends_and_exact_values() {
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-0.0), 1.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp(f64::INFINITY), f64::INFINITY);
        assert!(exp(f64::NAN).is_nan());
        assert_eq!(exp(-800.0), 0.0);
        assert_eq!(exp(710.0), f64::INFINITY);
        for x in [-708.0, -707.9999, 708.9999, 709.0] {
            close(x, 2.0);
        }
        // Subnormal results come from the platform's exp.
        assert_eq!(exp(-740.0), (-740.0f64).exp());
    }
}
