//! 100 seeded dense starts of 20 unicycles with the GRITSBot limits: the
//! safety constraints keep every pair of centres at least `safety_distance`
//! apart (minus the integration tolerance) and every robot inside the arena,
//! and the swarm still covers.

use coverage_laws::LawParams;
use coverage_scenario::Scenario;
use coverage_sim::{simulate, SimOptions};

/// Forward Euler at dt = 0.033 s lets a pair close in by up to
/// `2 · 0.2 m/s · dt` between two checks of the barrier: the documented
/// integration tolerance on the safety distance.
const INTEGRATION_TOLERANCE: f64 = 2.0 * 0.2 * 0.033;
/// The swarm still covers: J at the end with the barriers is at most this
/// factor above (plus `COVER_FLOOR`) the same run without them.
const COVER_FACTOR: f64 = 5.0;
const COVER_FLOOR: f64 = 0.05;
/// Seeded starts (the issue asks for 100).
const STARTS: u64 = 100;
/// Simulated seconds per start.
const SECONDS: f64 = 8.0;

fn dense_start(seed: u64, s: &Scenario) -> Vec<[f64; 3]> {
    let mut rng = coverage_sim::SplitMix64::new(seed);
    let mut next = move || rng.next_f64();
    // A 5 × 4 block, 0.3 m between centres, jittered by ±1.5 cm, placed
    // at random in the arena, every robot facing about the same way (±0.05
    // rad) so that the controlled points, 5 cm ahead, start outside each
    // other's barrier (safety_distance + 2l = 0.25 m).
    let (cx, cy) = (-1.6 + 0.75 + 1.7 * next(), -1.0 + 0.6 + 0.8 * next());
    let heading = std::f64::consts::TAU * next();
    let mut pts: Vec<[f64; 3]> = Vec::new();
    for j in 0..4 {
        for i in 0..5 {
            let x = cx + 0.3 * (i as f64 - 2.0) + 0.03 * (next() - 0.5);
            let y = cy + 0.3 * (j as f64 - 1.5) + 0.03 * (next() - 0.5);
            pts.push([x, y, heading + 0.1 * (next() - 0.5)]);
        }
    }
    let _ = s;
    assert_eq!(pts.len(), 20, "seed {seed}: could not place 20 robots");
    pts
}

#[test]
fn barriers_keep_distance_and_arena_and_the_swarm_still_covers() {
    let base = Scenario::from_toml(include_str!("../../../configs/safety.toml"), "safety").unwrap();
    let d_s = base.safety.unwrap().safety_distance;
    let mut worst = f64::INFINITY;
    let mut worst_ratio: f64 = 0.0;
    for seed in 0..STARTS {
        let mut s = base.clone();
        s.time.duration = SECONDS;
        s.robots.initial = dense_start(seed, &s);
        let law = LawParams { ..s.law };
        let safe = simulate(&s, law, &SimOptions::default(), &mut |_, _| {});
        let m = &safe.metrics;
        assert!(
            m.min_pairwise_distance >= d_s - INTEGRATION_TOLERANCE,
            "seed {seed}: centres came within {} m",
            m.min_pairwise_distance
        );
        assert_eq!(
            m.ticks_outside_arena, 0,
            "seed {seed}: a robot left the arena"
        );
        let mut free = s.clone();
        free.safety = None;
        let without = simulate(&free, law, &SimOptions::default(), &mut |_, _| {});
        let bound = COVER_FACTOR * without.metrics.final_j + COVER_FLOOR;
        assert!(
            m.final_j <= bound,
            "seed {seed}: J(T) {} with barriers, {} without",
            m.final_j,
            without.metrics.final_j
        );
        worst = worst.min(m.min_pairwise_distance);
        worst_ratio = worst_ratio.max(m.final_j / without.metrics.final_j.max(1e-12));
    }
    println!("{STARTS} starts: closest centres {worst:.4} m (D_s = {d_s}), worst J(T) ratio {worst_ratio:.2}");
}
