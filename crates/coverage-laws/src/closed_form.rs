use crate::Vec2;

/// The closed-form solution of the single-constraint QP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedForm {
    /// The command.
    pub u: Vec2,
    /// The slack (zero without slack).
    pub delta: f64,
    /// Whether a solution exists (only eq. (19) can lack one: `a = 0`, `b > 0`).
    pub feasible: bool,
}

/// `min ||u||² + w δ²  s.t.  -aᵀu ≥ b - δ` (with slack, `slack_weight = Some(w)`)
/// or `min ||u||²  s.t.  -aᵀu ≥ b` (without).
///
/// With `e = x_i - G_i`, `a = (I - ∂G_i/∂x_i)ᵀ e` and
/// `b = -α(-J_i) - eᵀ ∂G_i/∂t` this is eq. (18) or (19). The solution: if
/// `b ≤ 0`, `u = 0`; else `u = -b a / (||a||² + 1/w)` and
/// `δ = b / (w ||a||² + 1)` with slack, `u = -b a / ||a||²` without. These are
/// the oracles the clarabel solution is tested against.
pub fn min_energy_closed_form(a: Vec2, b: f64, slack_weight: Option<f64>) -> ClosedForm {
    if b <= 0.0 {
        return ClosedForm {
            u: Vec2::zeros(),
            delta: 0.0,
            feasible: true,
        };
    }
    let aa = a.norm_squared();
    match slack_weight {
        Some(w) => ClosedForm {
            u: -a * (b / (aa + 1.0 / w)),
            delta: b / (w * aa + 1.0),
            feasible: true,
        },
        None if aa > 0.0 => ClosedForm {
            u: -a * (b / aa),
            delta: 0.0,
            feasible: true,
        },
        None => ClosedForm {
            u: Vec2::zeros(),
            delta: 0.0,
            feasible: false,
        },
    }
}
