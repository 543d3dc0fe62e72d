//! The per-robot control step and its parts, on a typical cell: robot 0 of
//! a hexagonal-ish neighbourhood with six Delaunay neighbours, on the
//! paper's density at t = 10 s.
//!
//! `cargo bench --bench step` (see BENCHMARKS.md).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

use coverage_density::Density;
use coverage_dynamics::Pose;
use coverage_geometry::{CellBuilder, Rect, Vec2};
use coverage_integrals::Integrator;
use coverage_laws::{
    safety_rows, Controller, CoverageQp, Heard, LawKind, LawParams, QpLayout, SafeQp, SafetyInput,
    SafetyParams,
};
use coverage_robot::RobotBrain;
use coverage_scenario::Scenario;

mod common;
use common::neighbourhood;

fn bench(c: &mut Criterion) {
    let domain = Rect::new([-1.6, 1.6], [-1.0, 1.0]).unwrap();
    let density = Density::paper();
    let frame = density.at(10.0);
    let (me, others) = neighbourhood();
    let mut builder = CellBuilder::default();
    let cell = builder.cell(&domain, 0, me, &others).unwrap();
    assert_eq!(
        cell.neighbors().len(),
        6,
        "the benchmark cell must have six neighbours"
    );

    c.bench_function("cell (6 neighbours)", |b| {
        let mut out = cell.clone();
        b.iter(|| {
            builder
                .cell_into(&domain, 0, black_box(me), black_box(&others), &mut out)
                .unwrap()
        })
    });
    let mut integ = Integrator::default();
    let mut g = integ.integrate(&cell, &frame);
    c.bench_function("integrals (paper density)", |b| {
        b.iter(|| integ.integrate_into(black_box(&cell), black_box(&frame), &mut g))
    });
    c.bench_function("cell + integrals", |b| {
        let mut out = cell.clone();
        b.iter(|| {
            builder
                .cell_into(&domain, 0, black_box(me), black_box(&others), &mut out)
                .unwrap();
            integ.integrate_into(&out, &frame, &mut g);
        })
    });
    let mut qp = CoverageQp::new(QpLayout {
        slack_weight: Some(1.0),
        speed_bound: None,
    })
    .unwrap();
    let ctl = Controller::new(LawParams::paper(LawKind::MinEnergy));
    let (a, bb) = ctl.constraint(&g);
    c.bench_function("clarabel QP eq. (18)", |b| {
        b.iter(|| qp.solve(black_box(a), black_box(bb)))
    });

    let safety = SafetyParams {
        safety_distance: 0.15,
        gamma: 5.0,
        wall_margin: 0.06,
        wall_gamma: 2.0,
        max_speed: Some(0.2),
        range: 3.0,
    };
    let near: Vec<Vec2> = others
        .iter()
        .map(|o| o.1)
        .filter(|p| (p - me).norm() < 0.6)
        .collect();
    let input = SafetyInput {
        position: me,
        others: &near,
        arena: [domain.min, domain.max],
        obstacles: &[],
    };
    let rows = safety_rows(
        &SafetyParams {
            range: 10.0,
            ..safety
        },
        &input,
    );
    let mut safe = SafeQp::new(Some(1.0), Some(0.2)).unwrap();
    c.bench_function(
        &format!(
            "clarabel QP eq. (18) + speed cone + {} barrier rows",
            rows.rows.len()
        ),
        |b| {
            b.iter(|| {
                safe.solve(
                    Vec2::zeros(),
                    Some((black_box(a), black_box(bb))),
                    black_box(&rows),
                )
            })
        },
    );

    let scenario = Scenario::from_toml(include_str!("../configs/paper.toml"), "paper").unwrap();
    // Lee–Neumann and min_energy_swarm also hear one vector from each
    // Delaunay neighbour (made up here: the values do not change the cost);
    // min_energy_swarm also computes what it sends them.
    for kind in [
        LawKind::Lloyd,
        LawKind::MinEnergy,
        LawKind::LeeNeumann,
        LawKind::MinEnergySwarm,
    ] {
        let mut brain = RobotBrain::new(
            0,
            &scenario,
            LawParams {
                kind,
                ..scenario.law
            },
        );
        let pose = Pose {
            x: me.x - 0.05,
            y: me.y,
            theta: 0.0,
        };
        brain.observe(me, &others, 10.0, &density, 10.0).unwrap();
        let heard: Vec<Heard> = if kind.needs_neighbor_w() {
            brain
                .integrals()
                .dg_dx_neighbors
                .iter()
                .map(|(j, _)| Heard::new(*j, Vec2::new(0.01, -0.02)).with_rate(Vec2::new(0.1, 0.0)))
                .collect()
        } else {
            Vec::new()
        };
        c.bench_function(&format!("full step {}", kind.name()), |b| {
            b.iter(|| {
                brain
                    .observe(black_box(me), black_box(&others), 10.0, &density, 10.0)
                    .unwrap();
                if kind == LawKind::MinEnergySwarm {
                    black_box(brain.neighbour_terms());
                }
                brain.decide(pose, black_box(&heard))
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
