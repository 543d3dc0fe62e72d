//! The robot's presence in the neighbourhood keys: the cell it publishes
//! (and answers queries) in, and the cells around it it listens to.

use std::collections::BTreeSet;

use coverage_wire::{CellKey, NeighbourGrid, Pattern, Topic};

use crate::io::Net;

/// Which grid cells a robot publishes in and listens to.
#[derive(Debug, Clone)]
pub(crate) struct Watch {
    pub grid: NeighbourGrid,
    /// Every robot within this distance of the robot publishes on a
    /// watched cell.
    pub radius: f64,
    /// The cell the robot publishes in.
    own: Option<CellKey>,
    /// The cells that meet the disc of `radius`.
    watched: Vec<CellKey>,
    /// Scratch for the next set of watched cells.
    scratch: Vec<CellKey>,
    /// The cells subscribed to: the watched ones, and some no longer
    /// watched that are let go of a few at a time.
    subscribed: BTreeSet<CellKey>,
    /// Ticks in a row with the radius comfortably above what is asked.
    pub slack_ticks: u32,
    /// Whether a cell has been certified since the watch started.
    pub settled: bool,
    /// Subscriptions dropped per update at most
    /// ([`super::Tuning::unsubscribe_per_update`]).
    unsubscribe_per_update: usize,
}

impl Watch {
    /// A watch of `radius` on `grid` that lets go of at most
    /// `unsubscribe_per_update` cells per update (at least one).
    pub fn new(grid: NeighbourGrid, radius: f64, unsubscribe_per_update: usize) -> Self {
        Self {
            grid,
            radius,
            own: None,
            watched: Vec::new(),
            scratch: Vec::new(),
            subscribed: BTreeSet::new(),
            slack_ticks: 0,
            settled: false,
            unsubscribe_per_update: unsubscribe_per_update.max(1),
        }
    }

    /// The cell the robot publishes in.
    pub fn own_cell(&self) -> Option<CellKey> {
        self.own
    }

    /// The robot's own key (where it publishes and answers queries).
    pub fn own_topic(&self, id: u32) -> Option<Topic> {
        self.own.map(|c| Topic::Neighbourhood(c, id))
    }

    /// Moves the robot's own key to the cell of `point` and its
    /// subscriptions to the cells within `radius` of it, changing only what
    /// changed. Cells no longer watched are let go of at most a few per
    /// update; until then their positions still arrive, and are as good as
    /// any.
    pub fn update(&mut self, id: u32, point: [f64; 2], radius: f64, out: &mut impl Extend<Net>) {
        let cell = self.grid.cell_of(point);
        if self.own != Some(cell) {
            if let Some(old) = self.own_topic(id) {
                out.extend([Net::Unserve(old)]);
            }
            self.own = Some(cell);
            out.extend([Net::Serve(Topic::Neighbourhood(cell, id))]);
        }
        self.radius = radius;
        self.grid
            .cells_within_into(point, radius, &mut self.scratch);
        if self.scratch == self.watched && self.subscribed.len() == self.watched.len() {
            return; // the same cells, and none left to let go of
        }
        std::mem::swap(&mut self.scratch, &mut self.watched);
        let dropped: Vec<CellKey> = self
            .subscribed
            .iter()
            .filter(|c| !self.watched.contains(c))
            .take(self.unsubscribe_per_update)
            .copied()
            .collect();
        for c in &dropped {
            self.subscribed.remove(c);
            out.extend([Net::Unsubscribe(Pattern::Cell(*c))]);
        }
        for &c in &self.watched {
            if self.subscribed.insert(c) {
                out.extend([Net::Subscribe(Pattern::Cell(c))]);
            }
        }
    }

    /// The cells currently watched.
    pub fn block(&self) -> &[CellKey] {
        &self.watched
    }

    /// The cells within `radius` of `point` that are not watched.
    pub fn cells_beyond(&self, point: [f64; 2], radius: f64) -> Vec<CellKey> {
        self.grid
            .cells_within(point, radius)
            .into_iter()
            .filter(|c| !self.watched.contains(c))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_narrower_watch_lets_go_of_at_most_four_cells_per_update() {
        // 100 robots on a 10 × 10 arena: 1 m cells.
        let grid = NeighbourGrid::for_arena([0.0, 10.0], [0.0, 10.0], 100);
        let mut w = Watch::new(grid, 6.0, 4);
        let mut out = Vec::new();
        w.update(3, [5.5, 5.5], 6.0, &mut out);
        let wide = w.block().len();
        assert!(out.contains(&Net::Serve(Topic::Neighbourhood(CellKey { x: 5, y: 5 }, 3))));
        assert_eq!(
            out.iter()
                .filter(|n| matches!(n, Net::Subscribe(_)))
                .count(),
            wide
        );
        let mut dropped = Vec::new();
        for _ in 0..100 {
            let mut out = Vec::new();
            w.update(3, [5.5, 5.5], 1.0, &mut out);
            let n = out
                .iter()
                .filter(|n| matches!(n, Net::Unsubscribe(_)))
                .count();
            assert!(n <= 4);
            if n == 0 {
                break;
            }
            dropped.push(n);
        }
        let narrow = w.block().len();
        assert_eq!(dropped.iter().sum::<usize>(), wide - narrow);
        assert!(dropped.len() > 1, "{dropped:?}");
    }

    #[test]
    fn moving_to_another_cell_moves_the_robots_own_key() {
        let grid = NeighbourGrid::for_arena([0.0, 3.0], [0.0, 1.0], 3);
        let mut w = Watch::new(grid, 2.0, 4);
        let mut out = Vec::new();
        w.update(1, [1.5, 0.5], 2.0, &mut out);
        out.clear();
        w.update(1, [2.5, 0.5], 2.0, &mut out);
        assert_eq!(
            out,
            vec![
                Net::Unserve(Topic::Neighbourhood(CellKey { x: 1, y: 0 }, 1)),
                Net::Serve(Topic::Neighbourhood(CellKey { x: 2, y: 0 }, 1)),
            ]
        );
    }
}
