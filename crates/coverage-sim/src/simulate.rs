use std::sync::{Arc, Mutex};
use std::time::Duration;

use coverage_core::{
    Clocking, LockstepClock, RobotConfig, RobotNode, Time, WorldConfig, WorldCore, WorldOutput,
};
use coverage_dynamics::Pose;
use coverage_laws::{LawKind, LawParams};
use coverage_runlog::{LawMetrics, LogOptions, RunLog, Snapshot, StatusCounts, TickRow};
use coverage_scenario::Scenario;

use crate::bus::{Bus, Central, Instant, Node, WorldSink};
use crate::IntegralsMemo;

/// What to record besides the metrics.
pub type SimOptions = LogOptions;

/// The result of one in-process run.
#[derive(Debug, Clone)]
pub struct SimRun {
    /// The law that ran.
    pub law: LawParams,
    /// The figures of `metrics.json`.
    pub metrics: LawMetrics,
    /// One row per tick `k = 0..=K`.
    pub rows: Vec<TickRow>,
    /// The snapshots asked for.
    pub snapshots: Vec<Snapshot>,
    /// `trajectory[k][i]`: robot `i`'s pose at tick `k` (if recorded).
    pub trajectory: Vec<Vec<Pose>>,
    /// The final poses.
    pub final_poses: Vec<Pose>,
    /// Law statuses over the run.
    pub statuses: StatusCounts,
    /// The whole record, as `sim-world` keeps it.
    pub log: RunLog,
    /// Why an observation failed (a position that is not finite), if one
    /// did: its J and H are then not numbers.
    pub error: Option<String>,
}

impl PartialEq for SimRun {
    /// Runs are equal when everything they report is (the log is where
    /// those figures came from).
    fn eq(&self, o: &Self) -> bool {
        self.law == o.law
            && self.metrics == o.metrics
            && self.rows == o.rows
            && self.snapshots == o.snapshots
            && self.trajectory == o.trajectory
            && self.final_poses == o.final_poses
            && self.statuses == o.statuses
    }
}

/// Hands the world's outputs to a shared log, and each tick's integrals,
/// observed in full, to the memo where the robots find their own.
struct LogSink {
    log: Arc<Mutex<RunLog>>,
    memo: Arc<IntegralsMemo>,
}

impl WorldSink for LogSink {
    fn world_output(&mut self, _: Time, out: &WorldOutput, _: &WorldCore) {
        let Ok(mut log) = self.log.lock() else {
            return;
        };
        log.record(out);
        if let (WorldOutput::Began(state), Some((_, observer))) = (out, log.seen()) {
            let version = log.density_version();
            self.memo
                .record(state.t, version, &observer.cells, &observer.integrals);
        }
    }
}

/// How long the in-process world waits for a robot's command: far more
/// than a robot ever waits for its neighbours (the bus delivers at once).
const IN_PROCESS_TICK_TIMEOUT: Duration = Duration::from_secs(5);
/// How long it waits for the robots to say hello.
const IN_PROCESS_START_TIMEOUT: Duration = Duration::from_secs(60);

/// Runs `law` on `scenario` in one process: the world's core and one robot
/// core per robot (a central controller for Lee's centralized law) on an
/// in-memory bus that routes like the Zenoh router, in lockstep: the very
/// code of `sim-world` and `robot-node`. `progress(k, K)` is called after
/// each tick. Deterministic: the same inputs give bit-identical outputs,
/// whatever the number of threads.
pub fn simulate(
    scenario: &Scenario,
    law: LawParams,
    options: &SimOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> SimRun {
    simulate_on(Bus::new(Instant), scenario, law, options, progress)
}

/// [`simulate`] on a given (empty) bus.
fn simulate_on(
    mut bus: Bus<Instant>,
    scenario: &Scenario,
    law: LawParams,
    options: &SimOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> SimRun {
    let mut scenario = scenario.clone();
    scenario.law = law;
    let steps = scenario.steps();
    // The record observes every cell in full once a tick; each robot takes
    // its own from the memo instead of integrating it again (the same bits).
    let log = RunLog::new(&scenario, options, true)
        .full_integrals()
        .parallel(true);
    let log = Arc::new(Mutex::new(log));
    let memo = Arc::new(IntegralsMemo::new());
    let world = WorldCore::new(WorldConfig {
        scenario: scenario.clone(),
        expect: None,
        start_timeout: IN_PROCESS_START_TIMEOUT,
        clocking: Clocking::Lockstep(LockstepClock {
            tick_timeout: IN_PROCESS_TICK_TIMEOUT,
            pace: None,
        }),
    });
    let sink = LogSink {
        log: log.clone(),
        memo: memo.clone(),
    };
    bus.add(Node::world(world, Box::new(sink)));
    let source: Arc<dyn coverage_robot::IntegralsSource> = memo;
    if law.kind == LawKind::LeeCentralized {
        bus.add(Node::central(Central::new(&scenario)));
    } else {
        for id in 0..scenario.robot_count() as u32 {
            bus.add(Node::robot(RobotNode::new(RobotConfig {
                integrals: Some(source.clone()),
                ..RobotConfig::new(Some(id), scenario.clone())
            })));
        }
    }
    let mut reported = None;
    while bus.step() {
        let last = log.lock().ok().and_then(|l| l.last_tick());
        if last != reported {
            reported = last;
            if let Some(k) = last {
                progress(k as usize, steps);
            }
        }
        if bus.node(0).is_none_or(Node::is_finished) {
            break;
        }
    }
    drop(bus);
    let log = Arc::try_unwrap(log)
        .ok()
        .and_then(|m| m.into_inner().ok())
        .unwrap_or_else(|| RunLog::new(&scenario, options, true));
    SimRun {
        law,
        metrics: log.summary(),
        rows: log.metrics().rows().to_vec(),
        snapshots: log.snapshots().to_vec(),
        trajectory: log
            .trajectory()
            .map(|t| t.iter().map(|(_, p)| p.clone()).collect())
            .unwrap_or_default(),
        final_poses: log.last_poses().to_vec(),
        statuses: log.statuses(),
        error: log.error().map(str::to_owned),
        log,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Delivering a round's inputs on rayon's pool (every round, with a
    /// threshold of 1) gives the very run of delivering them one by one.
    #[test]
    fn parallel_delivery_changes_nothing() {
        let text = include_str!("../../../configs/paper.toml");
        let mut s = Scenario::from_toml(text, "paper.toml").expect("paper.toml");
        s.robots.initial = (0..40)
            .map(|k| {
                let (x, y) = ((k * 37) % 40, (k * 11) % 40);
                [
                    -1.5 + 3.0 * x as f64 / 40.0,
                    -0.95 + 1.9 * y as f64 / 40.0,
                    0.2 * k as f64,
                ]
            })
            .collect();
        s.time.duration = 1.0;
        let law = LawParams::paper(LawKind::MinEnergy);
        let opts = SimOptions {
            record_trajectory: true,
            ..SimOptions::default()
        };
        let run = |from: usize| {
            let bus = Bus::new(Instant).parallel_deliveries(from);
            simulate_on(bus, &s, law, &opts, &mut |_, _| {})
        };
        let serial = run(usize::MAX);
        assert_eq!(serial.rows.len(), s.steps() + 1);
        assert_eq!(run(1), serial);
    }
}
