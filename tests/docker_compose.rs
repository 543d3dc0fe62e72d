//! The swarm as containers: `./scripts/build-images`, then
//! `docker compose up --scale robot=6` on the paper scenario cut to a few
//! seconds, and the two-site compose file (two networks, a router each,
//! the routers linked). Everything the tests start is torn down — containers,
//! networks, volumes — also when they fail.
//!
//! Without a Docker engine these tests print why they were skipped, on the
//! terminal (past the test harness's capture), and pass; with
//! `COVERAGE_REQUIRE_DOCKER=1` they fail instead.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use common::*;

/// One image build and one compose project at a time.
static DOCKER: Mutex<Built> = Mutex::new(None);

/// Whether the image was built (once per test binary), and why not.
type Built = Option<Result<(), String>>;

/// How long one compose run may take.
const RUN_LIMIT: Duration = Duration::from_secs(600);

/// The compose command on this machine: the `docker compose` plugin, else
/// the `docker-compose` program.
fn compose_command() -> Result<Vec<String>, String> {
    let ok = |c: &mut Command| {
        c.stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    };
    if !ok(Command::new("docker").arg("info")) {
        return Err("no Docker engine answers `docker info`".into());
    }
    if ok(Command::new("docker").args(["compose", "version"])) {
        return Ok(vec!["docker".into(), "compose".into()]);
    }
    if ok(Command::new("docker-compose").arg("version")) {
        return Ok(vec!["docker-compose".into()]);
    }
    Err("neither `docker compose` nor `docker-compose` is installed".into())
}

/// The compose command, or `None` after saying on the terminal why the
/// test is skipped.
fn docker_or_skip(test: &str) -> Option<Vec<String>> {
    match compose_command() {
        Ok(c) => Some(c),
        Err(why) => {
            skip(test, "COVERAGE_REQUIRE_DOCKER", &why);
            None
        }
    }
}

/// The compose command and the lock on Docker for one test, with the image
/// built; `None` (after saying so) without Docker.
fn docker_ready(test: &str) -> Option<(Vec<String>, MutexGuard<'static, Built>)> {
    let compose = docker_or_skip(test)?;
    let mut guard = DOCKER.lock().unwrap_or_else(|e| e.into_inner());
    build_images(&mut guard);
    Some((compose, guard))
}

/// Builds the image once for the whole test binary.
fn build_images(guard: &mut Built) {
    let result = guard.get_or_insert_with(|| {
        // From the binaries this test build made (its profile): no second
        // build of the workspace.
        let o = Command::new(root().join("scripts/build-images"))
            .env("IMAGE", "coverage-swarm:test")
            .env("PROFILE", "dev")
            .output()
            .map_err(|e| e.to_string())?;
        if o.status.success() {
            Ok(())
        } else {
            Err(format!(
                "scripts/build-images failed:\n{}{}",
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            ))
        }
    });
    if let Err(e) = result {
        panic!("{e}");
    }
}

/// A compose project taken down (containers, networks, volumes) on drop.
struct Project {
    compose: Vec<String>,
    file: PathBuf,
    name: String,
    env: Vec<(String, String)>,
}

impl Project {
    fn set_env(&mut self, key: &str, value: &str) {
        self.env.retain(|(k, _)| k != key);
        self.env.push((key.into(), value.into()));
    }

    fn env_value(&self, key: &str) -> String {
        self.env
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.clone())
            .unwrap_or_default()
    }

    fn command(&self) -> Command {
        let mut c = Command::new(&self.compose[0]);
        c.args(&self.compose[1..])
            .arg("-p")
            .arg(&self.name)
            .arg("-f")
            .arg(&self.file)
            .envs(self.env.iter().map(|(k, v)| (k, v)));
        c
    }

    /// `up ARGS --abort-on-container-exit`, bounded; returns the exit status
    /// and the combined output.
    fn up(&self, args: &[&str], log: &Path) -> (bool, String) {
        let mut child = self
            .command()
            .arg("up")
            .args(args)
            .arg("--abort-on-container-exit")
            .stdout(std::fs::File::create(log).unwrap())
            .stderr(Stdio::from(
                std::fs::File::options().append(true).open(log).unwrap(),
            ))
            .spawn()
            .unwrap();
        let end = Instant::now() + RUN_LIMIT;
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if Instant::now() > end {
                let _ = child.kill();
                let _ = child.wait();
                panic!(
                    "compose up did not end within {RUN_LIMIT:?}; log: {}",
                    log.display()
                );
            }
            std::thread::sleep(Duration::from_millis(100));
        };
        (
            status.success(),
            std::fs::read_to_string(log).unwrap_or_default(),
        )
    }

    /// The log lines of one service.
    fn logs(&self, service: &str) -> String {
        let o = self
            .command()
            .args(["logs", "--no-color", service])
            .output()
            .unwrap();
        String::from_utf8_lossy(&o.stdout).into_owned()
    }
}

impl Drop for Project {
    fn drop(&mut self) {
        let _ = self
            .command()
            .args(["down", "--volumes", "--remove-orphans", "--timeout", "2"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status();
    }
}

/// The paper's arena and density for `seconds`, with `robots` robots in a
/// grid (the first six at the paper's start).
fn scenario(dir: &Path, seconds: f64, robots: usize) -> PathBuf {
    let configs = dir.join("configs");
    std::fs::create_dir_all(&configs).unwrap();
    let p = paper(dir, seconds, "min_energy");
    let mut text = std::fs::read_to_string(&p).unwrap();
    if robots != 6 {
        let start = text.find("initial = [").unwrap();
        let end = start + text[start..].find("]\n\n").unwrap() + 1;
        let cols = (robots as f64).sqrt().ceil() as usize;
        let rows = robots.div_ceil(cols);
        let mut list = String::from("initial = [\n");
        for k in 0..robots {
            let x = -1.4 + 2.8 * ((k % cols) as f64 + 0.5) / cols as f64;
            let y = -0.9 + 1.8 * ((k / cols) as f64 + 0.5) / rows as f64;
            list.push_str(&format!("    [{x:.3}, {y:.3}, 0.0],\n"));
        }
        list.push(']');
        text.replace_range(start..end, &list);
    }
    std::fs::write(configs.join("scenario.toml"), text).unwrap();
    configs
}

fn project(compose: Vec<String>, file: &str, tag: &str, dir: &Path) -> Project {
    let name = format!("covtest{}{tag}", std::process::id());
    let runs = dir.join("runs");
    std::fs::create_dir_all(&runs).unwrap();
    Project {
        compose,
        file: root().join(file),
        name,
        env: vec![
            ("IMAGE".into(), "coverage-swarm:test".into()),
            ("SCENARIO".into(), "scenario.toml".into()),
            (
                "SWARM_CONFIGS".into(),
                dir.join("configs").display().to_string(),
            ),
            ("SWARM_RUNS".into(), runs.display().to_string()),
            ("RUN".into(), "run".into()),
            ("START_TIMEOUT".into(), "120".into()),
            ("PACE".into(), "0".into()),
            ("VIEW_PORT".into(), common::free_port().to_string()),
        ],
    }
}

/// J over the run, from timeseries.csv.
fn j_series(out: &Path) -> Vec<f64> {
    std::fs::read_to_string(out.join("timeseries.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn compose_up_runs_a_swarm_of_six_containers_to_completion() {
    let Some((compose, _docker)) =
        docker_ready("compose_up_runs_a_swarm_of_six_containers_to_completion")
    else {
        return;
    };
    let dir = tmp("compose");
    scenario(&dir, 4.0, 6);
    let mut p = project(compose, "docker-compose.yml", "one", &dir);
    // At real time, so that the live view published from the world's
    // container can be watched from the host meanwhile.
    p.set_env("PACE", "1");
    // Over TCP with UDP beside it: lockstep sends everything reliably on
    // either, and the run is still the in-process one, bit for bit.
    p.set_env("TRANSPORT", "udp"); // the default, said
    let port: u16 = p.env_value("VIEW_PORT").parse().unwrap();
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let watcher = {
        let done = done.clone();
        std::thread::spawn(move || {
            let mut most = 0;
            while !done.load(std::sync::atomic::Ordering::SeqCst) {
                if let Some(n) = common::cdp::try_http_get(port, "/state.json")
                    .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
                    .and_then(|v| v["robots"].as_u64())
                {
                    most = most.max(n);
                }
                std::thread::sleep(Duration::from_millis(200));
            }
            most
        })
    };
    let (ok, log) = p.up(&["--scale", "robot=6"], &dir.join("compose.log"));
    done.store(true, std::sync::atomic::Ordering::SeqCst);
    let seen = watcher.join().unwrap();
    assert!(ok, "compose up failed:\n{log}");
    assert_eq!(
        seen, 6,
        "the view on host port {port} never showed 6 robots"
    );
    let out = dir.join("runs/run");
    let m = json(&out.join("metrics.json"));
    let law = &m["laws"]["min_energy"];
    assert_eq!(law["robots_final"].as_array().unwrap().len(), 6, "{law}");
    let net = json(&out.join("network.json"));
    let robots = net["robots"].as_array().unwrap();
    assert_eq!(robots.len(), 6, "every robot reports: {net}");
    // Lockstep in containers is still the in-process run, bit for bit.
    compare_poses(&dir, &dir.join("configs/scenario.toml"), "min_energy");
    let c = json(&dir.join("compare/metrics.json"));
    assert_eq!(law["integral_J"], c["laws"]["min_energy"]["integral_J"]);
    assert_eq!(
        law["integral_effort"],
        c["laws"]["min_energy"]["integral_effort"]
    );
    let j = j_series(&out);
    assert_eq!(j.len(), 122, "4 s at dt 0.033 is ticks 0..=121");
    assert!(
        j[j.len() - 1] < j[0],
        "J did not decrease: {} -> {}",
        j[0],
        j[j.len() - 1]
    );
    // Ids were granted by the world, each once.
    let mut granted: Vec<u32> = p
        .logs("robot")
        .lines()
        .filter_map(|l| l.split("the world granted id ").nth(1)?.trim().parse().ok())
        .collect();
    granted.sort_unstable();
    assert_eq!(granted, vec![0, 1, 2, 3, 4, 5]);
    let pngs = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "png"))
        })
        .count();
    assert!(pngs > 0, "no plots in {}", out.display());
}

#[test]
fn compose_up_runs_the_obstacle_scenario() {
    let Some((compose, _docker)) = docker_ready("compose_up_runs_the_obstacle_scenario") else {
        return;
    };
    let dir = tmp("compose-obstacles");
    let configs = dir.join("configs");
    std::fs::create_dir_all(&configs).unwrap();
    let text = std::fs::read_to_string(root().join("configs/obstacles.toml"))
        .unwrap()
        .replace("duration = 60.0", "duration = 3.0");
    std::fs::write(configs.join("obstacles.toml"), text).unwrap();
    let mut p = project(compose, "docker-compose.yml", "obst", &dir);
    p.set_env("SCENARIO", "obstacles.toml");
    let (ok, log) = p.up(&["--scale", "robot=10"], &dir.join("compose.log"));
    assert!(ok, "compose up failed:\n{log}");
    let out = dir.join("runs/run");
    let m = json(&out.join("metrics.json"));
    let law = &m["laws"]["min_energy"];
    let clearance = law["min_obstacle_clearance"].as_f64().unwrap();
    assert!(clearance >= 0.06 - 0.2 * 0.033, "{law}");
    compare_poses(&dir, &configs.join("obstacles.toml"), "min_energy");
    let c = json(&dir.join("compare/metrics.json"));
    assert_eq!(law["integral_J"], c["laws"]["min_energy"]["integral_J"]);
    assert_eq!(
        law["min_obstacle_clearance"],
        c["laws"]["min_energy"]["min_obstacle_clearance"]
    );
}

#[test]
fn two_sites_with_linked_routers_cover_one_world_and_stay_local() {
    let Some((compose, _docker)) =
        docker_ready("two_sites_with_linked_routers_cover_one_world_and_stay_local")
    else {
        return;
    };
    let dir = tmp("two-sites");
    let n = 36;
    scenario(&dir, 3.0, n);
    let p = project(compose, "docker/two-sites.yml", "two", &dir);
    let (ok, log) = p.up(
        &["--scale", "robot-a=18", "--scale", "robot-b=18"],
        &dir.join("compose.log"),
    );
    assert!(ok, "compose up failed:\n{log}");
    let out = dir.join("runs/run");
    let m = json(&out.join("metrics.json"));
    assert_eq!(robots_final(&m, "min_energy"), n);
    let ids = |service: &str| -> Vec<u32> {
        p.logs(service)
            .lines()
            .filter_map(|l| l.split("the world granted id ").nth(1)?.trim().parse().ok())
            .collect()
    };
    let (a, b) = (ids("robot-a"), ids("robot-b"));
    assert_eq!((a.len(), b.len()), (18, 18), "site A {a:?}, site B {b:?}");
    let net = json(&out.join("network.json"));
    let robots = net["robots"].as_array().unwrap();
    assert_eq!(robots.len(), n);
    // Locality across the routers: each robot hears the robots around it,
    // not the swarm (at 36 robots under 60% of the others per tick, most of
    // them in the first ticks, when the certificate radius is widest).
    let degree = net["mean_delaunay_degree"].as_f64().unwrap();
    for r in robots {
        let mean = r["position_msgs_per_tick_mean"].as_f64().unwrap();
        assert!(
            mean < 0.6 * (n - 1) as f64,
            "robot {} hears {mean} positions per tick of {} others (Delaunay degree {degree})",
            r["id"],
            n - 1
        );
    }
    let j = j_series(&out);
    assert!(j[j.len() - 1] < j[0], "J did not decrease");
}

#[test]
fn scaling_past_the_scenarios_robots_joins_the_extra_ones() {
    let Some((compose, _docker)) =
        docker_ready("scaling_past_the_scenarios_robots_joins_the_extra_ones")
    else {
        return;
    };
    let dir = tmp("compose-scale");
    scenario(&dir, 5.0, 6);
    let mut p = project(compose, "docker-compose.yml", "scale", &dir);
    // Paced at real time, so the last containers have 5 s to start on a
    // loaded machine: an unpaced 3 s run once ended before two of them had
    // claimed an id.
    p.set_env("PACE", "1");
    let (ok, log) = p.up(&["--scale", "robot=8"], &dir.join("compose.log"));
    assert!(ok, "compose up failed:\n{log}");
    let m = json(&dir.join("runs/run/metrics.json"));
    assert_eq!(robots_final(&m, "min_energy"), 8);
    let mut joined: Vec<u64> = m["laws"]["min_energy"]["joins"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["id"].as_u64().unwrap())
        .collect();
    joined.sort_unstable();
    // The world starts once six robots have said hello; which two of the
    // eight ids granted said it last is up to the containers' start-up.
    assert_eq!(
        joined.len(),
        2,
        "two robots join the running swarm: {joined:?}"
    );
    assert!(joined.iter().all(|id| *id < 8), "{joined:?}");
}
