//! The exact keys of the robots a link hears in its watched cells: noted by
//! the subscriptions' callbacks, declared to the session once a tick by the
//! driver's loop, so that Zenoh matches each sample by key id rather than
//! by string, and undeclared when a sender goes quiet or leaves.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use coverage_wire::CellKey;
use zenoh::key_expr::KeyExpr;

/// A sender's key not heard for this many ticks is undeclared.
pub(crate) const FORGET_AFTER: u64 = 30;
/// Senders' keys declared per tick at most: a robot meets a handful of new
/// neighbours per tick and a whole neighbourhood (a few dozen) at its start;
/// a flood of forged ids must not make it declare thousands (each costs
/// the router a round of work for every watcher).
pub(crate) const DECLARE_PER_TICK: usize = 32;
/// Senders' keys declared at once at most (a robot hears a few dozen).
pub(crate) const MAX_SENDERS: usize = 512;
/// Senders' keys undeclared per tick at most (undeclaring costs the router,
/// as dropping a subscription does).
pub(crate) const UNDECLARE_PER_TICK: usize = 4;

/// The exact keys of the robots heard in the watched cells, declared to the
/// session, with the tick each was last heard on.
pub(crate) type Senders = Arc<Mutex<SenderTable>>;

/// A sender's key: declared by the driver's loop, or waiting to be.
pub(crate) struct SenderKey {
    /// `None` until [`crate::Link::tend_senders`] declares it.
    declared: Option<KeyExpr<'static>>,
    /// The tick the sender was last heard on.
    last: u64,
}

/// The declared senders' keys, and the budget of new declarations.
pub(crate) struct SenderTable {
    keys: HashMap<(CellKey, u32), SenderKey>,
    /// The robot's tick at the last [`crate::Link::tend_senders`]: a sender's
    /// tick is counted no further ahead than a neighbour's can be.
    tick: u64,
    /// Declarations left this tick.
    budget: usize,
    /// The members the robot's core last knew of (`None`: not yet): only
    /// their keys are noted. A flood of forged ids declared by every
    /// watcher costs the router a resource per key and per watcher, and
    /// stalled a lockstep swarm for seconds (tests/flood.rs).
    members: Option<Vec<u32>>,
}

impl Default for SenderTable {
    fn default() -> Self {
        Self {
            keys: HashMap::new(),
            tick: 0,
            budget: DECLARE_PER_TICK,
            members: None,
        }
    }
}

impl SenderTable {
    /// The locked part of [`crate::Link::tend_senders`]: takes the robot's
    /// tick and members, renews the budget, and returns the keys noted but
    /// not declared yet, and those to undeclare (not heard since
    /// [`FORGET_AFTER`] ticks, in a cell no longer `subscribed`, or no
    /// longer a member's; at most [`UNDECLARE_PER_TICK`]).
    pub(crate) fn tend(
        &mut self,
        tick: u64,
        members: Option<&[u32]>,
        subscribed: impl Fn(CellKey) -> bool,
    ) -> (Vec<(CellKey, u32)>, Vec<KeyExpr<'static>>) {
        self.tick = tick;
        self.budget = DECLARE_PER_TICK;
        match members {
            Some(new) => {
                let m = self.members.get_or_insert_with(Vec::new);
                m.clear();
                m.extend_from_slice(new);
            }
            None => self.members = None,
        }
        // Noted before the members were known, and no member: never
        // declared.
        let members = &self.members;
        self.keys
            .retain(|(_, id), k| k.declared.is_some() || !outsider(members, *id));
        let stale: Vec<(CellKey, u32)> = self
            .keys
            .iter()
            .filter(|((c, id), k)| {
                tick.saturating_sub(k.last) > FORGET_AFTER
                    || !subscribed(*c)
                    || outsider(members, *id)
            })
            .map(|(k, _)| *k)
            .take(UNDECLARE_PER_TICK)
            .collect();
        let stale: Vec<KeyExpr<'static>> = stale
            .iter()
            .filter_map(|k| self.keys.remove(k))
            .filter_map(|k| k.declared)
            .collect();
        // After the forgetting: nothing is declared to be undeclared.
        let noted: Vec<(CellKey, u32)> = self
            .keys
            .iter()
            .filter(|(_, k)| k.declared.is_none())
            .map(|(k, _)| *k)
            .collect();
        (noted, stale)
    }

    /// Sets the declared key of a sender noted; returns whether it is
    /// still there.
    pub(crate) fn declared(&mut self, cell: CellKey, id: u32, ke: KeyExpr<'static>) -> bool {
        self.keys
            .get_mut(&(cell, id))
            .map(|k| k.declared = Some(ke))
            .is_some()
    }
}

/// Whether `id` is known not to be a member (`None`: nobody is known yet).
pub(crate) fn outsider(members: &Option<Vec<u32>>, id: u32) -> bool {
    members
        .as_ref()
        .is_some_and(|m| m.binary_search(&id).is_err())
}

/// Notes, from a subscription's callback, that robot `id` was heard
/// publishing from `cell` on `tick` (see [`crate::Link::declare_senders`]). It
/// takes a lock and touches a map: nothing here waits on the network.
pub(crate) fn heard(senders: &Senders, cell: CellKey, id: u32, tick: u64) {
    let Ok(mut table) = senders.lock() else {
        return;
    };
    // A forged far-future tick must not keep a key declared for ever.
    let tick = tick.min(
        table
            .tick
            .saturating_add(coverage_core::robot::plausible::AHEAD_TICKS),
    );
    if let Some(entry) = table.keys.get_mut(&(cell, id)) {
        entry.last = entry.last.max(tick);
        return;
    }
    // Not a member of the swarm: the core refuses it too.
    if outsider(&table.members, id) {
        return;
    }
    // Past the budget the sample still arrives, matched by string: only
    // the shortcut is refused.
    if table.budget == 0 || table.keys.len() >= MAX_SENDERS {
        return;
    }
    table.budget -= 1;
    table.keys.insert(
        (cell, id),
        SenderKey {
            declared: None,
            last: tick,
        },
    );
}
