#![allow(dead_code)]
use coverage_density::{Bump, Density, Orbit, Weight};
use coverage_geometry::{Cell, CellBuilder, Rect, Vec2};
use proptest::prelude::*;

pub fn domain() -> Rect {
    Rect::new([-1.6, 1.6], [-1.0, 1.0]).unwrap()
}

/// The paper's density, and one whose bumps move and pulse fast.
pub fn densities() -> Vec<(&'static str, Density)> {
    let mut moving = Density::paper();
    moving.bumps[0].orbit = Some(Orbit {
        radius: 0.5,
        period: 20.0,
        phase: 0.3,
    });
    moving.bumps[1].weight = Weight {
        mean: 300.0,
        amplitude: 200.0,
        frequency: 0.1,
        phase: 1.0,
    };
    moving.bumps.push(Bump {
        center: [-1.0, 0.6],
        width: 0.05,
        weight: Weight::constant(80.0),
        orbit: Some(Orbit {
            radius: 0.3,
            period: 7.0,
            phase: 0.0,
        }),
    });
    vec![("paper", Density::paper()), ("moving", moving)]
}

pub fn cell_of(sites: &[Vec2], i: usize) -> Cell {
    let others: Vec<(u32, Vec2)> = sites
        .iter()
        .enumerate()
        .filter(|(j, _)| *j != i)
        .map(|(j, p)| (j as u32, *p))
        .collect();
    CellBuilder::default()
        .cell(&domain(), i as u32, sites[i], &others)
        .unwrap()
}

/// 3–9 robots, some near the walls, sometimes a close pair.
pub fn configuration() -> impl Strategy<Value = Vec<Vec2>> {
    let d = domain();
    let inner = (
        d.min.x + 0.01..d.max.x - 0.01,
        d.min.y + 0.01..d.max.y - 0.01,
    )
        .prop_map(|(x, y)| Vec2::new(x, y));
    let near_wall =
        (d.min.y + 0.01..d.max.y - 0.01).prop_map(move |y| Vec2::new(d.max.x - 0.005, y));
    let point = prop_oneof![5 => inner, 1 => near_wall];
    (prop::collection::vec(point, 3..=9), any::<bool>())
        .prop_map(|(mut pts, close)| {
            if close {
                let twin = pts[0] + Vec2::new(0.02, 0.013);
                pts[1] = domain().project(twin);
            }
            pts
        })
        // Coincident robots have no derivative (the documented tie-break).
        .prop_filter("distinct robots", |pts| {
            pts.iter()
                .enumerate()
                .all(|(i, p)| pts[i + 1..].iter().all(|q| (p - q).norm() > 1e-3))
        })
}

/// Proptest settings: `cases` cases, regressions saved beside the test file.
pub fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::WithSource("proptest-regressions"),
        )),
        ..ProptestConfig::default()
    }
}
