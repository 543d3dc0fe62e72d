//! A cell computed from the robots within a certified radius is the exact
//! cell, bit for bit; one that is not certified may differ.

mod common;

use coverage_geometry::{is_certified, required_radius, tessellate, CellBuilder, Vec2};
use proptest::prelude::*;

proptest! {
    #![proptest_config(common::config(1000))]

    #[test]
    fn certified_partial_cells_are_exact(sites in common::configuration(20), radius in 0.05f64..4.0) {
        let d = common::domain();
        let full = tessellate(&d, &sites, &mut CellBuilder::default()).unwrap();
        let mut b = CellBuilder::default();
        for (i, &p) in sites.iter().enumerate() {
            let known: Vec<(u32, Vec2)> = sites
                .iter()
                .enumerate()
                .filter(|(j, q)| *j != i && (*q - p).norm() <= radius)
                .map(|(j, q)| (j as u32, *q))
                .collect();
            let partial = b.cell(&d, i as u32, p, &known).unwrap();
            if is_certified(&partial, radius) {
                prop_assert_eq!(&partial, &full.cells[i]);
            }
            // The partial cell always contains the exact one.
            prop_assert!(partial.area() >= full.cells[i].area() - 1e-12);
        }
    }
}

#[test]
fn a_robot_that_knows_too_little_is_not_certified() {
    let d = common::domain();
    let sites = [Vec2::new(0.0, 0.0), Vec2::new(0.5, 0.0)];
    let mut b = CellBuilder::default();
    let alone = b.cell(&d, 0, sites[0], &[]).unwrap();
    // Knowing nobody within 0.4 m, the cell is the whole arena: the radius
    // needed is twice the distance to its far corner.
    assert!(!is_certified(&alone, 0.4));
    assert!((required_radius(&alone) - 2.0 * (1.6f64.hypot(1.0))).abs() < 1e-12);
}

proptest! {
    #![proptest_config(common::config(300))]

    #[test]
    fn the_grid_finds_exactly_the_robots_within_the_radius(sites in common::configuration(30), r in 0.0f64..4.0, k in 0usize..30) {
        let d = common::domain();
        let mut grid = coverage_geometry::SpatialGrid::default();
        grid.rebuild(&d, &sites, 0.3);
        let i = k % sites.len();
        let mut found = Vec::new();
        grid.within(sites[i], r, i as u32, &mut found);
        found.sort_by_key(|f| f.0);
        let expected: Vec<(u32, Vec2)> = sites
            .iter()
            .enumerate()
            .filter(|(j, q)| *j != i && (*q - sites[i]).norm_squared() <= r * r)
            .map(|(j, q)| (j as u32, *q))
            .collect();
        prop_assert_eq!(found, expected);
    }
}
