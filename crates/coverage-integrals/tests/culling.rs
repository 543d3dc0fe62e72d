//! Culled integrals against the same integrals with every bump, on random
//! cells and densities at two scales (the paper's 3.2 m arena and a 1024 m
//! one), with bumps placed just outside the cell at the distances where
//! culling starts.

use coverage_density::{Bump, Density, Orbit, Weight};
use coverage_geometry::{Cell, CellBuilder, Rect, Vec2};
use coverage_integrals::{CellIntegrals, Integrator, CULL_RATE_SCALE, CULL_TOLERANCE};
use proptest::prelude::*;

/// A bump drawn anywhere: `(centre, width, mean, amplitude, frequency,
/// orbit radius)` in units of the world's scale.
type Spread = ((f64, f64), f64, f64, f64, f64, f64);

/// A random world: the arena's scale, the sites, and the bumps.
#[derive(Debug, Clone)]
struct World {
    scale: f64,
    sites: Vec<(f64, f64)>,
    /// Bumps anywhere.
    spread: Vec<Spread>,
    /// Bumps at `k · sqrt(width)` from the cell's box, in direction `angle`.
    outside: Vec<(f64, f64, f64, f64)>,
}

fn world() -> impl Strategy<Value = World> {
    (
        prop_oneof![Just(1.0), Just(320.0)],
        prop::collection::vec((-1.5f64..1.5, -0.9f64..0.9), 3..10),
        prop::collection::vec(
            (
                (-1.6f64..1.6, -1.0f64..1.0),
                0.002f64..0.4,
                0.0f64..500.0,
                0.0f64..1.0,
                0.0f64..0.5,
                0.0f64..0.5,
            ),
            0..12,
        ),
        prop::collection::vec(
            (
                0.0f64..9.0,
                0.0f64..std::f64::consts::TAU,
                0.002f64..0.4,
                0.0f64..500.0,
            ),
            0..6,
        ),
    )
        .prop_map(|(scale, sites, spread, outside)| World {
            scale,
            sites,
            spread,
            outside,
        })
}

/// The cell of site 0 and the density, with every bump of one width if
/// `one_width` (so that culling leaves the quadrature's segments as they are).
fn build(w: &World, one_width: Option<f64>) -> Option<(Cell, Density)> {
    let s = w.scale;
    let domain = Rect::new([-1.6 * s, 1.6 * s], [-s, s]).ok()?;
    let sites: Vec<Vec2> = w
        .sites
        .iter()
        .map(|(x, y)| Vec2::new(x * s, y * s))
        .collect();
    let far_apart = sites
        .iter()
        .enumerate()
        .all(|(i, p)| sites[i + 1..].iter().all(|q| (p - q).norm() > 0.05 * s));
    if !far_apart {
        return None;
    }
    let others: Vec<(u32, Vec2)> = sites[1..]
        .iter()
        .enumerate()
        .map(|(k, p)| (k as u32 + 1, *p))
        .collect();
    let cell = CellBuilder::default()
        .cell(&domain, 0, sites[0], &others)
        .ok()?;
    if cell.is_empty() {
        return None;
    }
    let width = |x: f64| one_width.unwrap_or(x) * s * s;
    let mut bumps = Vec::new();
    for &((cx, cy), wd, mean, amp, freq, orbit) in &w.spread {
        bumps.push(Bump {
            center: [cx * s, cy * s],
            width: width(wd),
            weight: Weight {
                mean,
                amplitude: amp * mean,
                frequency: freq,
                phase: 0.7,
            },
            orbit: (orbit > 0.0).then_some(Orbit {
                radius: orbit * s,
                period: 5.0,
                phase: 0.0,
            }),
        });
    }
    let (lo, hi) = cell.vertices.iter().fold(
        (Vec2::repeat(f64::INFINITY), Vec2::repeat(f64::NEG_INFINITY)),
        |(lo, hi), v| (lo.inf(v), hi.sup(v)),
    );
    let middle = (lo + hi) / 2.0;
    let half = (hi - lo) / 2.0;
    for &(k, angle, wd, mean) in &w.outside {
        let wd = width(wd);
        let dir = Vec2::new(angle.cos(), angle.sin());
        // From the box's edge along `dir`, then k · sqrt(width) farther.
        let to_edge = (half.x / dir.x.abs().max(1e-12)).min(half.y / dir.y.abs().max(1e-12));
        let c = middle + dir * (to_edge + k * wd.sqrt());
        bumps.push(Bump {
            center: [c.x, c.y],
            width: wd,
            weight: Weight::constant(mean),
            orbit: None,
        });
    }
    let density = Density {
        base: 1e-3,
        bumps,
        updates: Vec::new(),
    };
    density.validate().ok()?;
    Some((cell, density))
}

/// Every field of the culled integrals within `tol` of the full ones, each
/// relative to its own scale: the mass `m`, lengths `R` (the farthest
/// vertex), rates per [`CULL_RATE_SCALE`].
fn agree(cell: &Cell, a: &CellIntegrals, b: &CellIntegrals, tol: f64) -> Result<(), String> {
    let r = cell.max_vertex_distance();
    let m = b.mass;
    let tau = CULL_RATE_SCALE;
    let check = |what: &str, diff: f64, scale: f64| {
        if diff <= tol * scale {
            Ok(())
        } else {
            Err(format!(
                "{what}: culled and full differ by {diff:e}, above {tol:e} of {scale:e}"
            ))
        }
    };
    check("mass", (a.mass - b.mass).abs(), m)?;
    check("centroid", (a.centroid - b.centroid).norm(), r)?;
    check("J", (a.j - b.j).abs(), r * r)?;
    check("H", (a.h - b.h).abs(), m * r * r)?;
    check(
        "mass rate",
        (a.mass_rate - b.mass_rate).abs(),
        m / tau + b.mass_rate.abs(),
    )?;
    check(
        "dG/dt",
        (a.dg_dt - b.dg_dt).norm(),
        r / tau + b.dg_dt.norm(),
    )?;
    check(
        "dG/dx_i",
        (a.dg_dx_self - b.dg_dx_self).norm(),
        1.0 + b.dg_dx_self.norm(),
    )?;
    if a.dg_dx_neighbors.len() != b.dg_dx_neighbors.len() {
        return Err("different neighbours".into());
    }
    for ((ja, x), (jb, y)) in a.dg_dx_neighbors.iter().zip(&b.dg_dx_neighbors) {
        if ja != jb {
            return Err("different neighbours".into());
        }
        check("dG/dx_j", (x - y).norm(), 1.0 + y.norm())?;
    }
    Ok(())
}

/// Integrates with and without culling at `t`; returns how many bumps the
/// culled one used.
fn compare(cell: &Cell, density: &Density, t: f64, tol: f64) -> Result<usize, String> {
    let frame = density.at(t);
    let mut culled = Integrator::default();
    let a = culled.integrate(cell, &frame);
    let b = Integrator::default()
        .without_culling()
        .integrate(cell, &frame);
    agree(cell, &a, &b, tol)?;
    Ok(culled.bumps_used())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    /// With one width for all bumps, culling changes nothing but the terms
    /// it leaves out (the segments stay as they are): the difference is
    /// within the bound, [`CULL_TOLERANCE`], plus rounding.
    #[test]
    fn one_width_culling_is_within_the_bound(w in world(), width in 0.002f64..0.4, t in 0.0f64..10.0) {
        let built = build(&w, Some(width));
        prop_assume!(built.is_some());
        let (cell, density) = built.unwrap();
        let r = compare(&cell, &density, t, 2.0 * CULL_TOLERANCE);
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    /// With mixed widths, culling a narrow bump also lengthens the segments
    /// (they follow the narrowest bump used): the difference is then the
    /// quadrature's own, far below the documented 1e-9.
    #[test]
    fn mixed_width_culling_is_within_the_quadratures_accuracy(w in world(), t in 0.0f64..10.0) {
        let built = build(&w, None);
        prop_assume!(built.is_some());
        let (cell, density) = built.unwrap();
        let r = compare(&cell, &density, t, 1e-11);
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }
}

/// The random worlds above do exercise culling: in over a quarter of them the
/// cell leaves a whole bump out (nodes left out are not counted here), so
/// the two property tests compare something.
#[test]
fn the_random_worlds_cull_bumps() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let (mut built, mut culled) = (0, 0);
    for _ in 0..500 {
        let w = world().new_tree(&mut runner).unwrap().current();
        let Some((cell, density)) = build(&w, None) else {
            continue;
        };
        built += 1;
        let mut integ = Integrator::default();
        integ.integrate(&cell, &density.at(1.0));
        if integ.bumps_used() < density.bumps.len() {
            culled += 1;
        }
    }
    assert!(built >= 250, "only {built} of 500 worlds had a cell");
    assert!(
        culled * 4 >= built,
        "only {culled} of {built} cells culled a bump"
    );
}

/// A constant bump of the wide world: weight 1, σ = 45 m (width 2σ²).
fn wide_bump(x: f64, y: f64) -> Bump {
    Bump {
        center: [x, y],
        width: 2.0 * 45.0 * 45.0,
        weight: Weight::constant(1.0),
        orbit: None,
    }
}

/// On a wide world (1024 m, σ = 45 m bumps) a cell far from a bump leaves
/// it out: culling does cull, and the bumps it keeps are the near ones.
#[test]
fn a_cell_keeps_the_near_bumps_and_leaves_out_the_far() {
    let domain = Rect::new([0.0, 1024.0], [0.0, 1024.0]).unwrap();
    let others = [(1, Vec2::new(200.0, 100.0)), (2, Vec2::new(100.0, 200.0))];
    let cell = CellBuilder::default()
        .cell(&domain, 0, Vec2::new(100.0, 100.0), &others)
        .unwrap();
    let density = Density {
        base: 1e-3,
        bumps: vec![
            wide_bump(120.0, 90.0),
            wide_bump(900.0, 900.0),
            wide_bump(1000.0, 100.0),
            wide_bump(300.0, 300.0),
        ],
        updates: Vec::new(),
    };
    let mut integ = Integrator::default();
    integ.integrate(&cell, &density.at(0.0));
    // The one inside and the one at 300 m (within ~6 sqrt(width) of the
    // cell) stay; the two 800 m away go.
    assert_eq!(integ.bumps_used(), 2);
    assert!(compare(&cell, &density, 0.0, 2.0 * CULL_TOLERANCE).is_ok());
    // A bump of zero weight and rate adds nothing and is always left out.
    let mut zero = density.clone();
    zero.bumps = vec![Bump {
        weight: Weight::constant(0.0),
        ..wide_bump(120.0, 90.0)
    }];
    integ.integrate(&cell, &zero.at(0.0));
    assert_eq!(integ.bumps_used(), 0);
}

/// With an obstacle over most of a cell, what culling leaves out stays
/// within the bound of the free region's own mass (the bound counts the
/// free area, not the cell's, and the hole's contour as well as the cell's).
#[test]
fn culling_over_a_free_sliver_is_within_the_bound_of_its_mass() {
    use coverage_geometry::{FreeSpace, GeometryTolerances, Obstacle};
    let domain = Rect::new([0.0, 1024.0], [0.0, 1024.0]).unwrap();
    // The cell of (100, 100) is [0, 150] × [0, 100.05]; the obstacle covers
    // y ≤ 99.99 of it, so 0.06% of the cell is free.
    let others = [(1, Vec2::new(200.0, 100.0)), (2, Vec2::new(100.0, 100.1))];
    let cell = CellBuilder::default()
        .cell(&domain, 0, Vec2::new(100.0, 100.0), &others)
        .unwrap();
    let shelf = Obstacle::new(
        0,
        &[
            Vec2::new(0.0, 0.0),
            Vec2::new(600.0, 0.0),
            Vec2::new(600.0, 99.99),
            Vec2::new(0.0, 99.99),
        ],
    )
    .unwrap();
    let free = FreeSpace::new(&domain, vec![shelf], &GeometryTolerances::default());
    // A bump under the obstacle, its centre 21 to 493 m below the free
    // strip: from near to beyond culling's reach.
    for k in 0..60 {
        let depth = 20.0 + 8.0 * k as f64;
        let density = Density {
            base: 1e-3,
            bumps: vec![wide_bump(75.0, 99.0 - depth)],
            updates: Vec::new(),
        };
        let frame = density.at(0.0);
        let mut culled = Integrator::default().with_free_space(free.clone());
        let a = culled.integrate(&cell, &frame);
        let b = Integrator::default()
            .with_free_space(free.clone())
            .without_culling()
            .integrate(&cell, &frame);
        assert!(b.mass > 0.0);
        let r = agree(&cell, &a, &b, 2.0 * CULL_TOLERANCE);
        assert!(r.is_ok(), "bump {depth} m below y = 99: {}", r.unwrap_err());
    }
}
