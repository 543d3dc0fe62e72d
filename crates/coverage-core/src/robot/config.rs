//! What a robot is started with: its id, the scenario, its real-time flags,
//! and its tuning, every constant of its timing and watch with the range in
//! which the protocol holds (the fault simulator varies them there).

use std::ops::RangeInclusive;
use std::sync::Arc;
use std::time::Duration;

use coverage_scenario::Scenario;

/// What a robot is started with.
#[derive(Debug, Clone)]
pub struct RobotConfig {
    /// Its id, or `None` to ask the world for one (`--id auto`).
    pub id: Option<u32>,
    /// The scenario (the world runs the same), shared: robots of one
    /// process hold one copy, not one each (its starting poses alone are
    /// as many as the robots).
    pub scenario: Arc<Scenario>,
    /// Where it stands if it joins a running swarm (`--pose`); else its
    /// scenario pose, else the world places it.
    pub pose: Option<[f64; 3]>,
    /// Real time: how long after its pose the robot waits for its
    /// neighbours' positions, as a fraction of dt (`--realtime-wait`,
    /// clamped to 0 to 1).
    pub realtime_wait: f64,
    /// Real time: the robot publishes its position every this many ticks
    /// (`--position-every`, clamped to 1 to [`MAX_POSITION_EVERY`]).
    pub position_every: u64,
    /// The constants of its timing and watch.
    pub tuning: Tuning,
    /// In one process with the run's observer: where the driver keeps the
    /// integrals it computed this tick, for the robot to take instead of
    /// integrating again (`None` over a network; see
    /// [`coverage_robot::IntegralsSource`]).
    pub integrals: Option<std::sync::Arc<dyn coverage_robot::IntegralsSource>>,
    /// A law from outside the workspace (Python) that decides instead of
    /// the scenario's whenever it answers ([`coverage_robot::ExternalLaw`]);
    /// the protocol is the same.
    pub external_law: Option<std::sync::Arc<dyn coverage_robot::ExternalLaw>>,
}

impl RobotConfig {
    /// Robot `id` of `scenario`, with every flag and constant at its
    /// default.
    pub fn new(id: Option<u32>, scenario: impl Into<Arc<Scenario>>) -> Self {
        Self {
            id,
            scenario: scenario.into(),
            pose: None,
            realtime_wait: REALTIME_WAIT,
            position_every: POSITION_EVERY,
            tuning: Tuning::default(),
            integrals: None,
            external_law: None,
        }
    }

    /// Where robot `id` starts: `--pose`, else its scenario pose.
    pub fn initial_pose(&self, id: u32) -> Option<[f64; 3]> {
        self.pose
            .or_else(|| self.scenario.robots.initial.get(id as usize).copied())
    }

    /// The real-time wait as a duration.
    pub(crate) fn realtime_wait_duration(&self) -> Duration {
        let w = self.realtime_wait.clamp(0.0, 1.0) * self.scenario.time.dt;
        Duration::try_from_secs_f64(w).unwrap_or(Duration::ZERO)
    }
}

/// The default real-time wait, a fraction of dt (`--realtime-wait`).
pub const REALTIME_WAIT: f64 = 0.35;

/// Real time: a robot publishes its position every other tick by default
/// (`--position-every`, 1 to [`MAX_POSITION_EVERY`]; lockstep publishes
/// every tick whatever this is). With `k` > 1 each robot publishes on the
/// ticks its id puts it on ([`super::realtime::last_due`]), so a tick
/// carries about `1/k` of the swarm's positions, and its neighbours wait
/// only for the robots due. It is a trade: every robot's cell is then
/// built around positions up to `k − 1` ticks old, its own included so
/// that the cells still tile the arena, and a position lost on a due tick
/// is replaced `k` ticks later. What it buys is capacity: messages, not
/// the control law, are what a robot's time goes on. Over 2000 fault
/// schedules 2 and 3 hold every invariant (1 does too) with 38% and 50%
/// fewer deliveries than 1; at N = 100 on two cores, five interleaved
/// rounds held a median of 0.960 (2) and 0.970 (3) of the ticks on time
/// against 0.947 (1), and an N = 50 run's integral of J moved by 4e-4 of
/// itself (BENCHMARKS.md, "Position every K ticks"). 2 rather than 3:
/// with 2 a position lost on its due tick leaves the one before it fresh
/// until the next, so the robot never drops out of its neighbours' cells;
/// with 3 it does, for two ticks.
pub const POSITION_EVERY: u64 = 2;

/// The most ticks between a robot's positions: its neighbours count a
/// position for [`Tuning::stale_ticks`] ticks, 3 at the least, so with
/// none lost its last one is at most two ticks old. (With 3, one lost
/// position leaves it stale for two ticks; with 2, never.)
pub const MAX_POSITION_EVERY: u64 = 3;

/// Every constant of a robot's timing and watch, with its default and the
/// range in which the protocol holds ([`Tuning::RANGES`]; the fault
/// simulator draws each seed's tuning from them, and every invariant holds
/// over its 10 000 seeds). A test or a simulator varies them; a process
/// runs the defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tuning {
    /// Real time: a neighbour's message up to this many ticks old still
    /// counts (3 to 5; at least [`MAX_POSITION_EVERY`], so that a robot
    /// publishing that rarely is never stale between its positions).
    pub stale_ticks: u64,
    /// How long a query (farther cells, density updates, the id claim's
    /// liveliness check) may take (0.2 to 1 s).
    pub query_timeout: Duration,
    /// Silence from the world after which a robot stops and waits for it
    /// (0.7 to 2 s: above a real-time world's start-tick wait, at most
    /// [`crate::FIRST_TICK_WAIT`], with room for the clock to arrive). A
    /// pose may jump ahead of the robot's own tick by up to twice this
    /// ([`Tuning::pose_jump`]).
    pub world_timeout: Duration,
    /// How often a robot repeats its hello until the world answers (a put
    /// made before the session reached its router is lost; 50 to 500 ms).
    pub hello_period: Duration,
    /// Lockstep: how often to look again (and query the cells still short
    /// of their count) while positions are missing (10 to 100 ms).
    pub recheck: Duration,
    /// Lockstep: how long to wait for missing positions or `w`s before
    /// going on with what was heard (the cell is then reported
    /// uncertified; 0.5 to 4 s, under the world's tick timeout).
    pub complete_timeout: Duration,
    /// How long a robot started with `--id auto` keeps asking for an id
    /// (1 s to 10 min).
    pub claim_timeout: Duration,
    /// How long one claim waits for the world's answer (0.1 to 5 s).
    pub claim_query_timeout: Duration,
    /// Pause between claims while no world answers (50 ms to 2 s).
    pub claim_retry: Duration,
    /// Real time: on the first tick it computes (and the first after it
    /// lost the world), a robot whose cell is still uncertified at its
    /// deadline goes on waiting for the positions that certify it, up to
    /// this long after its pose (0 to 400 ms, under the world's start-tick
    /// wait). Every robot starts at once, and at the deadline it had heard
    /// almost none of its neighbours (median 0 of about 10 at N = 75): the
    /// cell came out as big as the arena, its far Delaunay neighbours
    /// widened the next tick's watch (2.5 to 3.8 new subscriptions per
    /// robot at tick 1 at N = 100), and the swarm spent its next ticks
    /// narrowing again (docs/bench-log.md, "The real-time start"). The
    /// world's start ticks wait for every command (at most half a second),
    /// so the wait costs no late tick; a robot joining a run under way
    /// loses at most its first tick.
    pub first_cell_patience: Duration,
    /// Ticks of comfortable slack before the watched radius shrinks (2 to
    /// 40).
    pub shrink_after: u32,
    /// Real time: ticks in a row with an uncertified cell before the
    /// watched radius grows (1 to 8).
    pub grow_after: u32,
    /// The watched radius to start with, in mean robot spacings (1 to 4).
    /// An interior Voronoi cell needs about 1.4 (times [`Tuning::grow`]); a
    /// robot narrows it at its first certified cell. A wider start costs at
    /// once: at 3.2 spacings the first ticks of a 100-robot swarm brought
    /// each robot several times the positions it needs, with their keys
    /// still to declare, and ran late.
    pub start_radius: f64,
    /// Grow the watch to this multiple of the radius the certificate asks
    /// for (1.02 to 1.5).
    pub grow: f64,
    /// Shrink once the radius exceeds this multiple of what is asked (more
    /// than [`Tuning::shrink_to`]; 1.1 to 2) ...
    pub shrink_above: f64,
    /// ... to this multiple of it (at least [`Tuning::grow`]; 1.02 to 1.6).
    pub shrink_to: f64,
    /// Lockstep: each widening round grows the radius by at least this
    /// factor (1.05 to 2).
    pub lockstep_growth: f64,
    /// Subscriptions dropped per watch update at most (1 to 16). Dropping
    /// one costs the router more than the positions it still brings: when
    /// all 100 robots of a swarm narrowed their watch on the same tick,
    /// each dropping dozens of cells, no tick was on time for several
    /// ticks.
    pub unsubscribe_per_update: usize,
    /// A robot moving its watch keeps its last cell's Delaunay neighbours
    /// in it, out to this many times their distance (1 to 1.5; they move
    /// too, within a tick). Fault seeds 7283 and 9706: an uncertified robot
    /// moving away let go of a neighbour's cell before its watch grew, and
    /// computed the next tick with that neighbour's old position.
    pub keep_neighbours: f64,
}

impl Default for Tuning {
    fn default() -> Self {
        Self {
            stale_ticks: 3,
            query_timeout: Duration::from_millis(500),
            world_timeout: Duration::from_secs(1),
            hello_period: Duration::from_millis(200),
            recheck: Duration::from_millis(25),
            complete_timeout: Duration::from_secs(2),
            claim_timeout: Duration::from_secs(120),
            claim_query_timeout: Duration::from_secs(1),
            claim_retry: Duration::from_millis(250),
            first_cell_patience: Duration::from_millis(200),
            shrink_after: 10,
            grow_after: 3,
            start_radius: 2.0,
            grow: 1.1,
            shrink_above: 1.3,
            shrink_to: 1.15,
            lockstep_growth: 1.25,
            unsubscribe_per_update: 4,
            keep_neighbours: 1.1,
        }
    }
}

/// A range of a tuning field, as [`Tuning::RANGES`] lists them.
#[derive(Debug, Clone, PartialEq)]
pub enum Range {
    /// Whole numbers.
    Count(RangeInclusive<u64>),
    /// Seconds.
    Seconds(RangeInclusive<f64>),
    /// A factor or a length in spacings.
    Real(RangeInclusive<f64>),
}

impl Tuning {
    /// Every field's range, by name: the ones the documentation above
    /// gives, in which the fault simulator varies them.
    pub const RANGES: &'static [(&'static str, Range)] = &[
        ("stale_ticks", Range::Count(3..=5)),
        ("query_timeout", Range::Seconds(0.2..=1.0)),
        ("world_timeout", Range::Seconds(0.7..=2.0)),
        ("hello_period", Range::Seconds(0.05..=0.5)),
        ("recheck", Range::Seconds(0.01..=0.1)),
        ("complete_timeout", Range::Seconds(0.5..=4.0)),
        ("claim_timeout", Range::Seconds(1.0..=600.0)),
        ("claim_query_timeout", Range::Seconds(0.1..=5.0)),
        ("claim_retry", Range::Seconds(0.05..=2.0)),
        ("first_cell_patience", Range::Seconds(0.0..=0.4)),
        ("shrink_after", Range::Count(2..=40)),
        ("grow_after", Range::Count(1..=8)),
        ("start_radius", Range::Real(1.0..=4.0)),
        ("grow", Range::Real(1.02..=1.5)),
        ("shrink_above", Range::Real(1.1..=2.0)),
        ("shrink_to", Range::Real(1.02..=1.6)),
        ("lockstep_growth", Range::Real(1.05..=2.0)),
        ("unsubscribe_per_update", Range::Count(1..=16)),
        ("keep_neighbours", Range::Real(1.0..=1.5)),
    ];

    /// How far ahead of the robot's own a pose may be, in time: poses lost
    /// on the way or missed while the robot was stopped, short of the
    /// world's watchdog (after which the robot starts afresh anyway).
    pub fn pose_jump(&self) -> Duration {
        self.world_timeout.saturating_mul(2)
    }

    /// Whether every field is within its range, and the fields that depend
    /// on each other agree (the watch shrinks to no less than it grows to,
    /// and only from above).
    ///
    /// # Errors
    /// One line naming the first field out of range, its value and the
    /// range.
    pub fn validate(&self) -> Result<(), String> {
        for (name, range) in Self::RANGES {
            let ok = match (range, self.field(name)) {
                (Range::Count(r), v) => r.contains(&(v as u64)) && v.fract() == 0.0,
                (Range::Seconds(r) | Range::Real(r), v) => r.contains(&v),
            };
            if !ok {
                return Err(format!(
                    "tuning {name} = {}: expected {range:?}",
                    self.field(name)
                ));
            }
        }
        if self.shrink_to < self.grow || self.shrink_above <= self.shrink_to {
            return Err(format!(
                "tuning: expected grow ({}) <= shrink_to ({}) < shrink_above ({})",
                self.grow, self.shrink_to, self.shrink_above
            ));
        }
        Ok(())
    }

    /// A field by name, as a number (seconds for durations).
    pub fn field(&self, name: &str) -> f64 {
        match name {
            "stale_ticks" => self.stale_ticks as f64,
            "query_timeout" => self.query_timeout.as_secs_f64(),
            "world_timeout" => self.world_timeout.as_secs_f64(),
            "hello_period" => self.hello_period.as_secs_f64(),
            "recheck" => self.recheck.as_secs_f64(),
            "complete_timeout" => self.complete_timeout.as_secs_f64(),
            "claim_timeout" => self.claim_timeout.as_secs_f64(),
            "claim_query_timeout" => self.claim_query_timeout.as_secs_f64(),
            "claim_retry" => self.claim_retry.as_secs_f64(),
            "first_cell_patience" => self.first_cell_patience.as_secs_f64(),
            "shrink_after" => f64::from(self.shrink_after),
            "grow_after" => f64::from(self.grow_after),
            "start_radius" => self.start_radius,
            "grow" => self.grow,
            "shrink_above" => self.shrink_above,
            "shrink_to" => self.shrink_to,
            "lockstep_growth" => self.lockstep_growth,
            "unsubscribe_per_update" => self.unsubscribe_per_update as f64,
            "keep_neighbours" => self.keep_neighbours,
            _ => f64::NAN,
        }
    }

    /// Sets a field by name from a number (seconds for durations; counts
    /// rounded); returns whether the name is a field's.
    pub fn set_field(&mut self, name: &str, v: f64) -> bool {
        let secs = || Duration::try_from_secs_f64(v.max(0.0)).unwrap_or(Duration::MAX);
        let count = || v.round().max(0.0);
        match name {
            "stale_ticks" => self.stale_ticks = count() as u64,
            "query_timeout" => self.query_timeout = secs(),
            "world_timeout" => self.world_timeout = secs(),
            "hello_period" => self.hello_period = secs(),
            "recheck" => self.recheck = secs(),
            "complete_timeout" => self.complete_timeout = secs(),
            "claim_timeout" => self.claim_timeout = secs(),
            "claim_query_timeout" => self.claim_query_timeout = secs(),
            "claim_retry" => self.claim_retry = secs(),
            "first_cell_patience" => self.first_cell_patience = secs(),
            "shrink_after" => self.shrink_after = count() as u32,
            "grow_after" => self.grow_after = count() as u32,
            "start_radius" => self.start_radius = v,
            "grow" => self.grow = v,
            "shrink_above" => self.shrink_above = v,
            "shrink_to" => self.shrink_to = v,
            "lockstep_growth" => self.lockstep_growth = v,
            "unsubscribe_per_update" => self.unsubscribe_per_update = count() as usize,
            "keep_neighbours" => self.keep_neighbours = v,
            _ => return false,
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_within_their_ranges_and_every_range_names_a_field() {
        let t = Tuning::default();
        assert_eq!(t.validate(), Ok(()));
        for (name, _) in Tuning::RANGES {
            let mut u = t;
            assert!(u.set_field(name, t.field(name)), "{name}");
            assert_eq!(u, t, "{name} round-trips");
        }
        assert!(!t.clone().set_field("no_such_field", 1.0));
    }

    #[test]
    fn a_value_out_of_its_range_is_named() {
        let mut t = Tuning::default();
        t.set_field("stale_ticks", 2.0);
        assert!(t.validate().unwrap_err().contains("stale_ticks"));
        let t = Tuning {
            shrink_to: 1.05, // below grow (1.1)
            ..Tuning::default()
        };
        assert!(t.validate().unwrap_err().contains("shrink_to"));
        let t = Tuning {
            world_timeout: Duration::from_secs(5),
            ..Tuning::default()
        };
        assert!(t.validate().unwrap_err().contains("world_timeout"));
    }
}
