//! One robot's control step.

use coverage_integrals::CellIntegrals;

use crate::lee::{lee_neumann, lee_w};
use crate::swarm_law;
use crate::{
    min_energy_closed_form, obstacle_rows, safety_rows, CoverageQp, Heard, LawKind, LawParams,
    ObstacleParams, QpLayout, QpStatus, SafeQp, SafetyInput, SafetyParams, SafetyRows, Vec2,
};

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
    /// The safety constraints could not all hold: the least-violating
    /// command (no barrier made worse) was used.
    Unsafe,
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
    /// The command the law would give without safety constraints (equal to
    /// `u` when there are none).
    pub nominal: Vec2,
}

impl LawOutput {
    /// An output without safety (`nominal = u`).
    pub fn new(u: Vec2, delta: f64, status: LawStatus) -> Self {
        Self {
            u,
            delta,
            status,
            nominal: u,
        }
    }

    fn stop(status: LawStatus) -> Self {
        Self::new(Vec2::zeros(), 0.0, status)
    }
}

/// The hard constraints on a robot's command, and their QP.
#[derive(Debug)]
struct Guard {
    /// Walls, pairs and the speed bound (the `[safety]` table).
    safety: Option<SafetyParams>,
    /// The obstacles' barriers.
    obstacles: Option<ObstacleParams>,
    qp: SafeQp,
}

impl Guard {
    fn rows(&self, input: &SafetyInput<'_>) -> SafetyRows {
        let mut rows = match &self.safety {
            Some(p) => safety_rows(p, input),
            None => SafetyRows { rows: Vec::new() },
        };
        if let Some(o) = &self.obstacles {
            obstacle_rows(o, input.obstacles, &mut rows);
        }
        rows
    }
}

/// A robot's law with its persistent state (the QPs of the minimum-energy
/// laws and of the safety constraints), reused every tick.
#[derive(Debug)]
pub struct Controller {
    params: LawParams,
    qp: Option<CoverageQp>,
    guard: Option<Guard>,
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
            // The weight changes every tick (`solve_weighted`).
            LawKind::MinEnergySwarm => Some(QpLayout {
                slack_weight: Some(1.0),
                speed_bound: None,
            }),
            _ => None,
        };
        Self {
            params,
            qp: layout.and_then(CoverageQp::new),
            guard: None,
        }
    }

    /// A controller whose commands also satisfy the safety constraints of
    /// `safety` (see [`crate::SafeQp`]).
    pub fn with_safety(params: LawParams, safety: SafetyParams) -> Self {
        Self::guarded(params, Some(safety), None)
    }

    /// A controller whose commands satisfy the constraints of `safety` (if
    /// any) and keep from the obstacles (if any: their barrier parameters
    /// and how many obstacles the arena has, for the QP's rows). With
    /// neither, the law alone ([`Controller::new`]).
    pub fn guarded(
        params: LawParams,
        safety: Option<SafetyParams>,
        obstacles: Option<(ObstacleParams, usize)>,
    ) -> Self {
        let slack = match params.kind {
            LawKind::MinEnergyNoSlack => None,
            _ => Some(params.slack_weight),
        };
        let mut c = Self::new(params);
        let obstacles = obstacles.filter(|o| o.1 > 0);
        if safety.is_none() && obstacles.is_none() {
            return c;
        }
        let rows = obstacles.map_or(0, |o| o.1);
        let speed = [
            safety.and_then(|s| s.max_speed),
            obstacles.and_then(|o| o.0.max_speed),
        ]
        .into_iter()
        .flatten()
        .reduce(f64::min);
        c.guard = SafeQp::with_obstacle_rows(slack, speed, rows).map(|qp| Guard {
            safety,
            obstacles: obstacles.map(|o| o.0),
            qp,
        });
        c
    }

    /// Whether safety constraints (a `[safety]` table or obstacles) are in
    /// force.
    pub fn has_safety(&self) -> bool {
        self.guard.is_some()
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

    /// What a `min_energy_swarm` robot sends its neighbours after its cell:
    /// `(j, (∂G_i/∂x_j)ᵀ e_i)` for each Delaunay neighbour `j`.
    pub fn neighbour_terms(&self, g: &CellIntegrals) -> Vec<(u32, Vec2)> {
        swarm_law::neighbour_terms(g).collect()
    }

    /// What a `min_energy_swarm` robot sends its neighbours as its rate:
    /// `∂G_i/∂t - κ_f e_i` ([`swarm_law::shared_rate`]).
    pub fn shared_rate(&self, g: &CellIntegrals) -> Vec2 {
        swarm_law::shared_rate(g, self.params.pull_gain)
    }

    /// One step of the law for the robot whose cell integrals are `g`.
    /// `neighbor_w` holds what each Delaunay neighbour sent (see [`Heard`];
    /// ignored by the laws that need nothing).
    ///
    /// Never panics and never returns a non-finite command: any failure is
    /// a status with the zero command.
    pub fn step(&mut self, g: &CellIntegrals, neighbor_w: &[Heard]) -> LawOutput {
        let kappa = self.params.kappa;
        if g.empty || g.has_tie {
            return finite(LawOutput::new(
                (g.centroid - g.position) * kappa,
                0.0,
                LawStatus::Degenerate,
            ));
        }
        let out = match self.params.kind {
            LawKind::Lloyd => LawOutput::new((g.centroid - g.position) * kappa, 0.0, LawStatus::Ok),
            LawKind::QuasiStatic => {
                // Eq. (6): u = Ġ - (κ + Ṁ/M)(x - G).
                let u = g.dg_dt - g.error() * (kappa + g.mass_rate / g.mass);
                LawOutput::new(u, 0.0, LawStatus::Ok)
            }
            LawKind::LeeNeumann => {
                let (u, complete) = lee_neumann(g, kappa, neighbor_w);
                let status = if complete {
                    LawStatus::Ok
                } else {
                    LawStatus::MissingNeighborData
                };
                LawOutput::new(u, 0.0, status)
            }
            LawKind::LeeCentralized => return LawOutput::stop(LawStatus::NotLocal),
            LawKind::MinEnergySwarm => {
                let (grad, complete) = swarm_law::swarm_gradient(g, neighbor_w);
                let row = swarm_law::swarm_row(g, grad, &self.params, neighbor_w);
                let Some(qp) = self.qp.as_mut() else {
                    return LawOutput::stop(LawStatus::Failed);
                };
                let s = qp.solve_weighted(row.a, row.b, row.weight);
                let status = match s.status {
                    QpStatus::Solved | QpStatus::AlmostSolved if complete => LawStatus::Ok,
                    QpStatus::Solved | QpStatus::AlmostSolved => LawStatus::MissingNeighborData,
                    QpStatus::Infeasible => LawStatus::Infeasible,
                    QpStatus::Failed => LawStatus::Failed,
                };
                let u = match status {
                    LawStatus::Ok | LawStatus::MissingNeighborData => s.u + row.feed_forward,
                    _ => s.u,
                };
                LawOutput::new(u, s.delta, status)
            }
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
                LawOutput::new(s.u, s.delta, status)
            }
        };
        finite(out)
    }

    /// One step with the safety constraints of the robot's surroundings
    /// `input` (the same as [`Controller::step`] without safety settings).
    ///
    /// The minimum-energy laws solve eq. (18)/(19) with the safety rows in
    /// one QP; every other law's command is passed through the QP as a
    /// minimally invasive filter. If the hard constraints cannot all hold,
    /// the robot takes the least-violating command with [`LawStatus::Unsafe`].
    pub fn step_safe(
        &mut self,
        g: &CellIntegrals,
        neighbor_w: &[Heard],
        input: &SafetyInput<'_>,
    ) -> LawOutput {
        let Some(guard) = self.guard.as_ref() else {
            return self.step(g, neighbor_w);
        };
        let rows = guard.rows(input);
        let coverage = match self.params.kind {
            LawKind::MinEnergy | LawKind::MinEnergyNoSlack if !(g.empty || g.has_tie) => {
                Some(self.constraint(g))
            }
            _ => None,
        };
        // The nominal command: the law alone (for the minimum-energy laws,
        // the closed form of their single-constraint QP).
        let (nominal, nominal_status) = match coverage {
            Some((a, b)) => {
                let slack =
                    (self.params.kind == LawKind::MinEnergy).then_some(self.params.slack_weight);
                (min_energy_closed_form(a, b, slack).u, LawStatus::Ok)
            }
            None => {
                let o = self.step(g, neighbor_w);
                (o.u, o.status)
            }
        };
        let u_ref = if coverage.is_some() {
            Vec2::zeros()
        } else {
            nominal
        };
        let Some(guard) = self.guard.as_mut() else {
            return LawOutput::new(nominal, 0.0, nominal_status);
        };
        let s = guard.qp.solve(u_ref, coverage, &rows);
        let status = match s.status {
            QpStatus::Solved | QpStatus::AlmostSolved => nominal_status,
            QpStatus::Infeasible => LawStatus::Unsafe,
            QpStatus::Failed => LawStatus::Failed,
        };
        finite(LawOutput {
            u: s.u,
            delta: s.delta,
            status,
            nominal,
        })
    }

    /// Passes a command computed elsewhere (Lee's centralized law) through
    /// the safety constraints of `input` as a minimally invasive filter;
    /// `nominal` unchanged without constraints.
    pub fn filter(&mut self, nominal: LawOutput, input: &SafetyInput<'_>) -> LawOutput {
        let Some(guard) = self.guard.as_mut() else {
            return nominal;
        };
        let rows = guard.rows(input);
        let s = guard.qp.solve(nominal.u, None, &rows);
        let status = match s.status {
            QpStatus::Solved | QpStatus::AlmostSolved => nominal.status,
            QpStatus::Infeasible => LawStatus::Unsafe,
            QpStatus::Failed => LawStatus::Failed,
        };
        finite(LawOutput {
            u: s.u,
            delta: 0.0,
            status,
            nominal: nominal.u,
        })
    }
}

fn finite(out: LawOutput) -> LawOutput {
    let ok = [out.u.x, out.u.y, out.delta, out.nominal.x, out.nominal.y]
        .iter()
        .all(|v| v.is_finite());
    if ok {
        out
    } else {
        LawOutput::stop(LawStatus::Failed)
    }
}
