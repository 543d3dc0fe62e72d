//! The `swarm` command end to end: outputs, exit codes, error messages.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn swarm() -> Command {
    Command::new(env!("CARGO_BIN_EXE_swarm"))
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("swarm-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn short_paper(dir: &Path, seconds: f64) -> PathBuf {
    let text = std::fs::read_to_string(root().join("configs/paper.toml")).unwrap();
    let p = dir.join("short.toml");
    std::fs::write(
        &p,
        text.replace("duration = 60.0", &format!("duration = {seconds}")),
    )
    .unwrap();
    p
}

#[test]
fn snapshot_prints_cells_integrals_and_every_laws_command() {
    let dir = tmp("snapshot");
    let pos = dir.join("p.json");
    std::fs::write(
        &pos,
        r#"{"positions": [[-1.0, -0.5], [0.3, 0.2], [1.1, -0.6], [0.0, 0.7]]}"#,
    )
    .unwrap();
    let out = swarm()
        .args(["snapshot", "--scenario"])
        .arg(root().join("configs/paper.toml"))
        .arg("--positions")
        .arg(&pos)
        .args(["--time", "3.5"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["time"], 3.5);
    let robots = v["robots"].as_array().unwrap();
    assert_eq!(robots.len(), 4);
    let mut area = 0.0;
    for r in robots {
        for key in [
            "id",
            "position",
            "cell",
            "neighbors",
            "mass",
            "centroid",
            "dG_dx_self",
            "dG_dx_neighbors",
            "dG_dt",
            "J",
            "u",
            "delta",
        ] {
            assert!(r.get(key).is_some(), "missing {key}");
        }
        let cell: Vec<(f64, f64)> = r["cell"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
            .collect();
        for k in 0..cell.len() {
            let (a, b) = (cell[k], cell[(k + 1) % cell.len()]);
            area += 0.5 * (a.0 * b.1 - a.1 * b.0);
        }
        for law in [
            "lloyd",
            "quasi_static",
            "lee_centralized",
            "lee_neumann",
            "min_energy",
            "min_energy_no_slack",
            "min_energy_swarm",
        ] {
            assert_eq!(r["u"][law].as_array().unwrap().len(), 2, "{law}");
        }
        // dG_dx_neighbors has an entry for every neighbour.
        let n: Vec<String> = r["neighbors"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.to_string())
            .collect();
        let keys: Vec<String> = r["dG_dx_neighbors"]
            .as_object()
            .unwrap()
            .keys()
            .cloned()
            .collect();
        assert_eq!(n, keys);
    }
    assert!((area - 6.4).abs() < 1e-12, "cells cover the arena: {area}");
}

#[test]
fn snapshot_rejects_bad_input_naming_the_file() {
    let dir = tmp("snapshot-bad");
    let cases = [
        (
            "outside.json",
            r#"{"positions": [[5.0, 0.0]]}"#,
            "outside the arena",
        ),
        ("garbage.json", "{not json", "garbage.json"),
        (
            "extra.json",
            r#"{"positions": [[0.0, 0.0]], "velocity": 1}"#,
            "velocity",
        ),
    ];
    for (name, text, expected) in cases {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        let out = swarm()
            .args(["snapshot", "--scenario"])
            .arg(root().join("configs/paper.toml"))
            .arg("--positions")
            .arg(&p)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(expected) && err.contains(name),
            "{name}: {err}"
        );
    }
    let out = swarm()
        .args([
            "snapshot",
            "--scenario",
            "no/such.toml",
            "--positions",
            "x.json",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such.toml"));
}

#[test]
fn a_bad_scenario_exits_with_status_2_and_names_the_file_and_field() {
    let dir = tmp("bad-scenario");
    let text = std::fs::read_to_string(root().join("configs/paper.toml")).unwrap();
    let p = dir.join("typo.toml");
    std::fs::write(&p, text.replace("slack_weight", "slack_wieght")).unwrap();
    for cmd in ["compare", "sweep"] {
        let mut c = swarm();
        c.arg(cmd)
            .arg("--scenario")
            .arg(&p)
            .arg("--out")
            .arg(dir.join("o"));
        if cmd == "sweep" {
            c.args(["--param", "law.slack_weight=1"]);
        }
        let out = c.output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{cmd}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("typo.toml") && err.contains("slack_wieght"),
            "{cmd}: {err}"
        );
    }
}

#[test]
fn compare_writes_every_output_and_is_bit_for_bit_reproducible() {
    let dir = tmp("compare");
    let scenario = short_paper(&dir, 3.0);
    let run = |out: &Path| {
        let o = swarm()
            .arg("compare")
            .arg("--scenario")
            .arg(&scenario)
            .arg("--out")
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let table = run(&dir.join("a"));
    run(&dir.join("b"));
    assert!(
        table.contains("min_energy") && table.contains("lee_centralized"),
        "{table}"
    );
    for f in [
        "metrics.json",
        "timeseries.csv",
        "scenario.toml",
        "fig1_cumulative_cost.png",
        "fig1_cumulative_cost.svg",
        "fig2_cumulative_effort.png",
        "fig4_cost.svg",
        "snapshot_min_energy_t000s.png",
        "snapshot_min_energy_t003s.svg",
    ] {
        assert!(dir.join("a").join(f).exists(), "{f} missing");
    }
    for f in ["metrics.json", "timeseries.csv"] {
        let a = std::fs::read(dir.join("a").join(f)).unwrap();
        let b = std::fs::read(dir.join("b").join(f)).unwrap();
        assert!(a == b, "{f} differs between two identical runs");
    }
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("a/metrics.json")).unwrap()).unwrap();
    assert_eq!(m["scenario"], "paper");
    let laws = m["laws"].as_object().unwrap();
    assert_eq!(laws.len(), 7);
    for (name, l) in laws {
        for key in [
            "integral_J",
            "integral_effort",
            "integral_effort_applied",
            "initial_J",
            "final_J",
            "max_J",
            "final_H",
        ] {
            assert!(l[key].as_f64().unwrap().is_finite(), "{name}.{key}");
        }
    }
    // The left Riemann sum in metrics.json is the last cumulative value in the CSV.
    let csv = std::fs::read_to_string(dir.join("a/timeseries.csv")).unwrap();
    let last_lloyd = csv.lines().rfind(|l| l.starts_with("lloyd,")).unwrap();
    let cum: f64 = last_lloyd.split(',').nth(5).unwrap().parse().unwrap();
    assert_eq!(cum, laws["lloyd"]["integral_J"].as_f64().unwrap());
}

#[test]
fn sweep_writes_the_table_and_the_plot() {
    let dir = tmp("sweep");
    let scenario = short_paper(&dir, 1.0);
    let sweep = |args: &[&str], out: Option<&str>| {
        let mut c = swarm();
        c.arg("sweep").arg("--scenario").arg(&scenario).args(args);
        if let Some(o) = out {
            c.arg("--out").arg(dir.join(o));
        }
        c.output().unwrap()
    };
    let ok = |out: &std::process::Output| {
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        )
    };
    let grid = [
        "--param",
        "law.slack_weight=0.1,10",
        "--param",
        "law.alpha_power=0.5,1",
    ];
    ok(&sweep(&grid, Some("s")));
    let csv = std::fs::read_to_string(dir.join("s/sweep.csv")).unwrap();
    // 4 grid points and 6 reference laws, plus the header.
    assert_eq!(csv.lines().count(), 11, "{csv}");
    assert!(dir.join("s/cost_effort.png").exists() && dir.join("s/cost_effort.svg").exists());
    let bad = sweep(&["--param", "law.kappa=1"], None);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("kappa"));
    // The new law swept, on the applied effort: 2 points and 6 others.
    let swept = [
        "--law",
        "min_energy_swarm",
        "--effort",
        "applied",
        "--param",
        "law.decay_rate=3,6",
    ];
    ok(&sweep(&swept, Some("s2")));
    let csv = std::fs::read_to_string(dir.join("s2/sweep.csv")).unwrap();
    assert!(csv.contains("decay_rate=3,min_energy_swarm,"), "{csv}");
    assert_eq!(csv.lines().count(), 9, "{csv}");
    // Its pull, in the last column; a negative one is refused by name.
    let pulled = [
        "--law",
        "min_energy_swarm",
        "--param",
        "law.pull_gain=0,0.25",
    ];
    ok(&sweep(&pulled, Some("s3")));
    let csv = std::fs::read_to_string(dir.join("s3/sweep.csv")).unwrap();
    assert!(csv.lines().next().unwrap().ends_with(",pull_gain"), "{csv}");
    assert!(
        csv.lines()
            .any(|l| l.starts_with("pull_gain=0.25,min_energy_swarm,") && l.ends_with(",0.25")),
        "{csv}"
    );
    let negative = sweep(
        &["--law", "min_energy_swarm", "--param", "law.pull_gain=-1"],
        None,
    );
    assert_eq!(negative.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&negative.stderr).contains("pull_gain"));
    let central = sweep(
        &["--law", "lee_centralized", "--param", "law.alpha_gain=1"],
        None,
    );
    assert_eq!(central.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&central.stderr).contains("decentralized"));
}

#[test]
fn bad_kill_lists_waits_and_lee_centralized_runs_are_refused_before_anything_starts() {
    for (args, expected) in [
        (vec!["run", "--kill", "99@1"], "only 6 robots"),
        (vec!["run", "--kill", "2@soon"], "not a number"),
        (vec!["run", "--law", "lee_centralized"], "lee_centralized"),
        (vec!["run", "--law", "nonsense"], "unknown law"),
        (
            vec!["run", "--realtime-wait", "1.5"],
            "'1.5' for '--realtime-wait",
        ),
        (vec!["run", "--realtime-wait", "NaN"], "between 0 and 1"),
    ] {
        let out = swarm().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(expected), "{args:?}: {err}");
    }
}

#[test]
fn every_binary_refuses_a_bad_scenario_with_status_2_naming_the_file() {
    let dir = tmp("bad-scenario-everywhere");
    let text = std::fs::read_to_string(root().join("configs/paper.toml")).unwrap();
    let p = dir.join("broken.toml");
    std::fs::write(&p, text.replace("width = 0.4", "width = -0.4")).unwrap();
    let runs: Vec<Command> = vec![
        {
            let mut c = swarm();
            c.arg("run")
                .arg("--scenario")
                .arg(&p)
                .arg("--out")
                .arg(dir.join("o"));
            c
        },
        {
            let mut c = Command::new(common::bin("sim-world"));
            c.arg("--scenario").arg(&p).arg("--out").arg(dir.join("w"));
            c
        },
        {
            let mut c = Command::new(common::bin("robot-node"));
            c.args(["--id", "0", "--scenario"]).arg(&p);
            c
        },
    ];
    for mut c in runs {
        let out = c.output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{c:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("broken.toml") && err.contains("density.bump[0].width"),
            "{c:?}: {err}"
        );
    }
    // Nothing was started or written.
    assert!(!dir.join("o").exists() && !dir.join("w").exists());
}

#[test]
fn a_prefix_with_a_wildcard_or_an_empty_chunk_is_refused_at_the_flag() {
    for bin in [common::bin("robot-node"), common::bin("sim-world")] {
        for bad in ["**", "a/*", "", "a//b"] {
            let mut c = Command::new(bin);
            c.arg("--scenario")
                .arg(root().join("configs/paper.toml"))
                .args(["--prefix", bad]);
            if bin.ends_with("robot-node") {
                c.args(["--id", "0"]);
            } else {
                c.arg("--out").arg(tmp("bad-prefix").join("w"));
            }
            let out = c.output().unwrap();
            assert_eq!(out.status.code(), Some(2), "{bin} --prefix {bad:?}");
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(
                err.contains("--prefix") && err.contains("key chunks"),
                "{bin}: {err}"
            );
        }
    }
}

#[test]
fn a_zenoh_thread_layout_zenoh_cannot_read_is_refused_with_status_2() {
    for bin in [common::bin("robot-node"), common::bin("sim-world")] {
        let mut c = Command::new(bin);
        c.env("ZENOH_RUNTIME", "(rx: (workers: two))")
            .arg("--scenario")
            .arg(root().join("configs/paper.toml"));
        if bin.ends_with("robot-node") {
            c.args(["--id", "0"]);
        } else {
            c.arg("--out").arg(tmp("bad-layout").join("w"));
        }
        let out = c.output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{bin}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("ZENOH_RUNTIME=\"(rx: (workers: two))\" is not a layout"),
            "{bin}: {err}"
        );
        assert!(!err.contains("panicked"), "{bin}: {err}");
    }
}

#[test]
fn a_view_token_too_short_or_unsafe_is_refused_with_status_2_before_anything_starts() {
    let dir = tmp("bad-view-token");
    let paper = root().join("configs/paper.toml");
    let world = || {
        let mut c = Command::new(common::bin("sim-world"));
        c.arg("--scenario")
            .arg(&paper)
            .args(["--view", "127.0.0.1:0", "--out"])
            .arg(dir.join("w"));
        c
    };
    // From the environment: the variable is named, the token not echoed.
    let out = world()
        .env("COVERAGE_VIEW_TOKEN", "tooshort")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("COVERAGE_VIEW_TOKEN")
            && err.contains("16 to 256")
            && !err.contains("tooshort"),
        "{err}"
    );
    // From the flags, for the world and for swarm run.
    let mut flag = world();
    flag.args(["--view-token", "not a safe token at all"]);
    let mut run = swarm();
    run.args(["run", "--view-origin", "ftp://x", "--scenario"])
        .arg(&paper);
    for (mut c, what) in [(flag, "--view-token"), (run, "--view-origin")] {
        let out = c.output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{what}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(what), "{what}: {err}");
    }
    assert!(!dir.join("w").exists());
}
