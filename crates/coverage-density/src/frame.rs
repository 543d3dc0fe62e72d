use crate::Vec2;

/// One bump frozen at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BumpFrame {
    /// `c(t)`.
    pub center: Vec2,
    /// `dc/dt`.
    pub velocity: Vec2,
    /// The width (m²).
    pub width: f64,
    /// `w(t)`.
    pub weight: f64,
    /// `dw/dt`.
    pub weight_rate: f64,
}

/// A density frozen at one time: what the quadrature evaluates.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DensityFrame {
    /// The time `t` of the frame.
    pub time: f64,
    /// The constant floor.
    pub base: f64,
    /// The bumps at `t`.
    pub bumps: Vec<BumpFrame>,
}

impl DensityFrame {
    /// `phi(q, t)`.
    pub fn phi(&self, q: Vec2) -> f64 {
        self.base
            + self
                .bumps
                .iter()
                .map(|b| b.weight * (-(q - b.center).norm_squared() / b.width).exp())
                .sum::<f64>()
    }

    /// `∂phi/∂t (q, t)`, exact:
    /// `Σ_k [w'_k + w_k · 2 (q - c_k)·c'_k / width_k] · exp(-||q - c_k||² / width_k)`.
    pub fn dphi_dt(&self, q: Vec2) -> f64 {
        self.bumps
            .iter()
            .map(|b| {
                let r = q - b.center;
                let e = (-r.norm_squared() / b.width).exp();
                (b.weight_rate + b.weight * 2.0 * r.dot(&b.velocity) / b.width) * e
            })
            .sum()
    }

    /// The smallest bump width, which sets the quadrature's resolution
    /// (`None` without bumps).
    pub fn min_width(&self) -> Option<f64> {
        self.bumps.iter().map(|b| b.width).reduce(f64::min)
    }
}
