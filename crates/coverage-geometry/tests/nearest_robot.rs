//! Cells agree with an independent method: classify a fine grid of points by
//! their nearest robot.

mod common;

use coverage_geometry::{tessellate, CellBuilder, Vec2};
use proptest::prelude::*;

proptest! {
    #![proptest_config(common::config(200))]

    #[test]
    fn grid_points_lie_in_the_cell_of_their_nearest_robot(sites in common::configuration(12)) {
        let d = common::domain();
        let t = tessellate(&d, &sites, &mut CellBuilder::default()).unwrap();
        let steps = 60;
        for a in 0..=steps {
            for b in 0..=steps {
                let q = Vec2::new(
                    d.min.x + (d.max.x - d.min.x) * a as f64 / steps as f64,
                    d.min.y + (d.max.y - d.min.y) * b as f64 / steps as f64,
                );
                let mut dist: Vec<(f64, usize)> =
                    sites.iter().enumerate().map(|(i, p)| ((q - p).norm(), i)).collect();
                dist.sort_by(|x, y| x.0.total_cmp(&y.0));
                // Skip points (nearly) equidistant to two robots: either cell is right.
                if dist.len() > 1 && dist[1].0 - dist[0].0 < 1e-9 {
                    continue;
                }
                let owner = dist[0].1;
                prop_assert!(t.cells[owner].contains(q, 1e-12), "{q:?} not in the cell of its nearest robot {owner}");
                for (i, c) in t.cells.iter().enumerate() {
                    if i != owner && !c.is_empty() {
                        prop_assert!(!c.contains(q, -1e-9), "{q:?} strictly inside the cell of {i}, nearest is {owner}");
                    }
                }
            }
        }
    }
}
