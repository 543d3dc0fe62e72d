//! 100 seeded random starts on `configs/obstacles.toml` with the unicycle
//! limits, every law: no robot's centre comes closer to an obstacle than
//! the documented margin (`safety.wall_margin`) minus the integration
//! tolerance, no robot leaves the arena, and the swarm covers (J ends below
//! where it began, on average over the starts).

use coverage_laws::{LawKind, LawParams};
use coverage_scenario::Scenario;
use coverage_sim::{free_start, simulate, SimOptions, StartSpacing};

/// Forward Euler at dt = 0.033 s lets a robot go `0.2 m/s · dt` between two
/// checks of the barrier: the integration tolerance on the margin.
const INTEGRATION_TOLERANCE: f64 = 0.2 * 0.033;
/// Seeded starts (the issue asks for 100).
const STARTS: u64 = 100;
/// Simulated seconds per start.
const SECONDS: f64 = 10.0;

#[test]
fn no_law_brings_a_robot_into_an_obstacle_or_out_of_the_arena() {
    let base =
        Scenario::from_toml(include_str!("../../../configs/obstacles.toml"), "obstacles").unwrap();
    let margin = base.safety.unwrap().wall_margin;
    let l = base.dynamics.projection_distance;
    let safety_distance = base.safety.unwrap().safety_distance;
    // Controlled points start outside every barrier: the centre keeps the
    // margin plus 2l from obstacles and walls, and pairs the safety
    // distance plus 2l (the controlled points may face each other).
    let spacing = StartSpacing {
        obstacle: margin + 2.0 * l + 0.01,
        wall: margin + 2.0 * l + 0.01,
        pair: safety_distance + 2.0 * l + 0.01,
    };
    let seeds: Vec<u64> = (0..STARTS).collect();
    let results: Vec<(u64, LawKind, f64, f64, usize)> = std::thread::scope(|scope| {
        let handles: Vec<_> = seeds
            .chunks(STARTS as usize / 2)
            .map(|chunk| {
                let base = &base;
                scope.spawn(move || {
                    let mut out = Vec::new();
                    for &seed in chunk {
                        let mut s = base.clone();
                        s.time.duration = SECONDS;
                        s.robots.initial = free_start(&s, spacing, seed)
                            .unwrap_or_else(|| panic!("seed {seed}: no start fits"));
                        for kind in LawKind::ALL {
                            let law = LawParams { kind, ..s.law };
                            let run = simulate(&s, law, &SimOptions::default(), &mut |_, _| {});
                            let m = &run.metrics;
                            out.push((
                                seed,
                                kind,
                                m.min_obstacle_clearance.unwrap(),
                                m.final_j / m.initial_j,
                                m.ticks_outside_arena,
                            ));
                        }
                    }
                    out
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    for kind in LawKind::ALL {
        let mine: Vec<_> = results.iter().filter(|r| r.1 == kind).collect();
        let worst = mine.iter().map(|r| r.2).fold(f64::INFINITY, f64::min);
        let worst_ratio = mine.iter().map(|r| r.3).fold(0.0, f64::max);
        println!(
            "{:<20} closest centre to an obstacle {worst:.4} m (margin {margin}), worst J(T)/J(0) {worst_ratio:.3}",
            kind.name()
        );
    }
    for (seed, kind, clearance, ratio, outside) in &results {
        let law = kind.name();
        assert!(
            *clearance >= margin - INTEGRATION_TOLERANCE,
            "seed {seed}, {law}: a centre came within {clearance} m of an obstacle"
        );
        assert_eq!(*outside, 0, "seed {seed}, {law}: a robot left the arena");
        assert!(ratio.is_finite(), "seed {seed}, {law}: J(T)/J(0) = {ratio}");
    }
    // J decreases overall: on average over the starts, for every law (the
    // minimum-energy laws may let J rise for a while, by design).
    for kind in LawKind::ALL {
        let ratios: Vec<f64> = results
            .iter()
            .filter(|r| r.1 == kind)
            .map(|r| r.3)
            .collect();
        let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
        assert!(mean < 1.0, "{}: mean J(T)/J(0) = {mean}", kind.name());
    }
}
