//! Local minima around obstacles: every law from `STARTS` seeded random
//! starts on `configs/obstacles.toml` (60 s each), against the best
//! configuration any run reached.
//!
//! ```sh
//! cargo run --release --example obstacle_minima -- [STARTS]
//! ```
//!
//! J is zero at every centroidal configuration, good or poor; what tells a
//! local minimum from the best one is the locational cost H (eq. 5) at the
//! same final time. For each law it prints the median final J, the median
//! and worst final H relative to the smallest final H of all runs (every
//! law, every start), and the share of starts that end within 5% of it.
//! Starts keep centres 0.17 m from obstacles and walls and 0.26 m apart,
//! with uniform headings (`coverage_sim::free_start`).

use coverage_laws::{LawKind, LawParams};
use coverage_scenario::Scenario;
use coverage_sim::{free_start, simulate, SimOptions, StartSpacing};

/// Within this of the best H, a final configuration counts as the best one.
const NEAR_BEST: f64 = 0.05;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn main() {
    let starts: u64 = match std::env::args().nth(1).map(|s| s.parse()) {
        None => 20,
        Some(Ok(n)) if n > 0 => n,
        Some(_) => {
            eprintln!("usage: obstacle_minima [STARTS > 0]");
            std::process::exit(2);
        }
    };
    let base = match Scenario::from_toml(
        include_str!("../configs/obstacles.toml"),
        "configs/obstacles.toml",
    ) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let spacing = StartSpacing {
        obstacle: 0.17,
        wall: 0.17,
        pair: 0.26,
    };
    let seeds: Vec<u64> = (0..starts).collect();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = seeds.len().div_ceil(threads);
    let runs: Vec<(LawKind, f64, f64)> = std::thread::scope(|scope| {
        let handles: Vec<_> = seeds
            .chunks(chunk)
            .map(|part| {
                let base = &base;
                scope.spawn(move || {
                    let mut out = Vec::new();
                    for &seed in part {
                        let mut s = base.clone();
                        let Some(start) = free_start(&s, spacing, seed) else {
                            eprintln!("seed {seed}: the robots do not fit");
                            continue;
                        };
                        s.robots.initial = start;
                        for kind in LawKind::ALL {
                            let law = LawParams { kind, ..s.law };
                            let m =
                                simulate(&s, law, &SimOptions::default(), &mut |_, _| {}).metrics;
                            out.push((kind, m.final_j, m.final_h));
                        }
                    }
                    out
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_default())
            .collect()
    });
    let best = runs.iter().map(|r| r.2).fold(f64::INFINITY, f64::min);
    println!(
        "{starts} starts × 60 s on configs/obstacles.toml; best final H of all runs: {best:.4}"
    );
    println!("| law | median J(T) | median H(T)/best | worst H(T)/best | within 5% of best |");
    println!("| --- | ---: | ---: | ---: | ---: |");
    for kind in LawKind::ALL {
        let mine: Vec<&(LawKind, f64, f64)> = runs.iter().filter(|r| r.0 == kind).collect();
        let ratios: Vec<f64> = mine.iter().map(|r| r.2 / best).collect();
        let near = ratios.iter().filter(|&&r| r <= 1.0 + NEAR_BEST).count();
        println!(
            "| {} | {:.2e} | {:.3} | {:.3} | {}/{} |",
            kind.name(),
            median(mine.iter().map(|r| r.1).collect()),
            median(ratios.clone()),
            ratios.iter().copied().fold(0.0, f64::max),
            near,
            mine.len()
        );
    }
}
