//! `swarm replay FILE.mcap`: serves the live view from a recording, and can
//! write the recording's poses and its Fig. 3-like snapshot figures.

use std::collections::{BTreeMap, VecDeque};
use std::path::PathBuf;
use std::time::Duration;

use coverage_record::Recording;
use coverage_runlog::{Snapshot, SnapshotRobot};
use coverage_scenario::Scenario;
use coverage_wire::ViewMsg;

use crate::{outdir, ProcessError};

/// Positions kept in a snapshot's trails (as the world's figures).
const TRAIL: usize = 300;

/// `swarm replay FILE.mcap [--view ADDR] [--speed X] [--poses FILE] [--plots DIR]`
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The recording (`run.mcap` in a run's folder, or `--record FILE`).
    pub file: PathBuf,
    /// Where the view is served (default 127.0.0.1:8080, or a free port if
    /// that one is taken). Without `--poses`/`--plots` the view is served
    /// unless `--no-view`.
    #[arg(
        long,
        value_name = "HOST:PORT",
        conflicts_with = "no_view",
        value_parser = coverage_cli::flags::host_port
    )]
    pub view: Option<String>,
    /// Serve no view (only write what `--poses`/`--plots` ask for).
    #[arg(long)]
    pub no_view: bool,
    /// Playback speed: 1 is the run's own pace, 4 four times faster (0.001
    /// to 1000).
    #[arg(long, default_value_t = 1.0, value_parser = coverage_cli::flags::speed)]
    pub speed: f64,
    /// Start over at the end instead of stopping.
    #[arg(long = "loop")]
    pub repeat: bool,
    /// Seconds to keep serving the last frame after the end (default: until
    /// Ctrl-C; 0 to 86400).
    #[arg(long, value_parser = coverage_cli::flags::wait_secs)]
    pub linger: Option<f64>,
    /// Write every recorded pose to this CSV (`k,id,x,y,theta`, the format
    /// of a run's poses.csv).
    #[arg(long, value_name = "FILE.csv")]
    pub poses: Option<PathBuf>,
    /// Write the snapshot figures (PNG and SVG) into this folder.
    #[arg(long, value_name = "DIR")]
    pub plots: Option<PathBuf>,
    /// Times of the snapshots (s, comma-separated; default: 0, ¼, ½ and the
    /// end of the run, as `compare`).
    #[arg(long, value_name = "T,...")]
    pub at: Option<String>,
}

/// Runs the subcommand.
///
/// # Errors
/// [`ProcessError`] naming the recording or the flag.
pub fn run(args: &Args) -> Result<(), ProcessError> {
    if !(args.speed.is_finite() && args.speed > 0.0) {
        return Err(ProcessError::input(format!(
            "--speed {}: expected a positive number",
            args.speed
        )));
    }
    let rec = coverage_record::read(&args.file).map_err(|e| ProcessError::input(e.to_string()))?;
    if rec.frames.is_empty() {
        return Err(ProcessError::input(format!(
            "{}: the recording holds no frame",
            args.file.display()
        )));
    }
    let name = args.file.display().to_string();
    let scenario = scenario_of(&rec, &name)?;
    if let Some(path) = &args.poses {
        std::fs::write(path, poses_csv(&rec.frames))
            .map_err(|e| ProcessError::failure(format!("{}: {e}", path.display())))?;
        crate::say_line!("poses of {} ticks in {}", rec.frames.len(), path.display());
    }
    if let Some(dir) = &args.plots {
        let times = match &args.at {
            Some(list) => parse_times(list)?,
            None => {
                let end = rec.frames.last().map_or(0.0, |f| f.time);
                coverage_runlog::SNAPSHOT_FRACTIONS
                    .iter()
                    .map(|f| f * end)
                    .collect()
            }
        };
        let dir = outdir::prepare(Some(dir), "replay", &scenario.name)?;
        for path in plots(&rec, &scenario, &times, &dir)? {
            crate::say_line!("{}", path.display());
        }
    }
    let wants_files = args.poses.is_some() || args.plots.is_some();
    if args.no_view || (wants_files && args.view.is_none()) {
        return Ok(());
    }
    serve(args, rec, &scenario)
}

/// The scenario recorded with the run, its density replaced by the one the
/// run ended with (the operator's edits included).
fn scenario_of(rec: &Recording, name: &str) -> Result<Scenario, ProcessError> {
    let toml = rec.scenario_toml.as_deref().ok_or_else(|| {
        ProcessError::input(format!("{name}: the recording has no /world/scenario"))
    })?;
    let mut s = Scenario::from_toml(toml, &format!("{name} (/world/scenario)"))
        .map_err(|e| ProcessError::input(e.to_string()))?;
    s.density = rec.density.clone();
    Ok(s)
}

fn parse_times(list: &str) -> Result<Vec<f64>, ProcessError> {
    list.split(',')
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .map(|t| match t.parse::<f64>() {
            Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
            _ => Err(ProcessError::input(format!(
                "--at {list}: {t} is not a non-negative number of seconds"
            ))),
        })
        .collect()
}

/// `k,id,x,y,theta` for every robot of every frame, as the world writes it.
pub fn poses_csv(frames: &[ViewMsg]) -> String {
    let mut csv = String::from("k,id,x,y,theta\n");
    for f in frames {
        for r in &f.robots {
            let [x, y, th] = r.pose;
            csv.push_str(&format!("{},{},{x:e},{y:e},{th:e}\n", f.tick, r.id));
        }
    }
    csv
}

/// The snapshot figures at `times` (each at the last frame not after it).
fn plots(
    rec: &Recording,
    scenario: &Scenario,
    times: &[f64],
    dir: &std::path::Path,
) -> Result<Vec<PathBuf>, ProcessError> {
    let mut trails: BTreeMap<u32, VecDeque<[f64; 2]>> = BTreeMap::new();
    let mut wanted: Vec<f64> = times.to_vec();
    wanted.sort_by(f64::total_cmp);
    let mut written = Vec::new();
    let law = scenario.law.kind.name();
    let half_tick = 0.5 * scenario.time.dt;
    for (i, f) in rec.frames.iter().enumerate() {
        for r in &f.robots {
            let t = trails.entry(r.id).or_default();
            t.push_back(r.point);
            while t.len() > TRAIL {
                t.pop_front();
            }
        }
        let next = rec.frames.get(i + 1).map_or(f64::INFINITY, |n| n.time);
        while wanted
            .first()
            .is_some_and(|&t| t < next - half_tick || next.is_infinite())
        {
            wanted.remove(0);
            let snap = Snapshot {
                k: f.tick as usize,
                t: f.time,
                robots: f
                    .robots
                    .iter()
                    .enumerate()
                    .map(|(j, r)| SnapshotRobot {
                        id: r.id,
                        pose: r.pose,
                        point: r.point,
                        cell: f.cells.get(j).map_or_else(Vec::new, |c| {
                            c.iter()
                                .map(|v| [f64::from(v[0]), f64::from(v[1])])
                                .collect()
                        }),
                        centroid: r.centroid,
                        trail: trails
                            .get(&r.id)
                            .map(|t| t.iter().copied().collect())
                            .unwrap_or_default(),
                    })
                    .collect(),
            };
            let base = dir.join(format!("snapshot_{law}_t{:03.0}s", snap.t));
            written.extend(
                coverage_report::snapshot_plot(&base, scenario, law, &snap)
                    .map_err(|e| ProcessError::failure(e.to_string()))?,
            );
        }
    }
    Ok(written)
}

/// Serves the view, playing the frames at the recorded pace.
fn serve(args: &Args, rec: Recording, scenario: &Scenario) -> Result<(), ProcessError> {
    let addr = match &args.view {
        Some(a) => a.clone(),
        None if std::net::TcpListener::bind(coverage_view::DEFAULT_ADDR).is_ok() => {
            coverage_view::DEFAULT_ADDR.to_owned()
        }
        None => "127.0.0.1:0".to_owned(),
    };
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .map_err(|e| ProcessError::failure(format!("cannot start the view's runtime: {e}")))?;
    runtime.block_on(async {
        let info = coverage_view::ViewInfo {
            name: scenario.name.clone(),
            arena_x: scenario.arena.x,
            arena_y: scenario.arena.y,
            obstacles: scenario.obstacle_polygons(),
            mode: "replay".into(),
        };
        let view = coverage_view::View::bind(
            &addr,
            info,
            rec.density.clone(),
            None,
            coverage_view::Access::default(),
        )
        .await
        .map_err(|e| ProcessError::input(e.to_string()))?;
        crate::say_line!("view: {}", view.url());
        crate::say_line!(
            "replaying {} ticks of {} at {}× (Ctrl-C stops)",
            rec.frames.len(),
            args.file.display(),
            args.speed
        );
        loop {
            let start = tokio::time::Instant::now();
            let t0 = rec.frames[0].time;
            for f in &rec.frames {
                let at = start + Duration::from_secs_f64((f.time - t0).max(0.0) / args.speed);
                tokio::time::sleep_until(at).await;
                view.frame(f.clone());
            }
            if !args.repeat {
                break;
            }
        }
        match args.linger {
            Some(s) if s.is_finite() && s >= 0.0 => {
                tokio::time::sleep(Duration::from_secs_f64(s)).await;
            }
            Some(s) => {
                return Err(ProcessError::input(format!(
                    "--linger {s}: expected a non-negative number of seconds"
                )))
            }
            None => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
        Ok(())
    })
}
