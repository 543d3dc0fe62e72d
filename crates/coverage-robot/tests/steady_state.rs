//! The per-robot step allocates nothing once it is warm: the cell, the
//! density frame, the integrals and the QP solver are buffers the brain
//! owns and refills. dhat's counting allocator checks it for every
//! decentralized law, over ticks whose neighbourhood changes size.
//!
//! One allocation is not ours: clarabel 0.11 resets its always-on phase
//! timers at the start of every solve, which drops and re-creates the
//! hash map of the "IP iteration" timer's children (one block). The test
//! measures that on a bare solve and requires the laws that solve a QP to
//! add nothing to it.

use coverage_dynamics::Pose;
use coverage_geometry::Vec2;
use coverage_laws::{CoverageQp, Heard, LawKind, LawParams, QpLayout};
use coverage_robot::RobotBrain;
use coverage_scenario::Scenario;

// dhat's allocator counts every allocation; this file holds one test, so
// nothing else runs while it counts.
#[global_allocator]
static ALLOC: dhat::Alloc = dhat::Alloc;

/// Allocations (blocks) made while `f` runs.
fn allocations_in(f: impl FnOnce()) -> u64 {
    let before = dhat::HeapStats::get().total_blocks;
    f();
    dhat::HeapStats::get().total_blocks - before
}

/// Robot 0 and a ring of neighbours whose size varies with the tick
/// (between 4 and 9), moving a little each tick.
fn neighbourhood(k: usize, out: &mut Vec<(u32, Vec2)>) -> Vec2 {
    out.clear();
    let drift = 0.01 * (k as f64 * 0.3).sin();
    let me = Vec2::new(-0.1 + drift, 0.05);
    let count = 4 + k % 6;
    for j in 0..count {
        let a = std::f64::consts::TAU * j as f64 / count as f64 + 0.1 * k as f64;
        let r = 0.5 + 0.07 * (j % 3) as f64;
        out.push((j as u32 + 1, me + Vec2::new(a.cos(), a.sin()) * r));
    }
    me
}

#[test]
fn a_warm_step_allocates_nothing() {
    let _profiler = dhat::Profiler::builder().testing().build();
    let scenario = Scenario::from_toml(include_str!("../../../configs/paper.toml"), "paper")
        .expect("configs/paper.toml");
    let mut known = Vec::with_capacity(16);
    let w: Vec<Heard> = (1..10)
        .map(|j| Heard::new(j, Vec2::new(0.01, -0.02)).with_rate(Vec2::new(0.1, 0.0)))
        .collect();
    let per_solve = clarabel_allocations_per_solve();
    assert!(
        per_solve <= 1,
        "clarabel now allocates {per_solve} blocks per solve"
    );
    for kind in LawKind::ALL.into_iter().filter(|k| k.is_decentralized()) {
        let mut brain = RobotBrain::new(0, &scenario, LawParams::paper(kind));
        let mut step = |k: usize| {
            let me = neighbourhood(k, &mut known);
            let t = 0.033 * k as f64;
            brain
                .observe(me, &known, 10.0, &scenario.density, t)
                .expect("a valid neighbourhood");
            let pose = Pose {
                x: me.x - 0.05,
                y: me.y,
                theta: 0.1 * k as f64,
            };
            std::hint::black_box(brain.decide(pose, &w));
        };
        // Warm up over every neighbourhood size, so each buffer has grown
        // to the largest it will need.
        for k in 0..12 {
            step(k);
        }
        let n = allocations_in(|| {
            for k in 12..12 + STEPS {
                step(k);
            }
        });
        let solves = matches!(
            kind,
            LawKind::MinEnergy | LawKind::MinEnergyNoSlack | LawKind::MinEnergySwarm
        );
        let clarabel = if solves { per_solve * STEPS as u64 } else { 0 };
        assert_eq!(
            n,
            clarabel,
            "{}: {n} allocations in {STEPS} warm steps, {clarabel} of them clarabel's",
            kind.name()
        );
    }
}

/// Warm steps counted per law.
const STEPS: usize = 200;

/// The blocks one warm clarabel solve of eq. (18) allocates by itself.
fn clarabel_allocations_per_solve() -> u64 {
    let mut qp = CoverageQp::new(QpLayout {
        slack_weight: Some(1.0),
        speed_bound: None,
    })
    .expect("the eq. (18) QP");
    let data = |k: usize| (Vec2::new(0.3, -0.2 + 0.01 * k as f64), 0.1);
    for k in 0..4 {
        let (a, b) = data(k);
        qp.solve(a, b);
    }
    let n = allocations_in(|| {
        for k in 0..STEPS {
            let (a, b) = data(k);
            std::hint::black_box(qp.solve(a, b));
        }
    });
    n / STEPS as u64
}
