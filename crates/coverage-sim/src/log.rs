//! The record of a run, made from the world's observations and nothing
//! else: the metrics and time series, trails and snapshots, every pose,
//! the robots' counters and the timing of the ticks. `swarm compare` (the
//! in-process run) and `sim-world` (the distributed one) both fill it from
//! [`coverage_core::WorldOutput`]s, so for the same scenario they write the
//! same files.

use std::collections::{BTreeMap, VecDeque};
use std::time::Duration;

use serde::Serialize;

use coverage_core::{Applied, TickState, TickStep, Time, WorldCore, WorldEnd, WorldOutput};
use coverage_dynamics::Pose;
use coverage_geometry::Vec2;
use coverage_scenario::Scenario;
use coverage_wire::CommandMsg;

use crate::{Metrics, Snapshot, SnapshotRobot, StatusCounts};

/// Trail length in ticks, for snapshots (10 s at the paper's dt).
pub const TRAIL_TICKS: usize = 300;
/// Fractions of the run at which snapshots are taken.
pub const SNAPSHOT_FRACTIONS: [f64; 4] = [0.0, 0.25, 0.5, 1.0];
/// J counts as recovered after a failure once it is back below its level
/// before the failure plus this margin (m²).
pub const RECOVERY_MARGIN: f64 = 0.02;

/// What to record besides the metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct LogOptions {
    /// Times (s) at which to take a snapshot (the nearest tick is used).
    pub snapshot_times: Vec<f64>,
    /// Number of past positions kept for each robot's trail.
    pub trail_length: usize,
    /// Keep every robot's pose at every tick (`poses.csv`, determinism
    /// checks).
    pub record_trajectory: bool,
}

impl Default for LogOptions {
    fn default() -> Self {
        Self {
            snapshot_times: Vec::new(),
            trail_length: TRAIL_TICKS,
            record_trajectory: false,
        }
    }
}

impl LogOptions {
    /// Snapshots at [`SNAPSHOT_FRACTIONS`] of `scenario`'s run.
    pub fn with_snapshots(mut self, scenario: &Scenario) -> Self {
        let duration = scenario.steps() as f64 * scenario.time.dt;
        self.snapshot_times = SNAPSHOT_FRACTIONS.iter().map(|f| f * duration).collect();
        self
    }
}

/// How many late ticks `metrics.json` lists by number (`late_ticks_first`).
pub const LATE_TICKS_LISTED: usize = 32;

/// One robot's network counters over the run.
#[derive(Debug, Clone, Default)]
struct Net {
    ticks: u64,
    positions_sum: u64,
    positions_max: u32,
    from_delaunay_sum: u64,
    degree_sum: u64,
    bytes_in: u64,
    bytes_out: u64,
    rejected: u64,
    rejections: coverage_wire::Rejections,
    compute_us: Vec<u32>,
    missing: u64,
}

/// One robot's line of `network.json`.
#[derive(Debug, Clone, Serialize)]
pub struct NetRobot {
    id: u32,
    position_msgs_per_tick_mean: f64,
    position_msgs_per_tick_max: u32,
    delaunay_share: f64,
    bytes_in: u64,
    bytes_out: u64,
    rejected_payloads: u64,
    /// Of those, the ones that decoded but were implausible, by reason.
    rejections: coverage_wire::Rejections,
    mean_delaunay_degree: f64,
    compute_us_p50: u32,
    compute_us_p99: u32,
    missed_ticks: u64,
}

/// `network.json`.
#[derive(Debug, Clone, Serialize)]
pub struct NetFile {
    robots_count: usize,
    mean_delaunay_degree: f64,
    position_msgs_per_tick_mean: f64,
    world_rejected_payloads: u64,
    /// Of those, the ones that decoded but were implausible, by reason.
    world_rejections: coverage_wire::Rejections,
    robots: Vec<NetRobot>,
}

/// The record of one run.
#[derive(Debug, Clone)]
pub struct RunLog {
    dt: f64,
    metrics: Metrics,
    statuses: StatusCounts,
    trail_length: usize,
    trails: BTreeMap<u32, VecDeque<[f64; 2]>>,
    /// Robots observed at each tick.
    robot_counts: Vec<usize>,
    snapshot_ticks: Vec<u64>,
    snapshots: Vec<Snapshot>,
    poses: Option<Vec<(Vec<u32>, Vec<Pose>)>>,
    last_poses: Vec<Pose>,
    net: BTreeMap<u32, Net>,
    latencies_ms: Vec<f64>,
    lockstep: bool,
    ticks: u64,
    late_ticks: u64,
    /// The first [`LATE_TICKS_LISTED`] late ticks (real time): whether
    /// lateness is the start's or the run's.
    late_first: Vec<u64>,
    late_robot_ticks: u64,
    missing_ticks: u64,
    /// The largest relative gap between the arena's area and the sum of the
    /// robots' own cells, over ticks after every failure was detected.
    partition_error: f64,
    partition_ticks: u64,
    last_tick: Option<u64>,
    end: Option<WorldEnd>,
}

/// Percentile `q` of sorted values.
fn percentile<T: Copy>(sorted: &[T], q: f64) -> Option<T> {
    if sorted.is_empty() {
        return None;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    Some(sorted[i.min(sorted.len() - 1)])
}

impl RunLog {
    /// An empty record of a run of `scenario`.
    pub fn new(scenario: &Scenario, options: &LogOptions) -> Self {
        let dt = scenario.time.dt;
        let steps = scenario.steps() as u64;
        Self {
            dt,
            metrics: Metrics::new(dt),
            statuses: StatusCounts::default(),
            trail_length: options.trail_length.max(1),
            trails: BTreeMap::new(),
            robot_counts: Vec::new(),
            snapshot_ticks: options
                .snapshot_times
                .iter()
                .map(|t| ((t / dt).round().max(0.0) as u64).min(steps))
                .collect(),
            snapshots: Vec::new(),
            poses: options.record_trajectory.then(Vec::new),
            last_poses: Vec::new(),
            net: BTreeMap::new(),
            latencies_ms: Vec::new(),
            lockstep: true,
            ticks: 0,
            late_ticks: 0,
            late_first: Vec::new(),
            late_robot_ticks: 0,
            missing_ticks: 0,
            partition_error: 0.0,
            partition_ticks: 0,
            last_tick: None,
            end: None,
        }
    }

    /// Takes one of the world's outputs (the world as it is right after).
    pub fn record(&mut self, _now: Time, out: &WorldOutput, world: &WorldCore) {
        match out {
            WorldOutput::Observed(s) => {
                self.lockstep = world.is_lockstep();
                self.record_state(s, world);
            }
            WorldOutput::Stepped(s) => self.record_step(s),
            WorldOutput::Finished(Ok(end)) => self.end = Some((**end).clone()),
            _ => {}
        }
    }

    fn record_state(&mut self, s: &TickState, world: &WorldCore) {
        self.metrics
            .record_state(s.k as usize, s.j, s.h, s.min_distance, s.outside);
        self.metrics.record_clearance(s.min_obstacle_clearance);
        self.robot_counts.push(s.ids.len());
        self.last_tick = Some(s.k);
        for (i, id) in s.ids.iter().enumerate() {
            let p = s.points[i];
            let trail = self.trails.entry(*id).or_default();
            trail.push_back([p.x, p.y]);
            while trail.len() > self.trail_length {
                trail.pop_front();
            }
        }
        if let Some(frames) = &mut self.poses {
            frames.push((s.ids.clone(), s.poses.clone()));
        }
        self.last_poses.clone_from(&s.poses);
        for _ in self.snapshot_ticks.iter().filter(|&&k| k == s.k) {
            let observer = world.observer();
            let robots = s
                .ids
                .iter()
                .enumerate()
                .map(|(i, id)| {
                    let p = s.points[i];
                    SnapshotRobot {
                        id: *id,
                        pose: [s.poses[i].x, s.poses[i].y, s.poses[i].theta],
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
            self.snapshots.push(Snapshot {
                k: s.k as usize,
                t: s.t,
                robots,
            });
        }
    }

    fn record_step(&mut self, s: &TickStep) {
        for Applied {
            id,
            command,
            on_time,
        } in &s.applied
        {
            match command {
                Some(c) => {
                    self.metrics.record_safety(
                        Vec2::new(c.u[0], c.u[1]),
                        Vec2::new(c.nominal[0], c.nominal[1]),
                    );
                    if *on_time {
                        self.record_command(*id, c);
                    }
                }
                None => self.net.entry(*id).or_default().missing += 1,
            }
        }
        self.metrics.record_commands(s.effort, s.effort_applied);
        self.ticks += 1;
        if self.lockstep {
            if let Some(l) = s.latency {
                self.latencies_ms.push(l.as_secs_f64() * 1e3);
            }
            if s.late > 0 {
                self.missing_ticks += 1;
            }
        } else {
            if s.late > 0 {
                self.late_ticks += 1;
                self.late_robot_ticks += s.late as u64;
                if self.late_first.len() < LATE_TICKS_LISTED {
                    self.late_first.push(s.k);
                }
            }
            if let Some(l) = s.latency {
                self.latencies_ms.push(l.as_secs_f64() * 1e3);
            }
        }
        if let Some(gap) = s.partition_gap {
            self.partition_error = self.partition_error.max(gap);
            self.partition_ticks += 1;
        }
    }

    fn record_command(&mut self, id: u32, c: &CommandMsg) {
        let n = self.net.entry(id).or_default();
        n.ticks += 1;
        n.positions_sum += c.stats.positions_this_tick as u64;
        n.positions_max = n.positions_max.max(c.stats.positions_this_tick);
        n.from_delaunay_sum += c.stats.from_delaunay_this_tick as u64;
        n.degree_sum += c.neighbors.len() as u64;
        n.bytes_in = c.stats.bytes_in;
        n.bytes_out = c.stats.bytes_out;
        n.rejected = c.stats.rejected;
        n.rejections = c.stats.rejections;
        n.compute_us.push(c.compute_us);
        self.statuses.add_code(c.status);
    }

    /// The last tick observed.
    pub fn last_tick(&self) -> Option<u64> {
        self.last_tick
    }

    /// The run's bookkeeping of J, H and effort.
    /// The run's figures; with no robot left at the end, `final_J` and
    /// `final_H` are not numbers (`null` in metrics.json): an empty arena's
    /// J of 0 is no coverage.
    pub fn summary(&self) -> crate::LawMetrics {
        let mut m = self.metrics.summary();
        if self.robot_counts.last() == Some(&0) {
            m.final_j = f64::NAN;
            m.final_h = f64::NAN;
        }
        m
    }

    /// The running metrics.
    pub fn metrics(&self) -> &Metrics {
        &self.metrics
    }

    /// Robot-ticks per status.
    pub fn statuses(&self) -> StatusCounts {
        self.statuses
    }

    /// The snapshots taken.
    pub fn snapshots(&self) -> &[Snapshot] {
        &self.snapshots
    }

    /// The poses at the last tick observed, ascending by id.
    pub fn last_poses(&self) -> &[Pose] {
        &self.last_poses
    }

    /// Every pose at every tick, if recorded: `(ids, poses)` per tick.
    pub fn trajectory(&self) -> Option<&[(Vec<u32>, Vec<Pose>)]> {
        self.poses.as_deref()
    }

    /// `poses.csv`: `k,id,x,y,theta` for every tick and robot, if recorded.
    pub fn poses_csv(&self) -> Option<String> {
        let frames = self.poses.as_ref()?;
        let mut csv = String::from("k,id,x,y,theta\n");
        for (k, (ids, poses)) in frames.iter().enumerate() {
            for (id, q) in ids.iter().zip(poses) {
                csv.push_str(&format!("{k},{id},{:e},{:e},{:e}\n", q.x, q.y, q.theta));
            }
        }
        Some(csv)
    }

    /// What the world knew at the end, once the run is over.
    pub fn end(&self) -> Option<&WorldEnd> {
        self.end.as_ref()
    }

    /// The per-law figures of a run about the swarm's life: joins,
    /// failures, recovery and the partition check (both kinds of run write
    /// them).
    pub fn swarm_fields(&self) -> BTreeMap<String, serde_json::Value> {
        let mut extra = BTreeMap::new();
        let (members, failures) = match &self.end {
            Some(e) => (e.members.clone(), e.failures.clone()),
            None => (Vec::new(), Vec::new()),
        };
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
            // A swarm with nobody left has J = 0 and recovered nothing.
            self.metrics
                .rows()
                .iter()
                .zip(&self.robot_counts)
                .find(|(r, n)| **n > 0 && r.t > t0 && r.j <= first.j_before + RECOVERY_MARGIN)
                .map(|(r, _)| r.t - t0)
        });
        extra.insert(
            "robots_left".to_owned(),
            serde_json::json!(self.robot_counts.last()),
        );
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
        extra
    }

    /// The per-law figures about timing that only a run over a network
    /// measures (wall time, late ticks, latency).
    pub fn timing_fields(&self) -> BTreeMap<String, serde_json::Value> {
        let mut extra = BTreeMap::new();
        let mode = if self.lockstep {
            "lockstep"
        } else {
            "realtime"
        };
        extra.insert("mode".to_owned(), serde_json::json!(mode));
        if let Some(wall) = self
            .end
            .as_ref()
            .map(|e| e.tick_wall)
            .filter(|w| !w.is_zero())
        {
            extra.insert(
                "tick_wall_seconds".to_owned(),
                serde_json::json!(wall.as_secs_f64()),
            );
            extra.insert(
                "ticks_per_second".to_owned(),
                serde_json::json!(self.ticks as f64 / wall.as_secs_f64()),
            );
        }
        let mut lat = self.latencies_ms.clone();
        lat.sort_by(f64::total_cmp);
        extra.insert("ticks".to_owned(), serde_json::json!(self.ticks));
        extra.insert("late_ticks".to_owned(), serde_json::json!(self.late_ticks));
        if !self.lockstep {
            extra.insert(
                "late_ticks_first".to_owned(),
                serde_json::json!(self.late_first),
            );
        }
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
        for (name, q) in [("p50", 0.5), ("p90", 0.9), ("p99", 0.99)] {
            extra.insert(
                format!("latency_ms_{name}"),
                serde_json::json!(percentile(&lat, q)),
            );
        }
        extra.insert("latency_ms_max".to_owned(), serde_json::json!(lat.last()));
        extra
    }

    /// `network.json`, with the world's own count of rejected payloads.
    pub fn network(&self, world_rejected: u64) -> NetFile {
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
                    rejections: n.rejections,
                    mean_delaunay_degree: n.degree_sum as f64 / ticks,
                    compute_us_p50: percentile(&c, 0.5).unwrap_or(0),
                    compute_us_p99: percentile(&c, 0.99).unwrap_or(0),
                    missed_ticks: n.missing,
                }
            })
            .collect();
        let k = robots.len().max(1) as f64;
        NetFile {
            robots_count: robots.len(),
            mean_delaunay_degree: robots.iter().map(|r| r.mean_delaunay_degree).sum::<f64>() / k,
            position_msgs_per_tick_mean: robots
                .iter()
                .map(|r| r.position_msgs_per_tick_mean)
                .sum::<f64>()
                / k,
            world_rejected_payloads: world_rejected,
            world_rejections: self
                .end
                .as_ref()
                .map(|e| coverage_core::Rejection::tally(&e.rejected))
                .unwrap_or_default(),
            robots,
        }
    }

    /// The step of the run.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The tick loop's wall time (from the end of the run).
    pub fn tick_wall(&self) -> Option<Duration> {
        self.end.as_ref().map(|e| e.tick_wall)
    }
}
