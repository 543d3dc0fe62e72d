//! Messages, their envelope and the strict codec: one module per direction
//! of traffic ([`world`]: the world to the robots; [`neighbours`]: a robot
//! to its neighbourhood; [`robot`]: a robot to the world), and here the one
//! [`Message`] enum, its [`Envelope`] and [`encode`]/[`decode`].

use serde::{Deserialize, Serialize};

use crate::density::{DensityMsg, EditMsg, MAX_BUMPS};
use crate::view::ViewMsg;

pub mod neighbours;
pub mod robot;
pub mod world;

pub use neighbours::{NeighbourTerm, PositionMsg, TermsMsg, WMsg, MAX_TERMS};
pub use robot::{ClaimMsg, CommandMsg, HelloMsg, Losses, NetStats, Rejections, WireCommand};
pub use world::{ClockMsg, Phase, PoseMsg};

/// Bumped on every incompatible change of a message (2: commands carry the
/// density version they were computed with; 3: lockstep has no
/// acknowledgements, the counts come with the poses' clock; 4: commands
/// carry the robot's refusals by reason; 5: terms carry their sender's
/// `∂G/∂t`; 6: the clock names the tick's members; 7: refusals of unknown
/// ids and unconfirmed density updates are counted, a pose names its
/// density version's digest; 8: the clock gives each member's grid cell;
/// 9: commands carry the robot's count of the messages of a tick it never
/// took, by kind).
pub const PROTOCOL_VERSION: u16 = 9;

/// Largest payload accepted (bytes): anything bigger is rejected unread.
pub const MAX_PAYLOAD: usize = 64 * 1024;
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
    /// A clock's member cells, given, are not one per member.
    #[error("clock gives {cells} member cells for {members} members")]
    MemberCells {
        /// Cells given.
        cells: usize,
        /// Members named.
        members: usize,
    },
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
        if !c.member_cells.is_empty() && c.member_cells.len() != c.members.len() {
            return Err(WireError::MemberCells {
                cells: c.member_cells.len(),
                members: c.members.len(),
            });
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
