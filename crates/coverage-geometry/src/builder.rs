//! Computing one robot's clipped Voronoi cell from the robots it knows.

use crate::clip::{clip_half_plane, merge_close, HalfPlane};
use crate::{Cell, EdgeLabel, GeometryTolerances, Rect, Side, Vec2};

/// Why a cell could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CellError {
    /// The robot's own position is NaN or infinite.
    #[error("robot {id}: position ({x}, {y}) is not finite")]
    SiteNotFinite {
        /// Robot id.
        id: u32,
        /// Given x.
        x: f64,
        /// Given y.
        y: f64,
    },
    /// The robot's own position lies outside the domain.
    #[error("robot {id}: position ({x}, {y}) is outside the domain")]
    SiteOutsideDomain {
        /// Robot id.
        id: u32,
        /// Given x.
        x: f64,
        /// Given y.
        y: f64,
    },
    /// Another robot's position is NaN or infinite.
    #[error("robot {id}: neighbour {other} has a non-finite position")]
    OtherNotFinite {
        /// Robot id.
        id: u32,
        /// The offending neighbour.
        other: u32,
    },
    /// The robot's own id appears among the others.
    #[error("robot {id}: its own id appears among the other robots")]
    SelfAmongOthers {
        /// Robot id.
        id: u32,
    },
}

/// Computes cells with reusable buffers: after the first calls, computing a
/// cell allocates nothing but the returned [`Cell`] (and nothing at all with
/// [`CellBuilder::cell_into`]).
#[derive(Debug, Clone)]
pub struct CellBuilder {
    tol: GeometryTolerances,
    order: Vec<(f64, u32, Vec2)>,
    buf_v: Vec<Vec2>,
    buf_l: Vec<EdgeLabel>,
}

impl Default for CellBuilder {
    fn default() -> Self {
        Self::new(GeometryTolerances::default())
    }
}

impl CellBuilder {
    /// A builder with the given tolerances.
    pub fn new(tol: GeometryTolerances) -> Self {
        Self {
            tol,
            order: Vec::new(),
            buf_v: Vec::new(),
            buf_l: Vec::new(),
        }
    }

    /// The tolerances in use.
    pub fn tolerances(&self) -> &GeometryTolerances {
        &self.tol
    }

    /// The cell of robot `id` at `site` in `domain`, given the positions of
    /// other robots (in any order; far ones are skipped cheaply).
    ///
    /// The result is exact with respect to the robots given. Whether it is
    /// exact for the whole swarm is what [`crate::is_certified`] decides.
    /// Robots are processed by increasing distance (ties by id), so the result
    /// depends only on the robots near `site`, not on the order or on
    /// far-away extra robots: two callers that know different supersets of the
    /// relevant robots get bit-identical cells.
    ///
    /// # Errors
    /// [`CellError`] if `site` is not finite or outside `domain` (beyond the
    /// `outside` tolerance), if another position is not finite, or if `id`
    /// is among `others`.
    pub fn cell(
        &mut self,
        domain: &Rect,
        id: u32,
        site: Vec2,
        others: &[(u32, Vec2)],
    ) -> Result<Cell, CellError> {
        let mut cell = Cell::whole_domain(id, site, domain, 0.0);
        self.cell_into(domain, id, site, others, &mut cell)?;
        Ok(cell)
    }

    /// As [`CellBuilder::cell`], writing into `out` (reusing its buffers).
    ///
    /// # Errors
    /// As [`CellBuilder::cell`].
    pub fn cell_into(
        &mut self,
        domain: &Rect,
        id: u32,
        site: Vec2,
        others: &[(u32, Vec2)],
        out: &mut Cell,
    ) -> Result<(), CellError> {
        let scale = domain.diagonal();
        if !(site.x.is_finite() && site.y.is_finite()) {
            return Err(CellError::SiteNotFinite {
                id,
                x: site.x,
                y: site.y,
            });
        }
        if !domain.contains(site, self.tol.outside * scale) {
            return Err(CellError::SiteOutsideDomain {
                id,
                x: site.x,
                y: site.y,
            });
        }
        self.order.clear();
        for &(j, p) in others {
            if j == id {
                return Err(CellError::SelfAmongOthers { id });
            }
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(CellError::OtherNotFinite { id, other: j });
            }
            self.order.push(((p - site).norm(), j, p));
        }
        self.order
            .sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));

        out.id = id;
        out.site = site;
        out.min_edge_length = self.tol.merge * scale;
        out.vertices.clear();
        out.vertices.extend_from_slice(&domain.corners());
        out.labels.clear();
        out.labels.extend_from_slice(&[
            EdgeLabel::Wall(Side::Bottom),
            EdgeLabel::Wall(Side::Right),
            EdgeLabel::Wall(Side::Top),
            EdgeLabel::Wall(Side::Left),
        ]);

        let eps = self.tol.on_line * scale;
        let merge = self.tol.merge * scale;
        let coincident = self.tol.coincident * scale;
        for idx in 0..self.order.len() {
            let (d, j, p) = self.order[idx];
            let reach = out.max_vertex_distance();
            if out.vertices.len() < 3 || d > 2.0 * reach + eps {
                // No farther robot can cut this cell (Cortés' bound).
                break;
            }
            let (n, c, label) = if d <= coincident {
                let n = if j > id {
                    Vec2::new(1.0, 0.0)
                } else {
                    Vec2::new(-1.0, 0.0)
                };
                (n, n.dot(&site), EdgeLabel::Tie(j))
            } else {
                let n = (p - site) / d;
                (n, n.dot(&((p + site) * 0.5)), EdgeLabel::Neighbor(j))
            };
            clip_half_plane(
                &out.vertices,
                &out.labels,
                HalfPlane { n, c, eps, label },
                &mut self.buf_v,
                &mut self.buf_l,
            );
            std::mem::swap(&mut out.vertices, &mut self.buf_v);
            std::mem::swap(&mut out.labels, &mut self.buf_l);
            merge_close(&mut out.vertices, &mut out.labels, merge);
        }
        out.peers.clear();
        for label in &out.labels {
            if let Some(j) = label.robot() {
                if let Some(&(_, _, p)) = self.order.iter().find(|o| o.1 == j) {
                    out.peers.push((j, p));
                }
            }
        }
        out.peers.sort_unstable_by_key(|p| p.0);
        out.peers.dedup_by_key(|p| p.0);
        Ok(())
    }
}
