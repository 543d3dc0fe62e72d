//! Helpers for tests that start processes: fresh folders, free ports, and a
//! guard that kills every child on drop (also when the test fails).
#![allow(dead_code)]

pub mod cdp;
pub mod watchdog;

pub use watchdog::Watchdog;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

/// A binary of the workspace, beside `swarm`: `cargo test --workspace`
/// (what `scripts/test` runs) builds `robot-node` and `sim-world` with it.
/// A test of this package alone runs the ones built last; build them with
/// `cargo build -p robot-node -p sim-world` first.
pub fn bin(name: &str) -> &'static str {
    let swarm = Path::new(env!("CARGO_BIN_EXE_swarm"));
    let path = swarm.with_file_name(name);
    assert!(
        path.exists(),
        "{} is not built: run `cargo test --workspace` (or `cargo build -p {name}`)",
        path.display()
    );
    Box::leak(path.to_string_lossy().into_owned().into_boxed_str())
}

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("coverage-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The paper scenario cut to `seconds`, written into `dir`.
pub fn paper(dir: &Path, seconds: f64, law: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("configs/paper.toml")).unwrap();
    let text = text
        .replace("duration = 60.0", &format!("duration = {seconds}"))
        .replace("kind = \"min_energy\"", &format!("kind = \"{law}\""));
    let p = dir.join("scenario.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Children killed on drop (also when the test fails), and a [`Watchdog`]
/// that ends the test binary should the test outlive [`watchdog::TEST_LIMIT`].
#[derive(Default)]
pub struct Procs(pub Vec<Child>, pub Watchdog);

impl Drop for Procs {
    fn drop(&mut self) {
        // SIGTERM first, so that `swarm run` stops the processes it started
        // (a SIGKILL would leave them orphaned); SIGKILL what is left.
        for c in &mut self.0 {
            if matches!(c.try_wait(), Ok(None)) {
                let _ = Command::new("kill")
                    .args(["-TERM", &c.id().to_string()])
                    .status();
            }
        }
        let end = Instant::now() + Duration::from_secs(3);
        for c in &mut self.0 {
            while Instant::now() < end && matches!(c.try_wait(), Ok(None)) {
                std::thread::sleep(Duration::from_millis(20));
            }
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

pub struct World {
    pub endpoint: String,
    pub prefix: String,
    pub out: PathBuf,
    pub progress: Receiver<u64>,
}

impl World {
    /// Waits (bounded) until the world has reported tick `k`.
    pub fn wait_for_tick(&self, k: u64) {
        loop {
            let at = self
                .progress
                .recv_timeout(Duration::from_secs(60))
                .expect("the world never started");
            if at >= k {
                return;
            }
        }
    }
}

/// Starts sim-world (lockstep, router on a free port) writing into
/// `dir/out`; its `progress` lines arrive on the returned channel.
pub fn start_world(procs: &mut Procs, dir: &Path, scenario: &Path, extra: &[&str]) -> World {
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let prefix = format!("coverage/test-{}-{port}", std::process::id());
    let out = dir.join("out");
    let mut child = Command::new(bin("sim-world"))
        .arg("--scenario")
        .arg(scenario)
        .arg("--out")
        .arg(&out)
        .args([
            "--listen",
            &endpoint,
            "--no-multicast-scouting",
            "--prefix",
            &prefix,
            "--progress",
            "--poses",
        ])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(std::fs::File::create(dir.join("world.log")).unwrap())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    procs.0.push(child);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if let Some(k) = line
                .strip_prefix("progress ")
                .and_then(|r| r.split(' ').next())
                .and_then(|k| k.parse().ok())
            {
                let _ = tx.send(k);
            }
        }
    });
    World {
        endpoint,
        prefix,
        out,
        progress: rx,
    }
}

/// Starts the world (with `extra` flags) and robots `0..n` on `scenario`.
pub fn start_swarm(
    procs: &mut Procs,
    dir: &Path,
    scenario: &Path,
    extra: &[&str],
    n: u32,
) -> World {
    let world = start_world(procs, dir, scenario, extra);
    for id in 0..n {
        start_robot(procs, dir, scenario, &world, id, &[]);
    }
    world
}

/// A tokio runtime for a test's own Zenoh session (Zenoh needs a
/// multi-thread one; one worker is enough).
pub fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .unwrap()
}

/// Opens a client session to `world` on a [`runtime`] of its own and runs
/// `f` with it and the run's keys.
pub fn with_session<T>(
    world: &World,
    f: impl AsyncFnOnce(coverage_zenoh::zenoh::Session, coverage_wire::Keys) -> T,
) -> T {
    runtime().block_on(async {
        let s = client_session(&world.endpoint).await;
        f(s, coverage_wire::Keys::new(&world.prefix)).await
    })
}

pub fn start_robot(
    procs: &mut Procs,
    dir: &Path,
    scenario: &Path,
    world: &World,
    id: u32,
    extra: &[&str],
) {
    let log = dir.join(format!("robot-{id}.log"));
    start_robot_as(procs, &log, scenario, world, &id.to_string(), extra);
}

/// Starts a robot-node with `--id id` (a number or `auto`), its log in `log`.
pub fn start_robot_as(
    procs: &mut Procs,
    log: &Path,
    scenario: &Path,
    world: &World,
    id: &str,
    extra: &[&str],
) {
    let child = Command::new(bin("robot-node"))
        .args(["--id", id])
        .arg("--scenario")
        .arg(scenario)
        .args([
            "--connect",
            &world.endpoint,
            "--no-multicast-scouting",
            "--prefix",
            &world.prefix,
        ])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(log).unwrap())
        .spawn()
        .unwrap();
    procs.0.push(child);
}

/// The number of robots alive at the end of a run, from metrics.json.
pub fn robots_final(metrics: &serde_json::Value, law: &str) -> usize {
    metrics["laws"][law]["robots_final"]
        .as_array()
        .map_or(0, Vec::len)
}

/// Waits (bounded) for the world, the first child, to exit successfully.
pub fn wait_world(procs: &mut Procs, limit: Duration) {
    let end = Instant::now() + limit;
    loop {
        if let Some(s) = procs.0[0].try_wait().unwrap() {
            assert!(s.success(), "sim-world failed: {s}");
            return;
        }
        assert!(
            Instant::now() < end,
            "sim-world did not finish within {limit:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Runs `swarm compare` on `scenario` for one law with poses; returns the
/// poses file.
pub fn compare_poses(dir: &Path, scenario: &Path, law: &str) -> PathBuf {
    compare_poses_with(dir, scenario, law, &[])
}

/// [`compare_poses`] with `--set` overrides.
pub fn compare_poses_with(dir: &Path, scenario: &Path, law: &str, sets: &[&str]) -> PathBuf {
    let out = dir.join("compare");
    let o = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .arg("compare")
        .arg("--scenario")
        .arg(scenario)
        .args(["--laws", law, "--poses", "--no-plots", "--out"])
        .arg(&out)
        .args(sets.iter().flat_map(|s| ["--set", s]))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out.join(format!("poses_{law}.csv"))
}

pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(
        &std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
    )
    .unwrap()
}

/// Processes whose command line mentions `needle` (from /proc).
pub fn processes_mentioning(needle: &str) -> Vec<String> {
    let mut out = Vec::new();
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return out;
    };
    for e in dir.flatten() {
        let name = e.file_name();
        let Some(pid) = name
            .to_str()
            .filter(|s| s.chars().all(|c| c.is_ascii_digit()))
        else {
            continue;
        };
        if let Ok(cmd) = std::fs::read(e.path().join("cmdline")) {
            let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
            if cmd.contains(needle) && !cmd.contains("cargo") {
                out.push(format!("{pid}: {cmd}"));
            }
        }
    }
    out
}

/// A Zenoh client session to `endpoint`, retried for up to 30 s: the world
/// may still be opening its router.
pub async fn client_session(endpoint: &str) -> coverage_zenoh::zenoh::Session {
    use coverage_zenoh::zenoh;
    let end = Instant::now() + Duration::from_secs(30);
    loop {
        let mut config = zenoh::Config::default();
        config.insert_json5("mode", "\"client\"").unwrap();
        config
            .insert_json5("connect/endpoints", &format!("[\"{endpoint}\"]"))
            .unwrap();
        config
            .insert_json5("scouting/multicast/enabled", "false")
            .unwrap();
        match zenoh::open(config).await {
            Ok(s) => return s,
            Err(_) if Instant::now() < end => {
                tokio::time::sleep(Duration::from_millis(200)).await;
            }
            Err(e) => panic!("cannot connect to {endpoint} within 30 s: {e}"),
        }
    }
}

/// Says on the terminal that `test` is skipped and why (written to the
/// process's stderr, past the harness's capture); fails instead when the
/// environment variable `required` is set, as CI sets it.
pub fn skip(test: &str, required: &str, why: &str) {
    assert!(
        std::env::var_os(required).is_none(),
        "{test}: {required} is set but {why}"
    );
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "SKIPPED {test}: {why}");
}
