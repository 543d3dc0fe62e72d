/// The extended class-K function `α(s) = gain · sign(s) · |s|^power`.
///
/// The paper uses the real cube root (`power = 1/3`, `gain = 1`), for which
/// `-α(-J) = J^(1/3)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassK {
    /// Multiplier (positive).
    pub gain: f64,
    /// Exponent (positive).
    pub power: f64,
}

impl ClassK {
    /// `α(s)`.
    pub fn eval(&self, s: f64) -> f64 {
        self.gain * s.signum() * s.abs().powf(self.power)
    }

    /// `-α(-J)` for `J ≥ 0`: the decay the coverage constraint demands.
    pub fn decay(&self, j: f64) -> f64 {
        -self.eval(-j.max(0.0))
    }
}
