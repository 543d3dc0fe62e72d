//! What goes into a core and what a core asks its driver to do on the
//! network. Both cores speak this vocabulary; each adds its own outputs
//! (see [`crate::RobotOutput`] and [`crate::WorldOutput`]).

use std::borrow::Cow;
use std::sync::Arc;
use std::time::Duration;

use coverage_wire::{Message, Pattern, Topic};

/// Names one query a core made (or one query a core is asked to answer),
/// so that replies find their way back. Chosen by whoever starts the
/// query: the core for its own queries, the driver for queries it hands in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct QueryId(pub u64);

/// One input to a core, owned: what every driver queues (the Zenoh link,
/// the in-memory bus) and hands over with the time it happened.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub enum Input {
    /// The driver is ready: the core declares what it needs.
    Start,
    /// A decoded message and the topic it came on. The core checks that
    /// they fit ([`Message::fits`]) before it changes anything.
    Message {
        /// Where it came from.
        topic: Topic,
        /// What it says.
        message: Payload,
    },
    /// A liveliness token appeared (`alive`) or went.
    Token {
        /// The token's topic ([`Topic::Alive`]).
        topic: Topic,
        /// Whether it is there.
        alive: bool,
    },
    /// Somebody queries a topic this core serves ([`Net::Serve`]); answer
    /// with [`Net::Reply`] and end with [`Net::ReplyEnd`].
    Query {
        /// The driver's name for the query.
        query: QueryId,
        /// What was asked for.
        topic: Topic,
    },
    /// A reply to one of this core's queries.
    Reply {
        /// The core's query.
        query: QueryId,
        /// The reply.
        message: Payload,
    },
    /// A liveliness query of this core found a token.
    TokenFound {
        /// The core's query.
        query: QueryId,
    },
    /// No more replies will come for this query (all in, or timed out).
    QueryDone {
        /// The core's query.
        query: QueryId,
    },
    /// The time the core asked to be woken at has come.
    Wake,
    /// An operator's edit from the driver itself (the view it hosts), which
    /// needs no authority on the network; robots ignore it.
    OperatorEdit(coverage_wire::EditMsg),
}

impl Input {
    /// A message that came on `topic`.
    pub fn message(topic: Topic, message: impl Into<Payload>) -> Self {
        Input::Message {
            topic,
            message: message.into(),
        }
    }

    /// A reply to the core's `query`.
    pub fn reply(query: QueryId, message: impl Into<Payload>) -> Self {
        Input::Reply {
            query,
            message: message.into(),
        }
    }
}

/// A message on its way to a core. The commonest ones, a neighbour's
/// position (about twenty a tick for each robot) and a robot's pose, travel
/// by value; the rest are shared, so that one put that reaches many
/// subscribers (a clock naming every member) is one allocation.
#[derive(Debug, Clone, PartialEq)]
pub enum Payload {
    /// A neighbour's position.
    Position(coverage_wire::PositionMsg),
    /// A robot's pose.
    Pose(coverage_wire::PoseMsg),
    /// Any other message.
    Shared(Arc<Message>),
}

impl From<Message> for Payload {
    fn from(m: Message) -> Self {
        match m {
            Message::Position(p) => Payload::Position(p),
            Message::Pose(p) => Payload::Pose(p),
            m => Payload::Shared(Arc::new(m)),
        }
    }
}

impl From<Arc<Message>> for Payload {
    fn from(m: Arc<Message>) -> Self {
        match *m {
            Message::Position(p) => Payload::Position(p),
            Message::Pose(p) => Payload::Pose(p),
            _ => Payload::Shared(m),
        }
    }
}

impl From<&Message> for Payload {
    fn from(m: &Message) -> Self {
        Payload::from(m.clone())
    }
}

impl Payload {
    /// The message it carries: borrowed, or rebuilt beside it for the kinds
    /// that travel by value.
    pub fn message(&self) -> Cow<'_, Message> {
        match self {
            Payload::Position(p) => Cow::Owned(Message::Position(*p)),
            Payload::Pose(p) => Cow::Owned(Message::Pose(*p)),
            Payload::Shared(m) => Cow::Borrowed(m),
        }
    }
}

/// A network action a core asks its driver to carry out. Delivery is best
/// effort, as Zenoh's `put` with `CongestionControl::Drop`: a core never
/// assumes a message arrived.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Net {
    /// Publish `message` on `topic`. Never delivered back to the sender.
    Put(Topic, Message),
    /// Start hearing every message on topics matching the pattern.
    Subscribe(Pattern),
    /// Stop hearing them.
    Unsubscribe(Pattern),
    /// Start hearing liveliness tokens matching the pattern (those already
    /// there arrive as [`Input::Token`] too).
    WatchTokens(Pattern),
    /// Hold a liveliness token on the topic while the process lives.
    DeclareToken(Topic),
    /// Answer queries on the topic (they arrive as [`Input::Query`]).
    Serve(Topic),
    /// Stop answering them.
    Unserve(Topic),
    /// Ask everyone serving a matching topic; the replies come as
    /// [`Input::Reply`], then one [`Input::QueryDone`] once all are in or
    /// `timeout` passed.
    Query {
        /// The core's name for the query.
        query: QueryId,
        /// Who to ask.
        target: Pattern,
        /// How long to wait for replies.
        timeout: Duration,
    },
    /// Ask whether a liveliness token is held on the topic: an
    /// [`Input::TokenFound`] if so, then [`Input::QueryDone`].
    QueryToken {
        /// The core's name for the query.
        query: QueryId,
        /// The token's topic.
        topic: Topic,
        /// How long to wait.
        timeout: Duration,
    },
    /// One reply to a query handed in with [`Input::Query`].
    Reply {
        /// The driver's name for the query.
        query: QueryId,
        /// The topic the reply is on.
        topic: Topic,
        /// The reply.
        message: Message,
    },
    /// The query is answered: no more replies.
    ReplyEnd(QueryId),
}

/// Why a core dropped a message that decoded fine: it was checked against
/// the receiver's own state and found implausible. Counted per reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Rejection {
    /// The message's kind or sender does not fit the key it came on.
    WrongKey,
    /// Its tick lies further ahead of the receiver's than any genuine one
    /// can (a forged or corrupted tick; see `robot::plausible`).
    FutureTick,
    /// Its tick lies further behind than any that still counts, or than a
    /// world that is still running sends.
    StaleTick,
    /// A `Finished` clock that does not name the run's last tick near the
    /// receiver's own, while the world is still alive.
    EarlyFinish,
    /// A new sender past the most a robot keeps (a flood of ids).
    TooMany,
    /// A neighbour's message of a tick whose clock does not name its
    /// sender among the members (a forged id).
    NotMember,
    /// An id the swarm does not admit (beyond the scenario's robots and
    /// the spare ids claims are granted from).
    UnknownId,
    /// A density update no pose confirmed: of a version a pose named with
    /// another digest (a forged update), or of a version already held.
    UnconfirmedDensity,
    /// A neighbour's position off the arena, or farther from its last one
    /// than the scenario's limits let it move.
    ImplausiblePosition,
    /// An operator's edit on the network's edit key, which the world was
    /// not started to take (`sim-world --edits-from-network`).
    EditWithoutAuthority,
    /// A second clock of a lockstep tick whose counts differ from the
    /// first's after the robot took its pose, or a recount that raises a
    /// count.
    ConflictingClock,
}

impl Rejection {
    /// Where this reason is counted in a [`coverage_wire::Rejections`].
    pub fn count_in(self, counts: &mut coverage_wire::Rejections) -> &mut u32 {
        match self {
            Rejection::WrongKey => &mut counts.wrong_key,
            Rejection::FutureTick => &mut counts.future_tick,
            Rejection::StaleTick => &mut counts.stale_tick,
            Rejection::EarlyFinish => &mut counts.early_finish,
            Rejection::TooMany => &mut counts.too_many_senders,
            Rejection::NotMember => &mut counts.not_member,
            Rejection::UnknownId => &mut counts.unknown_id,
            Rejection::UnconfirmedDensity => &mut counts.unconfirmed_density,
            Rejection::ImplausiblePosition => &mut counts.implausible_position,
            Rejection::EditWithoutAuthority => &mut counts.edit_without_authority,
            Rejection::ConflictingClock => &mut counts.conflicting_clock,
        }
    }

    /// Counts by reason, as a command and `network.json` carry them (the
    /// reasons' names are the fields of [`coverage_wire::Rejections`]).
    pub fn tally(counts: &std::collections::BTreeMap<Rejection, u64>) -> coverage_wire::Rejections {
        let mut out = coverage_wire::Rejections::default();
        for (why, n) in counts {
            let count = why.count_in(&mut out);
            *count = count.saturating_add(u32::try_from(*n).unwrap_or(u32::MAX));
        }
        out
    }
}
