//! Folding a density's history changes nothing from the fold's time on,
//! and a density restarted from the folded suffix (what a late robot or a
//! page receives) agrees with the whole history too.

use coverage_density::{Bump, Density, DensityUpdate, Weight};
use proptest::prelude::*;

/// Random updates: (gap before the start, duration, bump x, bump weight).
fn history(spec: &[(f64, f64, f64, f64)]) -> Density {
    let mut d = Density::paper();
    let mut earliest = 0.0;
    for (v, (gap, duration, x, w)) in spec.iter().enumerate() {
        let start: f64 = earliest + gap;
        let mut bumps = d.target_bumps(f64::INFINITY).to_vec();
        // Keep one bump unchanged now and then, so matching is exercised.
        if v % 2 == 0 {
            bumps.truncate(1);
        }
        bumps.push(Bump {
            center: [*x, -x / 2.0],
            width: 0.1 + x.abs(),
            weight: Weight::constant(*w),
            orbit: None,
        });
        d.push_update(DensityUpdate {
            version: u32::try_from(v).unwrap() + 1,
            start,
            duration: *duration,
            bumps,
        })
        .unwrap();
        earliest = start + duration;
    }
    d
}

proptest! {
    #[test]
    fn folding_keeps_every_later_answer(
        spec in prop::collection::vec((0.0..3.0f64, 0.05..2.0f64, -1.0..1.0f64, 1.0..50.0f64), 0..8),
        fold in 0.0..20.0f64,
        later in prop::collection::vec(0.0..10.0f64, 1..6),
    ) {
        let whole = history(&spec);
        let mut folded = whole.clone();
        let dropped = folded.forget_before(fold);
        prop_assert_eq!(dropped + folded.updates.len(), whole.updates.len());
        prop_assert_eq!(folded.latest_version(), whole.latest_version());
        let mut restarted = Density::paper();
        let needed = whole.needed_from(fold);
        if let Some((first, rest)) = needed.split_first() {
            if first.start <= fold && (fold - first.start) / first.duration >= 1.0 {
                restarted.restart_from(first.clone()).unwrap();
                for u in rest {
                    restarted.push_update(u.clone()).unwrap();
                }
            } else {
                restarted = whole.clone();
            }
        }
        for dt in later {
            let t = fold + dt;
            for d in [&folded, &restarted] {
                prop_assert_eq!(d.at(t), whole.at(t), "at t = {}", t);
                prop_assert_eq!(d.version_at(t), whole.version_at(t));
                prop_assert_eq!(d.target_bumps(t), whole.target_bumps(t));
            }
        }
    }
}
