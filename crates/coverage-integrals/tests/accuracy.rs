//! The fast contour quadrature against the independent 2-D reference.

mod common;

use coverage_geometry::CellBuilder;
use coverage_integrals::{reference, GaussLegendre, Integrator, QuadratureSettings, Vec2};
use proptest::prelude::*;

/// The documented accuracy of the default rule (relative, per quantity).
const DOCUMENTED_RELATIVE_ERROR: f64 = 1e-9;

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(f64::MIN_POSITIVE)
}

proptest! {
    #![proptest_config(common::config(60))]

    #[test]
    fn area_integrals_match_the_refined_reference(sites in common::configuration(), t in 0.0f64..60.0) {
        for (name, density) in common::densities() {
            let frame = density.at(t);
            for i in 0..sites.len() {
                let cell = common::cell_of(&sites, i);
                let fast = Integrator::default().integrate(&cell, &frame);
                let refd = reference::area_integrals(&cell, &frame, 3, 12);
                let mscale = refd.mass;
                prop_assert!(rel(fast.mass, refd.mass, mscale) <= DOCUMENTED_RELATIVE_ERROR, "{name} mass {} vs {}", fast.mass, refd.mass);
                let g_ref = cell.site + refd.first / refd.mass;
                // Centroid: relative to the cell's size.
                let size = cell.max_vertex_distance();
                prop_assert!((fast.centroid - g_ref).norm() / size <= DOCUMENTED_RELATIVE_ERROR, "{name} centroid");
                // H relative to its bound M · size² (every point of the
                // convex cell is within `size` of the site), as the centroid
                // is relative to the size: a sliver cell by the wall has a
                // tiny H whose rounding is not.
                let hscale = refd.h.max(refd.mass * size * size);
                prop_assert!(rel(fast.h, refd.h, hscale) <= DOCUMENTED_RELATIVE_ERROR, "{name} H {} vs {}", fast.h, refd.h);
                let rate_scale = refd.mass_rate.abs().max(1e-6 * refd.mass);
                prop_assert!(rel(fast.mass_rate, refd.mass_rate, rate_scale) <= DOCUMENTED_RELATIVE_ERROR, "{name} Mdot {} vs {}", fast.mass_rate, refd.mass_rate);
                let dgdt_ref = (refd.first_rate - refd.first / refd.mass * refd.mass_rate) / refd.mass;
                // Ġ is a difference of two terms that can cancel (where the
                // density barely moves, Ġ is nanometres per second while the
                // terms are not): its error is relative to the terms, as a
                // rounding error would be.
                let terms = refd.first_rate.norm() / refd.mass
                    + refd.first.norm() / refd.mass * refd.mass_rate.abs() / refd.mass;
                let dscale = dgdt_ref.norm().max(terms).max(1e-9);
                prop_assert!((fast.dg_dt - dgdt_ref).norm() / dscale <= DOCUMENTED_RELATIVE_ERROR, "{name} dG/dt {:?} vs {:?}", fast.dg_dt, dgdt_ref);
            }
        }
    }
}

#[test]
fn masses_sum_to_the_integral_of_the_density() {
    let d = common::domain();
    for (name, density) in common::densities() {
        let frame = density.at(12.5);
        let whole = CellBuilder::default().cell(&d, 0, d.center(), &[]).unwrap();
        let total_ref = reference::area_integrals(&whole, &frame, 4, 14).mass;
        let sites: Vec<Vec2> = (0..10)
            .map(|k| {
                Vec2::new(
                    -1.4 + 0.3 * k as f64,
                    0.8 * ((k * 7 % 10) as f64 / 10.0 - 0.5),
                )
            })
            .collect();
        let sum: f64 = (0..sites.len())
            .map(|i| {
                Integrator::default()
                    .integrate(&common::cell_of(&sites, i), &frame)
                    .mass
            })
            .sum();
        assert!(
            ((sum - total_ref) / total_ref).abs() < 1e-11,
            "{name}: {sum} vs {total_ref}"
        );
    }
}

#[test]
fn the_rule_converges_on_the_papers_gaussians() {
    // A big cell straddling both bumps, resolved ever more finely.
    let sites = [Vec2::new(0.1, 0.0), Vec2::new(1.4, 0.9)];
    let cell = common::cell_of(&sites, 0);
    let frame = common::densities()[1].1.at(3.0);
    let exact = reference::area_integrals(&cell, &frame, 4, 14).mass;
    let mut errors = Vec::new();
    for n in [2usize, 3, 4, 6, 8] {
        let s = QuadratureSettings {
            nodes_per_segment: n,
            ..QuadratureSettings::default()
        };
        let m = Integrator::new(s).integrate(&cell, &frame).mass;
        errors.push(((m - exact) / exact).abs());
    }
    // Very low orders oscillate; from three nodes on, every refinement helps.
    for w in errors[1..].windows(2) {
        assert!(w[1] <= w[0].max(1e-14), "not converging: {errors:?}");
    }
    assert!(
        errors[0] > 1e-9 && errors[1] > 1e-9,
        "the coarsest rule should be visibly inexact: {errors:?}"
    );
    assert!(*errors.last().unwrap() < 1e-12, "{errors:?}");
}

#[test]
fn gauss_legendre_is_exact_up_to_its_degree() {
    for n in 1..=20 {
        let g = GaussLegendre::new(n);
        assert!((g.weights.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        for deg in 0..=(2 * n - 1) {
            let v: f64 = g
                .nodes
                .iter()
                .zip(&g.weights)
                .map(|(x, w)| w * x.powi(deg as i32))
                .sum();
            let exact = 1.0 / (deg as f64 + 1.0);
            assert!(
                (v - exact).abs() < 1e-14,
                "n = {n}, degree {deg}: {v} vs {exact}"
            );
        }
        // And not beyond it (visible while the error is above rounding).
        if n > 6 {
            continue;
        }
        let deg = 2 * n;
        let v: f64 = g
            .nodes
            .iter()
            .zip(&g.weights)
            .map(|(x, w)| w * x.powi(deg as i32))
            .sum();
        assert!((v - 1.0 / (deg as f64 + 1.0)).abs() > 1e-16);
    }
}

#[test]
fn the_reference_triangle_rule_is_exact_up_to_its_degree() {
    let (a, b, c) = (
        Vec2::new(0.1, -0.2),
        Vec2::new(0.9, 0.1),
        Vec2::new(0.3, 0.7),
    );
    for n in 2..=6 {
        let g = GaussLegendre::new(n);
        for px in 0..=(2 * n - 2) {
            for py in 0..=(2 * n - 2 - px) {
                let coarse = reference::triangle(a, b, c, &g, &mut |q: Vec2| {
                    [q.x.powi(px as i32) * q.y.powi(py as i32)]
                })[0];
                let fine = reference::triangle_refined(
                    a,
                    b,
                    c,
                    3,
                    &GaussLegendre::new(12),
                    &mut |q: Vec2| [q.x.powi(px as i32) * q.y.powi(py as i32)],
                )[0];
                assert!(
                    (coarse - fine).abs() < 1e-14,
                    "n {n} x^{px} y^{py}: {coarse} vs {fine}"
                );
            }
        }
    }
}

#[test]
fn a_constant_density_is_integrated_exactly() {
    let sites = [
        Vec2::new(-0.3, 0.2),
        Vec2::new(0.5, -0.4),
        Vec2::new(1.0, 0.7),
    ];
    let frame = coverage_density::Density::uniform(2.5).at(0.0);
    for i in 0..sites.len() {
        let cell = common::cell_of(&sites, i);
        let s = QuadratureSettings {
            nodes_per_segment: 2,
            ..QuadratureSettings::default()
        };
        let fast = Integrator::new(s).integrate(&cell, &frame);
        assert!((fast.mass - 2.5 * cell.area()).abs() < 1e-14);
        let refd = reference::area_integrals(&cell, &frame, 0, 3);
        assert!((fast.h - refd.h).abs() < 1e-14);
        assert!((fast.centroid - (cell.site + refd.first / refd.mass)).norm() < 1e-14);
        assert_eq!(fast.mass_rate, 0.0);
    }
}
