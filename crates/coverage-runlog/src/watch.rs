//! The swarm observed from outside, tick by tick, from what the world
//! reports: the poses it sent (which the cells are made of) and the density
//! updates it scheduled (which the costs are integrated under).

use coverage_core::{TickState, WorldOutput};
use coverage_density::Density;
use coverage_dynamics::DynamicsParams;
use coverage_geometry::{FreeSpace, Rect, Vec2};
use coverage_scenario::Scenario;

use crate::observer::{min_pairwise_distance, Observer};

/// What the record saw of one tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// Tick.
    pub k: u64,
    /// `t_k = k · dt`.
    pub t: f64,
    /// The members' controlled points projected onto the arena (what the
    /// cells are made of), in the order of [`TickState::ids`].
    pub points: Vec<Vec2>,
    /// `J(x_k, t_k)` over the members' cells.
    pub j: f64,
    /// `H(x_k, t_k)`.
    pub h: f64,
    /// The smallest distance between two robots' centres.
    pub min_distance: f64,
    /// Whether some robot's centre is outside the arena.
    pub outside: bool,
    /// The smallest signed distance from a robot's centre to an obstacle
    /// (negative inside one; infinite without obstacles).
    pub min_obstacle_clearance: f64,
}

/// Follows a world's outputs and observes every tick it begins: every cell
/// and its integrals ([`Observer`]) under the density as the world holds it
/// (the scenario's, with each update the world scheduled).
#[derive(Debug, Clone)]
pub struct WorldObserver {
    domain: Rect,
    dynamics: DynamicsParams,
    density: Density,
    free: FreeSpace,
    observer: Observer,
    /// Why an observation or an update failed, the first time one did.
    error: Option<String>,
}

impl WorldObserver {
    /// An observer of a world running `scenario` that integrates only what
    /// a run's figures need ([`Observer::costs_only`]).
    pub fn new(scenario: &Scenario) -> Self {
        Self {
            domain: scenario.rect(),
            dynamics: scenario.dynamics,
            density: scenario.density.clone(),
            free: scenario.free_space(),
            observer: Observer::new(scenario.rect(), scenario.quadrature_settings())
                .with_free_space(scenario.free_space())
                .costs_only(true),
            error: None,
        }
    }

    /// Integrates every cell in full, as the robots do (for a driver that
    /// hands the integrals to robots of the same process).
    pub fn full_integrals(mut self) -> Self {
        self.observer = self.observer.costs_only(false);
        self
    }

    /// Computes the cells on rayon's pool for large swarms (see
    /// [`Observer::parallel`]); the same bits.
    pub fn parallel(mut self, on: bool) -> Self {
        self.observer = self.observer.parallel(on);
        self
    }

    /// Takes one of the world's outputs: a density update it scheduled is
    /// held from now on, and a tick it began is observed.
    pub fn take(&mut self, out: &WorldOutput) -> Option<Observation> {
        match out {
            WorldOutput::Began(state) => Some(self.observe(state)),
            WorldOutput::Scheduled { update, .. } => {
                if let Err(e) = self.density.push_update(update.clone()) {
                    self.fail(format!("density update {}: {e}", update.version));
                }
                None
            }
            _ => None,
        }
    }

    /// Observes the tick `state` began: every member's cell and its
    /// integrals at `t_k`. Positions that are not finite leave J and H not
    /// numbers for the tick, and [`WorldObserver::error`] says so.
    pub fn observe(&mut self, s: &TickState) -> Observation {
        let points: Vec<Vec2> = s
            .poses
            .iter()
            .map(|p| p.controlled_point(&self.dynamics))
            .collect();
        let (j, h) = match self
            .observer
            .observe_ids(&s.ids, &points, &self.density, s.t)
        {
            Ok(costs) => costs,
            Err(e) => {
                self.fail(format!("tick {}: {e}", s.k));
                (f64::NAN, f64::NAN)
            }
        };
        let centres: Vec<Vec2> = s.poses.iter().map(|p| p.position()).collect();
        Observation {
            k: s.k,
            t: s.t,
            points: points.iter().map(|p| self.domain.project(*p)).collect(),
            j,
            h,
            min_distance: min_pairwise_distance(&centres),
            outside: centres.iter().any(|c| !self.domain.contains(*c, 0.0)),
            min_obstacle_clearance: centres
                .iter()
                .map(|c| self.free.clearance(*c))
                .fold(f64::INFINITY, f64::min),
        }
    }

    fn fail(&mut self, why: String) {
        self.error.get_or_insert(why);
    }

    /// The cells and integrals of the last observation.
    pub fn observer(&self) -> &Observer {
        &self.observer
    }

    /// The density, with the updates scheduled so far.
    pub fn density(&self) -> &Density {
        &self.density
    }

    /// Why an observation failed, if one did.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }
}
