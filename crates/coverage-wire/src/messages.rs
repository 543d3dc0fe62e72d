//! Messages, their envelope and the strict codec.

use serde::{Deserialize, Serialize};

use crate::density::{DensityMsg, EditMsg, MAX_BUMPS};
use crate::view::ViewMsg;

/// Bumped on every incompatible change of a message (2: commands carry the
/// density version they were computed with; 3: lockstep has no
/// acknowledgements, the counts come with the poses' clock; 4: commands
/// carry the robot's refusals by reason; 5: terms carry their sender's
/// `∂G/∂t`; 6: the clock names the tick's members).
pub const PROTOCOL_VERSION: u16 = 6;

/// Largest payload accepted (bytes): anything bigger is rejected unread.
pub const MAX_PAYLOAD: usize = 64 * 1024;

/// Where the world is within a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Phase {
    /// Poses of tick `k` are out; robots publish their positions. In
    /// lockstep the clock carries the tick's occupancy counts.
    Poses,
    /// Lockstep: a robot was lost during tick `k`; the clock carries the
    /// tick's counts without it, so nobody waits for its position.
    Recount,
    /// The run is over: robots stop.
    Finished,
}

/// World → everyone: the clock.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct ClockMsg {
    /// Tick `k`.
    pub tick: u64,
    /// `t_k = k · dt` (s).
    pub time: f64,
    /// Version of the density in force (changes with operator edits).
    pub density_version: u32,
    /// Where the tick is.
    pub phase: Phase,
    /// Whether the world runs in lockstep (robots wait until they have
    /// heard everyone the counts announce) or in real time (robots compute
    /// at a deadline).
    pub lockstep: bool,
    /// Lockstep: how many robots publish their position of this tick in
    /// each neighbourhood grid cell (row-major, `nx · ny` counts; empty in
    /// real time). Counts, not positions: they let a robot know when it has
    /// heard every robot of the cells it watches, whatever order Zenoh
    /// delivers the samples of different publishers in.
    pub occupancy: Vec<u16>,
    /// The ids of the robots taking part in this tick, strictly ascending
    /// (the decoder refuses any other order). A robot takes neighbours'
    /// messages of this tick or older only from these ids: a flood of
    /// forged ids is refused before it takes room or counts as heard.
    pub members: Vec<u32>,
}

/// World → robot `i` only: its own pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct PoseMsg {
    /// Tick `k`.
    pub tick: u64,
    /// `t_k` (s).
    pub time: f64,
    /// `[x, y, θ]` of the axle centre.
    pub pose: [f64; 3],
    /// Version of the density in force.
    pub density_version: u32,
}

/// Robot → its neighbourhood: where its controlled point is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct PositionMsg {
    /// Sender.
    pub id: u32,
    /// Tick the position belongs to.
    pub tick: u64,
    /// The controlled point `[x, y]`.
    pub point: [f64; 2],
}

/// Robot → its neighbourhood (Lee–Neumann's second exchange).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct WMsg {
    /// Sender.
    pub id: u32,
    /// Tick.
    pub tick: u64,
    /// `w_i = κ (G_i - x_i) + ∂G_i/∂t`.
    pub w: [f64; 2],
}

/// At most this many terms in a [`TermsMsg`]: a Voronoi cell has about six
/// Delaunay neighbours, and a robot's receive side keeps far fewer senders
/// than this.
pub const MAX_TERMS: usize = 64;

/// One entry of a [`TermsMsg`]: what the sender's own cost term does when
/// robot `to` moves.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct NeighbourTerm {
    /// The neighbour it is for.
    pub to: u32,
    /// `(∂G_i/∂x_to)ᵀ (x_i - G_i)`, with `i` the sender.
    pub v: [f64; 2],
}

/// Robot → its neighbourhood (`min_energy_swarm`'s second exchange): for
/// each Delaunay neighbour `j` of the sender `i`, the part of `∂J/∂x_j`
/// that only `i` can compute, `-(∂G_i/∂x_j)ᵀ (x_i - G_i)` without its sign,
/// and the rate the sender feeds forward, `∂G_i/∂t - κ_f (x_i - G_i)` (for
/// the neighbours' feed-forward; `∂G_i/∂t` alone when `law.pull_gain` κ_f
/// is 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct TermsMsg {
    /// Sender.
    pub id: u32,
    /// Tick.
    pub tick: u64,
    /// The sender's shared rate `∂G_i/∂t - κ_f (x_i - G_i)` (the field keeps
    /// its name: with κ_f = 0 it is `∂G_i/∂t`).
    pub dg_dt: [f64; 2],
    /// One per Delaunay neighbour of the sender, at most [`MAX_TERMS`].
    pub terms: Vec<NeighbourTerm>,
}

impl TermsMsg {
    /// A terms message.
    pub fn new(id: u32, tick: u64, dg_dt: [f64; 2], terms: Vec<NeighbourTerm>) -> Self {
        Self {
            id,
            tick,
            dg_dt,
            terms,
        }
    }

    /// The term for robot `to`: zero if the sender does not count it among
    /// its neighbours (its cell does not depend on `to`).
    pub fn term_for(&self, to: u32) -> [f64; 2] {
        self.terms
            .iter()
            .find(|t| t.to == to)
            .map_or([0.0, 0.0], |t| t.v)
    }
}

impl NeighbourTerm {
    /// A term.
    pub fn new(to: u32, v: [f64; 2]) -> Self {
        Self { to, v }
    }
}

/// A command as it travels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum WireCommand {
    /// Single integrator: velocity of the point.
    Velocity([f64; 2]),
    /// Unicycle: `(v, ω)` before the world's limits.
    Unicycle {
        /// m/s.
        v: f64,
        /// rad/s.
        omega: f64,
    },
}

/// A robot's network counters (cumulative since it started, except where
/// noted).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[non_exhaustive]
pub struct NetStats {
    /// Position messages received for this tick.
    pub positions_this_tick: u32,
    /// Of those, from Delaunay neighbours.
    pub from_delaunay_this_tick: u32,
    /// Bytes received.
    pub bytes_in: u64,
    /// Bytes sent.
    pub bytes_out: u64,
    /// Payloads rejected: by the decoder, and after decoding (all of
    /// [`NetStats::rejections`]).
    pub rejected: u64,
    /// Messages refused after decoding, by reason.
    pub rejections: Rejections,
}

/// A receiver's messages refused after decoding, by reason (cumulative),
/// named as in `network.json`: the reasons of `coverage_core::Rejection`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[non_exhaustive]
pub struct Rejections {
    /// Its kind or sender does not fit the key it came on.
    pub wrong_key: u64,
    /// A tick further ahead than any genuine one.
    pub future_tick: u64,
    /// A tick further behind than any that still counts.
    pub stale_tick: u64,
    /// A `Finished` clock that was not plausible yet.
    pub early_finish: u64,
    /// A new sender past the most a robot keeps.
    pub too_many_senders: u64,
    /// A neighbour's message from an id the world's clock does not name.
    pub not_member: u64,
}

impl Rejections {
    /// All of them.
    pub fn total(&self) -> u64 {
        [
            self.wrong_key,
            self.future_tick,
            self.stale_tick,
            self.early_finish,
            self.too_many_senders,
            self.not_member,
        ]
        .iter()
        .fold(0u64, |a, b| a.saturating_add(*b))
    }
}

/// Robot → world: the command and what the world needs for its metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct CommandMsg {
    /// Sender.
    pub id: u32,
    /// Tick the command answers.
    pub tick: u64,
    /// The command.
    pub command: WireCommand,
    /// The single-integrator command the law asked for.
    pub u: [f64; 2],
    /// The command before the safety constraints (equal to `u` without).
    pub nominal: [f64; 2],
    /// QP slack.
    pub delta: f64,
    /// `J_i`.
    pub j: f64,
    /// Law status (0 ok, 1 infeasible, 2 failed, 3 missing neighbour data,
    /// 4 degenerate, 5 safety fallback).
    pub status: u8,
    /// Whether the cell was certified.
    pub certified: bool,
    /// The area of the robot's own cell (m²): the world checks that the
    /// survivors' cells still partition the arena.
    pub cell_area: f64,
    /// Time from the pose's arrival to the command (µs).
    pub compute_us: u32,
    /// Delaunay neighbours.
    pub neighbors: Vec<u32>,
    /// Network counters.
    pub stats: NetStats,
    /// The density version the robot computed with.
    pub density_version: u32,
}

/// A robot announcing itself (and, optionally, where it stands).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct HelloMsg {
    /// The id it claims.
    pub id: u32,
    /// Its pose `[x, y, θ]` if it has one (a robot joining a running swarm).
    pub pose: Option<[f64; 3]>,
}

/// World → a robot started with `--id auto`: the id it may use. The world
/// hands out each id once, so two robots can never be given the same one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct ClaimMsg {
    /// The id granted.
    pub id: u32,
}

impl ClaimMsg {
    /// A grant of `id`.
    pub fn new(id: u32) -> Self {
        Self { id }
    }
}

/// Every message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Message {
    /// The clock.
    Clock(ClockMsg),
    /// A robot's own pose.
    Pose(PoseMsg),
    /// A robot's position, to its neighbours.
    Position(PositionMsg),
    /// A robot's `w`, to its neighbours.
    W(WMsg),
    /// A command.
    Command(CommandMsg),
    /// A robot announcing itself.
    Hello(HelloMsg),
    /// An id granted by the world.
    Claim(ClaimMsg),
    /// A versioned density update.
    Density(DensityMsg),
    /// An operator's edit of the bumps.
    Edit(EditMsg),
    /// The world's per-tick frame for observers.
    View(ViewMsg),
    /// A robot's neighbour terms, to its neighbours (added last, so every
    /// other message keeps its encoding).
    Terms(TermsMsg),
}

impl Message {
    /// The robot that sent a robot's message (position, `w`, command,
    /// hello); `None` for the world's messages. Receivers compare it with
    /// the id in the key ([`crate::Keys::sender_of`]): with access control a
    /// robot may put only on its own keys, and this check stops it from
    /// speaking for another robot inside its own key.
    pub fn sender(&self) -> Option<u32> {
        match self {
            Message::Position(m) => Some(m.id),
            Message::W(m) => Some(m.id),
            Message::Terms(m) => Some(m.id),
            Message::Command(m) => Some(m.id),
            Message::Hello(m) => Some(m.id),
            Message::Clock(_)
            | Message::Pose(_)
            | Message::Claim(_)
            | Message::Density(_)
            | Message::Edit(_)
            | Message::View(_) => None,
        }
    }
}

/// What goes on the wire: the protocol version, then the message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// [`PROTOCOL_VERSION`] of the sender.
    pub version: u16,
    /// The message.
    pub message: Message,
}

/// Why a payload was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WireError {
    /// Not a valid envelope (malformed or truncated).
    #[error("malformed payload ({0} bytes): {1}")]
    Malformed(usize, String),
    /// Valid, but followed by extra bytes.
    #[error("payload has {0} trailing bytes")]
    Trailing(usize),
    /// From another protocol version.
    #[error("protocol version {0}, expected {PROTOCOL_VERSION}")]
    Version(u16),
    /// Too big to be one of ours.
    #[error("payload of {0} bytes exceeds {MAX_PAYLOAD}")]
    TooLarge(usize),
    /// A number in it is NaN or infinite.
    #[error("payload carries a non-finite number")]
    NonFinite,
    /// More bumps than [`MAX_BUMPS`].
    #[error("payload carries {0} bumps, more than {MAX_BUMPS}")]
    TooManyBumps(usize),
    /// More neighbour terms than [`MAX_TERMS`].
    #[error("payload carries {0} neighbour terms, more than {MAX_TERMS}")]
    TooManyTerms(usize),
    /// A clock's members not strictly ascending.
    #[error("clock names its members out of order (at position {0})")]
    MembersOutOfOrder(usize),
}

/// Encodes `message` in an envelope of the current version.
pub fn encode(message: &Message) -> Vec<u8> {
    let env = Envelope {
        version: PROTOCOL_VERSION,
        message: message.clone(),
    };
    // Serialising these plain structs into a Vec cannot fail.
    postcard::to_allocvec(&env).unwrap_or_default()
}

/// Decodes a payload strictly.
///
/// # Errors
/// [`WireError`] for anything that is not exactly one envelope of the
/// current version carrying finite numbers.
pub fn decode(bytes: &[u8]) -> Result<Message, WireError> {
    if bytes.len() > MAX_PAYLOAD {
        return Err(WireError::TooLarge(bytes.len()));
    }
    let (env, rest): (Envelope, &[u8]) = postcard::take_from_bytes(bytes)
        .map_err(|e| WireError::Malformed(bytes.len(), e.to_string()))?;
    if !rest.is_empty() {
        return Err(WireError::Trailing(rest.len()));
    }
    if env.version != PROTOCOL_VERSION {
        return Err(WireError::Version(env.version));
    }
    if !env.message.is_finite() {
        return Err(WireError::NonFinite);
    }
    let bumps = match &env.message {
        Message::Density(d) => d.bumps.len(),
        Message::Edit(e) => e.bumps.len(),
        _ => 0,
    };
    if bumps > MAX_BUMPS {
        return Err(WireError::TooManyBumps(bumps));
    }
    if let Message::Terms(t) = &env.message {
        if t.terms.len() > MAX_TERMS {
            return Err(WireError::TooManyTerms(t.terms.len()));
        }
    }
    if let Message::Clock(c) = &env.message {
        if let Some(i) = c.members.windows(2).position(|w| w[0] >= w[1]) {
            return Err(WireError::MembersOutOfOrder(i + 1));
        }
    }
    Ok(env.message)
}

impl Message {
    /// Whether every number it carries is finite (the decoder rejects any
    /// message that is not).
    pub fn is_finite(&self) -> bool {
        finite(self)
    }
}

fn finite(m: &Message) -> bool {
    let all = |v: &[f64]| v.iter().all(|x| x.is_finite());
    match m {
        Message::Clock(c) => c.time.is_finite(),
        Message::Pose(p) => p.time.is_finite() && all(&p.pose),
        Message::Position(p) => all(&p.point),
        Message::W(w) => all(&w.w),
        Message::Terms(t) => all(&t.dg_dt) && t.terms.iter().all(|x| all(&x.v)),
        Message::Claim(_) => true,
        Message::Command(c) => {
            let cmd = match c.command {
                WireCommand::Velocity(u) => all(&u),
                WireCommand::Unicycle { v, omega } => v.is_finite() && omega.is_finite(),
            };
            cmd && all(&c.u)
                && all(&c.nominal)
                && c.delta.is_finite()
                && c.j.is_finite()
                && c.cell_area.is_finite()
        }
        Message::Hello(h) => h.pose.is_none_or(|p| all(&p)),
        Message::Density(d) => {
            d.start.is_finite()
                && d.duration.is_finite()
                && d.bumps.iter().all(|b| b.numbers().all(f64::is_finite))
        }
        Message::Edit(e) => {
            e.transition.is_finite() && e.bumps.iter().all(|b| b.numbers().all(f64::is_finite))
        }
        Message::View(v) => {
            v.time.is_finite()
                && v.j.is_finite()
                && v.effort.is_finite()
                && v.robots
                    .iter()
                    .all(|r| all(&r.pose) && all(&r.point) && all(&r.centroid))
                && v.cells.iter().flatten().flatten().all(|x| x.is_finite())
        }
    }
}

impl ClockMsg {
    /// A clock message.
    pub fn new(tick: u64, time: f64, density_version: u32, phase: Phase, lockstep: bool) -> Self {
        Self {
            tick,
            time,
            density_version,
            phase,
            lockstep,
            occupancy: Vec::new(),
            members: Vec::new(),
        }
    }

    /// The same clock naming the tick's members (any order: they are
    /// sorted, and repeats dropped).
    pub fn with_members(mut self, members: impl IntoIterator<Item = u32>) -> Self {
        self.members = members.into_iter().collect();
        self.members.sort_unstable();
        self.members.dedup();
        self
    }

    /// Whether robot `id` is one of the tick's members.
    pub fn is_member(&self, id: u32) -> bool {
        self.members.binary_search(&id).is_ok()
    }

    /// The same clock carrying a lockstep tick's occupancy counts.
    pub fn with_occupancy(mut self, occupancy: Vec<u16>) -> Self {
        self.occupancy = occupancy;
        self
    }
}

impl PoseMsg {
    /// A pose message.
    pub fn new(tick: u64, time: f64, pose: [f64; 3], density_version: u32) -> Self {
        Self {
            tick,
            time,
            pose,
            density_version,
        }
    }
}

impl PositionMsg {
    /// A position message.
    pub fn new(id: u32, tick: u64, point: [f64; 2]) -> Self {
        Self { id, tick, point }
    }
}

impl WMsg {
    /// A `w` message.
    pub fn new(id: u32, tick: u64, w: [f64; 2]) -> Self {
        Self { id, tick, w }
    }
}

impl HelloMsg {
    /// A hello.
    pub fn new(id: u32, pose: Option<[f64; 3]>) -> Self {
        Self { id, pose }
    }
}

impl NetStats {
    /// Counters with the given values.
    pub fn new(
        positions_this_tick: u32,
        from_delaunay_this_tick: u32,
        bytes_in: u64,
        bytes_out: u64,
        rejected: u64,
    ) -> Self {
        Self {
            positions_this_tick,
            from_delaunay_this_tick,
            bytes_in,
            bytes_out,
            rejected,
            rejections: Rejections::default(),
        }
    }

    /// These counters with the refusals by reason.
    #[must_use]
    pub fn with_rejections(mut self, rejections: Rejections) -> Self {
        self.rejections = rejections;
        self
    }
}

impl CommandMsg {
    /// A command message.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        id: u32,
        tick: u64,
        command: WireCommand,
        u: [f64; 2],
        nominal: [f64; 2],
        delta: f64,
        j: f64,
        status: u8,
        certified: bool,
        cell_area: f64,
        compute_us: u32,
        neighbors: Vec<u32>,
        stats: NetStats,
        density_version: u32,
    ) -> Self {
        Self {
            id,
            tick,
            command,
            u,
            nominal,
            delta,
            j,
            status,
            certified,
            cell_area,
            compute_us,
            neighbors,
            stats,
            density_version,
        }
    }

    /// A bare velocity command `u` for `tick`: no cell, no counters, status
    /// 0 (what a tool, a test or an attacker puts).
    pub fn velocity(id: u32, tick: u64, u: [f64; 2]) -> Self {
        Self::new(
            id,
            tick,
            WireCommand::Velocity(u),
            u,
            u,
            0.0,
            0.0,
            0,
            true,
            0.0,
            0,
            Vec::new(),
            NetStats::default(),
            0,
        )
    }
}
