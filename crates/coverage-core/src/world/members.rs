//! Who takes part: hellos, liveliness, id claims, admission, commands in.

use coverage_dynamics::Pose;
use coverage_geometry::Vec2;
use coverage_wire::{ClaimMsg, DensityMsg, Message, Topic};

use super::{Failure, Member, Phase, WorldCore, WorldNotice, WorldOutput};

/// A granted id whose robot shows no liveliness token within this is given
/// back (a robot declares its token within a second of its claim).
pub(super) const CLAIM_TTL: std::time::Duration = std::time::Duration::from_secs(10);
/// Claims outstanding at most: past this a claim gets no answer (the robot
/// asks again) until older ones are taken up or expire.
pub(super) const MAX_PENDING_CLAIMS: usize = 1024;
/// Robots alive or said hello that the world keeps track of at most: the
/// largest scenario's robots twice over (a flood of ids goes no further).
const MAX_WAITING: usize = 2 * coverage_scenario::MAX_ROBOTS;
/// A robot placed by the world starts on a point of this many by this many
/// over the arena.
const FREE_SPOT_GRID: usize = 32;
use crate::io::{Net, QueryId, Rejection};
use crate::time::Time;

impl WorldCore {
    pub(super) fn on_message(
        &mut self,
        now: Time,
        topic: Topic,
        message: &Message,
        out: &mut Vec<WorldOutput>,
    ) {
        if !message.fits(&topic) {
            *self.rejected.entry(Rejection::WrongKey).or_default() += 1;
            return;
        }
        match message {
            Message::Command(c) => {
                if !self.members.contains_key(&c.id) {
                    return;
                }
                // A command for a tick whose poses are not out yet is
                // forged or corrupt: taken, it would shadow every genuine
                // one after it.
                if self.published().is_none_or(|k| c.tick > k) {
                    *self.rejected.entry(Rejection::FutureTick).or_default() += 1;
                    return;
                }
                let newer = self.commands.get(&c.id).is_none_or(|old| c.tick > old.tick);
                if !newer {
                    return;
                }
                if let super::Clocking::Realtime(rt) = &mut self.clocking {
                    rt.arrivals.insert(c.tick, now);
                }
                self.commands.insert(c.id, c.clone());
                if let Phase::Awaiting { tick, .. } = self.phase {
                    // Newer than the member's last: its first answer of the tick.
                    if c.tick == tick {
                        self.answers += 1;
                    }
                    if self.answered(tick) {
                        self.tick_answered(now, tick, out);
                    }
                }
            }
            Message::Hello(h) => {
                // Hellos of ids with no token yet wait, but not without end.
                let room = self.hellos.len() < MAX_WAITING || self.hellos.contains_key(&h.id);
                if !room {
                    *self.rejected.entry(Rejection::TooMany).or_default() += 1;
                    return;
                }
                // A pose outside the arena is no place to start.
                let arena = self.scenario.rect();
                let mut h = *h;
                h.pose = h
                    .pose
                    .filter(|p| arena.contains(Vec2::new(p[0], p[1]), 0.0));
                self.hellos.insert(h.id, h);
                self.try_start(now, out);
            }
            Message::Edit(e) => {
                if self.pending_edit.is_some() {
                    out.push(WorldOutput::Notice(WorldNotice::EditReplaced));
                }
                self.pending_edit = Some(e.clone());
            }
            _ => *self.rejected.entry(Rejection::WrongKey).or_default() += 1,
        }
    }

    pub(super) fn on_token(
        &mut self,
        now: Time,
        topic: Topic,
        alive: bool,
        out: &mut Vec<WorldOutput>,
    ) {
        let Topic::Alive(id) = topic else {
            return;
        };
        if alive {
            if self.alive.len() >= MAX_WAITING && !self.members.contains_key(&id) {
                *self.rejected.entry(Rejection::TooMany).or_default() += 1;
                return;
            }
            self.alive.insert(id);
            self.try_start(now, out);
            return;
        }
        self.alive.remove(&id);
        // Its id is free again (a restarted robot may claim it back); back,
        // it says hello again.
        self.claimed.remove(&id);
        self.hellos.remove(&id);
        if self.members.remove(&id).is_some() {
            if let Phase::Awaiting { tick, .. } = self.phase {
                if self.commands.get(&id).is_some_and(|c| c.tick == tick) {
                    self.answers -= 1;
                }
            }
            // Back, it starts afresh: its old command (and the neighbours
            // it listed) must not stand for the new one.
            self.commands.remove(&id);
            self.failures.push(Failure {
                id,
                killed_at: self.run_time,
                j_before: self.last_j,
                detected_at: None,
            });
            out.push(WorldOutput::Notice(WorldNotice::Gone(id)));
            // Nobody waits for a lost robot. In lockstep its neighbours, who
            // may be waiting for its position, get the tick's counts again
            // without it.
            if let Phase::Awaiting { tick, .. } = self.phase {
                if self.answered(tick) {
                    self.tick_answered(now, tick, out);
                } else if self.is_lockstep() {
                    self.recount(tick, out);
                }
            }
        }
    }

    pub(super) fn on_query(
        &mut self,
        now: Time,
        query: QueryId,
        topic: Topic,
        out: &mut Vec<WorldOutput>,
    ) {
        match topic {
            Topic::Claim => {
                // A claim whose robot never showed up is given back.
                let alive = &self.alive;
                self.claimed
                    .retain(|id, at| alive.contains(id) || now.since(*at) < CLAIM_TTL);
                if self.claimed.len() < MAX_PENDING_CLAIMS {
                    let id = self.free_id();
                    self.claimed.insert(id, now);
                    out.push(WorldOutput::Net(Net::Reply {
                        query,
                        topic: Topic::Claim,
                        message: Message::Claim(ClaimMsg::new(id)),
                    }));
                    out.push(WorldOutput::Notice(WorldNotice::Granted(id)));
                }
            }
            Topic::Density => {
                // The state, not the history: the last update over by the
                // time last observed (never later than the asker's tick)
                // and what follows it.
                for u in self.scenario.density.needed_from(self.run_time) {
                    out.push(WorldOutput::Net(Net::Reply {
                        query,
                        topic: Topic::Density,
                        message: Message::Density(DensityMsg::from(u)),
                    }));
                }
            }
            _ => {}
        }
        out.push(WorldOutput::Net(Net::ReplyEnd(query)));
    }

    /// The lowest id nobody holds, was granted, or announced itself with:
    /// the scenario's poses are used in order, and no id is granted twice.
    fn free_id(&self) -> u32 {
        (0..=u32::MAX)
            .find(|id| {
                !self.claimed.contains_key(id)
                    && !self.alive.contains(id)
                    && !self.members.contains_key(id)
                    && !self.hellos.contains_key(id)
            })
            .unwrap_or(u32::MAX)
    }

    /// Robots that are alive and said hello but are not members yet join
    /// (from this tick), at their own pose or their scenario pose.
    pub(super) fn admit(&mut self, tick: u64, out: &mut Vec<WorldOutput>) {
        let ready: Vec<u32> = self.ready().collect();
        for id in ready {
            let pose = self.hellos[&id]
                .pose
                .or_else(|| self.scenario.robots.initial.get(id as usize).copied())
                .unwrap_or_else(|| self.free_spot());
            if tick > 0 {
                out.push(WorldOutput::Notice(WorldNotice::Joined { id, tick }));
            }
            // A robot back before every survivor dropped it: its failure is
            // over (the survivors now list a robot that is there).
            let t = tick as f64 * self.scenario.time.dt;
            for f in self
                .failures
                .iter_mut()
                .filter(|f| f.id == id && f.detected_at.is_none())
            {
                f.detected_at = Some(t);
            }
            self.members.insert(
                id,
                Member {
                    pose: Pose::from_array(pose),
                    joined_at: tick,
                },
            );
        }
    }

    /// Where a robot that brings no pose and has none in the scenario
    /// starts: the point of a fixed grid over the arena farthest from
    /// every member (ties to the first, row by row), so that robots
    /// admitted together never share a spot.
    fn free_spot(&self) -> [f64; 3] {
        let r = self.scenario.rect();
        let taken: Vec<Vec2> = self
            .members
            .values()
            .map(|m| Vec2::new(m.pose.x, m.pose.y))
            .collect();
        if taken.is_empty() {
            let c = r.center();
            return [c.x, c.y, 0.0];
        }
        let mut best = (r.center(), f64::NEG_INFINITY);
        for i in 0..FREE_SPOT_GRID {
            for j in 0..FREE_SPOT_GRID {
                let f = |k: usize| (k as f64 + 0.5) / FREE_SPOT_GRID as f64;
                let p = Vec2::new(
                    r.min.x + f(j) * (r.max.x - r.min.x),
                    r.min.y + f(i) * (r.max.y - r.min.y),
                );
                let gap = taken
                    .iter()
                    .map(|q| (p - q).norm_squared())
                    .fold(f64::INFINITY, f64::min);
                if gap > best.1 {
                    best = (p, gap);
                }
            }
        }
        [best.0.x, best.0.y, 0.0]
    }

    /// Whether every member has answered `tick`, the tick under way (the
    /// answers are counted as they come, so this is O(1)).
    pub(super) fn answered(&self, tick: u64) -> bool {
        debug_assert_eq!(
            self.answers,
            self.members
                .keys()
                .filter(|id| self.commands.get(id).is_some_and(|c| c.tick == tick))
                .count()
        );
        self.answers == self.members.len()
    }
}
