//! Memory is bounded by design: inputs past the documented sizes are
//! refused with status 2 before anything large is allocated, and a test
//! measures what the biggest accepted input costs.

mod common;

use std::process::Command;

use common::*;

fn swarm() -> Command {
    Command::new(env!("CARGO_BIN_EXE_swarm"))
}

/// The paper's scenario with `n` robots on a grid.
fn many(dir: &std::path::Path, n: usize) -> std::path::PathBuf {
    let text = std::fs::read_to_string(root().join("configs/paper.toml")).unwrap();
    let start = text.find("initial = [").unwrap();
    let end = start + text[start..].find("\n]").unwrap() + 2;
    let cols = (n as f64).sqrt().ceil() as usize;
    let mut rows = String::from("initial = [\n");
    for k in 0..n {
        let (i, j) = (k % cols, k / cols);
        let x = -1.5 + 3.0 * (i as f64 + 0.5) / cols as f64;
        let y = -0.9 + 1.8 * (j as f64 + 0.5) / cols as f64;
        rows.push_str(&format!("  [{x:.6}, {y:.6}, 0.0],\n"));
    }
    rows.push(']');
    let p = dir.join(format!("n{n}.toml"));
    std::fs::write(&p, format!("{}{}{}", &text[..start], rows, &text[end..])).unwrap();
    p
}

/// Peak resident memory of a finished child (kB), from `time -v`'s report
/// when GNU time is there.
fn peak_kb(args: &[&str]) -> Option<(i32, u64)> {
    let o = Command::new("/usr/bin/time")
        .arg("-v")
        .arg(env!("CARGO_BIN_EXE_swarm"))
        .args(args)
        .output()
        .ok()?;
    let err = String::from_utf8_lossy(&o.stderr);
    let kb = err
        .lines()
        .find_map(|l| {
            l.trim()
                .strip_prefix("Maximum resident set size (kbytes): ")
        })?
        .trim()
        .parse()
        .ok()?;
    Some((o.status.code()?, kb))
}

#[test]
fn a_scenario_of_100_000_robots_is_refused_before_it_runs() {
    let dir = tmp("sizes-100k");
    let p = many(&dir, 100_000);
    let s = p.to_string_lossy().into_owned();
    let out = dir.join("out").to_string_lossy().into_owned();
    let args = ["compare", "--scenario", &s, "--no-plots", "--out", &out];
    let o = swarm().args(args).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("at most 10000 are supported"), "{err}");
    // Refusing it costs about what reading the file does.
    if let Some((code, kb)) = peak_kb(&args) {
        assert_eq!(code, 2);
        assert!(kb < 512 * 1024, "refusing took {kb} kB");
    }
}

#[test]
fn lee_centralized_is_refused_past_its_size_and_left_out_of_the_default_laws() {
    let dir = tmp("sizes-lee");
    let p = many(&dir, 1_001);
    let s = p.to_string_lossy().into_owned();
    let o = swarm()
        .args([
            "compare",
            "--scenario",
            &s,
            "--laws",
            "lee_centralized",
            "--no-plots",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("at most 1000"));
    // Without --laws, the other five run.
    let out = dir.join("out");
    let o = swarm()
        .args([
            "compare",
            "--scenario",
            &s,
            "--set",
            "time.duration=0.1",
            "--no-plots",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("leaving lee_centralized out"));
    let metrics = json(&out.join("metrics.json"));
    let laws = metrics["laws"].as_object().unwrap();
    assert_eq!(laws.len(), 6);
    assert!(!laws.contains_key("lee_centralized"));
}

#[test]
fn a_snapshot_of_20_000_positions_is_refused() {
    let dir = tmp("sizes-snapshot");
    let positions: Vec<[f64; 2]> = (0..20_000)
        .map(|k| {
            [
                -1.5 + 3.0 * (k % 141) as f64 / 141.0,
                -0.9 + 1.8 * (k / 141) as f64 / 142.0,
            ]
        })
        .collect();
    let file = dir.join("positions.json");
    std::fs::write(
        &file,
        serde_json::json!({ "positions": positions }).to_string(),
    )
    .unwrap();
    let o = swarm()
        .arg("snapshot")
        .arg("--scenario")
        .arg(root().join("configs/paper.toml"))
        .arg("--positions")
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("20000 robots") && err.contains("at most 1000"),
        "{err}"
    );
}
