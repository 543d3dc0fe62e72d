//! A uniform bucket grid for "which robots are within r of p" queries.

use crate::{Rect, Vec2};

/// Robots bucketed on a uniform grid over the domain (positions outside the
/// domain go to the nearest border bucket). Rebuilt each tick; the buffers
/// are reused.
#[derive(Debug, Clone, Default)]
pub struct SpatialGrid {
    min: Vec2,
    cell: f64,
    nx: usize,
    ny: usize,
    starts: Vec<usize>,
    entries: Vec<(u32, Vec2)>,
    scratch: Vec<(usize, u32, Vec2)>,
}

impl SpatialGrid {
    /// Rebuilds the grid for `points` (robot id = index) with buckets of
    /// about `cell_size` metres.
    pub fn rebuild(&mut self, domain: &Rect, points: &[Vec2], cell_size: f64) {
        let size = domain.max - domain.min;
        let cell = if cell_size.is_finite() && cell_size > 0.0 {
            cell_size
        } else {
            size.x.max(size.y)
        };
        self.min = domain.min;
        self.nx = ((size.x / cell).ceil() as usize).clamp(1, 4096);
        self.ny = ((size.y / cell).ceil() as usize).clamp(1, 4096);
        self.cell = cell;
        self.scratch.clear();
        for (i, p) in points.iter().enumerate() {
            let b = self.bucket_of(*p);
            self.scratch.push((b, i as u32, *p));
        }
        self.scratch.sort_unstable_by_key(|e| (e.0, e.1));
        self.starts.clear();
        self.starts.resize(self.nx * self.ny + 1, 0);
        for e in &self.scratch {
            self.starts[e.0 + 1] += 1;
        }
        for b in 0..self.nx * self.ny {
            self.starts[b + 1] += self.starts[b];
        }
        self.entries.clear();
        self.entries.extend(self.scratch.iter().map(|e| (e.1, e.2)));
    }

    fn coords(&self, p: Vec2) -> (usize, usize) {
        let fx = ((p.x - self.min.x) / self.cell).floor();
        let fy = ((p.y - self.min.y) / self.cell).floor();
        let cx = if fx.is_finite() {
            fx.clamp(0.0, (self.nx - 1) as f64) as usize
        } else {
            0
        };
        let cy = if fy.is_finite() {
            fy.clamp(0.0, (self.ny - 1) as f64) as usize
        } else {
            0
        };
        (cx, cy)
    }

    fn bucket_of(&self, p: Vec2) -> usize {
        let (cx, cy) = self.coords(p);
        cy * self.nx + cx
    }

    /// Appends to `out` every robot other than `exclude` within `r` of `p`
    /// (the order is the grid's; the cell builder sorts by distance anyway).
    pub fn within(&self, p: Vec2, r: f64, exclude: u32, out: &mut Vec<(u32, Vec2)>) {
        if self.nx == 0 {
            return;
        }
        let lo = self.coords(p - Vec2::new(r, r));
        let hi = self.coords(p + Vec2::new(r, r));
        let r2 = r * r;
        for cy in lo.1..=hi.1 {
            for cx in lo.0..=hi.0 {
                let b = cy * self.nx + cx;
                for &(j, q) in &self.entries[self.starts[b]..self.starts[b + 1]] {
                    if j != exclude && (q - p).norm_squared() <= r2 {
                        out.push((j, q));
                    }
                }
            }
        }
    }

    /// Number of robots in the grid.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether the grid holds no robot.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}
