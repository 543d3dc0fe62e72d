//! Integrates the 100 cells of the wide world (benches/common/bumps.rs)
//! `N` times under `B` bumps, for instruction counting under callgrind:
//!
//! ```sh
//! cargo run --release --example bump_cost -- B N [all] [costs]
//! ```
//!
//! With `all`, every bump is integrated (no culling); with `costs`, only
//! the mass, centroid, `J_i` and `H_i`, as a robot running Lloyd's law
//! integrates them (`Integrator::integrate_costs_into`). It prints how many
//! bumps a cell used on average. `scripts/bench-bumps` runs it under
//! `valgrind --tool=callgrind` and reports instructions per cell.

use std::hint::black_box;

use coverage_integrals::Integrator;
use coverage_laws::{LawKind, LawParams};
use coverage_robot::RobotBrain;

#[allow(dead_code)]
#[path = "../benches/common/mod.rs"]
mod common;
use common::bumps::{known, world, T};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let parsed = (
        args.get(1).and_then(|b| b.parse::<usize>().ok()),
        args.get(2).and_then(|n| n.parse::<u64>().ok()),
    );
    let (Some(bumps), Some(n)) = parsed else {
        eprintln!("usage: bump_cost BUMPS N [all] [costs]");
        std::process::exit(2);
    };
    let flag = |f: &str| args.iter().skip(3).any(|a| a == f);
    let (all, costs) = (flag("all"), flag("costs"));
    let (scenario, robots) = world(bumps);
    let (radius, known) = known(&robots);
    let cells: Vec<_> = robots
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let mut brain = RobotBrain::new(i as u32, &scenario, LawParams::paper(LawKind::Lloyd));
            brain
                .locate(*p, &known[i], radius)
                .expect("a finite position in the arena");
            brain.cell().clone()
        })
        .collect();
    let frame = scenario.density.at(T);
    let mut integ = if all {
        Integrator::default().without_culling()
    } else {
        Integrator::default()
    };
    let mut used = 0;
    for c in &cells {
        integ.integrate(c, &frame);
        used += integ.bumps_used();
    }
    let mut out = integ.integrate(&cells[0], &frame);
    for _ in 0..n {
        for c in &cells {
            if costs {
                integ.integrate_costs_into(black_box(c), &frame, &mut out);
            } else {
                integ.integrate_into(black_box(c), &frame, &mut out);
            }
            black_box(&out);
        }
    }
    println!(
        "{bumps} bumps: a cell uses {:.2} on average",
        used as f64 / cells.len() as f64
    );
}
