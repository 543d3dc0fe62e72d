//! The wire contract between `sim-world` and the `robot-node`s.
//!
//! * [`messages`]: every message, one enum [`Message`] in a versioned
//!   [`Envelope`], encoded with postcard. [`decode`] is strict: a wrong
//!   version, a malformed or truncated payload, or trailing bytes are an
//!   error, never a panic.
//! * [`keys`]: every Zenoh key expression, built here and nowhere else,
//!   and the spatial grid that puts a robot's position on a key of the cell
//!   it is in, so that Zenoh routes each robot only its neighbourhood.
//! * [`path`]: which messages travel best effort (those of a tick, which
//!   the next one replaces) and which must arrive.
//!
//! See PROTOCOL.md for who publishes and who subscribes, and the message
//! flow of one control step.

pub mod density;
pub mod keys;
pub mod messages;
pub mod path;
pub mod topic;
pub mod view;

pub use density::{DensityMsg, EditMsg, WireBump, MAX_BUMPS, MAX_TRANSITION};
pub use keys::{CellKey, Keys, NeighbourGrid};
pub use messages::{
    decode, encode, ClaimMsg, ClockMsg, CommandMsg, Envelope, HelloMsg, Losses, Message,
    NeighbourTerm, NetStats, Phase, PoseMsg, PositionMsg, Rejections, TermsMsg, WMsg, WireCommand,
    WireError, MAX_PAYLOAD, MAX_TERMS, PROTOCOL_VERSION,
};
pub use path::{copies, path, Path, REDUNDANT_COPIES};
pub use topic::{Pattern, Topic};
pub use view::{ViewMsg, ViewRobot};
