//! Runs one part of the per-robot step `N` times on the benchmark's cell
//! (benches/common), for instruction counting under callgrind:
//!
//! ```sh
//! cargo run --release --example step_cost -- integrals|qp|full|swarm N
//! ```
//!
//! `scripts/bench-callgrind` runs it with N = 0 and N = 2000 under
//! `valgrind --tool=callgrind` and reports instructions per call: unlike
//! wall-clock time these are the same on a loaded machine, so the ratio of
//! the full step to the integrals is a stable figure. `full` is
//! `min_energy`'s step; `swarm` is `min_energy_swarm`'s, hearing one share
//! from each Delaunay neighbour and computing the terms it sends them.

use std::hint::black_box;

use coverage_density::Density;
use coverage_dynamics::Pose;
use coverage_geometry::{CellBuilder, Rect, Vec2};
use coverage_integrals::Integrator;
use coverage_laws::{Controller, CoverageQp, Heard, LawKind, LawParams, QpLayout};
use coverage_robot::RobotBrain;
use coverage_scenario::Scenario;

#[path = "../benches/common/mod.rs"]
mod common;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (part, n) = match (args.get(1), args.get(2).and_then(|n| n.parse::<u64>().ok())) {
        (Some(p), Some(n)) if ["integrals", "qp", "full", "swarm"].contains(&p.as_str()) => {
            (p.clone(), n)
        }
        _ => {
            eprintln!("usage: step_cost integrals|qp|full|swarm N");
            std::process::exit(2);
        }
    };
    let domain = Rect::new([-1.6, 1.6], [-1.0, 1.0]).expect("the paper's arena");
    let density = Density::paper();
    let frame = density.at(10.0);
    let (me, others) = common::neighbourhood();
    let cell = CellBuilder::default()
        .cell(&domain, 0, me, &others)
        .expect("the benchmark cell");
    let mut integ = Integrator::default();
    let mut g = integ.integrate(&cell, &frame);
    let ctl = Controller::new(LawParams::paper(LawKind::MinEnergy));
    let (a, b) = ctl.constraint(&g);
    let mut qp = CoverageQp::new(QpLayout {
        slack_weight: Some(1.0),
        speed_bound: None,
    })
    .expect("the eq. (18) QP");
    let scenario = Scenario::from_toml(include_str!("../configs/paper.toml"), "paper")
        .expect("configs/paper.toml");
    let mut brain = RobotBrain::new(0, &scenario, scenario.law);
    let mut swarm = RobotBrain::new(
        0,
        &scenario,
        LawParams {
            kind: LawKind::MinEnergySwarm,
            ..scenario.law
        },
    );
    swarm
        .observe(me, &others, 10.0, &density, 10.0)
        .expect("the benchmark cell");
    let heard: Vec<Heard> = swarm
        .integrals()
        .dg_dx_neighbors
        .iter()
        .map(|(j, _)| Heard::new(*j, Vec2::new(0.01, -0.02)).with_rate(Vec2::new(0.1, 0.0)))
        .collect();
    let pose = Pose {
        x: me.x - 0.05,
        y: me.y,
        theta: 0.0,
    };
    for _ in 0..n {
        match part.as_str() {
            "integrals" => integ.integrate_into(black_box(&cell), black_box(&frame), &mut g),
            "qp" => {
                black_box(qp.solve(black_box(a), black_box(b)));
            }
            "full" => {
                brain
                    .observe(black_box(me), black_box(&others), 10.0, &density, 10.0)
                    .expect("the benchmark cell");
                black_box(brain.decide(pose, &[]));
            }
            _ => {
                swarm
                    .observe(black_box(me), black_box(&others), 10.0, &density, 10.0)
                    .expect("the benchmark cell");
                black_box(swarm.neighbour_terms());
                black_box(swarm.decide(pose, black_box(&heard)));
            }
        }
    }
}
