//! Properties of the tessellation on thousands of random configurations.

mod common;

use coverage_geometry::{tessellate, CellBuilder};
use proptest::prelude::*;

proptest! {
    #![proptest_config(common::config(3000))]

    #[test]
    fn cells_partition_the_domain(sites in common::configuration(14)) {
        let d = common::domain();
        let t = tessellate(&d, &sites, &mut CellBuilder::default()).unwrap();
        let total: f64 = t.cells.iter().map(|c| c.area()).sum();
        prop_assert!(((total - d.area()) / d.area()).abs() <= 1e-12, "areas sum to {total}");
        for c in &t.cells {
            prop_assert!(c.area() >= 0.0);
        }
    }

    #[test]
    fn each_robot_lies_in_its_own_cell(sites in common::configuration(14)) {
        let d = common::domain();
        let t = tessellate(&d, &sites, &mut CellBuilder::default()).unwrap();
        for c in &t.cells {
            prop_assert!(c.contains(c.site, 1e-12 * d.diagonal()), "robot {} outside its cell", c.id);
        }
    }

    #[test]
    fn cells_are_convex_and_counter_clockwise(sites in common::configuration(14)) {
        let d = common::domain();
        let t = tessellate(&d, &sites, &mut CellBuilder::default()).unwrap();
        for c in t.cells.iter().filter(|c| !c.is_empty()) {
            let n = c.vertices.len();
            for k in 0..n {
                let a = c.vertices[k];
                let b = c.vertices[(k + 1) % n];
                let e = c.vertices[(k + 2) % n];
                let cross = (b - a).x * (e - b).y - (b - a).y * (e - b).x;
                prop_assert!(cross >= -1e-12, "cell {} turns clockwise at vertex {}", c.id, k + 1);
            }
        }
    }

    #[test]
    fn neighbour_relation_is_symmetric(sites in common::configuration(14)) {
        let d = common::domain();
        let t = tessellate(&d, &sites, &mut CellBuilder::default()).unwrap();
        let d_min = sites
            .iter()
            .enumerate()
            .flat_map(|(i, p)| sites[i + 1..].iter().map(move |q| (p - q).norm()))
            .filter(|&dist| dist > 1e-12 * d.diagonal())
            .fold(f64::INFINITY, f64::min);
        // Coincident robots are the documented exception (see the crate docs).
        let tied = |i: u32| {
            let p = sites[i as usize];
            sites.iter().enumerate().any(|(j, q)| j != i as usize && (p - q).norm() <= 1e-12 * d.diagonal())
        };
        for c in t.cells.iter().filter(|c| !tied(c.id)) {
            for j in c.neighbors().into_iter().filter(|&j| !tied(j)) {
                let other = &t.cells[j as usize];
                // An edge at the length threshold may be seen from one side
                // only; anything longer must be seen from both.
                let len = c.shared_edge(j).unwrap().length();
                // A bisector's direction is computed from x_j - x_i: its
                // rounding error grows like 1e-16 / d, and an edge's end
                // lies on another bisector, so the closest pair sets the
                // tolerance.
                let tol = 1e-9 + 1e-14 / d_min;
                if len > tol {
                    prop_assert!(other.neighbors().contains(&c.id), "{} sees {} but not back", c.id, j);
                    let back = other.shared_edge(c.id).unwrap().length();
                    prop_assert!((back - len).abs() <= tol, "shared edge {}-{}: {len} vs {back}, d_min = {d_min}", c.id, j);
                }
            }
        }
    }
}
