//! One in-process run without building Zenoh: the quick loop for profiling
//! the bus and the cores (`perf record` this, not `swarm`).
//!
//! `cargo run --release -p coverage-sim --example inprocess -- FILE [LAW] [SECONDS]`
//! runs `LAW` (default: the scenario's own) on the scenario `FILE` for
//! `SECONDS` of simulated time (default: the scenario's duration) and
//! prints the ticks, the final J and a digest of the run. It reads no
//! clock, as nothing in this crate does: time it from outside
//! (`/usr/bin/time -f %e`, or `perf stat`).

use coverage_laws::{LawKind, LawParams};
use coverage_scenario::Scenario;
use coverage_sim::{simulate, SimOptions};

fn main() {
    if let Err(e) = run() {
        eprintln!("inprocess: {e}");
        std::process::exit(2);
    }
}

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let file = args.next().ok_or("usage: inprocess FILE [LAW] [SECONDS]")?;
    let text = std::fs::read_to_string(&file).map_err(|e| format!("{file}: {e}"))?;
    let mut scenario = Scenario::from_toml(&text, &file).map_err(|e| e.to_string())?;
    let law = match args.next() {
        Some(name) => {
            let kind = LawKind::from_name(&name).ok_or(format!("{name}: not a law"))?;
            LawParams {
                kind,
                ..scenario.law
            }
        }
        None => scenario.law,
    };
    if let Some(s) = args.next() {
        let s: f64 = s.parse().map_err(|_| format!("{s}: not a duration"))?;
        if !(s.is_finite() && s > 0.0) {
            return Err(format!("{s}: the duration must be positive"));
        }
        scenario.time.duration = s;
    }
    let run = simulate(&scenario, law, &SimOptions::default(), &mut |_, _| {});
    // A digest of every row and the final poses, to compare builds.
    let digest = fnv1a(format!("{:?}{:?}", run.rows, run.final_poses).as_bytes());
    println!(
        "{} {} robots, {} ticks: final J {:.6}, digest {digest:016x}",
        law.kind,
        scenario.robot_count(),
        run.rows.len().saturating_sub(1),
        run.metrics.final_j
    );
    Ok(())
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}
