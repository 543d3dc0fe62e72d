//! The members' commands: each one's latest, and how many of the tick
//! under way's members have answered it.

use std::collections::BTreeMap;

use coverage_wire::CommandMsg;

/// The commands the world holds.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Answers {
    /// Each member's latest command.
    latest: BTreeMap<u32, CommandMsg>,
    /// The members of the tick under way, as it began.
    tick_ids: Vec<u32>,
    /// How many members have answered the tick the world waits for.
    count: usize,
}

impl Answers {
    /// A tick begins with these members.
    pub fn begin(&mut self, ids: Vec<u32>) {
        self.tick_ids = ids;
        self.count = 0;
    }

    /// A member's command, taken if newer than its last; counted as an
    /// answer when it is for `awaited`, the tick the world waits for.
    /// Returns whether it was taken.
    pub fn take(&mut self, c: &CommandMsg, awaited: Option<u64>) -> bool {
        let newer = self.latest.get(&c.id).is_none_or(|old| c.tick > old.tick);
        if newer {
            // Newer than the member's last: its first answer of the tick.
            if awaited == Some(c.tick) {
                self.count += 1;
            }
            self.latest.insert(c.id, c.clone());
        }
        newer
    }

    /// Member `id` is lost: its answer no longer counts, and back, it
    /// starts afresh (its old command, and the neighbours it listed, must
    /// not stand for the new one).
    pub fn forget(&mut self, id: u32, awaited: Option<u64>) {
        if let Some(c) = self.latest.remove(&id) {
            if awaited == Some(c.tick) {
                self.count -= 1;
            }
        }
    }

    /// Whether all of `members` answered the tick the world waits for (the
    /// answers are counted as they come, so this is O(1)).
    pub fn all_in(&self, members: usize) -> bool {
        self.count == members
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

    #[test]
    fn answers_are_counted_once_per_member_and_forgotten_with_it() {
        let mut a = Answers::default();
        a.begin(vec![0, 1]);
        assert!(a.take(&CommandMsg::velocity(0, 4, [0.0, 0.0]), Some(4)));
        assert!(
            !a.take(&CommandMsg::velocity(0, 4, [1.0, 0.0]), Some(4)),
            "a repeat"
        );
        assert!(!a.all_in(2));
        assert!(a.take(&CommandMsg::velocity(1, 4, [0.0, 0.0]), Some(4)));
        assert!(a.all_in(2));
        a.forget(1, Some(4));
        assert!(a.all_in(1) && a.get(1).is_none());
        let mut b = Answers::default();
        b.begin(vec![0]);
        assert!(
            b.take(&CommandMsg::velocity(0, 3, [0.0, 0.0]), Some(4)),
            "newer"
        );
        assert!(!b.all_in(1), "not for the tick awaited");
    }
}
