//! Gathering a tick: neighbours' positions and `w`s, the world's clock (its
//! members and, in lockstep, its counts), fetching cells, and carrying out
//! what the pacing policy decides.

use coverage_laws::Heard;
use std::sync::Arc;

use coverage_wire::{CellKey, ClockMsg, Message, Pattern, Phase, PositionMsg};

use super::pace::Go;
use super::plausible::{self, SharedClock, AHEAD_TICKS};
use super::queries::Pending;
use super::robot::{Robot, Stage};
use super::{Ctx, RobotNotice};
use crate::io::{Net, Rejection};

impl Robot {
    /// Keeps a neighbour's position if the neighbourhood takes it (what is
    /// refused is counted); returns whether it did.
    pub(super) fn take_position(&mut self, cx: &mut Ctx<'_>, m: &PositionMsg) -> bool {
        let stale = self.tuning.stale_ticks;
        match self
            .hood
            .take_position(m, self.judging_tick(), self.tick(), stale)
        {
            Ok(counted) => {
                if let Some(c) = counted {
                    self.pace.heard(c, &self.hood);
                }
                true
            }
            Err(why) => {
                cx.reject(why);
                false
            }
        }
    }

    /// What a new position (or one the robot `fetched`) may let it do now.
    pub(super) fn after_position(&mut self, cx: &mut Ctx<'_>, fetched: bool) {
        let Stage::Gathering(k) = self.stage else {
            return;
        };
        let go = self.ask(cx.now, k, |pace, look| {
            if fetched {
                pace.fetched_position(k, look)
            } else {
                pace.position(k, look)
            }
        });
        self.go(cx, k, go);
    }

    /// A neighbour's `w` (or its term for this robot), if the neighbourhood
    /// takes it.
    pub(super) fn take_w(&mut self, cx: &mut Ctx<'_>, tick: u64, h: Heard) {
        let stale = self.tuning.stale_ticks;
        if let Err(why) = self.hood.take_w(tick, h, self.judging_tick(), stale) {
            cx.reject(why);
            return;
        }
        if let Stage::Exchanging(k) = self.stage {
            if self.pace.exchange_ends_when_heard() && self.all_w(k) {
                self.finish(cx, k);
            }
        }
    }

    /// Whether every Delaunay neighbour's part of tick `tick` is in.
    pub(super) fn all_w(&self, tick: u64) -> bool {
        self.brain
            .integrals()
            .dg_dx_neighbors
            .iter()
            .all(|(j, _)| self.hood.w(*j).is_some_and(|w| w.0 == tick))
    }

    /// A clock `c` (`shared`: the message as it came, so that in-process
    /// robots share one copy of its members).
    pub(super) fn on_clock(
        &mut self,
        cx: &mut Ctx<'_>,
        c: &ClockMsg,
        shared: Option<Arc<Message>>,
    ) -> Option<()> {
        let own = self.tick();
        let jump = self.fixed.max_pose_jump;
        if c.phase == Phase::Finished {
            // A forged `Finished` must not stop a running swarm: honoured
            // at the run's end, or once the world is gone.
            if plausible::finish_now(own, c.tick, self.fixed.steps, jump) || self.world.is_gone() {
                return Some(());
            }
            cx.reject(Rejection::EarlyFinish);
            self.world.hold_finish();
            return None;
        }
        if !plausible::clock_tick(own, c.tick, jump, self.tuning.stale_ticks) {
            cx.reject(if own.is_some_and(|t| c.tick > t) {
                Rejection::FutureTick
            } else {
                Rejection::StaleTick
            });
            return None;
        }
        if !self.pace.fits(c) && self.pose.is_some() && self.world.policy_settled() {
            // A world keeps its clock, and a new one is met only after the
            // old one is lost: once the robot follows a world (its policy
            // settled, [`super::world_link::WorldLink::policy_settled`]),
            // one of the other policy is forged (it would make a real-time
            // robot wait for lockstep's counts, or the reverse). Until then
            // the next genuine clock sets the policy again.
            cx.reject(Rejection::ConflictingClock);
            return None;
        }
        self.heard_world(cx.now);
        if !self.pace.fits(c) {
            // The world's clock says the other policy: it takes over,
            // afresh.
            self.pace = self.pace_for(Some(c));
            let gathering =
                matches!(self.stage, Stage::Gathering(_)) && self.timers.stage().is_none();
            let arrived = self.pose.map(|(_, at)| at).filter(|_| gathering);
            if let Some(t) = self.pace.took_over(arrived) {
                self.timers.set_stage(Some(t));
            }
        }
        self.world.took_policy(c.lockstep, self.pose.is_some());
        // Counts older than the robot's pose are stale, and no genuine
        // count runs further ahead than a neighbour's position.
        let current = own.is_none_or(|t| c.tick >= t && c.tick <= t.saturating_add(AHEAD_TICKS));
        // A clock past the robot's pose that does not name it: the world
        // dropped it (it fell silent), and it asks to take part again.
        if current
            && c.phase == Phase::Poses
            && own.is_some_and(|t| c.tick > t)
            && !c.is_member(self.id)
            && self.timers.may_hello(cx.now)
        {
            self.hello(cx);
        }
        if current && matches!(c.phase, Phase::Poses | Phase::Recount) {
            let keep = self.keeps_stale();
            let clock = shared
                .and_then(SharedClock::new)
                .or_else(|| SharedClock::new(Arc::new(Message::Clock(c.clone()))));
            if clock.is_some_and(|clock| self.hood.new_members(clock, keep)) {
                if let Some(tick) = self.tick() {
                    self.recount(tick);
                }
            }
        }
        let (changed, refused) = self.pace.clock(c, current);
        if let Some(why) = refused {
            cx.reject(why);
        }
        if changed {
            if let Stage::Gathering(k) = self.stage {
                let go = self.ask(cx.now, k, |pace, look| pace.counts(k, look));
                self.go(cx, k, go);
            }
        }
        if current && c.phase == Phase::Poses && c.is_member(self.id) {
            if let Some(p) = self.world.named(c.tick) {
                self.on_pose(cx, &p);
            }
        }
        if let Some(p) = self.world.took_clock(c.tick) {
            self.on_pose(cx, &p);
        }
        None
    }

    /// Counts the positions held of `tick` afresh.
    pub(super) fn recount(&mut self, tick: u64) {
        self.hood.recount(tick);
        self.pace.recount();
    }

    /// The stage's timer fired.
    pub(super) fn stage_due(&mut self, cx: &mut Ctx<'_>) {
        match self.stage {
            Stage::Gathering(k) => {
                let go = self.ask(cx.now, k, |pace, look| pace.due(k, look));
                self.go(cx, k, go);
            }
            Stage::Exchanging(k) => match self.pace.exchange_due(cx.now, self.all_w(k)) {
                Some(t) => self.timers.set_stage(Some(t)),
                None => self.finish(cx, k),
            },
            Stage::Idle | Stage::Syncing(_) => {}
        }
    }

    /// Every query of cells for the tick under way is answered.
    pub(super) fn fetched(&mut self, cx: &mut Ctx<'_>, tick: u64) {
        if self.stage == Stage::Gathering(tick) {
            let go = self.ask(cx.now, tick, |pace, look| pace.fetched(tick, look));
            self.go(cx, tick, go);
        }
    }

    /// Carries out what the policy decided for tick `k`.
    pub(super) fn go(&mut self, cx: &mut Ctx<'_>, k: u64, go: Go) {
        match go {
            Go::Compute { radius, short } => {
                if short > 0 {
                    cx.notice(RobotNotice::StillMissing {
                        tick: k,
                        cells: short,
                        after: self.tuning.complete_timeout,
                    });
                }
                self.timers.set_stage(None);
                let radius = radius.unwrap_or(self.hood.watch.radius);
                self.compute(cx, k, radius);
            }
            Go::WaitUntil(t) => self.timers.set_stage(Some(t)),
            Go::Fetch(cells) => self.fetch(cx, k, &cells),
            Go::Stay => {}
        }
    }

    /// Asks every robot in `cells` for its latest position.
    pub(super) fn fetch(&mut self, cx: &mut Ctx<'_>, tick: u64, cells: &[CellKey]) {
        for c in cells {
            let query = cx.query_id();
            self.queries.sent(query, Pending::Cells(tick));
            cx.net(Net::Query {
                query,
                target: Pattern::Cell(*c),
                timeout: self.tuning.query_timeout,
            });
        }
    }
}
