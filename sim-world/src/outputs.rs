//! What the world writes: the same files as `swarm compare`, plus
//! `network.json` and (optionally) `poses.csv`.

use std::collections::{BTreeMap, VecDeque};
use std::path::PathBuf;
use std::time::Duration;

use serde::Serialize;

use coverage_dynamics::Pose;
use coverage_geometry::Vec2;
use coverage_report::{
    line_plots, snapshot_plot, write_metrics, write_timeseries, LawReport, ReportError,
};
use coverage_scenario::Scenario;
use coverage_sim::{Metrics, Observer, Snapshot, SnapshotRobot, StatusCounts};
use coverage_wire::CommandMsg;

use crate::{Mode, WorldArgs};

/// Trail length in ticks, as in `swarm compare`.
const TRAIL: usize = 300;
/// Fractions of the run at which snapshots are drawn, as in `swarm compare`.
const SNAPSHOT_FRACTIONS: [f64; 4] = [0.0, 0.25, 0.5, 1.0];

/// A robot lost during the run.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Failure {
    pub id: u32,
    /// Run time at which the world saw its liveliness go (s).
    pub killed_at: f64,
    /// J when it went.
    pub j_before: f64,
    /// When the last surviving neighbour stopped listing it (s).
    pub detected_at: Option<f64>,
}

/// J counts as recovered after a failure once it is back below its level
/// before the failure plus this margin (m²).
pub const RECOVERY_MARGIN: f64 = 0.02;

pub(crate) struct RobotRecord {
    pub id: u32,
    pub joined_at: u64,
}

#[derive(Default)]
struct Net {
    ticks: u64,
    positions_sum: u64,
    positions_max: u32,
    from_delaunay_sum: u64,
    degree_sum: u64,
    bytes_in: u64,
    bytes_out: u64,
    rejected: u64,
    compute_us: Vec<u32>,
    missing: u64,
}

pub(crate) struct Outputs {
    dir: PathBuf,
    scenario: Scenario,
    mode: Mode,
    plots: bool,
    poses_csv: Option<String>,
    snapshot_ticks: Vec<usize>,
    snapshots: Vec<Snapshot>,
    trails: BTreeMap<u32, VecDeque<[f64; 2]>>,
    net: BTreeMap<u32, Net>,
    statuses: StatusCounts,
    latencies_ms: Vec<f64>,
    late_ticks: u64,
    tick_wall: Option<Duration>,
    late_robot_ticks: u64,
    missing_ticks: u64,
    ticks: u64,
    /// The largest relative gap between the arena's area and the sum of the
    /// robots' own cells, over ticks after every failure was detected.
    partition_error: f64,
    partition_ticks: u64,
}

#[derive(Serialize)]
struct NetRobot {
    id: u32,
    position_msgs_per_tick_mean: f64,
    position_msgs_per_tick_max: u32,
    delaunay_share: f64,
    bytes_in: u64,
    bytes_out: u64,
    rejected_payloads: u64,
    mean_delaunay_degree: f64,
    compute_us_p50: u32,
    compute_us_p99: u32,
    missed_ticks: u64,
}

#[derive(Serialize)]
struct NetFile {
    robots_count: usize,
    mean_delaunay_degree: f64,
    position_msgs_per_tick_mean: f64,
    world_rejected_payloads: u64,
    robots: Vec<NetRobot>,
}

fn percentile<T: Copy + PartialOrd>(sorted: &[T], q: f64) -> Option<T> {
    if sorted.is_empty() {
        return None;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    Some(sorted[i.min(sorted.len() - 1)])
}

impl Outputs {
    pub fn new(scenario: &Scenario, args: &WorldArgs) -> Self {
        let steps = scenario.steps();
        let duration = steps as f64 * scenario.time.dt;
        Self {
            dir: args.out.clone(),
            scenario: scenario.clone(),
            mode: args.clock,
            plots: args.plots,
            poses_csv: args.poses.then(|| String::from("k,id,x,y,theta\n")),
            snapshot_ticks: SNAPSHOT_FRACTIONS
                .iter()
                .map(|f| ((f * duration / scenario.time.dt).round() as usize).min(steps))
                .collect(),
            snapshots: Vec::new(),
            trails: BTreeMap::new(),
            net: BTreeMap::new(),
            statuses: StatusCounts::default(),
            latencies_ms: Vec::new(),
            late_ticks: 0,
            tick_wall: None,
            late_robot_ticks: 0,
            missing_ticks: 0,
            ticks: 0,
            partition_error: 0.0,
            partition_ticks: 0,
        }
    }

    pub fn record_state(
        &mut self,
        k: usize,
        t: f64,
        ids: &[u32],
        poses: &[Pose],
        points: &[Vec2],
        observer: &Observer,
    ) {
        let domain = self.scenario.rect();
        for (i, id) in ids.iter().enumerate() {
            let p = domain.project(points[i]);
            let trail = self.trails.entry(*id).or_default();
            trail.push_back([p.x, p.y]);
            while trail.len() > TRAIL {
                trail.pop_front();
            }
            if let Some(csv) = &mut self.poses_csv {
                let q = poses[i];
                csv.push_str(&format!("{k},{id},{:e},{:e},{:e}\n", q.x, q.y, q.theta));
            }
        }
        if self.snapshot_ticks.contains(&k) {
            let robots = ids
                .iter()
                .enumerate()
                .map(|(i, id)| {
                    let p = domain.project(points[i]);
                    SnapshotRobot {
                        id: *id,
                        pose: [poses[i].x, poses[i].y, poses[i].theta],
                        point: [p.x, p.y],
                        cell: observer
                            .cells
                            .get(i)
                            .map(|c| c.vertices.iter().map(|v| [v.x, v.y]).collect())
                            .unwrap_or_default(),
                        centroid: observer
                            .integrals
                            .get(i)
                            .map(|g| [g.centroid.x, g.centroid.y])
                            .unwrap_or([p.x, p.y]),
                        trail: self
                            .trails
                            .get(id)
                            .map(|t| t.iter().copied().collect())
                            .unwrap_or_default(),
                    }
                })
                .collect();
            self.snapshots.push(Snapshot { k, t, robots });
        }
    }

    /// The density as the run ended (with the operator's updates): what the
    /// figures draw and `scenario.toml` records.
    pub fn set_density(&mut self, density: &coverage_density::Density) {
        self.scenario.density = density.clone();
    }

    pub fn record_command(&mut self, id: u32, c: &CommandMsg) {
        let n = self.net.entry(id).or_default();
        n.ticks += 1;
        n.positions_sum += c.stats.positions_this_tick as u64;
        n.positions_max = n.positions_max.max(c.stats.positions_this_tick);
        n.from_delaunay_sum += c.stats.from_delaunay_this_tick as u64;
        n.degree_sum += c.neighbors.len() as u64;
        n.bytes_in = c.stats.bytes_in;
        n.bytes_out = c.stats.bytes_out;
        n.rejected = c.stats.rejected;
        n.compute_us.push(c.compute_us);
        match c.status {
            0 => self.statuses.ok += 1,
            1 => self.statuses.infeasible += 1,
            3 => self.statuses.missing_neighbor_data += 1,
            4 => self.statuses.degenerate += 1,
            5 => self.statuses.unsafe_fallback += 1,
            _ => self.statuses.failed += 1,
        }
    }

    pub fn record_partition(&mut self, relative_gap: f64) {
        self.partition_error = self.partition_error.max(relative_gap);
        self.partition_ticks += 1;
    }

    pub fn record_missing(&mut self, id: u32) {
        self.net.entry(id).or_default().missing += 1;
    }

    /// The wall time of the tick loop, from the first tick's poses to the
    /// last tick (the start-up of the processes excluded).
    pub fn set_tick_wall(&mut self, wall: Duration) {
        self.tick_wall = Some(wall);
    }

    pub fn record_tick(&mut self, latency: Duration, missing: usize) {
        self.ticks += 1;
        self.latencies_ms.push(latency.as_secs_f64() * 1e3);
        if missing > 0 {
            self.missing_ticks += 1;
        }
    }

    pub fn record_realtime_tick(&mut self, late: u64, latency: Option<Duration>) {
        self.ticks += 1;
        if late > 0 {
            self.late_ticks += 1;
            self.late_robot_ticks += late;
        }
        if let Some(l) = latency {
            self.latencies_ms.push(l.as_secs_f64() * 1e3);
        }
    }

    pub fn finish(
        &mut self,
        metrics: &Metrics,
        members: &[RobotRecord],
        failures: &[Failure],
        world_rejected: u64,
    ) -> Result<(), ReportError> {
        std::fs::create_dir_all(&self.dir).map_err(|source| ReportError::Io {
            path: self.dir.clone(),
            source,
        })?;
        let mut lat = self.latencies_ms.clone();
        lat.sort_by(f64::total_cmp);
        let mut extra = BTreeMap::new();
        let mode = match self.mode {
            Mode::Lockstep => "lockstep",
            Mode::Realtime => "realtime",
        };
        extra.insert("mode".to_owned(), serde_json::json!(mode));
        if let Some(wall) = self.tick_wall.filter(|w| !w.is_zero()) {
            extra.insert(
                "tick_wall_seconds".to_owned(),
                serde_json::json!(wall.as_secs_f64()),
            );
            extra.insert(
                "ticks_per_second".to_owned(),
                serde_json::json!(self.ticks as f64 / wall.as_secs_f64()),
            );
        }
        extra.insert("ticks".to_owned(), serde_json::json!(self.ticks));
        extra.insert("late_ticks".to_owned(), serde_json::json!(self.late_ticks));
        extra.insert(
            "late_robot_ticks".to_owned(),
            serde_json::json!(self.late_robot_ticks),
        );
        extra.insert(
            "ticks_with_missing_robots".to_owned(),
            serde_json::json!(self.missing_ticks),
        );
        extra.insert(
            "on_time_share".to_owned(),
            serde_json::json!(if self.ticks > 0 {
                1.0 - self.late_ticks as f64 / self.ticks as f64
            } else {
                1.0
            }),
        );
        extra.insert(
            "latency_ms_p50".to_owned(),
            serde_json::json!(percentile(&lat, 0.5)),
        );
        extra.insert(
            "latency_ms_p90".to_owned(),
            serde_json::json!(percentile(&lat, 0.9)),
        );
        extra.insert(
            "latency_ms_p99".to_owned(),
            serde_json::json!(percentile(&lat, 0.99)),
        );
        extra.insert("latency_ms_max".to_owned(), serde_json::json!(lat.last()));
        extra.insert(
            "robots_final".to_owned(),
            serde_json::json!(members.iter().map(|m| m.id).collect::<Vec<_>>()),
        );
        extra.insert(
            "joins".to_owned(),
            serde_json::json!(members
                .iter()
                .filter(|m| m.joined_at > 0)
                .map(|m| serde_json::json!({"id": m.id, "joined_at_tick": m.joined_at}))
                .collect::<Vec<_>>()),
        );
        extra.insert(
            "failures".to_owned(),
            serde_json::json!(failures
                .iter()
                .map(|f| serde_json::json!({
                    "id": f.id,
                    "killed_at": f.killed_at,
                    "detected_after_s": f.detected_at.map(|d| d - f.killed_at),
                }))
                .collect::<Vec<_>>()),
        );
        // From the first failure until J is back within the margin of its
        // level before it (null if it never is).
        let recovery = failures.first().and_then(|first| {
            let t0 = failures
                .iter()
                .map(|f| f.killed_at)
                .fold(f64::INFINITY, f64::min);
            metrics
                .rows()
                .iter()
                .find(|r| r.t > t0 && r.j <= first.j_before + RECOVERY_MARGIN)
                .map(|r| r.t - t0)
        });
        extra.insert("recovery_time_s".to_owned(), serde_json::json!(recovery));
        extra.insert(
            "recovery_margin".to_owned(),
            serde_json::json!(RECOVERY_MARGIN),
        );
        extra.insert(
            "partition_error_max".to_owned(),
            serde_json::json!(self.partition_error),
        );
        extra.insert(
            "partition_checked_ticks".to_owned(),
            serde_json::json!(self.partition_ticks),
        );
        let report = LawReport {
            metrics: metrics.summary(),
            statuses: self.statuses,
            extra,
        };
        let law = self.scenario.law.kind.name();
        let mut top = BTreeMap::new();
        top.insert(
            "robots".to_owned(),
            serde_json::json!(self.scenario.robot_count()),
        );
        top.insert("dt".to_owned(), serde_json::json!(self.scenario.time.dt));
        top.insert("steps".to_owned(), serde_json::json!(self.scenario.steps()));
        top.insert(
            "dynamics".to_owned(),
            serde_json::to_value(self.scenario.dynamics.model).unwrap_or_default(),
        );
        top.insert(
            "source".to_owned(),
            serde_json::json!(format!("sim-world ({mode})")),
        );
        write_metrics(&self.dir, &self.scenario.name, &[(law, report)], &top)?;
        write_timeseries(&self.dir, &[(law, metrics.rows())])?;
        self.write_network(world_rejected)?;
        // The scenario as it ended, operator edits included as
        // `[[density.update]]`: `swarm compare` on it replays the edits.
        let path = self.dir.join("scenario.toml");
        std::fs::write(&path, self.scenario.to_toml())
            .map_err(|source| ReportError::Io { path, source })?;
        if let Some(csv) = &self.poses_csv {
            let path = self.dir.join("poses.csv");
            std::fs::write(&path, csv).map_err(|source| ReportError::Io { path, source })?;
        }
        if self.plots {
            line_plots(&self.dir, &[(law, metrics.rows())])?;
            for s in &self.snapshots {
                let base = self.dir.join(format!("snapshot_{law}_t{:03.0}s", s.t));
                snapshot_plot(&base, &self.scenario, law, s)?;
            }
        }
        Ok(())
    }

    fn write_network(&self, world_rejected: u64) -> Result<(), ReportError> {
        let robots: Vec<NetRobot> = self
            .net
            .iter()
            .map(|(id, n)| {
                let mut c = n.compute_us.clone();
                c.sort_unstable();
                let ticks = n.ticks.max(1) as f64;
                NetRobot {
                    id: *id,
                    position_msgs_per_tick_mean: n.positions_sum as f64 / ticks,
                    position_msgs_per_tick_max: n.positions_max,
                    delaunay_share: if n.positions_sum > 0 {
                        n.from_delaunay_sum as f64 / n.positions_sum as f64
                    } else {
                        0.0
                    },
                    bytes_in: n.bytes_in,
                    bytes_out: n.bytes_out,
                    rejected_payloads: n.rejected,
                    mean_delaunay_degree: n.degree_sum as f64 / ticks,
                    compute_us_p50: percentile(&c, 0.5).unwrap_or(0),
                    compute_us_p99: percentile(&c, 0.99).unwrap_or(0),
                    missed_ticks: n.missing,
                }
            })
            .collect();
        let k = robots.len().max(1) as f64;
        let file = NetFile {
            robots_count: robots.len(),
            mean_delaunay_degree: robots.iter().map(|r| r.mean_delaunay_degree).sum::<f64>() / k,
            position_msgs_per_tick_mean: robots
                .iter()
                .map(|r| r.position_msgs_per_tick_mean)
                .sum::<f64>()
                / k,
            world_rejected_payloads: world_rejected,
            robots,
        };
        let path = self.dir.join("network.json");
        let text = serde_json::to_string_pretty(&file).unwrap_or_default();
        std::fs::write(&path, text + "\n").map_err(|source| ReportError::Io { path, source })
    }
}
