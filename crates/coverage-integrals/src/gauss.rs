//! Gauss–Legendre rules on `[0, 1]`.

/// An `n`-point Gauss–Legendre rule on `[0, 1]`: exact for polynomials of
/// degree up to `2n - 1`.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussLegendre {
    /// Nodes in `(0, 1)`, increasing.
    pub nodes: Vec<f64>,
    /// Positive weights summing to 1.
    pub weights: Vec<f64>,
}

/// Newton steps stop once a node moves less than this.
const NEWTON_STEP_TOLERANCE: f64 = 1e-15;
/// Newton iterations per node, at most (it converges in about five).
const NEWTON_MAX_ITERATIONS: usize = 100;

impl GaussLegendre {
    /// The `n`-point rule (`n ≥ 1`; `n = 0` is treated as 1).
    ///
    /// Nodes are the roots of the Legendre polynomial `P_n`, found by Newton's
    /// method from Chebyshev-like initial guesses.
    ///
    /// ```
    /// let g = coverage_integrals::GaussLegendre::new(3);
    /// // Exact up to degree 5: ∫₀¹ x⁵ dx = 1/6.
    /// let v: f64 = g.nodes.iter().zip(&g.weights).map(|(x, w)| w * x.powi(5)).sum();
    /// assert!((v - 1.0 / 6.0).abs() < 1e-15);
    /// ```
    pub fn new(n: usize) -> Self {
        let n = n.max(1);
        let mut nodes = vec![0.0; n];
        let mut weights = vec![0.0; n];
        for i in 0..n {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..NEWTON_MAX_ITERATIONS {
                let (p, d) = legendre(n, x);
                dp = d;
                let step = p / d;
                x -= step;
                if step.abs() < NEWTON_STEP_TOLERANCE {
                    break;
                }
            }
            let (_, d) = legendre(n, x);
            dp = if d.is_finite() { d } else { dp };
            // Map [-1, 1] to [0, 1]; x decreases with i, so fill from the end.
            nodes[n - 1 - i] = 0.5 * (1.0 + x);
            weights[n - 1 - i] = 1.0 / ((1.0 - x * x) * dp * dp);
        }
        Self { nodes, weights }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the rule has no node (never, by construction).
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
}

/// `P_n(x)` and `P_n'(x)` by the three-term recurrence.
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    for k in 2..=n {
        let k = k as f64;
        let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
    }
    let p = if n == 0 { 1.0 } else { p1 };
    let dp = n as f64 * (x * p - p0) / (x * x - 1.0);
    (p, dp)
}
