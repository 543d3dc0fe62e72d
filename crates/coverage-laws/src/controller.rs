//! One robot's control step.

use coverage_integrals::CellIntegrals;

use crate::lee::{lee_neumann, lee_w};
use crate::{CoverageQp, LawKind, LawParams, QpLayout, QpStatus, Vec2};

/// How a step ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LawStatus {
    /// A normal command.
    Ok,
    /// The QP had no solution (eq. (19) with `a = 0`, `b > 0`): safe stop.
    Infeasible,
    /// The solver failed, or the law produced a non-finite value: safe stop.
    Failed,
    /// A neighbour's `w_j` was missing (Lee–Neumann): its term was left out.
    MissingNeighborData,
    /// The cell is empty or has a coincident-robot tie: Lloyd's command
    /// (which separates coincident robots) was used instead.
    Degenerate,
    /// The law cannot run on one robot (Lee centralized).
    NotLocal,
}

/// A robot's command and what the law reports with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawOutput {
    /// The single-integrator command for the controlled point.
    pub u: Vec2,
    /// The slack of the minimum-energy QP (zero for other laws).
    pub delta: f64,
    /// How the step ended.
    pub status: LawStatus,
}

impl LawOutput {
    fn stop(status: LawStatus) -> Self {
        Self {
            u: Vec2::zeros(),
            delta: 0.0,
            status,
        }
    }
}

/// A robot's law with its persistent state (the QP for the minimum-energy
/// laws), reused every tick.
#[derive(Debug)]
pub struct Controller {
    params: LawParams,
    qp: Option<CoverageQp>,
}

impl Controller {
    /// A controller for `params` (assumed validated; see
    /// [`LawParams::validate`]).
    pub fn new(params: LawParams) -> Self {
        let layout = match params.kind {
            LawKind::MinEnergy => Some(QpLayout {
                slack_weight: Some(params.slack_weight),
                speed_bound: None,
            }),
            LawKind::MinEnergyNoSlack => Some(QpLayout {
                slack_weight: None,
                speed_bound: None,
            }),
            _ => None,
        };
        Self {
            params,
            qp: layout.and_then(CoverageQp::new),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &LawParams {
        &self.params
    }

    /// `w_i = κ (G_i - x_i) + ∂G_i/∂t`: what a Lee–Neumann robot shares with
    /// its neighbours before its step.
    pub fn w(&self, g: &CellIntegrals) -> Vec2 {
        lee_w(g, self.params.kappa)
    }

    /// The coverage constraint's data `(a, b)` of eq. (18):
    /// `a = (I - ∂G_i/∂x_i)ᵀ (x_i - G_i)`, `b = -α(-J_i) - (x_i - G_i)ᵀ ∂G_i/∂t`.
    pub fn constraint(&self, g: &CellIntegrals) -> (Vec2, f64) {
        let e = g.error();
        let a = (nalgebra::Matrix2::identity() - g.dg_dx_self).transpose() * e;
        let b = self.params.alpha().decay(g.j) - e.dot(&g.dg_dt);
        (a, b)
    }

    /// One step of the law for the robot whose cell integrals are `g`.
    /// `neighbor_w` holds `(j, w_j)` for Lee–Neumann (ignored otherwise).
    ///
    /// Never panics and never returns a non-finite command: any failure is
    /// a status with the zero command.
    pub fn step(&mut self, g: &CellIntegrals, neighbor_w: &[(u32, Vec2)]) -> LawOutput {
        let kappa = self.params.kappa;
        if g.empty || g.has_tie {
            return finite(LawOutput {
                u: (g.centroid - g.position) * kappa,
                delta: 0.0,
                status: LawStatus::Degenerate,
            });
        }
        let out = match self.params.kind {
            LawKind::Lloyd => LawOutput {
                u: (g.centroid - g.position) * kappa,
                delta: 0.0,
                status: LawStatus::Ok,
            },
            LawKind::QuasiStatic => {
                // Eq. (6): u = Ġ - (κ + Ṁ/M)(x - G).
                let u = g.dg_dt - g.error() * (kappa + g.mass_rate / g.mass);
                LawOutput {
                    u,
                    delta: 0.0,
                    status: LawStatus::Ok,
                }
            }
            LawKind::LeeNeumann => {
                let (u, complete) = lee_neumann(g, kappa, neighbor_w);
                let status = if complete {
                    LawStatus::Ok
                } else {
                    LawStatus::MissingNeighborData
                };
                LawOutput {
                    u,
                    delta: 0.0,
                    status,
                }
            }
            LawKind::LeeCentralized => return LawOutput::stop(LawStatus::NotLocal),
            LawKind::MinEnergy | LawKind::MinEnergyNoSlack => {
                let (a, b) = self.constraint(g);
                let Some(qp) = self.qp.as_mut() else {
                    return LawOutput::stop(LawStatus::Failed);
                };
                let s = qp.solve(a, b);
                let status = match s.status {
                    QpStatus::Solved | QpStatus::AlmostSolved => LawStatus::Ok,
                    QpStatus::Infeasible => LawStatus::Infeasible,
                    QpStatus::Failed => LawStatus::Failed,
                };
                LawOutput {
                    u: s.u,
                    delta: s.delta,
                    status,
                }
            }
        };
        finite(out)
    }
}

fn finite(out: LawOutput) -> LawOutput {
    if out.u.x.is_finite() && out.u.y.is_finite() && out.delta.is_finite() {
        out
    } else {
        LawOutput::stop(LawStatus::Failed)
    }
}
