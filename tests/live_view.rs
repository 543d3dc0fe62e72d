//! The live view in a real headless browser: it shows the swarm moving, an
//! operator's click adds a bump that every robot takes up and moves
//! toward, the edited run is reproduced by `swarm compare` on the scenario
//! it wrote, and its recording replays the same poses.
//!
//! Needs Chromium (`.ci/run` installs it). Without one the tests print
//! SKIPPED, unless COVERAGE_REQUIRE_BROWSER=1 makes that a failure.

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::cdp::{find_chromium, Browser, Page};
use common::{free_port, paper, tmp, Procs};
use serde_json::Value;

/// Where the operator adds a bump: a corner the paper's density leaves bare.
const NEW_BUMP: [f64; 2] = [1.15, 0.65];
/// Where the operator then drags it.
const MOVED_TO: [f64; 2] = [1.1, -0.6];

fn chromium_or_skip(test: &str) -> Option<PathBuf> {
    let found = find_chromium();
    if found.is_none() {
        common::skip(test, "COVERAGE_REQUIRE_BROWSER", "no chromium on PATH");
    }
    found
}

/// Starts `cmd` and waits for its `view: URL` line.
fn start_with_view(procs: &mut Procs, mut cmd: Command) -> String {
    let mut child = cmd.stdout(Stdio::piped()).spawn().expect("start");
    let out = child.stdout.take().unwrap();
    procs.0.push(child);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(out).lines().map_while(Result::ok) {
            if let Some(url) = line.strip_prefix("view: ") {
                let _ = tx.send(url.trim().to_owned());
            }
        }
    });
    rx.recv_timeout(Duration::from_secs(60))
        .expect("no `view: URL` line within 60 s")
}

fn points(page: &mut Page) -> Vec<[f64; 2]> {
    let v = page.eval("JSON.stringify(coverageView.frame.robots.map(r => [r.pose[0], r.pose[1]]))");
    serde_json::from_str(v.as_str().unwrap()).unwrap()
}

fn mean_distance(points: &[[f64; 2]], to: [f64; 2]) -> f64 {
    points
        .iter()
        .map(|p| ((p[0] - to[0]).powi(2) + (p[1] - to[1]).powi(2)).sqrt())
        .sum::<f64>()
        / points.len() as f64
}

/// The viewport coordinates of world point `at` on the arena canvas.
fn to_viewport(page: &mut Page, at: [f64; 2]) -> (f64, f64) {
    let v = page.eval(
        "(() => { const r = document.getElementById('arena').getBoundingClientRect(); \
         const i = coverageView.info; return [r.left, r.top, r.width, r.height, \
         i.arena_x[0], i.arena_x[1], i.arena_y[0], i.arena_y[1]]; })()",
    );
    let a: Vec<f64> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    (
        a[0] + (at[0] - a[4]) / (a[5] - a[4]) * a[2],
        a[1] + (a[7] - at[1]) / (a[7] - a[6]) * a[3],
    )
}

/// Clicks the arena at world point `at`.
fn click_world(page: &mut Page, at: [f64; 2]) {
    let (x, y) = to_viewport(page, at);
    page.click(x, y);
}

fn final_poses(csv: &Path) -> Vec<[f64; 2]> {
    let text = std::fs::read_to_string(csv).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let last = rows.last().unwrap()[0];
    rows.iter()
        .filter(|r| r[0] == last)
        .map(|r| [r[2].parse().unwrap(), r[3].parse().unwrap()])
        .collect()
}

#[test]
fn the_browser_shows_the_swarm_and_an_operator_edit_moves_it() {
    let Some(chromium) =
        chromium_or_skip("the_browser_shows_the_swarm_and_an_operator_edit_moves_it")
    else {
        return;
    };
    let dir = tmp("live-view");
    let scenario = paper(&dir, 16.0, "min_energy");
    let run = dir.join("run");
    let mut procs = Procs::default();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_swarm"));
    cmd.arg("run")
        .arg("--scenario")
        .arg(&scenario)
        .args(["--poses", "--no-plots", "--pace", "1", "--view-linger", "4"])
        .arg("--view")
        .arg(format!("127.0.0.1:{}", free_port()))
        .arg("--out")
        .arg(&run);
    let url = start_with_view(&mut procs, cmd);
    let browser = Browser::start(&chromium, &dir);
    let mut page = browser.page();
    page.navigate(&url);
    page.wait_for(
        "window.coverageView && coverageView.frames > 3",
        Duration::from_secs(60),
    );

    // The right number of robots, moving.
    assert_eq!(
        page.eval("coverageView.frame.robots.length"),
        Value::from(6)
    );
    assert_eq!(page.eval("coverageView.frame.cells.length"), Value::from(6));
    let before = points(&mut page);
    std::thread::sleep(Duration::from_millis(800));
    let after = points(&mut page);
    let moved = before
        .iter()
        .zip(&after)
        .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
        .fold(0.0, f64::max);
    assert!(moved > 1e-3, "no robot moved in 0.8 s ({moved} m)");

    // The operator clicks an empty corner: a new bump.
    assert_eq!(page.eval("coverageView.density.version"), Value::from(0));
    click_world(&mut page, NEW_BUMP);
    page.wait_for("coverageView.acks >= 1", Duration::from_secs(10));
    page.wait_for(
        "coverageView.density.version === 1 && coverageView.density.bumps.length === 3",
        Duration::from_secs(10),
    );
    // Every robot computes with the new version.
    page.wait_for(
        "coverageView.frame.robots.every(r => r.density_version === 1)",
        Duration::from_secs(10),
    );
    let at_edit = mean_distance(&points(&mut page), NEW_BUMP);
    std::thread::sleep(Duration::from_secs(3));
    page.screenshot(&run.join("live_view.png"));
    let later = mean_distance(&points(&mut page), NEW_BUMP);
    eprintln!("mean distance to the new bump: {at_edit:.3} m at the edit, {later:.3} m 3 s later");
    assert!(
        later < at_edit - 0.02,
        "the robots did not move toward the new bump: mean distance {at_edit:.3} m → {later:.3} m"
    );

    // Drag the new bump elsewhere, then shift-click it away.
    let (from, to) = (
        to_viewport(&mut page, NEW_BUMP),
        to_viewport(&mut page, MOVED_TO),
    );
    page.drag(from, to);
    page.wait_for(
        "coverageView.density.version === 2 && coverageView.density.bumps.length === 3",
        Duration::from_secs(10),
    );
    let c = page.eval("coverageView.density.bumps[2].center");
    let c: Vec<f64> = c
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(
        (c[0] - MOVED_TO[0]).abs() < 0.03 && (c[1] - MOVED_TO[1]).abs() < 0.03,
        "the bump was dragged to {c:?}, not {MOVED_TO:?}"
    );
    page.wait_for(
        "coverageView.frame.robots.every(r => r.density_version === 2)",
        Duration::from_secs(10),
    );
    let (x, y) = to_viewport(&mut page, MOVED_TO);
    page.click_with(x, y, 8);
    page.wait_for(
        "coverageView.density.version === 3 && coverageView.density.bumps.length === 2",
        Duration::from_secs(10),
    );

    // The run ends by itself.
    let end = Instant::now() + Duration::from_secs(90);
    while matches!(procs.0[0].try_wait(), Ok(None)) && Instant::now() < end {
        std::thread::sleep(Duration::from_millis(100));
    }
    let status = procs.0[0]
        .try_wait()
        .unwrap()
        .expect("swarm run did not end");
    assert!(status.success(), "swarm run failed: {status}");
    let last = final_poses(&run.join("poses.csv"));
    assert_eq!(last.len(), 6);
    let png = std::fs::read(run.join("live_view.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 10_000);
    // scripts/screenshot-view keeps it for README.
    if let Some(keep) = std::env::var_os("COVERAGE_VIEW_SCREENSHOT") {
        std::fs::write(&keep, &png).unwrap();
    }

    // The world wrote the edit into the scenario it ended with; compare on
    // it reproduces the edited run exactly: every robot and the world
    // switched at the same tick.
    let toml = std::fs::read_to_string(run.join("scenario.toml")).unwrap();
    assert_eq!(toml.matches("[[density.update]]").count(), 3, "{toml}");
    let compared = common::compare_poses(&dir, &run.join("scenario.toml"), "min_energy");
    assert!(
        std::fs::read(&compared).unwrap() == std::fs::read(run.join("poses.csv")).unwrap(),
        "the edited run and compare on its scenario.toml differ"
    );

    // The recording replays the same poses.
    let replayed = dir.join("replay.csv");
    let o = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .arg("replay")
        .arg(run.join("run.mcap"))
        .arg("--poses")
        .arg(&replayed)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        std::fs::read(&replayed).unwrap() == std::fs::read(run.join("poses.csv")).unwrap(),
        "the replayed poses differ from the live run's"
    );

    // And serves the same view, read-only.
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_swarm"));
    cmd.arg("replay")
        .arg(run.join("run.mcap"))
        .args(["--speed", "4", "--linger", "20"])
        .arg("--view")
        .arg(format!("127.0.0.1:{}", free_port()));
    let url = start_with_view(&mut procs, cmd);
    page.navigate(&url);
    page.wait_for(
        "window.coverageView && coverageView.frames > 3 && coverageView.info.mode === 'replay'",
        Duration::from_secs(30),
    );
    assert_eq!(
        page.eval("coverageView.frame.robots.length"),
        Value::from(6)
    );
    click_world(&mut page, [-1.0, 0.6]);
    page.wait_for("coverageView.errors.length >= 1", Duration::from_secs(10));
    let e = page.eval("coverageView.errors[0]");
    assert!(e.as_str().unwrap().contains("replay"), "{e}");
}

#[test]
fn the_browser_draws_the_obstacles() {
    let Some(chromium) = chromium_or_skip("the_browser_draws_the_obstacles") else {
        return;
    };
    let dir = tmp("live-view-obstacles");
    let scenario = dir.join("obstacles.toml");
    let text = std::fs::read_to_string(common::root().join("configs/obstacles.toml"))
        .unwrap()
        .replace("duration = 60.0", "duration = 6.0");
    std::fs::write(&scenario, text).unwrap();
    let mut procs = Procs::default();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_swarm"));
    cmd.arg("run")
        .arg("--scenario")
        .arg(&scenario)
        .args(["--no-plots", "--pace", "1", "--view-linger", "2"])
        .arg("--view")
        .arg(format!("127.0.0.1:{}", free_port()))
        .arg("--out")
        .arg(dir.join("run"));
    let url = start_with_view(&mut procs, cmd);
    let browser = Browser::start(&chromium, &dir);
    let mut page = browser.page();
    page.navigate(&url);
    page.wait_for(
        "window.coverageView && coverageView.frames > 3",
        Duration::from_secs(60),
    );
    assert_eq!(
        page.eval("coverageView.info.obstacles.length"),
        Value::from(3)
    );
    assert_eq!(
        page.eval("coverageView.frame.robots.length"),
        Value::from(10)
    );
    // Pixels inside the shelf (x in [-0.9, 0.5], y in [0.35, 0.5]) are the
    // obstacles' fill, not the density's heat map; a centroid's marker may
    // cover one of them.
    let shelf = [
        [-0.8, 0.42],
        [-0.5, 0.4],
        [-0.2, 0.44],
        [0.1, 0.41],
        [0.4, 0.43],
    ];
    let mut filled = 0;
    for p in shelf {
        let js = format!(
            "(() => {{ const c = document.getElementById('arena'); const i = coverageView.info; \
             const x = Math.round(({} - i.arena_x[0]) / (i.arena_x[1] - i.arena_x[0]) * c.width); \
             const y = Math.round((i.arena_y[1] - {}) / (i.arena_y[1] - i.arena_y[0]) * c.height); \
             return Array.from(c.getContext('2d').getImageData(x, y, 1, 1).data); }})()",
            p[0], p[1]
        );
        let rgba = page.eval(&js);
        if rgba == serde_json::json!([64, 64, 64, 255]) {
            filled += 1;
        }
    }
    assert!(
        filled >= 3,
        "only {filled} of 5 shelf pixels show the obstacle"
    );
    let end = Instant::now() + Duration::from_secs(60);
    while matches!(procs.0[0].try_wait(), Ok(None)) && Instant::now() < end {
        std::thread::sleep(Duration::from_millis(100));
    }
    let status = procs.0[0]
        .try_wait()
        .unwrap()
        .expect("swarm run did not end");
    assert!(status.success(), "swarm run failed: {status}");
}
