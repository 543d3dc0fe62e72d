//! The integrals of one cell and the derivatives of its centroid.

use coverage_density::DensityFrame;
use coverage_geometry::{Cell, EdgeLabel, FreeSpace};

use crate::cull::{cut_distances, segment_distance2, CellBox};
use crate::erf::ErfRef;
use crate::exp::exp;
use crate::{GaussLegendre, Mat2, QuadratureSettings, Vec2};

/// Everything a coverage law needs from one robot's cell at one time.
#[derive(Debug, Clone, PartialEq)]
pub struct CellIntegrals {
    /// The robot.
    pub id: u32,
    /// Its position `x_i`.
    pub position: Vec2,
    /// `m_i = ∫_{V_i} phi`.
    pub mass: f64,
    /// `G_i = (1/m_i) ∫_{V_i} q phi` (the position itself for an empty cell).
    pub centroid: Vec2,
    /// `Ṁ_i = ∫_{V_i} ∂phi/∂t`.
    pub mass_rate: f64,
    /// `∂G_i/∂t = (1/m_i) ∫_{V_i} (q - G_i) ∂phi/∂t`; also the `Ġ_i` of eq. (6).
    pub dg_dt: Vec2,
    /// `∂G_i/∂x_i` (row `a` = component `a` of `G_i`, column `b` = of `x_i`).
    pub dg_dx_self: Mat2,
    /// `∂G_i/∂x_j` for each Delaunay neighbour `j`, sorted by id.
    pub dg_dx_neighbors: Vec<(u32, Mat2)>,
    /// `J_i = ½ ||x_i - G_i||²`.
    pub j: f64,
    /// `H_i = ∫_{V_i} ||q - x_i||² phi` (eq. 5).
    pub h: f64,
    /// The cell has no interior (see the geometry crate's corner cases).
    pub empty: bool,
    /// The cell has an edge from a coincident-robot tie-break, whose motion
    /// is not differentiable: its derivative terms are left out.
    pub has_tie: bool,
}

impl CellIntegrals {
    /// `∂G_i/∂x_j`, zero if `j` is not a neighbour.
    pub fn dg_dx(&self, j: u32) -> Mat2 {
        if j == self.id {
            return self.dg_dx_self;
        }
        self.dg_dx_neighbors
            .binary_search_by_key(&j, |p| p.0)
            .map(|k| self.dg_dx_neighbors[k].1)
            .unwrap_or_else(|_| Mat2::zeros())
    }

    /// Integrals to be filled in for `cell` (those of an empty cell at its
    /// site until then).
    pub fn default_for(cell: &Cell) -> Self {
        Self::empty_at(cell.id, cell.site)
    }

    /// `x_i - G_i`.
    pub fn error(&self) -> Vec2 {
        self.position - self.centroid
    }

    fn empty_at(id: u32, position: Vec2) -> Self {
        Self {
            id,
            position,
            mass: 0.0,
            centroid: position,
            mass_rate: 0.0,
            dg_dt: Vec2::zeros(),
            dg_dx_self: Mat2::zeros(),
            dg_dx_neighbors: Vec::new(),
            j: 0.0,
            h: 0.0,
            empty: true,
            has_tie: false,
        }
    }
}

/// Per-bump constants of one cell computation.
#[derive(Debug, Clone, Copy)]
struct BumpTerms {
    c: Vec2,
    vel: Vec2,
    w: f64,
    /// `-1/w`, `1/sqrt(w)` and `2 weight / w`: the loop multiplies.
    neg_inv_w: f64,
    inv_sqrt_w: f64,
    k: f64,
    half_sqrt_pi_w: f64,
    weight: f64,
    weight_rate: f64,
    /// `(x_i - c_x)/sqrt(w)`: the lower limit of the x-antiderivative.
    x_ref: ErfRef,
    /// `c_x - x_i`.
    ax: f64,
    /// A node whose antiderivative's segment is this far (squared) from the
    /// centre leaves the bump out (see the `cull` module).
    cut2: f64,
}

/// Moments of `phi` along one neighbour edge, in coordinates relative to `x_i`.
#[derive(Debug, Clone, Copy)]
struct EdgeMoments {
    j: u32,
    mass: f64,
    first: Vec2,
    second: Mat2,
}

/// Area sums over one polygon, relative to the robot's position.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    mass: f64,
    first: Vec2,
    h: f64,
    mass_rate: f64,
    first_rate: Vec2,
}

impl Sums {
    fn minus(self, o: Sums) -> Sums {
        Sums {
            mass: self.mass - o.mass,
            first: self.first - o.first,
            h: self.h - o.h,
            mass_rate: self.mass_rate - o.mass_rate,
            first_rate: self.first_rate - o.first_rate,
        }
    }

    fn plus(self, o: Sums) -> Sums {
        Sums {
            mass: self.mass + o.mass,
            first: self.first + o.first,
            h: self.h + o.h,
            mass_rate: self.mass_rate + o.mass_rate,
            first_rate: self.first_rate + o.first_rate,
        }
    }
}

/// A free region whose area is below this fraction of its cell's is empty:
/// what is left is rounding in the difference of the cell and its holes.
pub const EMPTY_FREE_FRACTION: f64 = 1e-9;

/// Computes [`CellIntegrals`] with a fixed rule and reusable buffers.
///
/// With obstacles ([`Integrator::with_free_space`]) every integral is over
/// the free region: the cell's minus those of the parts obstacles cover
/// (the holes, see [`FreeSpace`]). A hole's pieces of bisector carry the
/// opposite sign, so the edge integrals run along the free parts of each
/// shared edge only; its obstacle edges are fixed and carry none.
#[derive(Debug, Clone)]
pub struct Integrator {
    settings: QuadratureSettings,
    rule: GaussLegendre,
    bumps: Vec<BumpTerms>,
    cut2: Vec<f64>,
    cull: bool,
    edges: Vec<EdgeMoments>,
    free: FreeSpace,
    holes: Vec<Cell>,
}

impl Default for Integrator {
    fn default() -> Self {
        Self::new(QuadratureSettings::default())
    }
}

impl Integrator {
    /// An integrator with `settings` (assumed valid; see
    /// [`QuadratureSettings::validate`]; out-of-range values are clamped).
    pub fn new(settings: QuadratureSettings) -> Self {
        Self {
            rule: GaussLegendre::new(settings.nodes_per_segment.clamp(1, 64)),
            settings,
            bumps: Vec::new(),
            cut2: Vec::new(),
            cull: true,
            edges: Vec::new(),
            free: FreeSpace::default(),
            holes: Vec::new(),
        }
    }

    /// Integrates over the free space around `free`'s obstacles.
    pub fn with_free_space(mut self, free: FreeSpace) -> Self {
        self.free = free;
        self
    }

    /// The free space in use (no obstacles by default).
    pub fn free_space(&self) -> &FreeSpace {
        &self.free
    }

    /// The settings in use.
    pub fn settings(&self) -> &QuadratureSettings {
        &self.settings
    }

    /// Integrates every bump, however far (culling is on by default; see
    /// [`crate::CULL_TOLERANCE`]): what the culled integrals are checked
    /// against.
    pub fn without_culling(mut self) -> Self {
        self.cull = false;
        self
    }

    /// How many of the frame's bumps the last cell integrated (the others
    /// were culled).
    pub fn bumps_used(&self) -> usize {
        self.bumps.len()
    }

    /// The parts of the last integrated cell that obstacles cover.
    pub fn holes(&self) -> &[Cell] {
        &self.holes
    }

    /// The integrals of `cell` under the density frozen in `frame`.
    pub fn integrate(&mut self, cell: &Cell, frame: &DensityFrame) -> CellIntegrals {
        let mut out = CellIntegrals::empty_at(cell.id, cell.site);
        self.integrate_into(cell, frame, &mut out);
        out
    }

    /// As [`Integrator::integrate`], writing into `out` (reusing its buffer).
    pub fn integrate_into(&mut self, cell: &Cell, frame: &DensityFrame, out: &mut CellIntegrals) {
        self.integrate_with(cell, frame, out, true);
    }

    /// Only what an observer of the swarm needs: mass, centroid, `J_i` and
    /// `H_i` (the rates and the centroid's derivatives are left zero). The
    /// quantities it computes are the same operations in the same order as
    /// in [`Integrator::integrate_into`], so they are bit-identical to it.
    pub fn integrate_costs_into(
        &mut self,
        cell: &Cell,
        frame: &DensityFrame,
        out: &mut CellIntegrals,
    ) {
        self.integrate_with(cell, frame, out, false);
    }

    fn integrate_with(
        &mut self,
        cell: &Cell,
        frame: &DensityFrame,
        out: &mut CellIntegrals,
        derivatives: bool,
    ) {
        let site = cell.site;
        out.id = cell.id;
        out.position = site;
        out.dg_dx_neighbors.clear();
        let has_tie = cell.labels.iter().any(|l| matches!(l, EdgeLabel::Tie(_)));
        if !self.free.is_empty() {
            self.free.holes_into(cell, &mut self.holes);
        } else {
            self.holes.clear();
        }
        let area = cell.area();
        let covered: f64 = self.holes.iter().map(Cell::area).sum();
        let free_area = area - covered;
        let all_covered = !self.holes.is_empty() && free_area <= EMPTY_FREE_FRACTION * area;
        if cell.is_empty() || all_covered {
            let keep = std::mem::take(&mut out.dg_dx_neighbors);
            *out = CellIntegrals::empty_at(cell.id, site);
            out.dg_dx_neighbors = keep;
            out.has_tie = has_tie;
            return;
        }
        out.empty = false;
        out.has_tie = has_tie;

        self.bumps.clear();
        if self.cull {
            let cell_box = CellBox::of(cell, free_area, self.holes.len());
            cut_distances(&cell_box, frame, &mut self.cut2);
        } else {
            self.cut2.clear();
            self.cut2.resize(frame.bumps.len(), f64::INFINITY);
        }
        let mut min_width = f64::INFINITY;
        for (b, &cut2) in frame.bumps.iter().zip(&self.cut2) {
            if cut2 == f64::NEG_INFINITY {
                continue; // the whole cell is beyond the bump's reach
            }
            min_width = min_width.min(b.width);
            let neg_inv_w = -1.0 / b.width;
            let inv_sqrt_w = 1.0 / b.width.sqrt();
            self.bumps.push(BumpTerms {
                c: b.center,
                vel: b.velocity,
                w: b.width,
                neg_inv_w,
                inv_sqrt_w,
                k: 2.0 / b.width * b.weight,
                half_sqrt_pi_w: 0.5 * (std::f64::consts::PI * b.width).sqrt(),
                cut2,
                weight: b.weight,
                weight_rate: b.weight_rate,
                x_ref: {
                    let xx = site.x - b.center.x;
                    ErfRef::new(xx * inv_sqrt_w, exp(xx * xx * neg_inv_w))
                },
                ax: b.center.x - site.x,
            });
        }
        let pass = Pass {
            rule: &self.rule,
            bumps: &self.bumps,
            site,
            base: frame.base,
            seg_len: self.settings.segment_per_sqrt_width * min_width.sqrt(),
            max_segments: self.settings.max_segments_per_edge,
            derivatives,
        };
        self.edges.clear();
        let mut sums = pass.accumulate(cell, 1.0, &mut self.edges);
        if !self.holes.is_empty() {
            let own = self.edges.len();
            let mut covered = Sums::default();
            for hole in &self.holes {
                covered = covered.plus(pass.accumulate(hole, -1.0, &mut self.edges));
            }
            sums = sums.minus(covered);
            merge_edges(&mut self.edges, own);
        }

        let mass = sums.mass;
        out.mass = mass;
        let g = sums.first / mass;
        out.centroid = site + g;
        out.mass_rate = sums.mass_rate;
        out.dg_dt = (sums.first_rate - g * sums.mass_rate) / mass;
        out.j = 0.5 * g.norm_squared();
        out.h = sums.h;

        let mut self_block = Mat2::zeros();
        for em in &self.edges {
            let Some(pj) = cell.peer(em.j) else { continue };
            let delta = pj - site;
            let d = delta.norm();
            let common = em.second - g * em.first.transpose();
            self_block += common / (mass * d);
            let cross = common - em.first * delta.transpose() + g * delta.transpose() * em.mass;
            out.dg_dx_neighbors.push((em.j, -cross / (mass * d)));
        }
        out.dg_dx_self = self_block;
        out.dg_dx_neighbors.sort_unstable_by_key(|p| p.0);
    }
}

/// Adds the holes' edge moments (from `own` on) into the cell's own ones
/// with the same neighbour, in place; a hole's piece of an edge the cell
/// does not count as shared is dropped.
fn merge_edges(edges: &mut Vec<EdgeMoments>, own: usize) {
    for k in own..edges.len() {
        let e = edges[k];
        if let Some(target) = edges[..own].iter_mut().find(|t| t.j == e.j) {
            target.mass += e.mass;
            target.first += e.first;
            target.second += e.second;
        }
    }
    edges.truncate(own);
}

/// What one pass over a polygon's edges shares with the others.
struct Pass<'a> {
    rule: &'a GaussLegendre,
    bumps: &'a [BumpTerms],
    site: Vec2,
    base: f64,
    seg_len: f64,
    max_segments: usize,
    derivatives: bool,
}

impl Pass<'_> {
    /// The area sums of `poly` by Green's theorem, and the moments along
    /// its shared edges (times `sign`) pushed onto `edges`.
    fn accumulate(&self, poly: &Cell, sign: f64, edges: &mut Vec<EdgeMoments>) -> Sums {
        let site = self.site;
        let base = self.base;
        let derivatives = self.derivatives;
        // Accumulators (relative to the site).
        let mut mass = 0.0;
        let mut first = Vec2::zeros();
        let mut h = 0.0;
        let mut mass_rate = 0.0;
        let mut first_rate = Vec2::zeros();

        for edge in poly.edges() {
            let len = edge.length();
            let dy = edge.b.y - edge.a.y;
            let neighbor = match edge.label {
                EdgeLabel::Neighbor(j) if derivatives && len > poly.min_edge_length => Some(j),
                _ => None,
            };
            if dy == 0.0 && neighbor.is_none() {
                continue;
            }
            let nseg = if self.seg_len.is_finite() {
                ((len / self.seg_len).ceil() as usize).clamp(1, self.max_segments)
            } else {
                1
            };
            let mut em = EdgeMoments {
                j: neighbor.unwrap_or(0),
                mass: 0.0,
                first: Vec2::zeros(),
                second: Mat2::zeros(),
            };
            let inv = 1.0 / nseg as f64;
            for seg in 0..nseg {
                for (&s, &gw) in self.rule.nodes.iter().zip(&self.rule.weights) {
                    let s = (seg as f64 + s) * inv;
                    let wq = gw * inv;
                    let q = edge.a + (edge.b - edge.a) * s;
                    let r = q - site;
                    let fy = dy * wq;
                    // Base: antiderivatives in x of 1, r_x, r_y, |r|².
                    mass += base * r.x * fy;
                    first.x += base * 0.5 * r.x * r.x * fy;
                    first.y += base * r.y * r.x * fy;
                    h += base * (r.x * r.x * r.x / 3.0 + r.y * r.y * r.x) * fy;
                    let mut phi = base;
                    for b in self.bumps {
                        if segment_distance2(b.c, site.x, q.x, q.y) >= b.cut2 {
                            continue;
                        }
                        let xx = q.x - b.c.x;
                        let yy = q.y - b.c.y;
                        let ex = exp(xx * xx * b.neg_inv_w);
                        let ey = exp(yy * yy * b.neg_inv_w);
                        phi += b.weight * ex * ey;
                        if fy == 0.0 {
                            continue;
                        }
                        let a0 = b.half_sqrt_pi_w * b.x_ref.diff(xx * b.inv_sqrt_w, ex);
                        let a1 = -0.5 * b.w * ex;
                        let a2 = 0.5 * b.w * (a0 - xx * ex);
                        let f = ey * fy;
                        let ax = b.ax;
                        mass += b.weight * a0 * f;
                        first.x += b.weight * (a1 + ax * a0) * f;
                        first.y += b.weight * a0 * r.y * f;
                        h += b.weight * (a2 + 2.0 * ax * a1 + (ax * ax + r.y * r.y) * a0) * f;
                        if !derivatives {
                            continue;
                        }
                        let k = b.k;
                        let rate0 = b.weight_rate * a0 + k * (b.vel.x * a1 + b.vel.y * yy * a0);
                        mass_rate += rate0 * f;
                        first_rate.x += (b.weight_rate * (a1 + ax * a0)
                            + k * (b.vel.x * (a2 + ax * a1) + b.vel.y * yy * (a1 + ax * a0)))
                            * f;
                        first_rate.y += r.y * rate0 * f;
                    }
                    if neighbor.is_some() {
                        let ds = len * wq * phi;
                        em.mass += ds;
                        em.first += r * ds;
                        em.second += r * r.transpose() * ds;
                    }
                }
            }
            if neighbor.is_some() {
                if sign != 1.0 {
                    em.mass *= sign;
                    em.first *= sign;
                    em.second *= sign;
                }
                edges.push(em);
            }
        }
        Sums {
            mass,
            first,
            h,
            mass_rate,
            first_rate,
        }
    }
}
