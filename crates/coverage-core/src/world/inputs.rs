//! What arrives at the world: commands, hellos and edits, liveliness
//! tokens, and queries for an id or the density, each routed to the part it
//! concerns.

use coverage_wire::{ClaimMsg, DensityMsg, Message, Topic};

use super::clocking::Answered;
use super::{Phase, WorldCore, WorldNotice, WorldOutput};
use crate::io::{Net, QueryId, Rejection};
use crate::time::Time;

impl WorldCore {
    /// The tick whose answers the world waits for, if it does.
    pub(super) fn awaited(&self) -> Option<u64> {
        match self.phase {
            Phase::Awaiting { tick, .. } => Some(tick),
            _ => None,
        }
    }

    fn reject(&mut self, why: Rejection) {
        *self.rejected.entry(why).or_default() += 1;
    }

    pub(super) fn on_message(
        &mut self,
        now: Time,
        topic: Topic,
        message: &Message,
        out: &mut Vec<WorldOutput>,
    ) {
        if !message.fits(&topic) {
            self.reject(Rejection::WrongKey);
            return;
        }
        match message {
            Message::Command(c) => {
                if !self.membership.is_member(c.id) {
                    return;
                }
                // A command for a tick whose poses are not out yet is
                // forged or corrupt: taken, it would shadow every genuine
                // one after it.
                if self.published().is_none_or(|k| c.tick > k) {
                    self.reject(Rejection::FutureTick);
                    return;
                }
                let awaited = self.awaited();
                if !self.answers.take(c, awaited, now) {
                    return;
                }
                self.clock.command(c.tick, now);
                if let Some(tick) = awaited {
                    if self.answers.all_in() {
                        self.tick_answered(now, tick, out);
                    }
                }
            }
            Message::Hello(h) => {
                let arena = self.scenario.rect();
                match self.membership.hello(h, &arena) {
                    Ok(()) => self.try_start(now, out),
                    Err(why) => self.reject(why),
                }
            }
            Message::Edit(e) if self.edits_from_network => self.on_edit(e.clone(), out),
            Message::Edit(_) => self.reject(Rejection::EditWithoutAuthority),
            _ => self.reject(Rejection::WrongKey),
        }
    }

    /// An operator's edit to schedule (the newest replaces one waiting).
    pub(super) fn on_edit(&mut self, e: coverage_wire::EditMsg, out: &mut Vec<WorldOutput>) {
        if self.pending_edit.is_some() {
            out.push(WorldOutput::Notice(WorldNotice::EditReplaced));
        }
        self.pending_edit = Some(e);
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
            match self.membership.came(id) {
                Ok(()) => self.try_start(now, out),
                Err(why) => self.reject(why),
            }
            return;
        }
        let was_alive = self.membership.is_alive(id);
        if !self.membership.went(id) {
            if was_alive
                && matches!(self.phase, Phase::Starting(_))
                && self.expect > 1
                && self.gone_before_start.insert(id)
            {
                // A robot seen alive and gone before the start is not
                // waited for: back, it joins the run under way. Its id is
                // known (`Membership::came`), so the set stays bounded.
                self.expect -= 1;
                self.try_start(now, out);
            }
            return;
        }
        let awaited = self.awaited();
        self.answers.forget(id, awaited);
        self.failures.lost(id, self.run_time);
        out.push(WorldOutput::Notice(WorldNotice::Gone(id)));
        // Nobody waits for a lost robot; its neighbours, who may be
        // waiting for its position, may get the tick's counts again
        // without it.
        if let Some(tick) = awaited {
            if self.answers.all_in() {
                self.tick_answered(now, tick, out);
            } else if self.clock.recounts_on_loss() {
                self.recount(tick, out);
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
                if let Some(id) = self.membership.claim(now) {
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
                // time of the tick last begun (never later than the
                // asker's) and what follows it.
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

    /// Every member answered tick `k` the world waits on, or its time is
    /// up: the clock says whether its commands are applied now (then the
    /// next tick begins when it says), or the next tick begins at a time
    /// and applies them.
    pub(super) fn tick_answered(&mut self, now: Time, k: u64, out: &mut Vec<WorldOutput>) {
        match self.clock.answered(k, now) {
            Answered::Step => {
                self.step(now, k, out);
                let at = self.clock.next_at(k + 1, now);
                self.phase = Phase::Before { tick: k + 1, at };
            }
            Answered::NextAt(at) => self.phase = Phase::Before { tick: k + 1, at },
        }
    }
}
