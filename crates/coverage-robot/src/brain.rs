use coverage_density::{Density, DensityFrame};
use coverage_dynamics::{to_unicycle, Command, DynamicsParams, Model, Pose};
use coverage_geometry::{
    required_radius, Cell, CellBuilder, CellError, GeometryTolerances, Rect, Vec2,
};
use coverage_integrals::{CellIntegrals, Integrator};
use coverage_laws::{
    Controller, Heard, LawOutput, LawParams, LawStatus, SafetyInput, SafetyParams,
};
use coverage_scenario::Scenario;

use std::sync::Arc;

use crate::IntegralsMemo;

/// What phase 1 found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Whether the cell is exact given that the robot knows every robot
    /// within the radius it was told.
    pub certified: bool,
    /// The radius it must know for the cell to be certified.
    pub required_radius: f64,
}

/// What phase 2 decided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// The single-integrator command the law asked for.
    pub u: Vec2,
    /// The command for the robot's dynamics (before the world's limits).
    pub command: Command,
    /// The QP slack (minimum-energy laws).
    pub delta: f64,
    /// How the law ended.
    pub status: LawStatus,
    /// The command the law gave before the safety constraints.
    pub nominal: Vec2,
}

/// A robot's persistent computing state, reused every tick.
#[derive(Debug)]
pub struct RobotBrain {
    id: u32,
    domain: Rect,
    dynamics: DynamicsParams,
    builder: CellBuilder,
    integrator: Integrator,
    controller: Controller,
    frame: DensityFrame,
    known: Vec<(u32, Vec2)>,
    cell: Cell,
    integrals: CellIntegrals,
    others: Vec<Vec2>,
    safety: Option<SafetyParams>,
    /// Integrals already computed in this process (see [`IntegralsMemo`]).
    memo: Option<Arc<IntegralsMemo>>,
}

impl RobotBrain {
    /// The brain of robot `id` in `scenario`, running `law`.
    pub fn new(id: u32, scenario: &Scenario, law: LawParams) -> Self {
        let domain = scenario.rect();
        let mut builder = CellBuilder::new(GeometryTolerances::default());
        let mut integrator = Integrator::new(scenario.quadrature_settings());
        let site = domain.center();
        // Prime the buffers with a whole-domain cell (no robot outside, no error).
        let cell = builder
            .cell(&domain, id, site, &[])
            .unwrap_or_else(|_| Cell::whole_domain(id, site, &domain, 0.0));
        let frame = scenario.density.at(0.0);
        let integrals = integrator.integrate(&cell, &frame);
        Self {
            id,
            domain,
            dynamics: scenario.dynamics,
            builder,
            integrator,
            controller: match scenario.safety {
                Some(safety) => Controller::with_safety(
                    law,
                    Self::for_controlled_points(safety, &scenario.dynamics),
                ),
                None => Controller::new(law),
            },
            frame,
            known: Vec::new(),
            cell,
            integrals,
            others: Vec::new(),
            safety: scenario
                .safety
                .map(|s| Self::for_controlled_points(s, &scenario.dynamics)),
            memo: None,
        }
    }

    /// Takes the integrals of a cell from `memo` when the very same cell
    /// was integrated already this tick (in one process, by the world's
    /// observer): the same bits, computed once.
    pub fn share_integrals(&mut self, memo: Option<Arc<IntegralsMemo>>) {
        self.memo = memo;
    }

    /// The barriers act on the controlled points; for a unicycle those are
    /// `l` ahead of the axle, so the distances grow by `2l` (pairs) and `l`
    /// (walls) for the robots' centres to keep the configured ones.
    fn for_controlled_points(
        s: SafetyParams,
        d: &coverage_dynamics::DynamicsParams,
    ) -> SafetyParams {
        match d.model {
            Model::SingleIntegrator => s,
            Model::Unicycle => SafetyParams {
                safety_distance: s.safety_distance + 2.0 * d.projection_distance,
                wall_margin: s.wall_margin + d.projection_distance,
                ..s
            },
        }
    }

    /// How far the safety barriers look (0 without safety): a robot must
    /// know every robot within this distance as well.
    pub fn safety_reach(&self) -> f64 {
        self.safety
            .map(|s| s.range * s.safety_distance)
            .unwrap_or(0.0)
    }

    /// The robot's id.
    pub fn id(&self) -> u32 {
        self.id
    }

    /// The law's parameters.
    pub fn law(&self) -> &LawParams {
        self.controller.params()
    }

    /// Phase 1: [`RobotBrain::locate`] then [`RobotBrain::integrate`].
    ///
    /// # Errors
    /// As [`RobotBrain::locate`].
    pub fn observe(
        &mut self,
        own: Vec2,
        known: &[(u32, Vec2)],
        known_radius: f64,
        density: &Density,
        t: f64,
    ) -> Result<Observation, CellError> {
        let obs = self.locate(own, known, known_radius)?;
        self.integrate(density, t);
        Ok(obs)
    }

    /// The cell of the robot whose controlled point is `own`, from the
    /// robots it knows (`known`, which must not contain itself), told that it
    /// knows every robot within `known_radius`. Positions outside the arena
    /// are projected.
    ///
    /// # Errors
    /// [`CellError`] for a non-finite position or a duplicate of the robot's
    /// own id; the previous cell is kept.
    pub fn locate(
        &mut self,
        own: Vec2,
        known: &[(u32, Vec2)],
        known_radius: f64,
    ) -> Result<Observation, CellError> {
        let site = self.project(own);
        self.known.clear();
        for &(j, p) in known {
            let q = if p.x.is_finite() && p.y.is_finite() {
                self.domain.project(p)
            } else {
                p
            };
            self.known.push((j, q));
        }
        self.builder
            .cell_into(&self.domain, self.id, site, &self.known, &mut self.cell)?;
        let required = required_radius(&self.cell);
        Ok(Observation {
            certified: known_radius >= required,
            required_radius: required,
        })
    }

    /// The integrals of the current cell under `density` at time `t`.
    pub fn integrate(&mut self, density: &Density, t: f64) {
        if let Some(m) = &self.memo {
            if m.get(&self.cell, t, density.latest_version(), &mut self.integrals) {
                return;
            }
        }
        density.at_into(t, &mut self.frame);
        self.integrator
            .integrate_into(&self.cell, &self.frame, &mut self.integrals);
    }

    /// The projection of a position onto the arena (non-finite stays as is,
    /// for the cell computation to reject).
    pub fn project(&self, p: Vec2) -> Vec2 {
        if p.x.is_finite() && p.y.is_finite() {
            self.domain.project(p)
        } else {
            p
        }
    }

    /// The cell of the last observation.
    pub fn cell(&self) -> &Cell {
        &self.cell
    }

    /// The integrals of the last observation.
    pub fn integrals(&self) -> &CellIntegrals {
        &self.integrals
    }

    /// `w_i` for Lee–Neumann's exchange (from the last observation).
    pub fn w(&self) -> Vec2 {
        self.controller.w(&self.integrals)
    }

    /// `min_energy_swarm`'s terms for the neighbours (from the last
    /// observation): `(j, (∂G_i/∂x_j)ᵀ e_i)`.
    pub fn neighbour_terms(&self) -> Vec<(u32, Vec2)> {
        self.controller.neighbour_terms(&self.integrals)
    }

    /// Phase 2: the law's command at `pose`, with the neighbours' `w_j`
    /// (or terms).
    pub fn decide(&mut self, pose: Pose, neighbor_w: &[Heard]) -> Decision {
        let out = if self.controller.has_safety() {
            self.others.clear();
            self.others.extend(self.known.iter().map(|k| k.1));
            let input = SafetyInput {
                position: self.cell.site,
                others: &self.others,
                arena: [self.domain.min, self.domain.max],
            };
            self.controller
                .step_safe(&self.integrals, neighbor_w, &input)
        } else {
            self.controller.step(&self.integrals, neighbor_w)
        };
        self.command_for(pose, out)
    }

    /// The command for an externally computed law output (Lee centralized).
    pub fn command_for(&self, pose: Pose, out: LawOutput) -> Decision {
        let command = match self.dynamics.model {
            Model::SingleIntegrator => Command::Velocity(out.u),
            Model::Unicycle => {
                let (v, omega) = to_unicycle(&self.dynamics, pose, out.u);
                Command::Unicycle { v, omega }
            }
        };
        Decision {
            u: out.u,
            command,
            delta: out.delta,
            status: out.status,
            nominal: out.nominal,
        }
    }
}
