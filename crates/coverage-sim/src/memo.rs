//! A memo of cell integrals for cores that share one process.

use std::sync::RwLock;

use rayon::prelude::*;

use coverage_geometry::Cell;
use coverage_integrals::CellIntegrals;

/// The integrals of each robot's cell as the run's observer computed them
/// this tick, with the cell, the time and the density version: a memo of a
/// pure function.
///
/// In one process (the in-process simulation) the run's observer and every
/// robot integrate bit-identical cells under the same density at the same
/// time: the observer first, when the world reports the tick begun; each
/// robot then finds its own cell here instead of integrating it again. A
/// hit is an exact match of every number the integrals depend on, so the
/// result is the same bits as integrating. Processes on a network share
/// nothing and have no memo.
#[derive(Debug, Default)]
pub struct IntegralsMemo {
    slots: RwLock<Slots>,
}

/// From this many cells on, [`IntegralsMemo::record`] copies them on
/// rayon's pool (the copy is the world's, on the one thread between ticks).
pub const PARALLEL_RECORD: usize = 48;

#[derive(Debug, Default)]
struct Slots {
    t: u64,
    version: u32,
    /// The cells and their integrals, in the order recorded.
    slots: Vec<(Cell, CellIntegrals)>,
    /// `(id, slot)`, ascending by id.
    by_id: Vec<(u32, usize)>,
}

/// Whether two cells are the same bits.
fn same(a: &Cell, b: &Cell) -> bool {
    let v = |x: &coverage_geometry::Vec2, y: &coverage_geometry::Vec2| {
        x.x.to_bits() == y.x.to_bits() && x.y.to_bits() == y.y.to_bits()
    };
    a.id == b.id
        && v(&a.site, &b.site)
        && a.min_edge_length.to_bits() == b.min_edge_length.to_bits()
        && a.vertices.len() == b.vertices.len()
        && a.vertices.iter().zip(&b.vertices).all(|(x, y)| v(x, y))
        && a.labels == b.labels
        && a.peers.len() == b.peers.len()
        && a.peers
            .iter()
            .zip(&b.peers)
            .all(|(x, y)| x.0 == y.0 && v(&x.1, &y.1))
}

impl IntegralsMemo {
    /// An empty memo.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records this tick's cells and their integrals, computed at time `t`
    /// under density `version`, replacing the last tick's (their memory is
    /// reused).
    pub fn record(&self, t: f64, version: u32, cells: &[Cell], integrals: &[CellIntegrals]) {
        let Ok(mut s) = self.slots.write() else {
            return;
        };
        let s = &mut *s;
        s.t = t.to_bits();
        s.version = version;
        let n = cells.len().min(integrals.len());
        s.slots.truncate(n);
        while s.slots.len() < n {
            let i = s.slots.len();
            s.slots.push((cells[i].clone(), integrals[i].clone()));
        }
        let copy =
            |((c, g), (cell, gi)): ((&mut Cell, &mut CellIntegrals), (&Cell, &CellIntegrals))| {
                c.clone_from(cell);
                g.clone_from(gi);
            };
        let pairs = cells.iter().zip(integrals);
        if n >= PARALLEL_RECORD {
            s.slots
                .par_iter_mut()
                .map(|(c, g)| (c, g))
                .zip(cells.par_iter().zip(integrals.par_iter()))
                .for_each(copy);
        } else {
            s.slots
                .iter_mut()
                .map(|(c, g)| (c, g))
                .zip(pairs)
                .for_each(copy);
        }
        let same_ids = s.by_id.len() == n && s.by_id.iter().all(|&(id, i)| cells[i].id == id);
        if !same_ids {
            s.by_id.clear();
            s.by_id
                .extend(cells[..n].iter().enumerate().map(|(i, c)| (c.id, i)));
            s.by_id.sort_unstable();
        }
    }
}

impl coverage_robot::IntegralsSource for IntegralsMemo {
    /// The integrals of `cell` at `t` under `version` into `out`, if the
    /// very same cell was integrated; returns whether it was.
    fn integrals_of(&self, cell: &Cell, t: f64, version: u32, out: &mut CellIntegrals) -> bool {
        let Ok(s) = self.slots.read() else {
            return false;
        };
        if s.t != t.to_bits() || s.version != version {
            return false;
        }
        let slot = s
            .by_id
            .binary_search_by_key(&cell.id, |e| e.0)
            .ok()
            .and_then(|k| s.slots.get(s.by_id[k].1));
        match slot {
            Some((c, g)) if same(c, cell) => {
                out.clone_from(g);
                true
            }
            _ => false,
        }
    }
}
