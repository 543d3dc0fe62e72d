//! Who takes part: hellos, liveliness, id claims, admission, commands in.

use coverage_dynamics::Pose;
use coverage_wire::{ClaimMsg, DensityMsg, Message, Topic};

use super::{Failure, Member, Phase, WorldCore, WorldNotice, WorldOutput};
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
                        self.end_tick(now, tick, out);
                    }
                }
            }
            Message::Hello(h) => {
                self.hellos.insert(h.id, *h);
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
            self.alive.insert(id);
            self.try_start(now, out);
            return;
        }
        self.alive.remove(&id);
        if self.members.remove(&id).is_some() {
            if let Phase::Awaiting { tick, .. } = self.phase {
                if self.commands.get(&id).is_some_and(|c| c.tick == tick) {
                    self.answers -= 1;
                }
            }
            self.failures.push(Failure {
                id,
                killed_at: self.run_time,
                j_before: self.last_j,
                detected_at: None,
            });
            out.push(WorldOutput::Notice(WorldNotice::Gone(id)));
            // Lockstep: nobody waits for a lost robot. Its neighbours, who
            // may be waiting for its position, get the tick's counts again
            // without it.
            if let Phase::Awaiting { tick, .. } = self.phase {
                if self.answered(tick) {
                    self.end_tick(now, tick, out);
                } else {
                    self.recount(tick, out);
                }
            }
        }
    }

    pub(super) fn on_query(&mut self, query: QueryId, topic: Topic, out: &mut Vec<WorldOutput>) {
        match topic {
            Topic::Claim => {
                let id = self.free_id();
                self.claimed.insert(id);
                out.push(WorldOutput::Net(Net::Reply {
                    query,
                    topic: Topic::Claim,
                    message: Message::Claim(ClaimMsg::new(id)),
                }));
                out.push(WorldOutput::Notice(WorldNotice::Granted(id)));
            }
            Topic::Density => {
                for u in &self.scenario.density.updates {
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
                !self.claimed.contains(id)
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
                .unwrap_or_else(|| {
                    let c = self.scenario.rect().center();
                    [c.x, c.y, 0.0]
                });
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
