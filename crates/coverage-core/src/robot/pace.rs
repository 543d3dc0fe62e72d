//! How a robot paces a tick: the two policies, lockstep
//! ([`super::lockstep::Lockstep`]) and real time
//! ([`super::realtime::Realtime`]), behind one trait. The world's clock says
//! which one the swarm follows; the robot asks its policy the questions
//! whose answers differ ("may I compute now, or wait until t, or fetch
//! these cells first?", "does this neighbour's position still count?") and
//! never asks which policy it is.

use std::time::Duration;

use coverage_geometry::Vec2;
use coverage_wire::{CellKey, ClockMsg, PositionMsg};

use super::lockstep::Lockstep;
use super::neighbourhood::{Counted, Neighbourhood};
use super::realtime::Realtime;
use super::Tuning;
use crate::time::Time;

/// What the policy sees of the robot when it decides.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Look<'a> {
    /// Now.
    pub now: Time,
    /// The robot's neighbourhood.
    pub hood: &'a Neighbourhood,
    /// When the pose of the tick under way arrived.
    pub arrived: Option<Time>,
    /// Whether queries of cells for the tick are still out.
    pub fetching: bool,
    /// Whether the stage's timer is set.
    pub timer_set: bool,
}

/// What the robot does next with the tick it is gathering.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Go {
    /// Compute the cell now, certified out to `radius` (`None`: the watch's
    /// radius); `short` watched cells still lack robots the counts
    /// announced (the robot says so).
    Compute {
        /// The radius the cell is certified against.
        radius: Option<f64>,
        /// Watched cells still short of their count.
        short: usize,
    },
    /// Look again at this time.
    WaitUntil(Time),
    /// Ask the robots of these cells for their positions.
    Fetch(Vec<CellKey>),
    /// Nothing now.
    Stay,
}

impl Go {
    /// Compute with the watch's radius, nothing missing.
    pub const COMPUTE: Go = Go::Compute {
        radius: None,
        short: 0,
    };
}

/// What to do with a cell that is not certified out to where it must be.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Short {
    /// Go on with the cell as it is; the watch's radius becomes this from
    /// the next tick on.
    Accept(f64),
    /// Wait for more positions until then (each may certify it).
    WaitUntil(Time),
    /// Fetch these farther cells first, then compute again.
    Widen(Vec<CellKey>),
    /// Compute again with this radius now.
    Retry(f64),
}

/// The questions a robot asks of how it paces a tick.
pub(crate) trait Pace: std::fmt::Debug + Send + Sync {
    /// The policy's name, as the world's clocks name it: `lockstep` or
    /// `realtime`.
    fn name(&self) -> &'static str;

    /// Whether the world's clock `c` asks for this policy.
    fn fits(&self, c: &ClockMsg) -> bool;

    /// Whether a neighbour's message of tick `sent` counts at `tick`.
    fn fresh(&self, sent: u64, tick: u64) -> bool;

    /// Whether robot `id` puts its position of tick `k` on the network.
    fn publishes(&self, id: u32, k: u64) -> bool;

    /// Where the robot's own cell is built around at `tick` when not where
    /// it stands: the position it last put, `published`, which its
    /// neighbours build their cells with.
    fn agreed_site(&self, published: Option<&PositionMsg>, tick: u64) -> Option<Vec2>;

    /// Whether the watchdog on the world waits while a tick is `busy`
    /// (under way).
    fn holds_watchdog(&self, busy: bool) -> bool;

    /// Whether the tick's cell may be reported certified: nobody the tick's
    /// counts announced is missing.
    fn complete(&self) -> bool;

    /// Whether the world waits for the robot's command of tick `k` before
    /// it sends another tick (lockstep, with `k`'s counts in: the wait for
    /// positions then ends within its timeout), so that a later pose meant
    /// now is forged or the world gave up on it.
    fn waits_for_command(&self, k: u64) -> bool;

    /// The world was lost: the next tick the robot computes is a first one.
    fn world_lost(&mut self);

    /// The policy takes over from the other one while the robot gathers a
    /// tick whose pose `arrived` and no timer is set; returns when to look
    /// again, if it must.
    fn took_over(&mut self, arrived: Option<Time>) -> Option<Time>;

    /// A clock of the world's, `current` if it is of the robot's tick (or a
    /// little ahead); returns whether it brought the tick's counts, and a
    /// refusal to count (a clock that conflicts with one already held).
    fn clock(&mut self, c: &ClockMsg, current: bool) -> (bool, Option<crate::io::Rejection>);

    /// A position of the tick under way was counted.
    fn heard(&mut self, counted: Counted, hood: &Neighbourhood);

    /// What the robot holds of the tick changed (the watch moved, the
    /// tick's positions were counted again): what is missing must be
    /// counted again.
    fn recount(&mut self);

    /// The pose of tick `k` was taken: the robot gathers its neighbours.
    fn begin(&mut self, k: u64, look: &Look<'_>) -> Go;

    /// A neighbour's position came while the robot gathers tick `k`.
    fn position(&mut self, k: u64, look: &Look<'_>) -> Go;

    /// A position the robot fetched came while it gathers tick `k`.
    fn fetched_position(&mut self, k: u64, look: &Look<'_>) -> Go;

    /// The tick's counts came while the robot gathers tick `k`.
    fn counts(&mut self, k: u64, look: &Look<'_>) -> Go;

    /// The stage's timer fired while the robot gathers tick `k`.
    fn due(&mut self, k: u64, look: &Look<'_>) -> Go;

    /// Every query of cells for tick `k` is answered.
    fn fetched(&mut self, k: u64, look: &Look<'_>) -> Go;

    /// The cell of tick `k` at `radius` is not certified out to `floor`
    /// (the safety barriers' reach), or its certificate `asks` for more:
    /// what now, for a robot whose site is `site`.
    fn short(
        &mut self,
        k: u64,
        radius: f64,
        asks: f64,
        floor: f64,
        site: Vec2,
        look: &Look<'_>,
    ) -> Short;

    /// The cell of tick `k` is certified.
    fn certified(&mut self, k: u64);

    /// The second exchange (`w`s, terms) begins at `now`: when to look again.
    fn exchange(&mut self, now: Time) -> Time;

    /// Whether the exchange ends as soon as every neighbour's part is in.
    fn exchange_ends_when_heard(&self) -> bool;

    /// The exchange's timer fired at `now` (`all_in`: every neighbour's
    /// part is in): when to look again, or `None` to command now.
    fn exchange_due(&self, now: Time, all_in: bool) -> Option<Time>;
}

/// What a policy is made with.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PaceConfig {
    /// The robot's tuning.
    pub tuning: Tuning,
    /// Real time: how long after its pose the robot waits for its
    /// neighbours.
    pub wait: Duration,
    /// Real time: the robot's position every this many ticks.
    pub every: u64,
    /// A planted bug: a neighbour's position never goes stale.
    pub never_forget: bool,
}

/// The policy the world's clock `c` asks for (`None`: lockstep, the
/// cautious one, which waits for everyone, until a clock says otherwise).
pub(crate) fn pace_for(c: Option<&ClockMsg>, config: PaceConfig) -> Box<dyn Pace> {
    match c {
        Some(c) if !c.lockstep => Box::new(Realtime::new(config)),
        _ => Box::new(Lockstep::new(config.tuning)),
    }
}
