use coverage_dynamics::Pose;
use coverage_laws::LawParams;
use coverage_runlog::{LawMetrics, LogOptions, RunLog, Snapshot, StatusCounts, TickRow};
use coverage_scenario::Scenario;

use crate::bus::{Bus, Instant};
use crate::InProcess;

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
    bus: Bus<Instant>,
    scenario: &Scenario,
    law: LawParams,
    options: &SimOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> SimRun {
    let mut run = InProcess::on(bus, scenario, law, options, None);
    let steps = run.steps();
    while let Some(k) = run.advance() {
        progress(k as usize, steps);
    }
    run.into_run()
}

#[cfg(test)]
mod tests {
    use super::*;
    use coverage_laws::LawKind;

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
