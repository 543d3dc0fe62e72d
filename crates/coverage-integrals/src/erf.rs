//! A cancellation-free difference of error functions, from the Gaussians
//! the integrator has already computed.

use crate::erfcx::erfcx;

/// Below this `|x|`, `erf(x)` is libm's, whose rational function there needs
/// no exponential; above it, `1 - exp(-x²) erfcx(x)`, which loses nothing to
/// the subtraction (`erfc(x) < 0.08` there).
const ERF_BY_RATIONAL: f64 = 1.25;

/// `erf(x)`, given `gauss = exp(-x²)`.
#[inline]
fn erf_given(x: f64, gauss: f64) -> f64 {
    if x.abs() < ERF_BY_RATIONAL {
        libm::erf(x)
    } else {
        (1.0 - gauss * erfcx(x.abs())).copysign(x)
    }
}

/// A fixed lower limit `b` of `erf(a) - erf(b)`, with its error function and
/// complementary error function computed once.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ErfRef {
    b: f64,
    erf_b: f64,
    erfc_abs_b: f64,
}

impl ErfRef {
    /// The limit `b`, with `gauss = exp(-b²)` computed as the nodes' own
    /// (so that `diff(b, gauss)` is exactly 0).
    pub(crate) fn new(b: f64, gauss: f64) -> Self {
        Self {
            b,
            erf_b: erf_given(b, gauss),
            erfc_abs_b: gauss * erfcx(b.abs()),
        }
    }

    /// `erf(a) - erf(b)`, given `gauss = exp(-a²)`; accurate also when both
    /// are close to ±1 (it then subtracts complementary error functions).
    #[inline]
    pub(crate) fn diff(&self, a: f64, gauss: f64) -> f64 {
        if a > 0.0 && self.b > 0.0 {
            self.erfc_abs_b - gauss * erfcx(a)
        } else if a < 0.0 && self.b < 0.0 {
            gauss * erfcx(-a) - self.erfc_abs_b
        } else {
            erf_given(a, gauss) - self.erf_b
        }
    }
}

#[cfg(test)]
pub(crate) fn erf_diff(a: f64, b: f64) -> f64 {
    ErfRef::new(b, (-b * b).exp()).diff(a, (-a * a).exp())
}

#[cfg(test)]
mod tests {
    use super::erf_diff;

    #[test]
    fn matches_plain_difference_where_that_is_accurate() {
        for (a, b) in [
            (0.3, -0.2),
            (1.0, 0.5),
            (-1.0, 2.0),
            (0.0, 0.0),
            (1.3, -1.7),
        ] {
            let plain = libm::erf(a) - libm::erf(b);
            assert!((erf_diff(a, b) - plain).abs() < 1e-15, "{a} {b}");
        }
    }

    #[test]
    fn keeps_precision_in_the_tails() {
        // erf(6) - erf(5) = erfc(5) - erfc(6) ≈ 1.5375e-12, lost by a plain difference.
        let d = erf_diff(6.0, 5.0);
        let expected = libm::erfc(5.0) - libm::erfc(6.0);
        // Each exp(-x²) is within about x² ε of the true one.
        assert!((d - expected).abs() <= 60.0 * f64::EPSILON * expected);
        assert!(d > 1.5e-12 && d < 1.6e-12);
        assert_eq!(erf_diff(-5.0, -6.0), d);
    }

    #[test]
    fn is_zero_at_its_limit() {
        for b in [-7.0, -2.0, -0.3, 0.0, 0.9, 1.25, 3.0, 30.0] {
            assert_eq!(erf_diff(b, b), 0.0, "{b}");
        }
    }
}
