//! Versioned density updates: `∂phi/∂t` stays exact through a transition,
//! `phi` is continuous at both ends, and bad updates are refused by name.

use coverage_density::{Bump, Density, DensityError, DensityUpdate, Orbit, Vec2, Weight};
use proptest::prelude::*;

/// Finite-difference step (s) and the agreement asked of `∂phi/∂t`.
const H: f64 = 1e-5;
const RATE_TOL: f64 = 1e-5;

fn bump(x: f64, y: f64, width: f64, w: f64) -> Bump {
    Bump {
        center: [x, y],
        width,
        weight: Weight {
            mean: w,
            amplitude: 0.3 * w,
            frequency: 0.05,
            phase: 0.4,
        },
        orbit: None,
    }
}

fn edited() -> Density {
    let mut d = Density::paper();
    let mut moved = d.bumps.clone();
    moved[1].center = [0.1, 0.5];
    moved.push(Bump {
        orbit: Some(Orbit {
            radius: 0.2,
            period: 7.0,
            phase: 0.0,
        }),
        ..bump(-0.8, 0.3, 0.05, 40.0)
    });
    d.push_update(DensityUpdate {
        version: 1,
        start: 2.0,
        duration: 1.5,
        bumps: moved.clone(),
    })
    .unwrap();
    moved.remove(0);
    d.push_update(DensityUpdate {
        version: 2,
        start: 4.0,
        duration: 0.5,
        bumps: moved,
    })
    .unwrap();
    d
}

fn phi(d: &Density, q: Vec2, t: f64) -> f64 {
    d.at(t).phi(q)
}

proptest! {
    #[test]
    fn dphi_dt_matches_a_central_difference(
        t in 0.0..6.0f64, x in -1.2..1.2f64, y in -0.8..0.8f64,
    ) {
        let d = edited();
        let q = Vec2::new(x, y);
        let exact = d.at(t).dphi_dt(q);
        let fd = (phi(&d, q, t + H) - phi(&d, q, t - H)) / (2.0 * H);
        let scale = 1.0 + exact.abs();
        prop_assert!((exact - fd).abs() <= RATE_TOL * scale, "t {t}: {exact} vs {fd}");
    }

    #[test]
    fn random_edits_keep_the_rate_exact(
        cx in -1.0..1.0f64, cy in -0.6..0.6f64, w in 1.0..300.0f64,
        s in 0.0..1.0f64, keep in proptest::bool::ANY,
    ) {
        let mut d = Density::paper();
        let mut next = if keep { d.bumps.clone() } else { vec![d.bumps[0]] };
        next.push(bump(cx, cy, 0.1, w));
        d.push_update(DensityUpdate { version: 1, start: 1.0, duration: 2.0, bumps: next })
            .unwrap();
        let t = 1.0 + 2.0 * s;
        for q in [Vec2::new(cx, cy), Vec2::new(0.0, 0.0), Vec2::new(0.6, 0.2)] {
            let exact = d.at(t).dphi_dt(q);
            let fd = (phi(&d, q, t + H) - phi(&d, q, t - H)) / (2.0 * H);
            prop_assert!((exact - fd).abs() <= RATE_TOL * (1.0 + exact.abs()));
        }
    }
}

#[test]
fn phi_and_its_rate_are_continuous_at_both_ends() {
    let d = edited();
    let eps = 1e-9;
    for q in [
        Vec2::new(0.6, 0.2),
        Vec2::new(0.1, 0.5),
        Vec2::new(-0.8, 0.5),
    ] {
        for t in [2.0, 3.5, 4.0, 4.5] {
            let (a, b) = (d.at(t - eps), d.at(t + eps));
            assert!((a.phi(q) - b.phi(q)).abs() < 1e-6, "phi jumps at t = {t}");
            assert!(
                (a.dphi_dt(q) - b.dphi_dt(q)).abs() < 1e-5,
                "dphi/dt jumps at t = {t}"
            );
        }
    }
}

#[test]
fn before_during_and_after() {
    let d = edited();
    let paper = Density::paper();
    let q = Vec2::new(0.1, 0.5);
    assert_eq!(d.at(1.0), paper.at(1.0), "nothing changes before the start");
    assert_eq!(d.version_at(1.99), 0);
    assert_eq!(d.version_at(2.0), 1);
    assert_eq!(d.version_at(10.0), 2);
    assert_eq!(d.latest_version(), 2);
    // After the second transition the density is exactly its bumps.
    let after = Density {
        base: 1.0,
        bumps: d.updates[1].bumps.clone(),
        updates: Vec::new(),
    };
    assert_eq!(d.at(5.0), after.at(5.0));
    // Midway, the moved bump's new place has gained weight.
    assert!(phi(&d, q, 2.75) > phi(&paper, q, 2.75));
    // The unchanged bump is carried once, unfaded, during the transition.
    assert_eq!(d.at(2.5).bumps.len(), 1 + 1 + 2);
    assert_eq!(d.target_bumps(2.5), &d.updates[0].bumps[..]);
}

#[test]
fn bad_updates_are_refused_and_named() {
    let mut d = edited();
    let before = d.clone();
    let cases = [
        (
            DensityUpdate {
                version: 2,
                start: 9.0,
                duration: 1.0,
                bumps: vec![],
            },
            "density.update[2].version",
        ),
        (
            DensityUpdate {
                version: 3,
                start: 4.2,
                duration: 1.0,
                bumps: vec![],
            },
            "density.update[2].start",
        ),
        (
            DensityUpdate {
                version: 3,
                start: 9.0,
                duration: 0.0,
                bumps: vec![],
            },
            "density.update[2].duration",
        ),
        (
            DensityUpdate {
                version: 3,
                start: 9.0,
                duration: 1.0,
                bumps: vec![bump(0.0, f64::NAN, 0.1, 1.0)],
            },
            "density.update[2].bump[0].center[1]",
        ),
        (
            DensityUpdate {
                version: 3,
                start: 9.0,
                duration: 1.0,
                bumps: vec![bump(0.0, 0.0, -0.1, 1.0)],
            },
            "density.update[2].bump[0].width",
        ),
    ];
    for (u, field) in cases {
        let e = d.push_update(u).unwrap_err();
        assert!(matches!(e, DensityError::Update { .. }));
        assert!(e.to_string().starts_with(field), "{e} should name {field}");
        assert_eq!(d, before, "a refused update leaves the density unchanged");
    }
}
