//! The per-robot step on a wide world with many bumps: 100 robots on a
//! 1024 m × 1024 m arena, Gaussian bumps of σ = 40–50 m (width 2σ²) at
//! seeded places, a small base (`benches/common/bumps.rs`). A cell is near
//! a few bumps, and within culling's reach of about half of them (see
//! BENCHMARKS.md, "Many bumps"): what a far bump costs it is what this
//! measures.
//!
//! `cargo bench --bench bumps` (see BENCHMARKS.md). Each benchmark runs the
//! step (cell, integrals, law) of all 100 robots once: the time per robot
//! step is a hundredth of it.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

use coverage_dynamics::Pose;
use coverage_laws::{LawKind, LawParams};
use coverage_robot::RobotBrain;

#[allow(dead_code)]
mod common;
use common::bumps::{known, world, T};

fn bench(c: &mut Criterion) {
    for bumps in [1, 2, 8, 32, 64] {
        let (scenario, robots) = world(bumps);
        let (radius, known) = known(&robots);
        for kind in [LawKind::Lloyd, LawKind::MinEnergy] {
            let mut brains: Vec<RobotBrain> = (0..robots.len())
                .map(|i| {
                    let law = LawParams {
                        kind,
                        ..LawParams::paper(kind)
                    };
                    RobotBrain::new(i as u32, &scenario, law)
                })
                .collect();
            let name = format!("100 robot steps, {}, {bumps} bumps", kind.name());
            c.bench_function(&name, |b| {
                b.iter(|| {
                    for (i, brain) in brains.iter_mut().enumerate() {
                        let p = robots[i];
                        brain
                            .observe(black_box(p), &known[i], radius, &scenario.density, T)
                            .expect("a finite position in the arena");
                        let pose = Pose {
                            x: p.x,
                            y: p.y,
                            theta: 0.0,
                        };
                        black_box(brain.decide(pose, &[]));
                    }
                })
            });
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
