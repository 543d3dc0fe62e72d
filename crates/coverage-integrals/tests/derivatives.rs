//! Every derivative against Richardson-extrapolated central differences of
//! the computed quantities.

mod common;

use coverage_density::Density;
use coverage_geometry::{Cell, Vec2};
use coverage_integrals::{CellIntegrals, Integrator, Mat2};
use proptest::prelude::*;

/// Finite-difference step (metres or seconds), reduced for close pairs: a
/// bisector of a pair `d` apart swings a lever as long as the arena (`L`),
/// so the centroid's second derivative grows like `L / d²` and the step must
/// stay well below `d² / L`.
const STEP: f64 = 1e-3;

fn step_for(sites: &[Vec2]) -> f64 {
    let d_min = sites
        .iter()
        .enumerate()
        .flat_map(|(i, p)| sites[i + 1..].iter().map(move |q| (p - q).norm()))
        .fold(f64::INFINITY, f64::min);
    let diagonal = common::domain().diagonal();
    STEP.min(d_min / 500.0)
        .min(d_min * d_min / (10.0 * diagonal))
}
/// Required agreement, relative to the derivative's size (floored at
/// `FLOOR`, the size of a derivative that no law would notice).
const RELATIVE: f64 = 1e-7;
const FLOOR: f64 = 1e-3;

fn integrals(sites: &[Vec2], i: usize, density: &Density, t: f64) -> (Cell, CellIntegrals) {
    let cell = common::cell_of(sites, i);
    let g = Integrator::default().integrate(&cell, &density.at(t));
    (cell, g)
}

/// The cell's combinatorics (which neighbour labels which edge): a finite
/// difference across a change of it measures a kink, not a derivative.
fn topology(cell: &Cell) -> Vec<coverage_geometry::EdgeLabel> {
    cell.labels.clone()
}

/// Richardson extrapolation of the central difference of `f` along `dir`.
/// Richardson estimates at `h`, `h/4`, `h/16`, ... (five levels); returns the
/// estimate that agrees best with the one before it, and its step. This is
/// what a finite-difference reference can certify for stiff configurations
/// (a close pair's bisector swinging across the arena), where no single step
/// is both small enough and far enough from rounding.
fn richardson_adaptive(mut f: impl FnMut(f64) -> Option<Vec2>, h: f64) -> Option<(Vec2, f64)> {
    let mut best: Option<(f64, Vec2, f64)> = None;
    let mut prev: Option<Vec2> = None;
    for level in 0..5 {
        let hk = h / 4f64.powi(level);
        let r = richardson(&mut f, hk)?;
        if let Some(p) = prev {
            let diff = (r - p).norm();
            if best.is_none_or(|b| diff < b.0) {
                best = Some((diff, r, hk));
            }
        }
        prev = Some(r);
    }
    best.map(|b| (b.1, b.2))
}

fn richardson(mut f: impl FnMut(f64) -> Option<Vec2>, h: f64) -> Option<Vec2> {
    let d = |f: &mut dyn FnMut(f64) -> Option<Vec2>, h: f64| Some((f(h)? - f(-h)?) / (2.0 * h));
    let d1 = d(&mut f, h)?;
    let d2 = d(&mut f, h / 2.0)?;
    Some((d2 * 4.0 - d1) / 3.0)
}

/// The centroid's own rounding error (metres; a sum over a few hundred nodes
/// at |q| ≈ 1 m): a difference quotient with step `h` cannot be trusted
/// below `CENTROID_ROUNDING / h`.
const CENTROID_ROUNDING: f64 = 1e-13;

fn check(analytic: Vec2, numeric: Vec2, h: f64, what: &str) -> Result<(), TestCaseError> {
    let scale = analytic.norm().max(numeric.norm()).max(FLOOR);
    let err = ((analytic - numeric).norm() - CENTROID_ROUNDING / h).max(0.0) / scale;
    prop_assert!(
        err <= RELATIVE,
        "{what}: analytic {analytic:?} vs numeric {numeric:?} (rel {err:e})"
    );
    Ok(())
}

proptest! {
    #![proptest_config(common::config(150))]

    #[test]
    fn centroid_derivatives_in_space(sites in common::configuration(), t in 0.0f64..40.0, which in 0usize..2) {
        let (_, density) = common::densities().swap_remove(which);
        let d = common::domain();
        for i in 0..sites.len() {
            let (cell, base) = integrals(&sites, i, &density, t);
            let topo = topology(&cell);
            let h = step_for(&sites);
            // Robot i itself, then each neighbour j.
            let mut movers = vec![i];
            movers.extend(base.dg_dx_neighbors.iter().map(|(j, _)| *j as usize));
            for &k in &movers {
                let analytic: Mat2 = base.dg_dx(k as u32);
                for axis in 0..2 {
                    let numeric = richardson_adaptive(|h| {
                        let mut moved = sites.to_vec();
                        moved[k][axis] += h;
                        if !d.contains(moved[k], 0.0) {
                            return None;
                        }
                        let (c, g) = integrals(&moved, i, &density, t);
                        (topology(&c) == topo).then_some(g.centroid)
                    }, h);
                    if let Some((numeric, h)) = numeric {
                        check(analytic.column(axis).into(), numeric, h, &format!("dG_{i}/dx_{k}[{axis}]"))?;
                    }
                }
            }
        }
    }

    #[test]
    fn centroid_and_mass_derivatives_in_time(sites in common::configuration(), t in 0.0f64..40.0) {
        let (_, density) = common::densities().swap_remove(1);
        for i in 0..sites.len() {
            let (_, base) = integrals(&sites, i, &density, t);
            let numeric = richardson(|h| Some(integrals(&sites, i, &density, t + h).1.centroid), STEP).unwrap();
            check(base.dg_dt, numeric, STEP, &format!("dG_{i}/dt"))?;
            let m = richardson(|h| Some(Vec2::new(integrals(&sites, i, &density, t + h).1.mass, 0.0)), STEP).unwrap();
            let scale = base.mass_rate.abs().max(m.x.abs()).max(FLOOR * base.mass);
            prop_assert!((base.mass_rate - m.x).abs() / scale <= RELATIVE, "Mdot_{i}: {} vs {}", base.mass_rate, m.x);
        }
    }
}

#[test]
fn the_density_time_derivative_is_exact() {
    let (_, density) = common::densities().swap_remove(1);
    for (k, q) in [
        Vec2::new(0.1, 0.2),
        Vec2::new(-1.0, 0.6),
        Vec2::new(0.6, -0.5),
    ]
    .into_iter()
    .enumerate()
    {
        let t = 3.0 + k as f64;
        let h = 1e-3;
        let d = |h: f64| (density.at(t + h).phi(q) - density.at(t - h).phi(q)) / (2.0 * h);
        let numeric = (4.0 * d(h / 2.0) - d(h)) / 3.0;
        let analytic = density.at(t).dphi_dt(q);
        assert!(
            (numeric - analytic).abs() <= 1e-8 * analytic.abs().max(1.0),
            "{numeric} vs {analytic}"
        );
    }
}

#[test]
fn a_close_pair_has_large_but_correct_derivatives() {
    let sites = [
        Vec2::new(0.0, 0.0),
        Vec2::new(1e-3, 2e-4),
        Vec2::new(0.8, 0.5),
        Vec2::new(-0.9, -0.4),
    ];
    let density = Density::paper();
    let (_, base) = integrals(&sites, 0, &density, 1.0);
    let analytic = base.dg_dx(1);
    let h = 1e-6;
    for axis in 0..2 {
        let numeric = richardson(
            |s| {
                let mut moved = sites.to_vec();
                moved[1][axis] += s;
                Some(integrals(&moved, 0, &density, 1.0).1.centroid)
            },
            h,
        )
        .unwrap();
        let a: Vec2 = analytic.column(axis).into();
        assert!(
            (a - numeric).norm() / a.norm() < 1e-6,
            "{a:?} vs {numeric:?}"
        );
    }
}
