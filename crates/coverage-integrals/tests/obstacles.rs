//! Free regions around convex obstacles: they tile the free space, every
//! free point belongs to its nearest robot, and the integrals and their
//! derivatives over them agree with references built another way.
//!
//! The reference region is not the cell minus its holes (what the
//! integrator does) but a partition of the free region into convex pieces
//! by this file's own clipping (outside edge `k` of an obstacle and inside
//! its edges before `k`), each integrated by the 2-D reference quadrature:
//! no Green's theorem, no subtraction.

mod common;

use coverage_density::Density;
use coverage_geometry::{
    Cell, CellBuilder, EdgeLabel, FreeSpace, GeometryTolerances, Obstacle, Vec2,
};
use coverage_integrals::{reference, CellIntegrals, Integrator};
use proptest::prelude::*;

/// The documented accuracy of the integrals (relative), as without obstacles.
const DOCUMENTED_RELATIVE_ERROR: f64 = 1e-9;
/// The free regions' areas sum to the free space's within this (relative).
const TILING: f64 = 1e-12;
/// Derivatives against Richardson-extrapolated central differences.
const DERIVATIVE_RELATIVE: f64 = 1e-7;
/// The size of a derivative no law would notice.
const FLOOR: f64 = 1e-3;
/// The centroid's rounding (metres), as in `derivatives.rs`.
const CENTROID_ROUNDING: f64 = 1e-13;

fn free_space(obstacles: &[Obstacle]) -> FreeSpace {
    FreeSpace::new(
        &common::domain(),
        obstacles.to_vec(),
        &GeometryTolerances::default(),
    )
}

/// 1–4 convex polygons (3–6 vertices on a circle, so convex) that keep out
/// of each other's circles and inside the arena.
fn obstacles() -> impl Strategy<Value = Vec<Obstacle>> {
    let d = common::domain();
    let one = (
        d.min.x + 0.1..d.max.x - 0.1,
        d.min.y + 0.1..d.max.y - 0.1,
        0.05f64..0.45,
        prop::collection::vec(0.0f64..1.0, 3..=6),
        any::<bool>(),
    );
    prop::collection::vec(one, 1..=4).prop_filter_map("obstacles apart and inside", move |raw| {
        let mut out: Vec<(Vec2, f64, Obstacle)> = Vec::new();
        for (x, y, r, mut angles, clockwise) in raw {
            let c = Vec2::new(x, y);
            if c.x - r < d.min.x || c.x + r > d.max.x || c.y - r < d.min.y || c.y + r > d.max.y {
                continue;
            }
            if out
                .iter()
                .any(|(c2, r2, _)| (c - c2).norm() < r + r2 + 0.01)
            {
                continue;
            }
            angles.sort_by(f64::total_cmp);
            let mut pts: Vec<Vec2> = angles
                .iter()
                .map(|a| {
                    let a = a * std::f64::consts::TAU;
                    c + Vec2::new(a.cos(), a.sin()) * r
                })
                .collect();
            if clockwise {
                pts.reverse();
            }
            if let Ok(o) = Obstacle::new(out.len() as u32, &pts) {
                out.push((c, r, o));
            }
        }
        (!out.is_empty()).then(|| out.into_iter().map(|o| o.2).collect())
    })
}

/// A configuration of robots none of which is in (or within 1 mm of) an
/// obstacle.
fn scene() -> impl Strategy<Value = (Vec<Vec2>, Vec<Obstacle>)> {
    (common::configuration(), obstacles()).prop_filter("robots outside", |(sites, obs)| {
        let free = free_space(obs);
        sites.iter().all(|p| free.clearance(*p) > 1e-3)
    })
}

fn integrator(obstacles: &[Obstacle]) -> Integrator {
    Integrator::default().with_free_space(free_space(obstacles))
}

/// This file's own clipping: the part of a convex CCW polygon with
/// `n·q ≤ c`.
fn clip(poly: &[Vec2], n: Vec2, c: f64) -> Vec<Vec2> {
    let mut out = Vec::new();
    for k in 0..poly.len() {
        let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
        let (sp, sq) = (n.dot(&p) - c, n.dot(&q) - c);
        if sp <= 0.0 {
            out.push(p);
        }
        if (sp < 0.0) != (sq < 0.0) && sp != 0.0 && sq != 0.0 {
            out.push(p + (q - p) * (sp / (sp - sq)));
        }
    }
    out
}

/// The free region of `cell` as disjoint convex pieces.
fn partition(cell: &Cell, obstacles: &[Obstacle]) -> Vec<Vec<Vec2>> {
    let mut pieces = vec![cell.vertices.clone()];
    for o in obstacles {
        let v = o.vertices();
        let lines: Vec<(Vec2, f64)> = (0..v.len())
            .map(|k| {
                let d = v[(k + 1) % v.len()] - v[k];
                let n = Vec2::new(d.y, -d.x) / d.norm();
                (n, n.dot(&v[k]))
            })
            .collect();
        let mut next = Vec::new();
        for p in &pieces {
            for k in 0..lines.len() {
                // Outside edge k, inside every edge before it.
                let mut part = clip(p, -lines[k].0, -lines[k].1);
                for l in &lines[..k] {
                    part = clip(&part, l.0, l.1);
                }
                if part.len() >= 3 {
                    next.push(part);
                }
            }
        }
        pieces = next;
    }
    pieces
}

fn area(poly: &[Vec2]) -> f64 {
    (0..poly.len())
        .map(|k| {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            0.5 * (a.x * b.y - a.y * b.x)
        })
        .sum()
}

fn reference_integrals(
    cell: &Cell,
    obstacles: &[Obstacle],
    frame: &coverage_density::DensityFrame,
) -> reference::AreaIntegrals {
    let mut acc = reference::AreaIntegrals {
        mass: 0.0,
        first: Vec2::zeros(),
        h: 0.0,
        mass_rate: 0.0,
        first_rate: Vec2::zeros(),
    };
    for piece in partition(cell, obstacles) {
        let mut c = cell.clone();
        c.vertices = piece;
        // Level 3 (64 sub-triangles per fan triangle): at level 2 the
        // reference itself erred by 1e-8 on a cell spanning most of the
        // arena under the 0.05-wide bump (a saved regression case).
        let a = reference::area_integrals(&c, frame, 3, 12);
        acc.mass += a.mass;
        acc.first += a.first;
        acc.h += a.h;
        acc.mass_rate += a.mass_rate;
        acc.first_rate += a.first_rate;
    }
    acc
}

fn cell_in(sites: &[Vec2], i: usize) -> Cell {
    common::cell_of(sites, i)
}

proptest! {
    #![proptest_config(common::config(2000))]

    #[test]
    fn free_regions_tile_the_free_space_and_leave_the_obstacles_out((sites, obs) in scene()) {
        let d = common::domain();
        let mut free = free_space(&obs);
        let covered: f64 = obs.iter().map(Obstacle::area).sum();
        let want = d.area() - covered;
        let mut sum = 0.0;
        let mut per_obstacle = vec![0.0; obs.len()];
        for i in 0..sites.len() {
            let cell = cell_in(&sites, i);
            let holes = free.holes(&cell);
            sum += cell.area() - holes.iter().map(Cell::area).sum::<f64>();
            for hole in &holes {
                let k = hole.labels.iter().find_map(|l| match l {
                    EdgeLabel::Obstacle(k) => Some(*k as usize),
                    _ => None,
                });
                // A hole lies in one obstacle (and names it unless it is the
                // whole obstacle's inside the cell, which still has its edges).
                let k = k.expect("a hole has an edge on its obstacle");
                for v in &hole.vertices {
                    prop_assert!(obs[k].contains(*v, 1e-12), "hole vertex {v:?} outside obstacle {k}");
                }
                per_obstacle[k] += hole.area();
            }
        }
        prop_assert!(((sum - want) / want).abs() <= TILING, "free areas {sum} vs {want}");
        for (k, o) in obs.iter().enumerate() {
            prop_assert!((per_obstacle[k] - o.area()).abs() / d.area() <= TILING, "obstacle {k}: {} vs {}", per_obstacle[k], o.area());
        }
    }

    #[test]
    fn every_free_point_lies_in_its_nearest_robots_region((sites, obs) in scene()) {
        let d = common::domain();
        let mut free = free_space(&obs);
        let regions: Vec<(Cell, Vec<Cell>)> = (0..sites.len())
            .map(|i| { let c = cell_in(&sites, i); let h = free.holes(&c); (c, h) })
            .collect();
        let n = 40;
        for a in 0..=n {
            for b in 0..=n {
                let q = Vec2::new(
                    d.min.x + (d.max.x - d.min.x) * a as f64 / n as f64,
                    d.min.y + (d.max.y - d.min.y) * b as f64 / n as f64,
                );
                if free.clearance(q) < 1e-9 {
                    continue; // inside or on an obstacle
                }
                let mut dist: Vec<(f64, usize)> = sites.iter().enumerate().map(|(i, p)| ((p - q).norm(), i)).collect();
                dist.sort_by(|x, y| x.0.total_cmp(&y.0));
                if dist.len() > 1 && dist[1].0 - dist[0].0 < 1e-9 {
                    continue; // on a bisector
                }
                let (cell, holes) = &regions[dist[0].1];
                prop_assert!(cell.contains(q, 1e-12), "{q:?} not in the cell of its nearest robot");
                prop_assert!(holes.iter().all(|h| !h.contains(q, -1e-12)), "{q:?} in a hole of its nearest robot");
            }
        }
    }

}

proptest! {
    #![proptest_config(common::config(300))]

    #[test]
    fn integrals_match_the_partitioned_reference((sites, obs) in scene(), t in 0.0f64..60.0) {
        for (name, density) in common::densities() {
            let frame = density.at(t);
            let mut integ = integrator(&obs);
            for i in 0..sites.len() {
                let cell = cell_in(&sites, i);
                let fast = integ.integrate(&cell, &frame);
                let r = reference_integrals(&cell, &obs, &frame);
                let pieces: f64 = partition(&cell, &obs).iter().map(|p| area(p)).sum();
                if pieces <= 1e-9 * cell.area() {
                    prop_assert!(fast.empty, "{name}: an all-covered cell is empty");
                    continue;
                }
                let size = cell.max_vertex_distance();
                prop_assert!((fast.mass - r.mass).abs() / r.mass <= DOCUMENTED_RELATIVE_ERROR, "{name} mass {} vs {}", fast.mass, r.mass);
                let g_ref = cell.site + r.first / r.mass;
                prop_assert!((fast.centroid - g_ref).norm() / size <= DOCUMENTED_RELATIVE_ERROR, "{name} centroid {:?} vs {g_ref:?}", fast.centroid);
                let hscale = r.h.max(r.mass * size * size);
                prop_assert!((fast.h - r.h).abs() / hscale <= DOCUMENTED_RELATIVE_ERROR, "{name} H {} vs {}", fast.h, r.h);
                let rate_scale = r.mass_rate.abs().max(1e-6 * r.mass);
                prop_assert!((fast.mass_rate - r.mass_rate).abs() / rate_scale <= DOCUMENTED_RELATIVE_ERROR, "{name} Mdot {} vs {}", fast.mass_rate, r.mass_rate);
                let dgdt_ref = (r.first_rate - r.first / r.mass * r.mass_rate) / r.mass;
                let terms = r.first_rate.norm() / r.mass + r.first.norm() / r.mass * r.mass_rate.abs() / r.mass;
                let dscale = dgdt_ref.norm().max(terms).max(1e-9);
                prop_assert!((fast.dg_dt - dgdt_ref).norm() / dscale <= DOCUMENTED_RELATIVE_ERROR, "{name} dG/dt {:?} vs {dgdt_ref:?}", fast.dg_dt);
            }
        }
    }

    #[test]
    fn derivatives_match_central_differences((sites, obs) in scene(), t in 0.0f64..40.0) {
        let density = common::densities().swap_remove(1).1;
        for i in 0..sites.len() {
            check_all_derivatives(&sites, &obs, i, &density, t)?;
        }
    }
}

fn integrals(
    sites: &[Vec2],
    obs: &[Obstacle],
    i: usize,
    density: &Density,
    t: f64,
) -> (Vec<EdgeLabel>, CellIntegrals) {
    let cell = cell_in(sites, i);
    let mut integ = integrator(obs);
    let g = integ.integrate(&cell, &density.at(t));
    // The combinatorics of the cell and of every hole: a difference across
    // a change of them measures a kink, not a derivative.
    let mut topo = cell.labels.clone();
    for h in integ.holes() {
        topo.push(EdgeLabel::Obstacle(u32::MAX));
        topo.extend_from_slice(&h.labels);
    }
    (topo, g)
}

fn richardson(mut f: impl FnMut(f64) -> Option<Vec2>, h: f64) -> Option<Vec2> {
    let mut d = |h: f64| Some((f(h)? - f(-h)?) / (2.0 * h));
    let d1 = d(h)?;
    let d2 = d(h / 2.0)?;
    Some((d2 * 4.0 - d1) / 3.0)
}

/// Richardson estimates at `h`, `h/4`, ... (four levels): the one that
/// agrees best with the one before it, and its step.
fn richardson_adaptive(mut f: impl FnMut(f64) -> Option<Vec2>, h: f64) -> Option<(Vec2, f64)> {
    let mut best: Option<(f64, Vec2, f64)> = None;
    let mut prev: Option<Vec2> = None;
    for level in 0..4 {
        let hk = h / 4f64.powi(level);
        let Some(r) = richardson(&mut f, hk) else {
            continue;
        };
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

fn close(analytic: Vec2, numeric: Vec2, h: f64) -> f64 {
    let scale = analytic.norm().max(numeric.norm()).max(FLOOR);
    ((analytic - numeric).norm() - CENTROID_ROUNDING / h).max(0.0) / scale
}

fn check_all_derivatives(
    sites: &[Vec2],
    obs: &[Obstacle],
    i: usize,
    density: &Density,
    t: f64,
) -> Result<(), TestCaseError> {
    let d = common::domain();
    let (topo, base) = integrals(sites, obs, i, density, t);
    if base.empty {
        return Ok(());
    }
    let d_min = sites
        .iter()
        .enumerate()
        .flat_map(|(a, p)| sites[a + 1..].iter().map(move |q| (p - q).norm()))
        .fold(f64::INFINITY, f64::min);
    let h = 1e-3f64
        .min(d_min / 500.0)
        .min(d_min * d_min / (10.0 * d.diagonal()));
    let mut movers = vec![i];
    movers.extend(base.dg_dx_neighbors.iter().map(|(j, _)| *j as usize));
    for &k in &movers {
        let analytic = base.dg_dx(k as u32);
        for axis in 0..2 {
            let numeric = richardson_adaptive(
                |s| {
                    let mut moved = sites.to_vec();
                    moved[k][axis] += s;
                    if !d.contains(moved[k], 0.0) {
                        return None;
                    }
                    let (c, g) = integrals(&moved, obs, i, density, t);
                    (c == topo).then_some(g.centroid)
                },
                h,
            );
            if let Some((numeric, h)) = numeric {
                let a: Vec2 = analytic.column(axis).into();
                let err = close(a, numeric, h);
                prop_assert!(
                    err <= DERIVATIVE_RELATIVE,
                    "dG_{i}/dx_{k}[{axis}]: analytic {a:?} vs numeric {numeric:?} (rel {err:e})"
                );
            }
        }
    }
    let step = 1e-3;
    let numeric = richardson(
        |s| Some(integrals(sites, obs, i, density, t + s).1.centroid),
        step,
    );
    if let Some(numeric) = numeric {
        let err = close(base.dg_dt, numeric, step);
        prop_assert!(
            err <= DERIVATIVE_RELATIVE,
            "dG_{i}/dt: {:?} vs {numeric:?}",
            base.dg_dt
        );
    }
    let m = richardson(
        |s| {
            Some(Vec2::new(
                integrals(sites, obs, i, density, t + s).1.mass,
                0.0,
            ))
        },
        step,
    );
    if let Some(m) = m {
        let scale = base.mass_rate.abs().max(m.x.abs()).max(FLOOR * base.mass);
        prop_assert!(
            (base.mass_rate - m.x).abs() / scale <= DERIVATIVE_RELATIVE,
            "Mdot_{i}: {} vs {}",
            base.mass_rate,
            m.x
        );
    }
    Ok(())
}

fn polygon(points: &[[f64; 2]]) -> Vec<Vec2> {
    points.iter().map(|p| Vec2::new(p[0], p[1])).collect()
}

#[test]
fn a_shelf_across_a_cell_cuts_it_in_two_and_every_derivative_holds() {
    // Robot 1's cell is -0.3 ≤ x ≤ 0.3, y ≤ 0.25; the shelf crosses it at
    // 0 ≤ y ≤ 0.15 and leaves two free pieces, one above and one below.
    let sites = [
        Vec2::new(-0.6, -0.3),
        Vec2::new(0.0, -0.3),
        Vec2::new(0.6, -0.3),
        Vec2::new(0.0, 0.8),
    ];
    let shelf = Obstacle::new(
        0,
        &polygon(&[[-0.9, 0.0], [0.9, 0.0], [0.9, 0.15], [-0.9, 0.15]]),
    )
    .unwrap();
    let obs = [shelf];
    let cell = cell_in(&sites, 1);
    let pieces = partition(&cell, &obs);
    assert_eq!(pieces.len(), 2, "{pieces:?}");
    assert!(pieces.iter().any(|p| p.iter().all(|v| v.y <= 1e-12)));
    assert!(pieces.iter().any(|p| p.iter().all(|v| v.y >= 0.15 - 1e-12)));
    let density = common::densities().swap_remove(1).1;
    for i in 0..sites.len() {
        check_all_derivatives(&sites, &obs, i, &density, 2.5).unwrap();
    }
    let frame = density.at(2.5);
    let fast = integrator(&obs).integrate(&cell, &frame);
    let r = reference_integrals(&cell, &obs, &frame);
    assert!((fast.mass - r.mass).abs() / r.mass <= DOCUMENTED_RELATIVE_ERROR);
}

#[test]
fn a_robot_five_millimetres_from_an_edge_has_exact_derivatives() {
    let pillar = Obstacle::new(
        0,
        &polygon(&[[0.2, -0.2], [0.5, -0.2], [0.5, 0.1], [0.2, 0.1]]),
    )
    .unwrap();
    let tri = Obstacle::new(1, &polygon(&[[-1.2, 0.3], [-0.6, 0.3], [-0.9, 0.8]])).unwrap();
    let obs = [pillar, tri];
    let sites = [
        Vec2::new(0.195, -0.05),
        Vec2::new(0.8, 0.0),
        Vec2::new(-0.9, 0.295),
        Vec2::new(-0.3, -0.6),
        Vec2::new(0.35, 0.105),
    ];
    let density = common::densities().swap_remove(1).1;
    let frame = density.at(7.0);
    let mut integ = integrator(&obs);
    for i in 0..sites.len() {
        check_all_derivatives(&sites, &obs, i, &density, 7.0).unwrap();
        let cell = cell_in(&sites, i);
        let fast = integ.integrate(&cell, &frame);
        let r = reference_integrals(&cell, &obs, &frame);
        assert!(
            (fast.mass - r.mass).abs() / r.mass <= DOCUMENTED_RELATIVE_ERROR,
            "robot {i}"
        );
        if i == 0 || i == 2 {
            assert!(
                !integ.holes().is_empty(),
                "robot {i}'s cell meets an obstacle"
            );
        }
    }
}

#[test]
fn without_obstacles_the_integrals_are_the_same_bits() {
    let sites = [
        Vec2::new(-0.4, 0.1),
        Vec2::new(0.3, -0.2),
        Vec2::new(0.9, 0.6),
    ];
    let frame = common::densities()[1].1.at(4.0);
    for i in 0..sites.len() {
        let cell = cell_in(&sites, i);
        let plain = Integrator::default().integrate(&cell, &frame);
        let with = integrator(&[]).integrate(&cell, &frame);
        assert_eq!(plain, with);
    }
}

#[test]
fn a_cell_inside_an_obstacle_is_empty_not_nan() {
    // A robot wrongly inside a big obstacle whose cell lies within it.
    let big = Obstacle::new(
        0,
        &polygon(&[[-1.5, -0.9], [1.5, -0.9], [1.5, 0.9], [-1.5, 0.9]]),
    )
    .unwrap();
    let sites = [
        Vec2::new(0.0, 0.0),
        Vec2::new(0.1, 0.0),
        Vec2::new(0.0, 0.1),
        Vec2::new(-0.1, -0.1),
    ];
    let cell = CellBuilder::default()
        .cell(
            &common::domain(),
            0,
            sites[0],
            &[(1, sites[1]), (2, sites[2]), (3, sites[3])],
        )
        .unwrap();
    let g = integrator(&[big]).integrate(&cell, &common::densities()[0].1.at(0.0));
    assert!(g.empty);
    assert!(g.centroid.x.is_finite() && g.j == 0.0);
}
