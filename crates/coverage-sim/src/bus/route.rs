//! Running a round's nodes and routing what they asked for.

use std::sync::Arc;

use rayon::prelude::*;

use coverage_core::{Input, Net, Payload, QueryId, Time};
use coverage_wire::{Message, Path, Pattern, Topic};

use super::node::{Node, Out};
use super::{Bus, Inbound, Links, NodeId, OpenQuery, PARALLEL_NODES};

/// A put's message as each subscriber gets it.
fn inbound(payload: &Payload, topic: Topic) -> Inbound {
    Inbound::In(Input::Message {
        topic,
        message: payload.clone(),
    })
}

/// A put's message, shared (for the tap).
fn shared(payload: &Payload) -> Arc<Message> {
    match payload {
        Payload::Shared(m) => m.clone(),
        other => Arc::new(other.message().into_owned()),
    }
}

/// A busy node of a round, with its inbox and its output buffer.
type Work = (NodeId, Box<Node>, Vec<(NodeId, Inbound)>, Vec<Out>);

impl<L: Links> Bus<L> {
    /// Each node handles its inputs; in parallel when many have work.
    pub(super) fn run_nodes(
        &mut self,
        busy: &[NodeId],
        inboxes: &mut [Vec<(NodeId, Inbound)>],
    ) -> Vec<(NodeId, Vec<Out>)> {
        let now = self.now;
        // Each busy node with its inbox and an output buffer (both lent and
        // returned, so their memory is reused round after round).
        let mut work: Vec<Work> = busy
            .iter()
            .filter_map(|&id| {
                let inbox = std::mem::take(&mut inboxes[id]);
                let out = std::mem::take(&mut self.outboxes[id]);
                let node = self.nodes.get_mut(id)?.take()?;
                Some((id, node, inbox, out))
            })
            .collect();
        let run = |w: &mut Work| {
            w.1.process(now, &mut w.2, &mut w.3);
        };
        if work.len() >= PARALLEL_NODES {
            work.par_iter_mut().for_each(run);
        } else {
            work.iter_mut().for_each(run);
        }
        work.into_iter()
            .map(|(id, node, inbox, out)| {
                self.nodes[id] = Some(node);
                inboxes[id] = inbox;
                (id, out)
            })
            .collect()
    }

    /// Starts a round's routing: what becomes due now waits in buckets,
    /// one per range of receivers, two ranges per thread.
    pub(super) fn begin_deferring(&mut self) {
        let parts = 2 * rayon::current_num_threads().max(1);
        self.part_size = self.nodes.len().div_ceil(parts).max(1);
        self.deferred.resize_with(parts, Vec::new);
        self.deferring = true;
    }

    /// Puts what the round's routing made due now into the inboxes: each
    /// inbox gets its inputs in the order they were made (they are all in
    /// one bucket), whether the buckets are emptied one after another or on
    /// rayon's pool.
    pub(super) fn deliver_deferred(&mut self) {
        let mut buckets = std::mem::take(&mut self.deferred);
        let total: usize = buckets.iter().map(Vec::len).sum();
        let size = self.part_size;
        let span = size * buckets.len();
        let last = buckets.iter().flatten().map(|d| d.0).max().unwrap_or(0);
        if total < self.parallel_deliveries.max(1) || last >= span {
            for (to, from, what) in buckets.iter_mut().flat_map(|b| b.drain(..)) {
                self.due_now(from, to, what);
            }
            self.deferred = buckets;
            return;
        }
        if self.inboxes.len() < span {
            self.inboxes.resize_with(span, Vec::new);
        }
        let due: Vec<Vec<NodeId>> = self.inboxes[..span]
            .par_chunks_mut(size)
            .zip(buckets.par_iter_mut())
            .enumerate()
            .map(|(c, (boxes, bucket))| {
                let lo = c * size;
                let mut due = Vec::new();
                for (to, from, what) in bucket.drain(..) {
                    let inbox = &mut boxes[to - lo];
                    if inbox.is_empty() {
                        due.push(to);
                    }
                    inbox.push((from, what));
                }
                due
            })
            .collect();
        for d in due {
            self.due.extend(d);
        }
        self.deferred = buckets;
    }

    /// Carries out one node's outputs, in order (and keeps the buffer).
    pub(super) fn route(&mut self, from: NodeId, mut outs: Vec<Out>) {
        for o in outs.drain(..) {
            match o {
                Out::Wake(t) => self.set_timer(from, t),
                Out::Net(n) => self.net_from(from, n),
            }
        }
        if let Some(slot) = self.outboxes.get_mut(from) {
            *slot = outs;
        }
    }

    pub(super) fn net_from(&mut self, from: NodeId, n: Net) {
        let now = self.now;
        match n {
            Net::Put(topic, message) => {
                let path = coverage_wire::path(&topic, &message, false);
                // A position or a pose goes by value (the commonest
                // messages: about twenty positions a tick for each robot,
                // and its pose); anything else is shared.
                let payload = Payload::from(message);
                if let Some(t) = &mut self.tapped {
                    t.push(super::Tapped {
                        at: now,
                        from,
                        topic,
                        message: shared(&payload),
                    });
                }
                let mut to_all = std::mem::take(&mut self.scratch);
                self.subscribers(&topic, &mut to_all);
                for &to in &to_all {
                    if to == from {
                        continue; // puts are never delivered back
                    }
                    for d in self.links.deliver(now, from, to, path).latencies() {
                        self.traffic.deliveries += 1;
                        self.schedule(now + d, from, to, inbound(&payload, topic));
                    }
                }
                self.scratch = to_all;
            }
            Net::Subscribe(p) => {
                let new = self.tables.subs.entry(p).or_default().insert(from);
                self.traffic.subscriptions += u64::from(new);
            }
            Net::Unsubscribe(p) => {
                if let Some(s) = self.tables.subs.get_mut(&p) {
                    s.remove(&from);
                }
            }
            Net::WatchTokens(p) => {
                self.tables
                    .token_watchers
                    .entry(p)
                    .or_default()
                    .insert(from);
                // The tokens already there arrive too (a subscriber with
                // history).
                let there: Vec<Topic> = self
                    .tables
                    .tokens
                    .keys()
                    .filter(|t| p.matches(t))
                    .copied()
                    .collect();
                for t in there {
                    self.schedule(
                        now,
                        from,
                        from,
                        Inbound::In(Input::Token {
                            topic: t,
                            alive: true,
                        }),
                    );
                }
            }
            Net::DeclareToken(topic) => {
                self.tables.tokens.insert(topic, from);
                for w in self.tables.token_watchers_of(&topic) {
                    if w != from {
                        self.schedule(
                            now,
                            from,
                            w,
                            Inbound::In(Input::Token { topic, alive: true }),
                        );
                    }
                }
            }
            Net::Serve(topic) => {
                if let Topic::Neighbourhood(cell, id) = topic {
                    self.tables
                        .served_cells
                        .entry(cell)
                        .or_default()
                        .insert((id, from));
                } else {
                    self.tables.served.insert(topic, from);
                }
            }
            Net::Unserve(topic) => {
                if let Topic::Neighbourhood(cell, id) = topic {
                    if let Some(s) = self.tables.served_cells.get_mut(&cell) {
                        s.remove(&(id, from));
                    }
                } else if self.tables.served.get(&topic) == Some(&from) {
                    self.tables.served.remove(&topic);
                }
            }
            Net::Query {
                query,
                target,
                timeout,
            } => {
                let servers: Vec<(NodeId, Topic)> = match target {
                    Pattern::Exact(t) => self
                        .tables
                        .served
                        .get(&t)
                        .map(|n| vec![(*n, t)])
                        .unwrap_or_default(),
                    Pattern::Cell(c) => self
                        .tables
                        .served_cells
                        .get(&c)
                        .map(|s| {
                            s.iter()
                                .map(|(id, n)| (*n, Topic::Neighbourhood(c, *id)))
                                .collect()
                        })
                        .unwrap_or_default(),
                    _ => Vec::new(),
                };
                let servers: Vec<(NodeId, Topic)> =
                    servers.into_iter().filter(|(n, _)| *n != from).collect();
                if servers.is_empty() {
                    self.schedule(now, from, from, Inbound::In(Input::QueryDone { query }));
                    return;
                }
                self.tables.next_query += 1;
                let bus_query = self.tables.next_query;
                self.tables.open.insert(
                    bus_query,
                    OpenQuery {
                        asker: from,
                        query,
                        owed: servers.len(),
                        last_reply: now,
                    },
                );
                for (to, topic) in servers {
                    match self.links.deliver(now, from, to, Path::Reliable).first() {
                        Some(d) => {
                            let q = Inbound::In(Input::Query {
                                query: QueryId(bus_query),
                                topic,
                            });
                            self.schedule(now + d, from, to, q)
                        }
                        None => self.end_owed(bus_query, None),
                    }
                }
                // Whatever has not answered by then never will.
                self.schedule(now + timeout, from, from, Inbound::Expire(bus_query));
            }
            Net::QueryToken {
                query,
                topic,
                timeout: _,
            } => {
                if self.tables.tokens.contains_key(&topic) {
                    self.schedule(now, from, from, Inbound::In(Input::TokenFound { query }));
                }
                self.schedule(now, from, from, Inbound::In(Input::QueryDone { query }));
            }
            Net::Reply {
                query,
                topic: _,
                message,
            } => {
                let Some(q) = self.tables.open.get(&query.0) else {
                    return;
                };
                let (asker, theirs) = (q.asker, q.query);
                if let Some(d) = self.links.deliver(now, from, asker, Path::Reliable).first() {
                    if let Some(q) = self.tables.open.get_mut(&query.0) {
                        q.last_reply = q.last_reply.max(now + d);
                    }
                    let r = Inbound::In(Input::reply(theirs, message));
                    self.schedule(now + d, from, asker, r);
                }
            }
            Net::ReplyEnd(query) => {
                // The end travels like a reply; lost, the asker's timeout
                // closes the query.
                let asker = self.tables.open.get(&query.0).map(|q| q.asker);
                if let Some(asker) = asker {
                    if let Some(d) = self.links.deliver(now, from, asker, Path::Reliable).first() {
                        self.end_owed(query.0, Some(now + d));
                    }
                }
            }
            _ => {}
        }
    }

    /// One server is done with a query (its end arriving at `at`, or
    /// never); the last one closes it, after every reply.
    fn end_owed(&mut self, bus_query: u64, at: Option<Time>) {
        let Some(q) = self.tables.open.get_mut(&bus_query) else {
            return;
        };
        q.owed = q.owed.saturating_sub(1);
        if let Some(at) = at {
            q.last_reply = q.last_reply.max(at);
        }
        if q.owed == 0 {
            if let Some(q) = self.tables.open.remove(&bus_query) {
                let done = Inbound::In(Input::QueryDone { query: q.query });
                self.schedule(q.last_reply, q.asker, q.asker, done);
            }
        }
    }

    /// Who hears a put on `topic`, ascending, once each.
    fn subscribers(&self, topic: &Topic, out: &mut Vec<NodeId>) {
        out.clear();
        let exact = self.tables.subs.get(&Pattern::Exact(*topic));
        let family = topic.family().and_then(|p| self.tables.subs.get(&p));
        match (exact, family) {
            (Some(s), None) | (None, Some(s)) => out.extend_from_slice(s.as_slice()),
            (Some(a), Some(b)) => {
                out.extend(a.as_slice().iter().chain(b.as_slice()).copied());
                out.sort_unstable();
                out.dedup();
            }
            (None, None) => {}
        }
    }
}
