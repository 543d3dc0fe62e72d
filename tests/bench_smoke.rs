//! Every benchmark script runs, once and tiny, so that they keep working:
//! `scripts/bench --smoke` with this build's `swarm` (the paper comparison,
//! in-process scaling, the distributed swarm in lockstep and real time with
//! its process sampling, and the cost of recording). Criterion's benches
//! are smoke-run by `cargo test --all-targets` itself. No figure is
//! asserted: these machines are shared, and the figures belong in
//! BENCHMARKS.md, not in a test.

use std::process::Command;

#[test]
fn every_benchmark_script_runs() {
    let root = env!("CARGO_MANIFEST_DIR");
    let out = Command::new(format!("{root}/scripts/bench"))
        .arg("--smoke")
        .arg(env!("CARGO_BIN_EXE_swarm"))
        .current_dir(root)
        .output()
        .expect("scripts/bench runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "scripts/bench --smoke failed\n{stdout}\n{stderr}"
    );
    // Each script printed its table or its medians.
    for needle in [
        "1818 ticks",
        "| 10 | min_energy |",
        "| 10 | lee_centralized |",
        "ticks/s (tick loop)",
        "on-time share",
        "| 6, median of 2 |",
        "median recorded",
        "run.mcap:",
    ] {
        assert!(stdout.contains(needle), "no {needle:?} in\n{stdout}");
    }
}
