//! One in-process run, a tick at a time: what [`crate::simulate`] runs to
//! its end, and what a caller (the Python package) steps itself.

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use coverage_core::{
    Clocking, LockstepClock, RobotConfig, RobotNode, Time, WorldConfig, WorldCore, WorldOutput,
};
use coverage_laws::{LawKind, LawParams};
use coverage_robot::ExternalLaw;
use coverage_runlog::RunLog;
use coverage_scenario::Scenario;

use crate::bus::{Bus, Central, Instant, Node, WorldSink};
use crate::{IntegralsMemo, SimOptions, SimRun};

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

/// One in-process run: the world's core and one robot core per robot (a
/// central controller for Lee's centralized law) on an in-memory bus, in
/// lockstep, recorded by a [`RunLog`]. [`InProcess::advance`] runs it to
/// the next tick the world begins; between two calls the robots have the
/// tick's poses on their way and have not yet computed, so an outside
/// law's inputs set then are the tick's.
pub struct InProcess {
    bus: Bus<Instant>,
    log: Arc<Mutex<RunLog>>,
    scenario: Scenario,
    options: SimOptions,
    law: LawParams,
    reported: Option<u64>,
    finished: bool,
}

impl std::fmt::Debug for InProcess {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("InProcess")
            .field("scenario", &self.scenario.name)
            .field("law", &self.law.kind)
            .field("tick", &self.reported)
            .field("finished", &self.finished)
            .finish_non_exhaustive()
    }
}

impl InProcess {
    /// `law` on `scenario`, not yet started; with `external`, every robot
    /// asks that law first ([`ExternalLaw`]; Lee's centralized law has no
    /// robots to ask).
    pub fn new(
        scenario: &Scenario,
        law: LawParams,
        options: &SimOptions,
        external: Option<Arc<dyn ExternalLaw>>,
    ) -> Self {
        Self::on(Bus::new(Instant), scenario, law, options, external)
    }

    /// [`InProcess::new`] on a given (empty) bus.
    pub(crate) fn on(
        mut bus: Bus<Instant>,
        scenario: &Scenario,
        law: LawParams,
        options: &SimOptions,
        external: Option<Arc<dyn ExternalLaw>>,
    ) -> Self {
        let mut scenario = scenario.clone();
        scenario.law = law;
        // The record observes every cell once a tick; each robot takes its
        // own from the memo instead of integrating it again (the same
        // bits). In full when a robot reads the derivatives; else only the
        // mass, centroid, J and H, which are the same bits either way.
        let full = coverage_robot::needs_derivatives(law.kind, external.as_ref());
        let log = RunLog::new(&scenario, options, true).parallel(true);
        let log = if full { log.full_integrals() } else { log };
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
            // The bus is the run's own: whatever is on it, it put there.
            edits_from_network: true,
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
            // One scenario for every robot: its starting poses alone are
            // as many as the robots.
            let shared = Arc::new(scenario.clone());
            for id in 0..scenario.robot_count() as u32 {
                bus.add(Node::robot(RobotNode::new(RobotConfig {
                    integrals: Some(source.clone()),
                    external_law: external.clone(),
                    ..RobotConfig::new(Some(id), shared.clone())
                })));
            }
        }
        Self {
            bus,
            log,
            scenario,
            options: options.clone(),
            law,
            reported: None,
            finished: false,
        }
    }

    /// The run's last tick, `K`.
    pub fn steps(&self) -> usize {
        self.scenario.steps()
    }

    /// Runs until the world begins its next tick (and the record has
    /// observed it); returns that tick, or `None` once the run is over.
    pub fn advance(&mut self) -> Option<u64> {
        while !self.finished {
            if !self.bus.step() {
                self.finished = true;
                break;
            }
            let last = self.log().last_tick();
            let new = last != self.reported;
            self.reported = last;
            if self.bus.node(0).is_none_or(Node::is_finished) {
                self.finished = true;
            }
            if new {
                return last;
            }
        }
        None
    }

    /// The last tick the world began, once it began one.
    pub fn tick(&self) -> Option<u64> {
        self.reported
    }

    /// Whether the run is over (the world finished, or nothing is left to
    /// run).
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// The record so far.
    pub fn log(&self) -> MutexGuard<'_, RunLog> {
        self.log.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// What the run recorded, as [`crate::simulate`] returns it (a run not
    /// yet over gives what it has so far).
    pub fn into_run(self) -> SimRun {
        let Self {
            bus,
            log,
            scenario,
            options,
            law,
            ..
        } = self;
        drop(bus);
        let log = Arc::try_unwrap(log)
            .ok()
            .and_then(|m| m.into_inner().ok())
            .unwrap_or_else(|| RunLog::new(&scenario, &options, true));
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
}
