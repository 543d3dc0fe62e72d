//! The outside view of the swarm: every cell and its integrals, from every
//! position. No robot ever computes this; the run's record does, from the
//! poses the world reports.

use rayon::prelude::*;

use coverage_density::{Density, DensityFrame};
use coverage_geometry::{Cell, CellBuilder, CellError, Rect, SpatialGrid, Vec2};
use coverage_integrals::{CellIntegrals, Integrator, QuadratureSettings};

/// With [`Observer::parallel`], at least this many cells are computed on
/// rayon's pool; fewer cost more to hand out than to compute.
pub const PARALLEL_THRESHOLD: usize = 48;

/// The outside view of a swarm: every cell and its integrals from all
/// positions (what the run's record computes for J and H; robots never do
/// this).
#[derive(Debug, Clone)]
pub struct Observer {
    domain: Rect,
    builder: CellBuilder,
    integrator: Integrator,
    frame: DensityFrame,
    grid: SpatialGrid,
    scratch: Vec<(u32, Vec2)>,
    /// The integrals of every robot at the last [`Observer::observe`]
    /// (with [`Observer::costs_only`], only mass, centroid, `J_i`, `H_i`).
    pub integrals: Vec<CellIntegrals>,
    /// The cells of the last observation.
    pub cells: Vec<coverage_geometry::Cell>,
    parallel: bool,
    /// Compute only mass, centroid, `J_i` and `H_i`.
    costs_only: bool,
}

impl Observer {
    /// An observer of `domain` with the given quadrature.
    pub fn new(domain: Rect, quadrature: QuadratureSettings) -> Self {
        Self {
            domain,
            builder: CellBuilder::default(),
            integrator: Integrator::new(quadrature),
            frame: DensityFrame::default(),
            grid: SpatialGrid::default(),
            scratch: Vec::new(),
            integrals: Vec::new(),
            cells: Vec::new(),
            parallel: false,
            costs_only: false,
        }
    }

    /// Integrates over the free space around `free`'s obstacles (see
    /// [`Integrator::with_free_space`]).
    pub fn with_free_space(mut self, free: coverage_geometry::FreeSpace) -> Self {
        self.integrator = self.integrator.with_free_space(free);
        self
    }

    /// The free space the cells are integrated over.
    pub fn free_space(&self) -> &coverage_geometry::FreeSpace {
        self.integrator.free_space()
    }

    /// Computes only what a run's figures need: mass, centroid, `J_i` and
    /// `H_i` (the derivatives are left zero; the same bits for what is
    /// computed). Off, every integral is computed, as a robot computes its
    /// own (what robots of the same process may take instead of
    /// integrating again).
    pub fn costs_only(mut self, on: bool) -> Self {
        self.costs_only = on;
        self
    }

    /// Computes the cells of one observation on rayon's pool (from
    /// [`PARALLEL_THRESHOLD`] robots on), with bit-identical results: each
    /// cell is computed alone, and J and H are summed in order.
    pub fn parallel(mut self, on: bool) -> Self {
        self.parallel = on;
        self
    }

    /// Computes every robot's cell and integrals (positions are projected
    /// onto the arena, as the robots do). Returns `(J, H)`.
    ///
    /// # Errors
    /// [`CellError`] if a position is not finite.
    pub fn observe(
        &mut self,
        points: &[Vec2],
        density: &Density,
        t: f64,
    ) -> Result<(f64, f64), CellError> {
        let ids: Vec<u32> = (0..points.len() as u32).collect();
        self.observe_ids(&ids, points, density, t)
    }

    /// [`Observer::observe`] for robots with these ids (`ids[i]` at
    /// `points[i]`): the cells carry the robots' ids, as the robots' own do.
    ///
    /// # Errors
    /// [`CellError`] if a position is not finite.
    pub fn observe_ids(
        &mut self,
        ids: &[u32],
        points: &[Vec2],
        density: &Density,
        t: f64,
    ) -> Result<(f64, f64), CellError> {
        let full = !self.costs_only;
        let projected: Vec<Vec2> = points
            .iter()
            .map(|p| {
                if p.x.is_finite() && p.y.is_finite() {
                    self.domain.project(*p)
                } else {
                    *p
                }
            })
            .collect();
        density.at_into(t, &mut self.frame);
        let n = projected.len().max(1);
        let spacing = (self.domain.area() / n as f64).sqrt();
        self.grid.rebuild(&self.domain, &projected, spacing);
        self.cells.resize_with(projected.len(), || {
            coverage_geometry::Cell::whole_domain(0, Vec2::zeros(), &self.domain, 0.0)
        });
        self.integrals.truncate(projected.len());
        let diag = self.domain.diagonal();
        if self.parallel && projected.len() >= PARALLEL_THRESHOLD {
            // In place, into the buffers of the last observation.
            let (domain, grid, frame) = (&self.domain, &self.grid, &self.frame);
            let proto = (self.builder.clone(), self.integrator.clone());
            let n = projected.len();
            while self.integrals.len() < n {
                let c = &self.cells[self.integrals.len()];
                self.integrals.push(CellIntegrals::default_for(c));
            }
            let failed: Option<CellError> = self
                .cells
                .par_iter_mut()
                .zip(self.integrals.par_iter_mut())
                .zip(projected.par_iter().enumerate())
                .map_init(
                    || (proto.0.clone(), proto.1.clone(), Vec::new()),
                    |(builder, integrator, scratch), ((cell, g), (i, &p))| {
                        let at = (i, ids);
                        match certified_cell(
                            domain, grid, builder, scratch, at, p, spacing, diag, cell,
                        ) {
                            Ok(()) => {
                                integrate(integrator, cell, frame, g, full);
                                None
                            }
                            Err(e) => Some(e),
                        }
                    },
                )
                .reduce(|| None, |a, b| a.or(b));
            if let Some(e) = failed {
                return Err(e);
            }
        } else {
            for (i, &p) in projected.iter().enumerate() {
                certified_cell(
                    &self.domain,
                    &self.grid,
                    &mut self.builder,
                    &mut self.scratch,
                    (i, ids),
                    p,
                    spacing,
                    diag,
                    &mut self.cells[i],
                )?;
                if i >= self.integrals.len() {
                    self.integrals
                        .push(CellIntegrals::default_for(&self.cells[i]));
                }
                let (cell, frame) = (&self.cells[i], &self.frame);
                integrate(
                    &mut self.integrator,
                    cell,
                    frame,
                    &mut self.integrals[i],
                    full,
                );
            }
        }
        let (mut j, mut h) = (0.0, 0.0);
        for g in &self.integrals {
            j += g.j;
            h += g.h;
        }
        Ok((j, h))
    }
}

/// All the integrals, or only mass, centroid, `J_i` and `H_i` (the same
/// bits for those).
fn integrate(
    integrator: &mut Integrator,
    cell: &Cell,
    frame: &DensityFrame,
    out: &mut CellIntegrals,
    full: bool,
) {
    if full {
        integrator.integrate_into(cell, frame, out);
    } else {
        integrator.integrate_costs_into(cell, frame, out);
    }
}

/// Robot `ids[i]`'s cell from the robots within a radius that doubles from
/// 2.5 spacings until the cell is certified (everyone past twice the
/// arena's diagonal).
#[allow(clippy::too_many_arguments)]
fn certified_cell(
    domain: &Rect,
    grid: &SpatialGrid,
    builder: &mut CellBuilder,
    scratch: &mut Vec<(u32, Vec2)>,
    (i, ids): (usize, &[u32]),
    p: Vec2,
    spacing: f64,
    diag: f64,
    cell: &mut Cell,
) -> Result<(), CellError> {
    let mut r = 2.5 * spacing;
    loop {
        scratch.clear();
        let everyone = r >= 2.0 * diag;
        grid.within(
            p,
            if everyone { f64::MAX.sqrt() } else { r },
            i as u32,
            scratch,
        );
        for e in scratch.iter_mut() {
            e.0 = ids.get(e.0 as usize).copied().unwrap_or(e.0);
        }
        let id = ids.get(i).copied().unwrap_or(i as u32);
        builder.cell_into(domain, id, p, scratch, cell)?;
        if everyone || coverage_geometry::is_certified(cell, r) {
            return Ok(());
        }
        r *= 2.0;
    }
}

/// The smallest distance between two of `points` (infinity for fewer than
/// two), by a sweep along x.
pub fn min_pairwise_distance(points: &[Vec2]) -> f64 {
    let mut sorted: Vec<Vec2> = points
        .iter()
        .copied()
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .collect();
    sorted.sort_unstable_by(|a, b| a.x.total_cmp(&b.x));
    let mut best = f64::INFINITY;
    for i in 0..sorted.len() {
        for j in i + 1..sorted.len() {
            if sorted[j].x - sorted[i].x >= best {
                break;
            }
            best = best.min((sorted[j] - sorted[i]).norm());
        }
    }
    best
}
