#![allow(dead_code)]
use coverage_geometry::{Rect, Vec2};
use proptest::prelude::*;

pub fn domain() -> Rect {
    Rect::new([-1.6, 1.6], [-1.0, 1.0]).unwrap()
}

/// Random configurations that include the corner cases: points on the
/// boundary, exact duplicates, collinear rows, and very close pairs.
pub fn configuration(max_n: usize) -> impl Strategy<Value = Vec<Vec2>> {
    let d = domain();
    let point = (d.min.x..=d.max.x, d.min.y..=d.max.y).prop_map(|(x, y)| Vec2::new(x, y));
    let special = prop_oneof![
        4 => point.clone(),
        1 => (d.min.y..=d.max.y).prop_map(move |y| Vec2::new(d.min.x, y)),
        1 => (d.min.x..=d.max.x).prop_map(move |x| Vec2::new(x, d.max.y)),
        1 => Just(d.max),
        1 => (d.min.x..=d.max.x).prop_map(|x| Vec2::new(x, 0.25)),
    ];
    (prop::collection::vec(special, 1..=max_n), any::<u64>()).prop_map(|(mut pts, seed)| {
        // Sometimes duplicate a point, sometimes add a near twin.
        if pts.len() >= 2 && seed % 5 == 0 {
            let k = (seed as usize / 5) % pts.len();
            let n = pts.len();
            pts[(k + 1) % n] = pts[k];
        }
        if pts.len() >= 2 && seed % 7 == 0 {
            let k = (seed as usize / 7) % pts.len();
            let twin = domain().project(pts[k] + Vec2::new(1e-7, -3e-8));
            let n = pts.len();
            pts[(k + 1) % n] = twin;
        }
        pts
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
