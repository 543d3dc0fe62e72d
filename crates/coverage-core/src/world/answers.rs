//! The members' commands: each one's latest, how many of the tick under
//! way's members have answered it, and who has stopped answering.
//!
//! A member earns its place by answering. One that misses a tick is
//! *silent*: where the clock waits for answers (lockstep) it is not waited
//! for again, nor counted among the robots its neighbours wait for, until
//! it answers a tick the world waits for; and one that has answered none of
//! the last [`MEMBER_TIMEOUT_TICKS`] ticks for [`MEMBER_TIMEOUT`] is
//! dropped, its liveliness token or not. A robot that hangs thus costs one
//! tick timeout, not one per tick; one that joins a run under way is
//! silent until its first command, so an id that holds a token and says
//! hello but never answers costs none.

use std::collections::{BTreeMap, BTreeSet};
use std::time::Duration;

use coverage_wire::CommandMsg;

use crate::time::Time;

/// A member that has sent no new command for this long ...
pub const MEMBER_TIMEOUT: Duration = Duration::from_secs(3);
/// ... while this many ticks went by is dropped (both: a world paused, or
/// a slow tick, drops nobody).
pub const MEMBER_TIMEOUT_TICKS: u64 = 30;

/// The commands the world holds.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Answers {
    /// Each member's latest command.
    latest: BTreeMap<u32, CommandMsg>,
    /// The members of the tick under way, as it began.
    tick_ids: Vec<u32>,
    /// How many members have answered the tick the world waits for.
    count: usize,
    /// Members that missed a tick and have not answered one awaited since.
    silent: BTreeSet<u32>,
    /// Of those, members that joined a run under way and have sent no
    /// command yet: the first, of any tick, earns their place.
    newcomers: BTreeSet<u32>,
    /// How many of the tick's members are waited for (not silent).
    waited: usize,
    /// When, and at which tick, each member last sent a new command (or
    /// joined).
    last_word: BTreeMap<u32, (Time, u64)>,
}

impl Answers {
    /// Tick `k` begins at `now` with these members.
    pub fn begin(&mut self, ids: Vec<u32>, k: u64, now: Time) {
        for id in &ids {
            self.last_word.entry(*id).or_insert((now, k));
        }
        self.waited = ids.iter().filter(|id| !self.silent.contains(id)).count();
        self.tick_ids = ids;
        self.count = 0;
    }

    /// A member's command at `now`, taken if newer than its last; counted
    /// as an answer when it is for `awaited`, the tick the world waits for
    /// (a silent member answering it is waited for again). Returns whether
    /// it was taken.
    pub fn take(&mut self, c: &CommandMsg, awaited: Option<u64>, now: Time) -> bool {
        let newer = self.latest.get(&c.id).is_none_or(|old| c.tick > old.tick);
        if newer && self.newcomers.remove(&c.id) {
            // A newcomer's first command, even one the world did not wait
            // for (it waits for its neighbours, who do not wait for it): it
            // is waited for from now on.
            if self.silent.remove(&c.id) && self.tick_ids.binary_search(&c.id).is_ok() {
                self.waited += 1;
            }
        }
        if newer {
            // Newer than the member's last: its first answer of the tick.
            if awaited == Some(c.tick) {
                if self.silent.remove(&c.id) && self.tick_ids.binary_search(&c.id).is_ok() {
                    self.waited += 1;
                }
                self.count += 1;
            }
            self.last_word.insert(c.id, (now, c.tick));
            self.latest.insert(c.id, c.clone());
        }
        newer
    }

    /// The tick `k` is over: its members without its command are silent.
    pub fn close(&mut self, k: u64) {
        for id in &self.tick_ids {
            if self.latest.get(id).is_none_or(|c| c.tick != k) {
                self.silent.insert(*id);
            }
        }
    }

    /// Member `id` joined a run under way: it is silent until it sends its
    /// first command (an id that holds a token and says hello but never
    /// answers costs no tick at all).
    pub fn newcomer(&mut self, id: u32) {
        self.silent.insert(id);
        self.newcomers.insert(id);
    }

    /// Whether member `id` is silent.
    pub fn is_silent(&self, id: u32) -> bool {
        self.silent.contains(&id)
    }

    /// The silent members that have sent nothing new for
    /// [`MEMBER_TIMEOUT`] and [`MEMBER_TIMEOUT_TICKS`], at `now` and tick
    /// `k`.
    pub fn timed_out(&self, now: Time, k: u64) -> Vec<u32> {
        self.silent
            .iter()
            .copied()
            .filter(|id| {
                self.last_word.get(id).is_some_and(|(at, tick)| {
                    now.since(*at) >= MEMBER_TIMEOUT
                        && k.saturating_sub(*tick) >= MEMBER_TIMEOUT_TICKS
                })
            })
            .collect()
    }

    /// Member `id` is lost: its answer no longer counts, and back, it
    /// starts afresh (its old command, and the neighbours it listed, must
    /// not stand for the new one).
    pub fn forget(&mut self, id: u32, awaited: Option<u64>) {
        self.newcomers.remove(&id);
        let waited = !self.silent.remove(&id) && self.tick_ids.binary_search(&id).is_ok();
        if let Some(c) = self.latest.remove(&id) {
            if awaited == Some(c.tick) {
                self.count -= 1;
            }
        }
        if waited && awaited.is_some() {
            self.waited -= 1;
        }
        self.last_word.remove(&id);
    }

    /// Whether every member waited for answered the tick the world waits
    /// for (the answers are counted as they come, so this is O(1)).
    pub fn all_in(&self) -> bool {
        self.count >= self.waited
    }

    /// Member `id`'s latest command.
    pub fn get(&self, id: u32) -> Option<&CommandMsg> {
        self.latest.get(&id)
    }

    /// Every member's latest command.
    pub fn latest(&self) -> &BTreeMap<u32, CommandMsg> {
        &self.latest
    }

    /// The members of the tick under way, as it began.
    pub fn tick_ids(&self) -> &[u32] {
        &self.tick_ids
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(s: f64) -> Time {
        Time::from_secs_f64(s)
    }

    #[test]
    fn answers_are_counted_once_per_member_and_forgotten_with_it() {
        let mut a = Answers::default();
        a.begin(vec![0, 1], 4, at(0.0));
        assert!(a.take(&CommandMsg::velocity(0, 4, [0.0, 0.0]), Some(4), at(0.1)));
        assert!(
            !a.take(&CommandMsg::velocity(0, 4, [1.0, 0.0]), Some(4), at(0.1)),
            "a repeat"
        );
        assert!(!a.all_in());
        assert!(a.take(&CommandMsg::velocity(1, 4, [0.0, 0.0]), Some(4), at(0.1)));
        assert!(a.all_in());
        a.forget(1, Some(4));
        assert!(a.all_in() && a.get(1).is_none());
        let mut b = Answers::default();
        b.begin(vec![0], 4, at(0.0));
        assert!(
            b.take(&CommandMsg::velocity(0, 3, [0.0, 0.0]), Some(4), at(0.1)),
            "newer"
        );
        assert!(!b.all_in(), "not for the tick awaited");
    }

    #[test]
    fn a_member_that_misses_a_tick_is_not_waited_for_until_it_answers_one() {
        let mut a = Answers::default();
        a.begin(vec![0, 1], 0, at(0.0));
        a.take(&CommandMsg::velocity(0, 0, [0.0, 0.0]), Some(0), at(0.1));
        assert!(!a.all_in(), "robot 1 is waited for on its first tick");
        a.close(0); // the tick timed out
        assert!(a.is_silent(1) && !a.is_silent(0));
        a.begin(vec![0, 1], 1, at(5.0));
        a.take(&CommandMsg::velocity(0, 1, [0.0, 0.0]), Some(1), at(5.1));
        assert!(a.all_in(), "the silent member is not waited for");
        // An answer of a tick gone by does not make it waited for again ...
        a.take(&CommandMsg::velocity(1, 0, [0.0, 0.0]), Some(1), at(5.2));
        assert!(a.is_silent(1));
        a.close(1);
        // ... one of the tick awaited does, and counts.
        a.begin(vec![0, 1], 2, at(5.3));
        a.take(&CommandMsg::velocity(1, 2, [0.0, 0.0]), Some(2), at(5.4));
        assert!(!a.is_silent(1) && !a.all_in());
        a.take(&CommandMsg::velocity(0, 2, [0.0, 0.0]), Some(2), at(5.4));
        assert!(a.all_in());
    }

    #[test]
    fn a_silent_member_times_out_after_both_the_time_and_the_ticks() {
        let mut a = Answers::default();
        a.begin(vec![0, 1], 0, at(0.0));
        a.take(&CommandMsg::velocity(0, 0, [0.0, 0.0]), Some(0), at(0.1));
        a.close(0);
        let t = MEMBER_TIMEOUT.as_secs_f64();
        assert!(a.timed_out(at(t + 1.0), 1).is_empty(), "a world paused");
        assert!(
            a.timed_out(at(0.5), MEMBER_TIMEOUT_TICKS).is_empty(),
            "fast ticks"
        );
        assert_eq!(a.timed_out(at(t), MEMBER_TIMEOUT_TICKS), vec![1]);
        a.forget(1, None);
        assert!(!a.is_silent(1) && a.timed_out(at(99.0), 999).is_empty());
    }
}
