//! A cancellation-free difference of error functions.

/// A fixed lower limit `b` of `erf(a) - erf(b)`, with its error function and
/// complementary error function computed once.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ErfRef {
    b: f64,
    erf_b: f64,
    erfc_abs_b: f64,
}

impl ErfRef {
    pub(crate) fn new(b: f64) -> Self {
        Self {
            b,
            erf_b: libm::erf(b),
            erfc_abs_b: libm::erfc(b.abs()),
        }
    }

    /// `erf(a) - erf(b)`, accurate also when both are close to ±1 (it then
    /// subtracts complementary error functions instead).
    pub(crate) fn diff(&self, a: f64) -> f64 {
        if a > 0.0 && self.b > 0.0 {
            self.erfc_abs_b - libm::erfc(a)
        } else if a < 0.0 && self.b < 0.0 {
            libm::erfc(-a) - self.erfc_abs_b
        } else {
            libm::erf(a) - self.erf_b
        }
    }
}

#[cfg(test)]
pub(crate) fn erf_diff(a: f64, b: f64) -> f64 {
    ErfRef::new(b).diff(a)
}

#[cfg(test)]
mod tests {
    use super::erf_diff;

    #[test]
    fn matches_plain_difference_where_that_is_accurate() {
        for (a, b) in [(0.3, -0.2), (1.0, 0.5), (-1.0, 2.0), (0.0, 0.0)] {
            let plain = libm::erf(a) - libm::erf(b);
            assert!((erf_diff(a, b) - plain).abs() < 1e-15);
        }
    }

    #[test]
    fn keeps_precision_in_the_tails() {
        // erf(6) - erf(5) = erfc(5) - erfc(6) ≈ 1.5375e-12, lost by a plain difference.
        let d = erf_diff(6.0, 5.0);
        let expected = libm::erfc(5.0) - libm::erfc(6.0);
        assert!((d - expected).abs() <= 1e-26);
        assert!(d > 1.5e-12 && d < 1.6e-12);
        assert!((erf_diff(-5.0, -6.0) - d).abs() <= 1e-26);
    }
}
