use coverage_density::{Density, DensityFrame};
use coverage_geometry::{CellBuilder, CellError, Rect, SpatialGrid, Vec2};
use coverage_integrals::{CellIntegrals, Integrator, QuadratureSettings};

/// The outside view of a swarm: every cell and its integrals from all
/// positions (what the world computes for J and H; robots never do this).
#[derive(Debug, Clone)]
pub struct Observer {
    domain: Rect,
    builder: CellBuilder,
    integrator: Integrator,
    frame: DensityFrame,
    grid: SpatialGrid,
    scratch: Vec<(u32, Vec2)>,
    /// The integrals of every robot at the last [`Observer::observe`].
    pub integrals: Vec<CellIntegrals>,
    /// The cells of the last observation.
    pub cells: Vec<coverage_geometry::Cell>,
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
        }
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
        let (mut j, mut h) = (0.0, 0.0);
        for (i, &p) in projected.iter().enumerate() {
            let mut r = 2.5 * spacing;
            loop {
                self.scratch.clear();
                let everyone = r >= 2.0 * diag;
                self.grid.within(
                    p,
                    if everyone { f64::MAX.sqrt() } else { r },
                    i as u32,
                    &mut self.scratch,
                );
                self.builder.cell_into(
                    &self.domain,
                    i as u32,
                    p,
                    &self.scratch,
                    &mut self.cells[i],
                )?;
                if everyone || coverage_geometry::is_certified(&self.cells[i], r) {
                    break;
                }
                r *= 2.0;
            }
            let g = self.integrator.integrate(&self.cells[i], &self.frame);
            j += g.j;
            h += g.h;
            if i < self.integrals.len() {
                self.integrals[i] = g;
            } else {
                self.integrals.push(g);
            }
        }
        Ok((j, h))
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
