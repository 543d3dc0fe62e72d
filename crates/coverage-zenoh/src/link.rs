//! Carries out a core's network actions ([`coverage_core::Net`]) on a Zenoh
//! session, and turns what Zenoh delivers into the core's own [`Input`]s.
//!
//! Every callback decodes (strictly, counting bytes and rejected payloads
//! in [`Traffic`]), names the key's [`Topic`], and hands the event to the
//! driver's loop through one bounded queue: when the loop falls that far
//! behind, what arrives is dropped and counted, never buffered without end.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use coverage_core::{Input, Net, QueryId};
use coverage_wire::{Keys, Message, Path, Pattern, Topic};
use tokio::sync::mpsc::Sender;
use zenoh::key_expr::KeyExpr;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::Subscriber;
use zenoh::qos::{CongestionControl, Priority, Reliability};
use zenoh::query::{ConsolidationMode, Query, QueryTarget, Queryable};
use zenoh::sample::{Locality, SampleKind};
use zenoh::{Session, Wait};

use crate::senders::{heard, Senders};
use crate::{failed, ProcessError, Traffic};

/// How many events may wait for a driver's loop. A robot receives a few
/// dozen messages per tick, the world one command per robot: this is
/// seconds of traffic.
pub const EVENT_QUEUE: usize = 16 * 1024;

/// The priority of everything the swarm itself puts, queries and replies:
/// one above Zenoh's default (`Data`), at which anyone's samples travel
/// unless they say otherwise. A router keeps a queue per priority toward
/// each session and empties the higher ones first, so a flood put at the
/// default priority (tests/flood.rs) fills and loses only its own queue:
/// the swarm's clock, poses, positions and commands are neither dropped
/// behind it nor delayed by it.
pub const SWARM_PRIORITY: Priority = Priority::DataHigh;

/// How the swarm's queries (and so their replies, which take the query's
/// policy) meet a full queue: dropped, as puts are, never waited on. Zenoh
/// sends a query blocking by default, and a block waits on the thread
/// that pushes it; with all of Zenoh's work on one thread
/// ([`crate::ZENOH_THREADS`]) nothing can empty the queue meanwhile, so
/// the wait lasts Zenoh's `wait_before_close` (5 s) and then closes the
/// session. A router (the world) routing robots' queries into queues a
/// flood had filled stalled a lockstep swarm that way for 25 s, until it
/// had closed every robot's session. A query lost to congestion ends at
/// its timeout, as one that nobody answers does.
pub const QUERY_CONGESTION: CongestionControl = CongestionControl::Drop;

/// How long a liveliness look-up waits for a router first: a look-up made
/// before the session has reached one would see nobody.
const ROUTER_WAIT: Duration = Duration::from_secs(3);

/// Keys a link declares for its own puts at most (the world puts on one
/// pose key per robot; past this, puts name their key by string).
const MAX_PUT_KEYS: usize = 4096;
/// One core's presence on a Zenoh session.
pub struct Link {
    session: Session,
    keys: Keys,
    traffic: Traffic,
    tx: Sender<Input>,
    subs: HashMap<Pattern, Subscriber<()>>,
    token_subs: Vec<Subscriber<()>>,
    queryables: HashMap<Topic, Queryable<()>>,
    tokens: Vec<LivelinessToken>,
    /// Queries handed to the core, until it ends them.
    incoming: Arc<Mutex<HashMap<QueryId, Query>>>,
    next_incoming: Arc<AtomicU64>,
    /// Declare the exact key of each robot heard in a watched cell (see
    /// [`Link::declare_senders`]).
    senders: Option<Senders>,
    /// The keys this link puts on, declared to the session (see
    /// [`Link::put`]).
    put_keys: HashMap<Topic, KeyExpr<'static>>,
    /// Whether the run is in lockstep, where every message is reliable
    /// ([`coverage_wire::path`]); until told, it is taken to be.
    lockstep: bool,
    /// Whether the session has a best-effort link beside its reliable one
    /// (`--transport udp`): then poses and commands go in
    /// [`coverage_wire::copies`] copies, each in a datagram of its own.
    best_effort_link: bool,
    /// The session the core's liveliness tokens are declared on, if not
    /// [`Link::session`] (a robot's presence session,
    /// [`crate::presence_config`]).
    presence: Option<Session>,
}

impl std::fmt::Debug for Link {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Link")
            .field("keys", &self.keys)
            .field("subscriptions", &self.subs.len())
            .finish_non_exhaustive()
    }
}

impl Link {
    /// A link on `session` under `keys`, handing events to `tx`.
    pub fn new(session: Session, keys: Keys, traffic: Traffic, tx: Sender<Input>) -> Self {
        Self {
            session,
            keys,
            traffic,
            tx,
            subs: HashMap::new(),
            token_subs: Vec::new(),
            queryables: HashMap::new(),
            tokens: Vec::new(),
            incoming: Arc::default(),
            next_incoming: Arc::default(),
            senders: None,
            put_keys: HashMap::new(),
            lockstep: true,
            best_effort_link: false,
            presence: None,
        }
    }

    /// A link that declares its liveliness tokens on `presence` (a
    /// session over reliable links alone, [`crate::presence_config`]),
    /// where there is one.
    pub fn with_presence(mut self, presence: Option<Session>) -> Self {
        self.presence = presence;
        self
    }

    /// A link whose session has a best-effort link beside its reliable one
    /// (`--transport udp`), or not.
    pub fn with_best_effort_link(mut self, yes: bool) -> Self {
        self.best_effort_link = yes;
        self
    }

    /// Tells the link whether the run is in lockstep (every message
    /// reliable) or in real time (the messages of a tick best effort: on
    /// the best-effort link where there is one, see
    /// [`coverage_cli::Transport`]).
    pub fn set_lockstep(&mut self, lockstep: bool) {
        self.lockstep = lockstep;
    }

    /// Declares the exact key `<p>/nb/<cx>/<cy>/<id>` of each robot heard in
    /// a watched cell: the subscription's callback notes a sender the first
    /// time it is heard, and [`Link::tend_senders`], called by the driver's
    /// loop once a tick, declares the keys noted and undeclares those not
    /// heard for [`FORGET_AFTER`] ticks.
    ///
    /// The callback never declares: it runs on Zenoh's receiving task, and
    /// a declaration that finds the session's queue to the router full
    /// waits for room on the thread that pushes it (Zenoh's
    /// `wait_before_close`, 5 s, then the session is closed). With all of
    /// Zenoh's work on that one thread ([`crate::ZENOH_THREADS`]), nothing
    /// empties the queue meanwhile; and a session that stops reading stops
    /// the router's queue toward it from draining too (see
    /// [`QUERY_CONGESTION`]).
    ///
    /// A sample on a key the receiving session has declared arrives as a
    /// numeric id, which Zenoh resolves to its subscribers through a table
    /// made at declaration; a sample on any other key is matched against
    /// every subscription of the session, string by string. A robot
    /// subscribes to a dozen or more cells, and that matching was the
    /// largest cost of a 100-robot swarm (BENCHMARKS.md, "Zenoh's key
    /// matching"). This changes no
    /// key and no message.
    pub fn declare_senders(mut self) -> Self {
        self.senders = Some(Arc::default());
        self
    }

    /// The session.
    pub fn session(&self) -> &Session {
        &self.session
    }

    /// The traffic counters.
    pub fn traffic(&self) -> &Traffic {
        &self.traffic
    }

    /// Carries out one network action.
    ///
    /// # Errors
    /// Zenoh's, when a declaration or a put fails.
    pub async fn apply(&mut self, n: Net) -> Result<(), ProcessError> {
        match n {
            Net::Put(topic, message) => self.put(topic, message).await?,
            Net::Subscribe(p) if !self.subs.contains_key(&p) => {
                let sub = self.subscribe(p).await?;
                self.subs.insert(p, sub);
            }
            Net::Unsubscribe(p) => {
                self.subs.remove(&p);
            }
            Net::WatchTokens(p) => {
                let (tx, keys, traffic) =
                    (self.tx.clone(), self.keys.clone(), self.traffic.clone());
                let sub = self
                    .session
                    .liveliness()
                    .declare_subscriber(self.keys.pattern(&p))
                    .history(true)
                    .callback(move |s| {
                        if let Some(topic) = keys.topic(s.key_expr().as_str()) {
                            let alive = s.kind() == SampleKind::Put;
                            send(&tx, &traffic, Input::Token { topic, alive });
                        }
                    })
                    .await
                    .map_err(failed)?;
                self.token_subs.push(sub);
            }
            Net::DeclareToken(topic) => {
                let token = self
                    .presence
                    .as_ref()
                    .unwrap_or(&self.session)
                    .liveliness()
                    .declare_token(self.keys.key(&topic))
                    .await
                    .map_err(failed)?;
                self.tokens.push(token);
            }
            Net::Serve(topic) => {
                let (tx, traffic) = (self.tx.clone(), self.traffic.clone());
                let (incoming, next) = (self.incoming.clone(), self.next_incoming.clone());
                let q = self
                    .session
                    .declare_queryable(self.keys.key(&topic))
                    .callback(move |query| {
                        let id = QueryId(next.fetch_add(1, Ordering::Relaxed));
                        if let Ok(mut m) = incoming.lock() {
                            m.insert(id, query);
                        }
                        // A query the loop never hears of must not stay.
                        if tx.try_send(Input::Query { query: id, topic }).is_err() {
                            traffic.drop_one();
                            if let Ok(mut m) = incoming.lock() {
                                m.remove(&id);
                            }
                        }
                    })
                    .await
                    .map_err(failed)?;
                self.queryables.insert(topic, q);
            }
            Net::Unserve(topic) => {
                self.queryables.remove(&topic);
                // A robot leaving a grid cell puts on its old key no more.
                if let Some(ke) = self.put_keys.remove(&topic) {
                    let _ = self.session.undeclare(ke).await;
                }
            }
            Net::Query {
                query,
                target,
                timeout,
            } => self.query(query, target, timeout),
            Net::QueryToken {
                query,
                topic,
                timeout,
            } => self.query_token(query, topic, timeout),
            Net::Reply {
                query,
                topic,
                message,
            } => {
                let bytes = self.traffic.encode(&message);
                let q = self.incoming.lock().ok().and_then(|m| {
                    m.get(&query)
                        .map(|q| q.reply(self.keys.key(&topic), bytes).wait())
                });
                if let Some(Err(e)) = q {
                    return Err(failed(format!("cannot reply to a query: {e}")));
                }
            }
            Net::ReplyEnd(query) => {
                // Dropping the query ends it.
                if let Ok(mut m) = self.incoming.lock() {
                    m.remove(&query);
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// Puts `message` on `topic`'s key, declared to the session on its
    /// first put: a put on a declared key travels with a numeric id, which
    /// the router resolves by a table look-up and a cached route instead
    /// of parsing the key and walking its tree of resources, and which
    /// spares the sender formatting and checking the key each time.
    async fn put(&mut self, topic: Topic, message: Message) -> Result<(), ProcessError> {
        let mut message = message;
        if let Message::Command(c) = &mut message {
            // The transport's counters ride on the command.
            c.stats.bytes_in = self.traffic.bytes_in();
            c.stats.bytes_out = self.traffic.bytes_out();
            c.stats.rejected += self.traffic.rejected();
        }
        let bytes = self.traffic.encode(&message);
        // What robots send and the world's poses have no listener in the
        // sending process; the world's clock, density and view may (the
        // live view is a subscriber in the world's session).
        let local = matches!(
            topic,
            Topic::Clock | Topic::Density | Topic::View | Topic::Edit | Topic::Claim
        );
        let reliability = match coverage_wire::path(&topic, &message, self.lockstep) {
            Path::Reliable => Reliability::Reliable,
            Path::BestEffort => Reliability::BestEffort,
        };
        let copies = if self.best_effort_link {
            coverage_wire::copies(&topic, &message, self.lockstep)
        } else {
            1
        };
        let bytes = zenoh::bytes::ZBytes::from(bytes);
        let key = self.put_key(topic).await;
        for copy in 0..copies {
            let put = match &key {
                Some(ke) => self.session.put(ke, bytes.clone()),
                None => self.session.put(self.keys.key(&topic), bytes.clone()),
            }
            .priority(SWARM_PRIORITY)
            .reliability(reliability)
            // Each copy in a datagram of its own, so that one loss costs
            // one copy.
            .express(copies > 1);
            // Local subscribers need one copy.
            let put = if local && copy == 0 {
                put
            } else {
                put.allowed_destination(Locality::Remote)
            };
            put.await.map_err(failed)?;
        }
        Ok(())
    }

    /// `topic`'s key, declared on first use while fewer than
    /// [`MAX_PUT_KEYS`] are (`None`: put it by string).
    async fn put_key(&mut self, topic: Topic) -> Option<KeyExpr<'static>> {
        if let Some(ke) = self.put_keys.get(&topic) {
            return Some(ke.clone());
        }
        if self.put_keys.len() >= MAX_PUT_KEYS {
            return None;
        }
        let ke = self
            .session
            .declare_keyexpr(self.keys.key(&topic))
            .await
            .ok()?;
        self.put_keys.insert(topic, ke.clone());
        Some(ke)
    }

    async fn subscribe(&self, p: Pattern) -> Result<Subscriber<()>, ProcessError> {
        let (tx, keys, traffic) = (self.tx.clone(), self.keys.clone(), self.traffic.clone());
        let declare = match (p, &self.senders) {
            (Pattern::Cell(cell), Some(s)) => Some((cell, s.clone())),
            _ => None,
        };
        self.session
            .declare_subscriber(self.keys.pattern(&p))
            .callback(move |sample| {
                let Some(message) = traffic.decode_sample(&sample) else {
                    return;
                };
                let Some(topic) = keys.topic(sample.key_expr().as_str()) else {
                    traffic.reject();
                    return;
                };
                if let (Some((cell, senders)), Message::Position(m)) = (&declare, &message) {
                    if topic == Topic::Neighbourhood(*cell, m.id) {
                        heard(senders, *cell, m.id, m.tick);
                    }
                }
                send(&tx, &traffic, Input::message(topic, message));
            })
            .await
            .map_err(failed)
    }

    fn query(&self, query: QueryId, target: Pattern, timeout: Duration) {
        let (tx, traffic, session) = (self.tx.clone(), self.traffic.clone(), self.session.clone());
        let key = self.keys.pattern(&target);
        tokio::spawn(async move {
            let get = session
                .get(key)
                .priority(SWARM_PRIORITY)
                .congestion_control(QUERY_CONGESTION)
                .target(QueryTarget::All)
                .consolidation(ConsolidationMode::None)
                .timeout(timeout);
            if let Ok(replies) = get.await {
                while let Ok(reply) = replies.recv_async().await {
                    if let Ok(sample) = reply.result() {
                        if let Some(m) = traffic.decode_sample(sample) {
                            send(&tx, &traffic, Input::reply(query, m));
                        }
                    }
                }
            }
            send(&tx, &traffic, Input::QueryDone { query });
        });
    }

    fn query_token(&self, query: QueryId, topic: Topic, timeout: Duration) {
        let (tx, traffic, session) = (self.tx.clone(), self.traffic.clone(), self.session.clone());
        let key = self.keys.key(&topic);
        tokio::spawn(async move {
            let deadline = tokio::time::Instant::now() + ROUTER_WAIT;
            while session.info().routers_zid().await.next().is_none()
                && tokio::time::Instant::now() < deadline
            {
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
            if let Ok(replies) = session.liveliness().get(key).timeout(timeout).await {
                while let Ok(reply) = replies.recv_async().await {
                    if reply.result().is_ok() {
                        send(&tx, &traffic, Input::TokenFound { query });
                        break;
                    }
                }
            }
            send(&tx, &traffic, Input::QueryDone { query });
        });
    }

    /// Once a tick, from the driver's loop, with the members the core
    /// knows of (`None`: none yet): declares the senders' keys that the
    /// subscriptions noted since the last call, then undeclares those not
    /// heard since [`FORGET_AFTER`] ticks before `tick`, no longer members,
    /// or in cells no longer subscribed to, at most [`UNDECLARE_PER_TICK`]
    /// of them per call, and renews the budget of new senders.
    pub async fn tend_senders(&self, tick: u64, members: Option<&[u32]>) {
        let Some(senders) = &self.senders else {
            return;
        };
        let (noted, stale) = match senders.lock() {
            Ok(mut table) => {
                table.tend(tick, members, |c| self.subs.contains_key(&Pattern::Cell(c)))
            }
            Err(_) => return,
        };
        // Declared outside the lock: the callbacks take it for every sample.
        for (cell, id) in noted {
            let Ok(ke) = self
                .session
                .declare_keyexpr(self.keys.neighbourhood(cell, id))
                .await
            else {
                continue;
            };
            let kept = match senders.lock() {
                Ok(mut table) => table.declared(cell, id, ke.clone()),
                Err(_) => false,
            };
            // Only this loop removes keys, so a key noted is still there;
            // if not, its declaration is not left behind.
            if !kept {
                let _ = self.session.undeclare(ke).await;
            }
        }
        for ke in stale {
            let _ = self.session.undeclare(ke).await;
        }
    }
}

/// Hands an event to the loop, or drops and counts it if the queue is full.
fn send(tx: &Sender<Input>, traffic: &Traffic, ev: Input) {
    if tx.try_send(ev).is_err() {
        traffic.drop_one();
    }
}
