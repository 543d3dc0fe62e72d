//! Convex obstacles: validated polygons, signed distances, and the part of a
//! cell that an obstacle covers.
//!
//! A robot's free region is its cell minus the obstacles. Each obstacle is
//! convex, so its intersection with a (convex) cell is convex too: the cell
//! clipped by the obstacle's edge lines. The free region is then the cell
//! with these convex *holes* taken out (obstacles do not overlap, so the
//! holes do not either), and every area integral over it is the cell's
//! minus the holes'. A hole's edges are pieces of the cell's own edges
//! (bisectors keep their labels, so their Leibniz terms drop out where
//! they run inside an obstacle) and pieces of the obstacle's edges
//! ([`EdgeLabel::Obstacle`]: fixed in space, like the walls).

use crate::clip::{clip_half_plane, merge_close, HalfPlane};
use crate::{Cell, EdgeLabel, GeometryTolerances, Rect, Vec2};

/// Why a polygon is not a valid obstacle.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObstacleError {
    /// Fewer than three vertices.
    #[error("expected at least 3 vertices [x, y], got {0}")]
    TooFewVertices(usize),
    /// A coordinate is NaN or infinite.
    #[error("vertex {0} is not finite")]
    NotFinite(usize),
    /// The polygon turns both ways, or winds around more than once.
    #[error("not convex (at vertex {0})")]
    NotConvex(usize),
    /// Three consecutive vertices on one line, or two equal ones.
    #[error("vertices {0}, {1} and {2} are collinear or repeated")]
    Collinear(usize, usize, usize),
}

/// A convex polygon that robots must stay out of and that is not covered.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    index: u32,
    /// Counter-clockwise.
    vertices: Vec<Vec2>,
    /// `normals[k]`: the unit outward normal of the edge from `vertices[k]`.
    normals: Vec<Vec2>,
    min: Vec2,
    max: Vec2,
}

/// Cross products of consecutive edges below this, relative to the squared
/// diameter, count as collinear.
pub const COLLINEAR_TOLERANCE: f64 = 1e-10;

impl Obstacle {
    /// A validated obstacle from its vertices in either orientation;
    /// `index` (its place in the scenario) labels the edges it cuts.
    ///
    /// # Errors
    /// [`ObstacleError`] naming the first vertex at fault.
    pub fn new(index: u32, points: &[Vec2]) -> Result<Self, ObstacleError> {
        let n = points.len();
        if n < 3 {
            return Err(ObstacleError::TooFewVertices(n));
        }
        if let Some(k) = points
            .iter()
            .position(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            return Err(ObstacleError::NotFinite(k));
        }
        let mut vertices = points.to_vec();
        let twice_area: f64 = (0..n)
            .map(|k| cross(vertices[k], vertices[(k + 1) % n]))
            .sum();
        // The input's own numbering in errors, whatever the orientation.
        let reversed = twice_area < 0.0;
        if reversed {
            vertices.reverse();
        }
        let original = |k: usize| if reversed { n - 1 - k } else { k };
        let mut min = vertices[0];
        let mut max = vertices[0];
        for v in &vertices {
            min = min.inf(v);
            max = max.sup(v);
        }
        let scale2 = (max - min).norm_squared();
        let mut turning = 0.0;
        for k in 0..n {
            let (a, b, c) = (vertices[k], vertices[(k + 1) % n], vertices[(k + 2) % n]);
            let turn = cross(b - a, c - b);
            if turn.abs() <= COLLINEAR_TOLERANCE * scale2 {
                let (i, j, l) = (original(k), original((k + 1) % n), original((k + 2) % n));
                let mut ids = [i, j, l];
                ids.sort_unstable();
                return Err(ObstacleError::Collinear(ids[0], ids[1], ids[2]));
            }
            if turn < 0.0 {
                return Err(ObstacleError::NotConvex(original((k + 1) % n)));
            }
            turning += turn.atan2((b - a).dot(&(c - b)));
        }
        // Left turns only, but a simple convex polygon turns exactly once.
        if turning > 3.0 * std::f64::consts::PI {
            return Err(ObstacleError::NotConvex(0));
        }
        let normals = (0..n)
            .map(|k| {
                let d = vertices[(k + 1) % n] - vertices[k];
                Vec2::new(d.y, -d.x) / d.norm()
            })
            .collect();
        Ok(Self {
            index,
            vertices,
            normals,
            min,
            max,
        })
    }

    /// Its place in the scenario.
    pub fn index(&self) -> u32 {
        self.index
    }

    /// The vertices, counter-clockwise.
    pub fn vertices(&self) -> &[Vec2] {
        &self.vertices
    }

    /// The bounding box `(min, max)`.
    pub fn bounds(&self) -> (Vec2, Vec2) {
        (self.min, self.max)
    }

    /// The area.
    pub fn area(&self) -> f64 {
        let n = self.vertices.len();
        let o = self.vertices[0];
        0.5 * (1..n - 1)
            .map(|k| cross(self.vertices[k] - o, self.vertices[k + 1] - o))
            .sum::<f64>()
    }

    /// The signed distance from `p` to the obstacle (negative inside) and
    /// its gradient: the unit vector pointing away from the obstacle (from
    /// the nearest boundary point to `p` outside; the outward normal of the
    /// nearest edge inside or on the boundary).
    pub fn clearance(&self, p: Vec2) -> (f64, Vec2) {
        let n = self.vertices.len();
        let (mut worst, mut worst_k) = (f64::NEG_INFINITY, 0);
        for k in 0..n {
            let s = self.normals[k].dot(&(p - self.vertices[k]));
            if s > worst {
                (worst, worst_k) = (s, k);
            }
        }
        if worst <= 0.0 {
            return (worst, self.normals[worst_k]);
        }
        let mut best = (f64::INFINITY, Vec2::zeros());
        for k in 0..n {
            let q = nearest_on_segment(p, self.vertices[k], self.vertices[(k + 1) % n]);
            let d = (p - q).norm();
            if d < best.0 {
                best = (d, q);
            }
        }
        let (d, q) = best;
        let normal = if d > 0.0 {
            (p - q) / d
        } else {
            self.normals[worst_k]
        };
        (d, normal)
    }

    /// Whether `p` lies in the closed obstacle grown by `slack` along each
    /// edge's normal.
    pub fn contains(&self, p: Vec2, slack: f64) -> bool {
        (0..self.vertices.len()).all(|k| self.normals[k].dot(&(p - self.vertices[k])) <= slack)
    }

    /// Whether the two obstacles share interior: the area of their
    /// intersection exceeds `tolerance` (absolute, m²).
    pub fn overlaps(&self, other: &Obstacle, tolerance: f64) -> bool {
        let mut piece = Cell {
            id: 0,
            site: other.vertices[0],
            vertices: other.vertices.clone(),
            labels: vec![EdgeLabel::Obstacle(other.index); other.vertices.len()],
            min_edge_length: 0.0,
            peers: Vec::new(),
        };
        let (mut bv, mut bl) = (Vec::new(), Vec::new());
        self.clip(&mut piece, 0.0, 0.0, &mut bv, &mut bl);
        piece.area() > tolerance
    }

    /// Clips `piece` (convex, counter-clockwise) to this obstacle in place.
    fn clip(
        &self,
        piece: &mut Cell,
        eps: f64,
        merge: f64,
        buf_v: &mut Vec<Vec2>,
        buf_l: &mut Vec<EdgeLabel>,
    ) {
        for (v, nrm) in self.vertices.iter().zip(&self.normals) {
            if piece.vertices.len() < 3 {
                break;
            }
            let hp = HalfPlane {
                n: *nrm,
                c: nrm.dot(v),
                eps,
                label: EdgeLabel::Obstacle(self.index),
            };
            clip_half_plane(&piece.vertices, &piece.labels, hp, buf_v, buf_l);
            std::mem::swap(&mut piece.vertices, buf_v);
            std::mem::swap(&mut piece.labels, buf_l);
            merge_close(&mut piece.vertices, &mut piece.labels, merge);
        }
    }
}

/// The obstacles of an arena with what cutting cells needs: the domain's
/// scale for the tolerances, and buffers.
#[derive(Debug, Clone, Default)]
pub struct FreeSpace {
    obstacles: Vec<Obstacle>,
    eps: f64,
    merge: f64,
    buf_v: Vec<Vec2>,
    buf_l: Vec<EdgeLabel>,
}

impl FreeSpace {
    /// The free space of `domain` around `obstacles` (validated; see
    /// [`Obstacle::new`]), with the tolerances of the cells.
    pub fn new(domain: &Rect, obstacles: Vec<Obstacle>, tol: &GeometryTolerances) -> Self {
        let scale = domain.diagonal();
        Self {
            obstacles,
            eps: tol.on_line * scale,
            merge: tol.merge * scale,
            buf_v: Vec::new(),
            buf_l: Vec::new(),
        }
    }

    /// The obstacles.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// Whether there are none (the free space is the whole domain).
    pub fn is_empty(&self) -> bool {
        self.obstacles.is_empty()
    }

    /// The parts of `cell` that obstacles cover, each a convex
    /// counter-clockwise polygon with labelled edges (in obstacle order,
    /// empty ones left out), written into `holes` (its cells reused). The
    /// cell's free region is `cell` minus these.
    pub fn holes_into(&mut self, cell: &Cell, holes: &mut Vec<Cell>) {
        let mut used = 0;
        if cell.is_empty() {
            holes.truncate(0);
            return;
        }
        let (cmin, cmax) = bounds(&cell.vertices);
        for ob in &self.obstacles {
            if ob.max.x < cmin.x || ob.min.x > cmax.x || ob.max.y < cmin.y || ob.min.y > cmax.y {
                continue;
            }
            if used == holes.len() {
                holes.push(cell.clone());
            }
            let piece = &mut holes[used];
            piece.id = cell.id;
            piece.site = cell.site;
            piece.min_edge_length = cell.min_edge_length;
            piece.vertices.clear();
            piece.vertices.extend_from_slice(&cell.vertices);
            piece.labels.clear();
            piece.labels.extend_from_slice(&cell.labels);
            piece.peers.clear();
            piece.peers.extend_from_slice(&cell.peers);
            ob.clip(
                piece,
                self.eps,
                self.merge,
                &mut self.buf_v,
                &mut self.buf_l,
            );
            if !piece.is_empty() && piece.area() > 0.0 {
                used += 1;
            }
        }
        holes.truncate(used);
    }

    /// The parts of `cell` that obstacles cover (see [`FreeSpace::holes_into`]).
    pub fn holes(&mut self, cell: &Cell) -> Vec<Cell> {
        let mut out = Vec::new();
        self.holes_into(cell, &mut out);
        out
    }

    /// The area of `cell`'s free region.
    pub fn free_area(&mut self, cell: &Cell) -> f64 {
        let holes = self.holes(cell);
        cell.area() - holes.iter().map(Cell::area).sum::<f64>()
    }

    /// The smallest signed distance from `p` to an obstacle (negative
    /// inside one; infinite without obstacles).
    pub fn clearance(&self, p: Vec2) -> f64 {
        self.obstacles
            .iter()
            .map(|o| o.clearance(p).0)
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether `p` lies inside an obstacle (not on its boundary).
    pub fn blocked(&self, p: Vec2) -> bool {
        self.obstacles
            .iter()
            .any(|o| o.contains(p, 0.0) && o.clearance(p).0 < 0.0)
    }
}

fn bounds(vertices: &[Vec2]) -> (Vec2, Vec2) {
    let mut min = Vec2::repeat(f64::INFINITY);
    let mut max = Vec2::repeat(f64::NEG_INFINITY);
    for v in vertices {
        min = min.inf(v);
        max = max.sup(v);
    }
    (min, max)
}

fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

fn nearest_on_segment(p: Vec2, a: Vec2, b: Vec2) -> Vec2 {
    let d = b - a;
    let len2 = d.norm_squared();
    if len2 == 0.0 {
        return a;
    }
    let t = ((p - a).dot(&d) / len2).clamp(0.0, 1.0);
    a + d * t
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poly(p: &[[f64; 2]]) -> Vec<Vec2> {
        p.iter().map(|q| Vec2::new(q[0], q[1])).collect()
    }

    #[test]
    fn either_orientation_is_counter_clockwise_and_errors_name_input_vertices() {
        let cw =
            Obstacle::new(0, &poly(&[[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]])).unwrap();
        assert!((cw.area() - 1.0).abs() < 1e-15);
        let dent = poly(&[[0.0, 0.0], [1.0, 0.0], [0.2, 0.2], [0.0, 1.0]]);
        assert_eq!(Obstacle::new(0, &dent), Err(ObstacleError::NotConvex(2)));
        let mut rev = dent.clone();
        rev.reverse();
        // Reversed input: the dent is its vertex 1.
        assert_eq!(Obstacle::new(0, &rev), Err(ObstacleError::NotConvex(1)));
        let star = poly(&[
            [1.0, 0.0],
            [-0.8, 0.6],
            [0.3, -0.95],
            [0.3, 0.95],
            [-0.8, -0.6],
        ]);
        assert!(matches!(
            Obstacle::new(0, &star),
            Err(ObstacleError::NotConvex(_))
        ));
        let repeated = poly(&[[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
        assert!(matches!(
            Obstacle::new(0, &repeated),
            Err(ObstacleError::Collinear(..))
        ));
    }

    #[test]
    fn clearance_is_signed_with_a_unit_gradient() {
        let o = Obstacle::new(0, &poly(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])).unwrap();
        let (d, n) = o.clearance(Vec2::new(2.0, 0.5));
        assert!((d - 1.0).abs() < 1e-15 && (n - Vec2::new(1.0, 0.0)).norm() < 1e-15);
        let (d, n) = o.clearance(Vec2::new(2.0, 2.0));
        assert!((d - 2f64.sqrt()).abs() < 1e-15);
        assert!((n - Vec2::new(1.0, 1.0) / 2f64.sqrt()).norm() < 1e-15);
        let (d, n) = o.clearance(Vec2::new(0.5, 0.1));
        assert!((d + 0.1).abs() < 1e-15 && (n - Vec2::new(0.0, -1.0)).norm() < 1e-15);
    }

    #[test]
    fn overlap_needs_shared_interior() {
        let a = Obstacle::new(0, &poly(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])).unwrap();
        let touching = Obstacle::new(1, &poly(&[[1.0, 0.0], [2.0, 0.0], [1.0, 1.0]])).unwrap();
        let inside = Obstacle::new(2, &poly(&[[0.2, 0.2], [0.4, 0.2], [0.3, 0.4]])).unwrap();
        assert!(!a.overlaps(&touching, 1e-12));
        assert!(a.overlaps(&inside, 1e-12) && inside.overlaps(&a, 1e-12));
    }
}
