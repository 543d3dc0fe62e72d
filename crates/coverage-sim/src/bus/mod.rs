//! An in-memory message bus that routes like the Zenoh router, in simulated
//! time: a node hears a put only if it subscribed to a matching pattern
//! (a robot hears only the grid cells it watches), queries reach only the
//! nodes serving a matching topic, liveliness tokens come and go with
//! their nodes. The cores ([`coverage_core::RobotNode`],
//! [`coverage_core::WorldCore`]) run on it unchanged.
//!
//! Time advances from event to event. Every delivery has a latency given
//! by a [`Links`] policy (zero for the in-process simulation; seeded delays,
//! drops and duplicates for the fault simulator). Events due at the same
//! time form a round: the nodes of a round handle their inputs in parallel
//! (rayon, for large rounds), and their outputs are routed in node order,
//! so a run is bit-identical whatever the number of threads.

mod links;
mod node;
mod queues;
mod route;
mod tables;

use std::collections::{BTreeMap, BTreeSet, BinaryHeap};

use queues::Timers;
use std::sync::Arc;

use coverage_core::{Input, Time};
use coverage_wire::{Message, Topic};

pub use links::{Delivery, Instant, Links};
pub use node::{Central, Node, NodeKind, WorldSink};
use tables::{OpenQuery, Tables};

/// A node's index on the bus.
pub type NodeId = usize;

/// Below this many nodes with work in a round, the round runs on one
/// thread: handing a few robots to a thread pool costs more than their step.
pub const PARALLEL_NODES: usize = 48;

/// From this many inputs due at once (a tick's positions: about twenty per
/// robot), they are put into their inboxes on rayon's pool, each thread
/// filling the inboxes of its own range of nodes.
pub const PARALLEL_DELIVERIES: usize = 4096;
/// What waits for a node: one of the cores' own inputs (messages travel as
/// [`coverage_core::Payload`]s: positions and poses by value, the rest
/// shared), or the bus's own timeout of a query.
#[derive(Debug, Clone)]
pub(crate) enum Inbound {
    /// An input for the node's core.
    In(Input),
    /// A bus query's timeout: closes it if still open.
    Expire(u64),
}

#[derive(Debug)]
struct Event {
    at: Time,
    seq: u64,
    from: NodeId,
    to: NodeId,
    what: Inbound,
}

/// The sender of what the bus injects itself (an operator's edit, a forged
/// packet).
pub const OUTSIDE: NodeId = usize::MAX;

/// A put, as the bus saw it go out (see [`Bus::tap`]).
#[derive(Debug, Clone)]
pub struct Tapped {
    /// When.
    pub at: Time,
    /// Who put it.
    pub from: NodeId,
    /// Where.
    pub topic: Topic,
    /// What.
    pub message: Arc<Message>,
}

impl PartialEq for Event {
    fn eq(&self, o: &Self) -> bool {
        (self.at, self.seq) == (o.at, o.seq)
    }
}
impl Eq for Event {}
impl PartialOrd for Event {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Event {
    /// Earliest first (the heap is a max-heap).
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        (o.at, o.seq).cmp(&(self.at, self.seq))
    }
}
/// The bus: nodes, their tables and the pending events.
pub struct Bus<L: Links = Instant> {
    pub(crate) nodes: Vec<Option<Box<Node>>>,
    pub(crate) tables: Tables,
    /// Events later than now.
    events: BinaryHeap<Event>,
    /// Each node's inputs due now, with their senders, in the order they
    /// were made: the next round's (a zero-latency bus never touches the
    /// heap). Their memory is reused round after round.
    inboxes: Vec<Vec<(NodeId, Inbound)>>,
    /// The nodes with inputs due now, in the order their first came.
    due: Vec<NodeId>,
    /// Each node's outputs of the round under way (reused).
    pub(crate) outboxes: Vec<Vec<node::Out>>,
    /// Each node's wake-up (one at most: a core's `WakeAt` replaces the
    /// last), ordered by time.
    timers: Timers,
    seq: u64,
    now: Time,
    links: L,
    /// Nodes paused (a stopped process): their events wait until resumed.
    paused: BTreeSet<NodeId>,
    held: Vec<Event>,
    /// Every put, if tapped.
    tapped: Option<Vec<Tapped>>,
    /// When each node last got a message from each sender, if tapped.
    heard: BTreeMap<(NodeId, NodeId), Time>,
    /// Scratch for the subscribers of a put.
    scratch: Vec<NodeId>,
    /// While routing a round: what is due now, `(to, from, input)`, in the
    /// order it was made, in one bucket per range of `part_size` receivers
    /// (so each bucket fills its own inboxes, in parallel).
    deferred: Vec<Vec<(NodeId, NodeId, Inbound)>>,
    part_size: usize,
    deferring: bool,
    /// From how many inputs due at once they are delivered in parallel.
    parallel_deliveries: usize,
    /// What the nodes asked of the network so far.
    pub(crate) traffic: Traffic,
}

/// What the nodes of a bus asked of the network: the load a protocol
/// change puts on a router, counted the same in every run of a seed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Traffic {
    /// Messages delivered to a subscriber (a put to `k` subscribers counts
    /// `k`; a duplicate counts again, a dropped one not).
    pub deliveries: u64,
    /// Subscriptions declared (each pattern a node did not hold already).
    pub subscriptions: u64,
}

impl<L: Links> std::fmt::Debug for Bus<L> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bus")
            .field("nodes", &self.nodes.len())
            .field("now", &self.now)
            .field("pending", &self.events.len())
            .finish_non_exhaustive()
    }
}

impl<L: Links> Bus<L> {
    /// An empty bus at time 0.
    pub fn new(links: L) -> Self {
        Self {
            nodes: Vec::new(),
            tables: Tables::default(),
            events: BinaryHeap::new(),
            inboxes: Vec::new(),
            due: Vec::new(),
            outboxes: Vec::new(),
            timers: Timers::default(),
            seq: 0,
            now: Time::ZERO,
            links,
            paused: BTreeSet::new(),
            held: Vec::new(),
            tapped: None,
            heard: BTreeMap::new(),
            scratch: Vec::new(),
            deferred: Vec::new(),
            part_size: 1,
            deferring: false,
            parallel_deliveries: PARALLEL_DELIVERIES,
            traffic: Traffic::default(),
        }
    }

    /// What the nodes asked of the network so far.
    pub fn traffic(&self) -> Traffic {
        self.traffic
    }

    /// Delivers what is due at once on rayon's pool from `count` inputs on
    /// (default [`PARALLEL_DELIVERIES`]; `usize::MAX`: never). The inboxes
    /// get the same inputs in the same order either way.
    pub fn parallel_deliveries(mut self, count: usize) -> Self {
        self.parallel_deliveries = count;
        self
    }

    /// Keeps every put and when each node last heard each sender, for
    /// whoever checks the run ([`Bus::drain_tapped`], [`Bus::last_heard`]).
    pub fn tap(mut self) -> Self {
        self.tapped = Some(Vec::new());
        self
    }

    /// The puts since the last call.
    pub fn drain_tapped(&mut self) -> Vec<Tapped> {
        self.tapped.as_mut().map(std::mem::take).unwrap_or_default()
    }

    /// When node `to` last got a message put by `from` (tapped buses only).
    pub fn last_heard(&self, to: NodeId, from: NodeId) -> Option<Time> {
        self.heard.get(&(to, from)).copied()
    }

    /// Puts `message` on `topic` from outside every node (an operator, an
    /// attacker), now.
    pub fn inject(&mut self, topic: Topic, message: Message) {
        self.net_from(OUTSIDE, coverage_core::Net::Put(topic, message));
    }

    /// The simulated time.
    pub fn now(&self) -> Time {
        self.now
    }

    /// The links policy.
    pub fn links_mut(&mut self) -> &mut L {
        &mut self.links
    }

    /// Adds a node and starts it now; returns its id.
    pub fn add(&mut self, node: Node) -> NodeId {
        let id = self.nodes.len();
        self.nodes.push(Some(Box::new(node)));
        self.schedule(self.now, id, id, Inbound::In(Input::Start));
        id
    }

    /// Replaces a dead node's slot with a new node (a restart), started now.
    pub fn replace(&mut self, id: NodeId, node: Node) {
        if let Some(slot) = self.nodes.get_mut(id) {
            *slot = Some(Box::new(node));
            self.set_timer(id, Time::NEVER);
            self.schedule(self.now, id, id, Inbound::In(Input::Start));
        }
    }

    /// The node, if it lives.
    pub fn node(&self, id: NodeId) -> Option<&Node> {
        self.nodes.get(id).and_then(|n| n.as_deref())
    }

    /// Every live node.
    pub fn nodes(&self) -> impl Iterator<Item = (NodeId, &Node)> {
        self.nodes
            .iter()
            .enumerate()
            .filter_map(|(i, n)| n.as_deref().map(|n| (i, n)))
    }

    /// Kills a node (SIGKILL): it vanishes from every table; its tokens are
    /// seen to go after the links' token-loss delay.
    pub fn kill(&mut self, id: NodeId) {
        if self.nodes.get_mut(id).and_then(Option::take).is_none() {
            return;
        }
        self.paused.remove(&id);
        self.set_timer(id, Time::NEVER);
        self.tables.forget(id);
        let lost: Vec<Topic> = self
            .tables
            .tokens
            .iter()
            .filter(|(_, n)| **n == id)
            .map(|(t, _)| *t)
            .collect();
        let delay = self.links.token_loss();
        for topic in lost {
            self.tables.tokens.remove(&topic);
            for w in self.tables.token_watchers_of(&topic) {
                self.schedule(
                    self.now + delay,
                    id,
                    w,
                    Inbound::In(Input::Token {
                        topic,
                        alive: false,
                    }),
                );
            }
        }
        // Queries it owed ends for: the asker's timeout closes them.
    }

    /// Pauses a node (SIGSTOP): what arrives for it waits.
    pub fn pause(&mut self, id: NodeId) {
        self.paused.insert(id);
    }

    /// Resumes a paused node: what waited is delivered now.
    pub fn resume(&mut self, id: NodeId) {
        if self.paused.remove(&id) {
            let (mine, rest): (Vec<Event>, Vec<Event>) = std::mem::take(&mut self.held)
                .into_iter()
                .partition(|e| e.to == id);
            self.held = rest;
            for e in mine {
                self.schedule(self.now, e.from, e.to, e.what);
            }
        }
    }

    /// Whether events or timers are pending.
    pub fn busy(&self) -> bool {
        !self.due.is_empty() || !self.events.is_empty() || !self.timers.is_empty()
    }

    /// The time of the next event or timer.
    pub fn next_at(&self) -> Option<Time> {
        if !self.due.is_empty() {
            return Some(self.now);
        }
        let e = self.events.peek().map(|e| e.at);
        let t = self.timers.first();
        match (e, t) {
            (Some(e), Some(t)) => Some(e.min(t)),
            (e, t) => e.or(t),
        }
    }

    /// Sets a node's one timer (`NEVER`: none).
    pub(crate) fn set_timer(&mut self, id: NodeId, at: Time) {
        let at = if at == Time::NEVER {
            at
        } else {
            at.max(self.now)
        };
        self.timers.set(id, at);
    }

    fn schedule(&mut self, at: Time, from: NodeId, to: NodeId, what: Inbound) {
        if at <= self.now {
            self.due_now(from, to, what);
            return;
        }
        self.seq += 1;
        self.events.push(Event {
            at,
            seq: self.seq,
            from,
            to,
            what,
        });
    }

    /// An input for the next round, into its node's inbox (or, while a
    /// round's outputs are routed, into the list of what is due).
    fn due_now(&mut self, from: NodeId, to: NodeId, what: Inbound) {
        if self.deferring {
            let part = (to / self.part_size).min(self.deferred.len() - 1);
            self.deferred[part].push((to, from, what));
            return;
        }
        if to >= self.inboxes.len() {
            self.inboxes.resize_with(to + 1, Vec::new);
        }
        let inbox = &mut self.inboxes[to];
        if inbox.is_empty() {
            self.due.push(to);
        }
        inbox.push((from, what));
    }

    /// Runs one round: every input due at the earliest pending time that
    /// was pending when the round began. Returns `false` if none was.
    pub fn step(&mut self) -> bool {
        let Some(at) = self.next_at() else {
            return false;
        };
        self.now = at;
        if self.due.is_empty() {
            if self.events.peek().is_some_and(|e| e.at == at) {
                // Messages before timers due at the same time.
                while self.events.peek().is_some_and(|e| e.at == at) {
                    if let Some(e) = self.events.pop() {
                        self.due_now(e.from, e.to, e.what);
                    }
                }
            } else {
                while let Some(id) = self.timers.pop_due(at) {
                    self.due_now(id, id, Inbound::In(Input::Wake));
                }
            }
        }
        let mut busy = std::mem::take(&mut self.due);
        busy.sort_unstable();
        let mut inboxes = std::mem::take(&mut self.inboxes);
        inboxes.resize_with(self.nodes.len().max(inboxes.len()), Vec::new);
        self.outboxes.resize_with(inboxes.len(), Vec::new);
        busy.retain(|&id| self.admit(id, &mut inboxes[id]));
        let outs = self.run_nodes(&busy, &mut inboxes);
        self.inboxes = inboxes;
        busy.clear();
        self.due = busy;
        // What is due now waits in one list while the round's outputs are
        // routed in node order, then goes to the inboxes at once.
        self.begin_deferring();
        for (id, out) in outs {
            self.route(id, out);
        }
        self.deferring = false;
        self.deliver_deferred();
        true
    }

    /// What of a node's inbox it gets this round: nothing if it is dead,
    /// nothing yet if it is paused (held until resumed); a bus query's
    /// timeout becomes its end if still open. Returns whether any is left.
    fn admit(&mut self, id: NodeId, inbox: &mut Vec<(NodeId, Inbound)>) -> bool {
        if self.paused.contains(&id) {
            let at = self.now;
            for (from, what) in inbox.drain(..) {
                self.seq += 1;
                let seq = self.seq;
                self.held.push(Event {
                    at,
                    seq,
                    from,
                    to: id,
                    what,
                });
            }
            return false;
        }
        if !matches!(self.nodes.get(id), Some(Some(_))) {
            inbox.clear();
            return false;
        }
        let (open, heard) = (&mut self.tables.open, &mut self.heard);
        let tapped = self.tapped.is_some();
        let at = self.now;
        inbox.retain_mut(|(from, what)| match what {
            Inbound::Expire(q) => match open.remove(q) {
                Some(o) => {
                    *what = Inbound::In(Input::QueryDone { query: o.query });
                    true
                }
                None => false,
            },
            Inbound::In(Input::Message { .. }) => {
                if tapped {
                    heard.insert((id, *from), at);
                }
                true
            }
            _ => true,
        });
        !inbox.is_empty()
    }

    /// Runs rounds until nothing is pending or `until` passes; returns the
    /// number of rounds.
    pub fn run_until(&mut self, until: Time) -> usize {
        let mut rounds = 0;
        while self.next_at().is_some_and(|t| t <= until) {
            self.step();
            rounds += 1;
        }
        if self.now < until && self.events.is_empty() {
            self.now = until;
        }
        rounds
    }

    /// Moves the clock to `t` (no event may be pending before it).
    pub fn advance_to(&mut self, t: Time) {
        if self.next_at().is_none_or(|n| n >= t) {
            self.now = self.now.max(t);
        }
    }
}
