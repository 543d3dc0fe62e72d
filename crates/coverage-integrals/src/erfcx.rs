//! The scaled complementary error function, `erfcx(x) = exp(x²) erfc(x)`.
//!
//! The integrator has `exp(-x²)` of each node already (it is the bump's
//! Gaussian there), so `erfc(x) = exp(-x²) erfcx(x)` costs it a division and
//! a polynomial instead of libm's own exponential and rational function.
//!
//! `erfcx(x) = u g(u)` with `u = 1/(1 + x)` in (0, 1] and `g` smooth, from
//! `1/√π` at `u = 0` to 1 at `u = 1`; `g` is a polynomial of degree 10 on
//! each of 16 equal pieces of `u`, fitted by `scripts/math-tables` (which
//! states the table's largest relative error, below 4e-16).

use crate::erfcx_table::{COEFFICIENTS, PIECES};

/// `exp(x²) erfc(x)` for `x ≥ 0` (0 at infinity, NaN for NaN).
#[inline]
pub(crate) fn erfcx(x: f64) -> f64 {
    debug_assert!(x >= 0.0 || x.is_nan(), "erfcx is tabulated for x ≥ 0 only");
    let u = 1.0 / (1.0 + x);
    let s = u * PIECES as f64;
    // `s as usize` saturates: 0 for NaN, whose result stays NaN through `u`.
    let j = (s as usize).min(PIECES - 1);
    let t = 2.0 * (s - j as f64) - 1.0;
    let c = &COEFFICIENTS[j];
    let mut p = c[c.len() - 1];
    for &ck in c[..c.len() - 1].iter().rev() {
        p = p * t + ck;
    }
    u * p
}

#[cfg(test)]
mod tests {
    use super::erfcx;

    /// `erfcx` at a few points: mpmath at 40 digits, rounded to f64.
    const KNOWN: [(f64, f64); 8] = [
        (0.0, 1.0),
        (0.25, 0.7703465477309968),
        (1.0, 0.427583576155807),
        (2.5, 0.2108063640611436),
        (6.0, 0.09277656780053835),
        (20.0, 0.02817434874105132),
        (1e3, 0.0005641893014533876),
        (1e8, 5.641895835477562e-09),
    ];

    #[test]
    fn matches_known_values() {
        for (x, v) in KNOWN {
            let rel = ((erfcx(x) - v) / v).abs();
            assert!(
                rel <= 4e-16,
                "erfcx({x}) = {} against {v}: {rel:e}",
                erfcx(x)
            );
        }
    }

    #[test]
    fn times_the_gaussian_is_libm_erfc() {
        // exp(-x²) is computed in f64, so its error grows with x² (≈ x² ε).
        for k in 0..=2600 {
            let x = k as f64 * 0.01;
            let ours = (-x * x).exp() * erfcx(x);
            let theirs = libm::erfc(x);
            let tol = (4.0 + 2.0 * x * x) * f64::EPSILON * theirs;
            assert!(
                (ours - theirs).abs() <= tol,
                "x = {x}: {ours:e} against {theirs:e}"
            );
        }
    }

    #[test]
    fn ends() {
        assert_eq!(erfcx(f64::INFINITY), 0.0);
        assert!(erfcx(f64::NAN).is_nan());
        let big = 1e300;
        let rel = (erfcx(big) * big * std::f64::consts::PI.sqrt() - 1.0).abs();
        assert!(rel < 1e-15);
    }
}
