//! The invariants, checked at every tick of a fault schedule.

use std::collections::{BTreeMap, BTreeSet};
use std::time::Duration;

use coverage_core::robot::STATUS_MISSING_DENSITY;
use coverage_core::{Time, WorldCore, WorldNotice, WorldOutput};
use coverage_dynamics::Pose;
use coverage_scenario::Scenario;
use coverage_wire::{Message, Topic};

use coverage_runlog::{Observation, WorldObserver, RECOVERY_MARGIN};

use super::schedule::{Episode, Schedule};
use crate::bus::{Tapped, WorldSink, OUTSIDE};

/// After the last disturbance (and outside any network spell), the swarm
/// counts as quiet after this long: every robot has heard everyone again
/// and its watch has settled.
pub const QUIET: Duration = Duration::from_millis(500);
/// ... and once this many ticks have begun in it: a real-time robot waits
/// for the neighbours it heard on the tick before, so one silent on tick
/// `k - 1` may be missing from its cell of tick `k`. (A real-time world's
/// start ticks may each last up to half a second, so time alone is not
/// enough: seeds 533 and 949, whose restarted world's tick 0 lasted 0.5 s.)
/// With positions every K ticks, a position lost on a robot's due tick is
/// replaced only at its next one, K ticks on: `K + 1` ticks
/// ([`quiet_ticks`]), which is this for K = 1.
pub const QUIET_TICKS: usize = 2;

/// The ticks that must begin in a quiet spell, for robots that publish
/// their positions every `every` ticks: [`QUIET_TICKS`] for 1, one more
/// for each tick more.
pub fn quiet_ticks(every: u64) -> usize {
    let more = usize::try_from(every.max(1) - 1).unwrap_or(usize::MAX);
    QUIET_TICKS.saturating_add(more)
}

/// A lost robot must be dropped by every survivor within this much quiet
/// time after its loss (about 0.17 s is usual).
pub const DETECT_BOUND: Duration = Duration::from_millis(1500);
/// The survivors' own cells tile the arena to this relative gap.
pub const TILING_TOLERANCE: f64 = 1e-9;
/// Density checks pause this long after the world is restarted, while
/// commands computed for the old world are still in flight.
const AFTER_RESTART: Duration = Duration::from_millis(500);
/// The window at the end of the run in which J must be back.
const FINAL_WINDOW: Duration = Duration::from_secs(1);

/// A property that must hold at every tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[non_exhaustive]
pub enum Invariant {
    /// Nothing panics.
    NoPanic,
    /// Every number put on the network and every observation is finite.
    Finite,
    /// Once every failure is detected, in quiet ticks, the survivors' own
    /// cells tile the arena.
    Tiling,
    /// A lost robot is dropped by every survivor within [`DETECT_BOUND`].
    Detection,
    /// A robot that has heard nothing from the world for
    /// its world timeout ([`coverage_core::Tuning::world_timeout`])
    /// commands no motion.
    Silence,
    /// No robot computes with a density version it does not hold: every
    /// command it computed names the version the world has in force.
    DensityVersion,
    /// Once the faults stop, J returns within the margin `recovery_time_s`
    /// uses ([`RECOVERY_MARGIN`]) of its level before them (not judged
    /// under sustained loss, which never stops: [`Invariant::LossCost`]).
    Recovery,
    /// Under sustained loss, the run's mean J (its ∫J over its length) is
    /// at most [`LOSS_COST_FACTOR`] times the lossless run's of the same
    /// seed, or its J in the last second is at most that factor times the
    /// lossless run's plus [`RECOVERY_MARGIN`].
    LossCost,
}

/// How much higher J may be under sustained loss than without it: a run
/// breaks [`Invariant::LossCost`] only if its mean J and its J at the end
/// are both that much higher (the end with [`RECOVERY_MARGIN`] beside). A
/// swarm that converged has J near zero, and loss that never stops keeps
/// a floor of its own (robots build cells from positions a tick old, the
/// world reuses late commands): the last values alone judge noise (seed 3:
/// 0.0008 against 0.0002), and heavy loss slows the descent without
/// stopping it (seed 45 at 29% loss and positions every 3 ticks: 0.030 at
/// 11 s, falling). The mean alone is 2.2 times the lossless run's in
/// seeds whose end is within 0.02 of it (257, 363, 566, 839, 1905).
pub const LOSS_COST_FACTOR: f64 = 2.0;

impl std::fmt::Display for Invariant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Invariant::NoPanic => "no panic",
            Invariant::Finite => "every output finite",
            Invariant::Tiling => "the survivors' own cells tile the arena",
            Invariant::Detection => "a lost robot is dropped",
            Invariant::Silence => "no motion without word from the world",
            Invariant::DensityVersion => "every robot computes with the density version in force",
            Invariant::Recovery => "J recovers once the faults stop",
            Invariant::LossCost => "J under sustained loss stays near the lossless run's",
        })
    }
}

/// One broken invariant.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// When (simulated time).
    pub at: Time,
    /// Which.
    pub invariant: Invariant,
    /// What was seen.
    pub detail: String,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} broken at t = {:.3} s: {}",
            self.invariant,
            self.at.as_secs_f64(),
            self.detail
        )
    }
}

/// The invariants' bookkeeping for one seed.
#[derive(Debug, Clone)]
pub(crate) struct Checker {
    dt: f64,
    /// The arena's area, which the survivors' own cells should tile.
    arena_area: f64,
    /// The robots' silence timeout.
    world_timeout: Duration,
    /// [`quiet_ticks`] of the robots' `position_every`.
    quiet_ticks: usize,
    episodes: Vec<Episode>,
    first_fault: Time,
    disturbed_at: Time,
    restarted_at: Option<Time>,
    /// J at the last tick before the first fault.
    j_ref: Option<f64>,
    js: Vec<(Time, f64)>,
    /// The density version in force at the world's last tick observed.
    density_version: u32,
    poses: BTreeMap<u32, Pose>,
    /// The members of the last tick observed.
    members: Vec<u32>,
    /// The members the last step had no command of, ascending.
    idle: Vec<u32>,
    ticks: u64,
    violations: Vec<Violation>,
    seen: BTreeSet<Invariant>,
    /// The run loses messages all along: cells built from positions a
    /// tick or more old need not tile, and J is judged against the
    /// lossless run ([`Invariant::LossCost`]).
    lossy: bool,
}

impl Checker {
    /// The checker of `schedule`'s run, whose robots publish their
    /// positions every `every` ticks.
    pub fn new(scenario: &Scenario, schedule: &Schedule, every: u64) -> Self {
        Self {
            dt: scenario.time.dt,
            arena_area: scenario.rect().area(),
            world_timeout: schedule.tuning.world_timeout,
            quiet_ticks: quiet_ticks(every),
            episodes: schedule.episodes(),
            first_fault: schedule.faults.first().map_or(Time::NEVER, |f| f.0),
            disturbed_at: Time::ZERO,
            restarted_at: None,
            j_ref: None,
            js: Vec::new(),
            density_version: 0,
            poses: BTreeMap::new(),
            members: Vec::new(),
            idle: Vec::new(),
            ticks: 0,
            violations: Vec::new(),
            seen: BTreeSet::new(),
            lossy: schedule.loss.is_some(),
        }
    }

    /// Records the first violation of each invariant.
    fn violate(&mut self, at: Time, invariant: Invariant, detail: String) {
        if self.seen.insert(invariant) {
            self.violations.push(Violation {
                at,
                invariant,
                detail,
            });
        }
    }

    /// How long the swarm has been quiet at `now`.
    fn quiet_for(&self, now: Time) -> Duration {
        self.quiet_since(now)
            .map_or(Duration::ZERO, |since| now.since(since))
    }

    /// Since when the swarm has been quiet at `now` (`None`: a network
    /// spell is under way).
    fn quiet_since(&self, now: Time) -> Option<Time> {
        let mut since = self.disturbed_at;
        for e in &self.episodes {
            if e.start <= now {
                if now < e.end {
                    return None;
                }
                since = since.max(e.end);
            }
        }
        Some(since)
    }

    /// Whether [`quiet_ticks`] observed ticks began in the quiet that lasts
    /// at `now` (looking back that many ticks at most).
    fn had_quiet_ticks(&self, now: Time) -> bool {
        let Some(since) = self.quiet_since(now) else {
            return false;
        };
        let began = self.js.iter().rev().take(self.quiet_ticks);
        began.filter(|(t, _)| *t > since).count() == self.quiet_ticks
    }

    pub fn disturbed(&mut self, at: Time) {
        self.disturbed_at = self.disturbed_at.max(at);
    }

    pub fn world_restarted(&mut self, at: Time) {
        self.restarted_at = Some(at);
        self.disturbed(at);
    }

    pub fn last_pose(&self, id: u32) -> Option<Pose> {
        self.poses.get(&id).copied()
    }

    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// The latest density version the world held at its last tick
    /// observed (edits it scheduled).
    pub fn density_version(&self) -> u32 {
        self.density_version
    }

    pub fn final_j(&self) -> Option<f64> {
        self.js.last().map(|j| j.1)
    }

    /// J once per simulated second (the first tick of each second).
    pub fn j_per_second(&self) -> Vec<(f64, f64)> {
        let mut out: Vec<(f64, f64)> = Vec::new();
        for (t, j) in &self.js {
            let s = t.as_secs_f64().floor();
            if out.last().is_none_or(|l| l.0 < s) {
                out.push((s, *j));
            }
        }
        out
    }

    pub fn violations(&self) -> &[Violation] {
        &self.violations
    }

    /// One put, with the world as it is and when its sender last heard the
    /// world.
    pub fn put(&mut self, p: &Tapped, world: Option<&WorldCore>, heard_world: Option<Time>) {
        if !p.message.is_finite() {
            self.violate(
                p.at,
                Invariant::Finite,
                format!("a non-finite message on {:?}", p.topic),
            );
        }
        let (Topic::Command(id), Message::Command(c)) = (p.topic, &*p.message) else {
            return;
        };
        if p.from == OUTSIDE {
            return;
        }
        // The world refuses a command for a tick it has not published (from
        // a robot that took a forged pose while it had no tick to judge it
        // by): it moves nothing.
        if world.is_some_and(|w| w.published().is_none_or(|k| c.tick > k)) {
            return;
        }
        let silent = heard_world.is_none_or(|h| p.at.since(h) > self.world_timeout);
        if silent {
            self.violate(
                p.at,
                Invariant::Silence,
                format!(
                    "robot {id} commanded tick {} after {} of silence from the world",
                    c.tick,
                    heard_world.map_or("a run".to_owned(), |h| format!(
                        "{:.3} s",
                        p.at.since(h).as_secs_f64()
                    ))
                ),
            );
        }
        let settling = self
            .restarted_at
            .is_some_and(|r| p.at >= r && p.at.since(r) < AFTER_RESTART);
        if let (Some(w), false, false) = (world, settling, c.status == STATUS_MISSING_DENSITY) {
            let want = w.density().version_at(c.tick as f64 * self.dt);
            if c.density_version != want {
                self.violate(
                    p.at,
                    Invariant::DensityVersion,
                    format!(
                        "robot {id} computed tick {} with density version {}, the world has {want} in force",
                        c.tick, c.density_version
                    ),
                );
            }
        }
    }

    fn observed(
        &mut self,
        now: Time,
        s: &coverage_core::TickState,
        seen: &Observation,
        world: &WorldCore,
    ) {
        self.ticks += 1;
        // A world's first tick, or a robot admitted at this one: they have
        // just found each other, and the newcomer's neighbours hear its
        // first position only now. (A real-time world's start ticks wait
        // for every member's command, so the next tick may come long after,
        // and robots that said hello meanwhile are admitted then.)
        let joined = s
            .ids
            .iter()
            .any(|id| self.members.binary_search(id).is_err());
        if s.k == 0 || joined {
            self.disturbed(now);
        }
        self.members.clone_from(&s.ids);
        self.density_version = world.density().latest_version();
        let finite = seen.j.is_finite()
            && seen.h.is_finite()
            && s.poses
                .iter()
                .all(|p| p.x.is_finite() && p.y.is_finite() && p.theta.is_finite());
        if !finite {
            self.violate(
                now,
                Invariant::Finite,
                format!(
                    "tick {}: J = {}, H = {}, or a pose is not finite",
                    s.k, seen.j, seen.h
                ),
            );
        }
        if now < self.first_fault {
            self.j_ref = Some(seen.j);
        }
        self.js.push((now, seen.j));
        for (id, p) in s.ids.iter().zip(&s.poses) {
            self.poses.insert(*id, *p);
        }
        if self.quiet_for(now) >= DETECT_BOUND {
            for f in world.failures().iter().filter(|f| f.detected_at.is_none()) {
                if s.t - f.killed_at > DETECT_BOUND.as_secs_f64() {
                    self.violate(
                        now,
                        Invariant::Detection,
                        format!(
                            "robot {} lost at t = {:.3} s is still listed by a survivor at t = {:.3} s",
                            f.id, f.killed_at, s.t
                        ),
                    );
                }
            }
        }
    }

    fn stepped(&mut self, now: Time, s: &coverage_core::TickStep) {
        // A member that had no command to apply (it hung, or joined and
        // has not computed yet) and answers on time now has just found its
        // neighbours, as a robot admitted at this tick has.
        let answering: Vec<u32> = s
            .applied
            .iter()
            .filter(|a| a.on_time)
            .map(|a| a.id)
            .collect();
        if answering
            .iter()
            .any(|id| self.idle.binary_search(id).is_ok())
        {
            self.disturbed(now);
        }
        self.idle = s
            .applied
            .iter()
            .filter(|a| a.command.is_none())
            .map(|a| a.id)
            .collect();
        self.idle.sort_unstable();
        if let Some(gap) = s.partition_gap(self.arena_area) {
            let quiet = self.quiet_for(now) >= QUIET && self.had_quiet_ticks(now);
            if quiet && !self.lossy && gap > TILING_TOLERANCE {
                self.violate(
                    now,
                    Invariant::Tiling,
                    format!(
                        "tick {}: the survivors' cells leave a relative gap of {gap:e}",
                        s.k
                    ),
                );
            }
        }
    }

    /// The lowest J in the run's last second (`None`: no tick in it).
    pub fn last_second_j(&self, end: Time) -> Option<f64> {
        let from = Time::from_duration(end.since_origin().saturating_sub(FINAL_WINDOW));
        self.js
            .iter()
            .filter(|(t, _)| *t >= from)
            .map(|(_, j)| *j)
            .reduce(f64::min)
    }

    /// The mean of J over the ticks observed.
    pub fn mean_j(&self) -> Option<f64> {
        let n = self.js.len();
        (n > 0).then(|| self.js.iter().map(|(_, j)| j).sum::<f64>() / n as f64)
    }

    /// Judges the lossy run's J against the lossless run's of the same seed
    /// (`lossless`: its mean J and its lowest J in the last second).
    pub fn judge_loss(&mut self, end: Time, lossless: Option<(f64, f64)>) {
        let (Some(mean), Some(last)) = (self.mean_j(), self.last_second_j(end)) else {
            return self.violate(
                end,
                Invariant::LossCost,
                "the world observed no tick in the lossy run's last second".to_owned(),
            );
        };
        let Some((clean_mean, clean_last)) = lossless else {
            return;
        };
        if mean > LOSS_COST_FACTOR * clean_mean
            && last > LOSS_COST_FACTOR * clean_last + RECOVERY_MARGIN
        {
            self.violate(
                end,
                Invariant::LossCost,
                format!(
                    "mean J = {mean:.4} and J = {last:.4} in the last second, above {LOSS_COST_FACTOR} times the lossless run's ({clean_mean:.4}; {clean_last:.4} plus {RECOVERY_MARGIN})"
                ),
            );
        }
    }

    /// The end of the run: did J come back?
    pub fn finish(&mut self, end: Time) {
        let Some(j_ref) = self.j_ref else {
            return;
        };
        if self.lossy {
            return; // judged against the lossless run
        }
        match self.last_second_j(end) {
            None => self.violate(
                end,
                Invariant::Recovery,
                "the world observed no tick in the run's last second".to_owned(),
            ),
            Some(j) if j > j_ref + RECOVERY_MARGIN => self.violate(
                end,
                Invariant::Recovery,
                format!(
                    "J = {j:.4} in the last second, above its level before the faults ({j_ref:.4}) plus {RECOVERY_MARGIN}"
                ),
            ),
            Some(_) => {}
        }
    }
}

/// Observes one world's run (J at every tick, from the poses it reports)
/// and hands what it saw to the shared checker. A restarted world gets a
/// sink of its own: it starts from the scenario's density again.
pub(crate) struct CheckSink {
    checker: std::sync::Arc<std::sync::Mutex<Checker>>,
    watch: WorldObserver,
}

impl CheckSink {
    /// The sink of a world of `scenario`, reporting to `checker`.
    pub fn new(checker: std::sync::Arc<std::sync::Mutex<Checker>>, scenario: &Scenario) -> Self {
        Self {
            checker,
            watch: WorldObserver::new(scenario),
        }
    }
}

impl WorldSink for CheckSink {
    fn world_output(&mut self, now: Time, out: &WorldOutput, world: &WorldCore) {
        let seen = self.watch.take(out);
        let Ok(mut c) = self.checker.lock() else {
            return;
        };
        match (out, seen) {
            (WorldOutput::Began(s), Some(seen)) => c.observed(now, s, &seen, world),
            (WorldOutput::Stepped(s), _) => c.stepped(now, s),
            // A member the world dropped (it hung) is lost as a killed one
            // is: the survivors need their quiet time.
            (WorldOutput::Notice(WorldNotice::Dropped { .. }), _) => c.disturbed(now),
            _ => {}
        }
    }
}
