//! A memo of cell integrals for cores that share one process.

use std::collections::BTreeMap;
use std::sync::RwLock;

use coverage_geometry::Cell;
use coverage_integrals::CellIntegrals;

/// The integrals of each robot's cell as the world's observer computed them
/// this tick, with the cell, the time and the density version: a memo of a
/// pure function.
///
/// In one process (the in-process simulation) the world's observer and
/// every robot integrate bit-identical cells under the same density at the
/// same time: the world first, when the tick begins; each robot then finds
/// its own cell here instead of integrating it again. A hit is an exact
/// match of every number the integrals depend on, so the result is the
/// same bits as integrating. Processes on a network share nothing and have
/// no memo.
#[derive(Debug, Default)]
pub struct IntegralsMemo {
    slots: RwLock<Slots>,
}

#[derive(Debug, Default)]
struct Slots {
    t: u64,
    version: u32,
    by_id: BTreeMap<u32, (Cell, CellIntegrals)>,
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
        s.t = t.to_bits();
        s.version = version;
        if s.by_id.len() > cells.len() {
            let keep: std::collections::BTreeSet<u32> = cells.iter().map(|c| c.id).collect();
            s.by_id.retain(|id, _| keep.contains(id));
        }
        for (cell, g) in cells.iter().zip(integrals) {
            match s.by_id.get_mut(&cell.id) {
                Some((c, i)) => {
                    c.clone_from(cell);
                    i.clone_from(g);
                }
                None => {
                    s.by_id.insert(cell.id, (cell.clone(), g.clone()));
                }
            }
        }
    }

    /// The integrals of `cell` at `t` under `version` into `out`, if the
    /// very same cell was integrated; returns whether it was.
    pub fn get(&self, cell: &Cell, t: f64, version: u32, out: &mut CellIntegrals) -> bool {
        let Ok(s) = self.slots.read() else {
            return false;
        };
        if s.t != t.to_bits() || s.version != version {
            return false;
        }
        match s.by_id.get(&cell.id) {
            Some((c, g)) if same(c, cell) => {
                out.clone_from(g);
                true
            }
            _ => false,
        }
    }
}
