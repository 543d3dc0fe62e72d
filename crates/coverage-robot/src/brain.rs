use coverage_density::{Density, DensityFrame};
use coverage_dynamics::{to_unicycle, Command, DynamicsParams, Model, Pose};
use coverage_geometry::{
    required_radius, Cell, CellBuilder, CellError, GeometryTolerances, Obstacle, Rect, Vec2,
};
use coverage_integrals::{CellIntegrals, Integrator};
use coverage_laws::{
    Clearance, Controller, Heard, LawOutput, LawParams, LawStatus, ObstacleParams, SafetyInput,
    SafetyParams,
};
use coverage_scenario::Scenario;

use std::sync::Arc;

use crate::{ExternalCommand, ExternalLaw, IntegralsSource, LocalView};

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
    obstacles: Vec<Obstacle>,
    clearances: Vec<Clearance>,
    /// Integrals already computed in this process (see
    /// [`IntegralsSource`]).
    source: Option<Arc<dyn IntegralsSource>>,
    /// A law from outside (Python) that decides instead of the scenario's
    /// when it answers (see [`ExternalLaw`]).
    external: Option<Arc<dyn ExternalLaw>>,
    /// The Delaunay neighbours and their positions, for the outside law.
    neighbours: Vec<(u32, Vec2)>,
    /// The time of the last integrals.
    t: f64,
}

impl RobotBrain {
    /// The brain of robot `id` in `scenario`, running `law`.
    pub fn new(id: u32, scenario: &Scenario, law: LawParams) -> Self {
        let domain = scenario.rect();
        let mut builder = CellBuilder::new(GeometryTolerances::default());
        let mut integrator =
            Integrator::new(scenario.quadrature_settings()).with_free_space(scenario.free_space());
        let obstacles = scenario.obstacles();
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
            controller: Controller::guarded(
                law,
                scenario
                    .safety
                    .map(|s| Self::for_controlled_points(s, &scenario.dynamics)),
                Some((
                    Self::obstacle_barrier(scenario.safety.as_ref(), &scenario.dynamics),
                    obstacles.len(),
                )),
            ),
            frame,
            known: Vec::new(),
            cell,
            integrals,
            others: Vec::new(),
            safety: scenario
                .safety
                .map(|s| Self::for_controlled_points(s, &scenario.dynamics)),
            obstacles,
            clearances: Vec::new(),
            source: None,
            external: None,
            neighbours: Vec::new(),
            t: 0.0,
        }
    }

    /// The obstacles' barrier on the controlled point: the walls' margin
    /// (grown by `l` for a unicycle, as the walls', so that the axle centre
    /// keeps the configured margin) and rate, and the speed below which the
    /// world's limits apply the command unchanged (so that what the barrier
    /// allowed is what happens).
    fn obstacle_barrier(
        safety: Option<&SafetyParams>,
        d: &coverage_dynamics::DynamicsParams,
    ) -> ObstacleParams {
        let p = ObstacleParams {
            max_speed: coverage_dynamics::unsaturated_speed(d),
            ..ObstacleParams::from_safety(safety)
        };
        match d.model {
            Model::SingleIntegrator => p,
            Model::Unicycle => ObstacleParams {
                margin: p.margin + d.projection_distance,
                ..p
            },
        }
    }

    /// Takes the integrals of a cell from `source` when the very same cell
    /// was integrated already this tick (in one process, by the run's
    /// observer): the same bits, computed once.
    pub fn share_integrals(&mut self, source: Option<Arc<dyn IntegralsSource>>) {
        self.source = source;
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

    /// Lets `law` decide each tick it answers (see [`ExternalLaw`]); the
    /// integrals are then taken in full if it reads derivatives
    /// ([`ExternalLaw::needs_derivatives`]), whatever the scenario's law
    /// reads.
    pub fn use_external(&mut self, law: Option<Arc<dyn ExternalLaw>>) {
        self.external = law;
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

    /// The integrals of the current cell under `density` at time `t`: for
    /// a law that reads no rate or derivative (Lloyd's, see
    /// [`coverage_laws::LawKind::needs_centroid_derivatives`]), only the
    /// mass, the centroid, `J_i` and `H_i`.
    pub fn integrate(&mut self, density: &Density, t: f64) {
        self.t = t;
        if let Some(m) = &self.source {
            if m.integrals_of(&self.cell, t, density.latest_version(), &mut self.integrals) {
                return;
            }
        }
        density.at_into(t, &mut self.frame);
        if self.needs_derivatives() {
            self.integrator
                .integrate_into(&self.cell, &self.frame, &mut self.integrals);
        } else {
            self.integrator
                .integrate_costs_into(&self.cell, &self.frame, &mut self.integrals);
        }
    }

    /// Whether this tick's integrals must be taken in full: the scenario's
    /// law or the outside one reads the centroid's derivatives.
    pub fn needs_derivatives(&self) -> bool {
        crate::needs_derivatives(self.law().kind, self.external.as_ref())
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

    /// `min_energy_swarm`: the rate this robot sends with its terms
    /// (`∂G_i/∂t - κ_f e_i`).
    pub fn shared_rate(&self) -> Vec2 {
        self.controller.shared_rate(&self.integrals)
    }

    /// Phase 2: the law's command at `pose`, with the neighbours' `w_j`
    /// (or terms).
    pub fn decide(&mut self, pose: Pose, neighbor_w: &[Heard]) -> Decision {
        if let Some(d) = self.decide_outside(pose) {
            return d;
        }
        let out = if self.controller.has_safety() {
            // Where it stands, which is the cell's site unless the cell was
            // built around an older position (real time with positions
            // every K > 1 ticks).
            let at = self.project(pose.controlled_point(&self.dynamics));
            self.with_surroundings(at, |c, g, input| c.step_safe(g, neighbor_w, input))
        } else {
            self.controller.step(&self.integrals, neighbor_w)
        };
        self.command_for(pose, out)
    }

    /// The outside law's command, if there is one and it answers: a point
    /// velocity goes through the safety constraints as the built-in laws'
    /// do; an error or a value that is not finite stops the robot.
    fn decide_outside(&mut self, pose: Pose) -> Option<Decision> {
        let law = self.external.clone()?;
        self.neighbours.clear();
        for j in self.cell.neighbors() {
            if let Some(p) = self.cell.peer(j) {
                self.neighbours.push((j, p));
            }
        }
        let view = LocalView {
            id: self.id,
            pose,
            t: self.t,
            position: self.cell.site,
            cell: &self.cell,
            neighbours: &self.neighbours,
            integrals: &self.integrals,
        };
        let finite = |u: Vec2| u.x.is_finite() && u.y.is_finite();
        let failed = LawOutput::new(Vec2::zeros(), 0.0, LawStatus::Failed);
        Some(match law.command(&view)? {
            Ok(ExternalCommand::Point(u)) if finite(u) => {
                let out = LawOutput::new(u, 0.0, LawStatus::Ok);
                let out = if self.controller.has_safety() {
                    let at = self.project(pose.controlled_point(&self.dynamics));
                    self.with_surroundings(at, |c, _, input| c.filter(out, input))
                } else {
                    out
                };
                self.command_for(pose, out)
            }
            Ok(ExternalCommand::Direct(command)) => {
                let u = match command {
                    Command::Velocity(u) => u,
                    Command::Unicycle { v, omega } => {
                        let (s, c) = pose.theta.sin_cos();
                        let l = self.dynamics.projection_distance;
                        Vec2::new(v * c - l * omega * s, v * s + l * omega * c)
                    }
                };
                if finite(u) {
                    Decision {
                        u,
                        command,
                        delta: 0.0,
                        status: LawStatus::Ok,
                        nominal: u,
                    }
                } else {
                    self.command_for(pose, failed)
                }
            }
            Ok(ExternalCommand::Point(_)) | Err(_) => self.command_for(pose, failed),
        })
    }

    /// Runs `f` on the controller with what the safety constraints see
    /// from the controlled point `site`: the known robots and the
    /// obstacles.
    fn with_surroundings<R>(
        &mut self,
        site: Vec2,
        f: impl FnOnce(&mut Controller, &CellIntegrals, &SafetyInput<'_>) -> R,
    ) -> R {
        self.others.clear();
        self.others.extend(self.known.iter().map(|k| k.1));
        self.clearances.clear();
        self.clearances.extend(self.obstacles.iter().map(|o| {
            let (distance, normal) = o.clearance(site);
            Clearance { distance, normal }
        }));
        let input = SafetyInput {
            position: site,
            others: &self.others,
            arena: [self.domain.min, self.domain.max],
            obstacles: &self.clearances,
        };
        f(&mut self.controller, &self.integrals, &input)
    }

    /// Passes a command computed elsewhere (Lee centralized) through this
    /// robot's safety constraints (walls, pairs, obstacles), as every other
    /// law's command is (see [`Controller::filter`]).
    pub fn guard(&mut self, out: LawOutput) -> LawOutput {
        if !self.controller.has_safety() {
            return out;
        }
        let site = self.cell.site;
        self.with_surroundings(site, |c, _, input| c.filter(out, input))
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
