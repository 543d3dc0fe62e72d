//! Which messages must arrive and which only matter while they are new:
//! the two delivery paths of the protocol (PROTOCOL.md, "Two paths").
//!
//! A message of a tick (the clock of a tick under way, a pose, a
//! position, a `w`, neighbour terms, a command, the view's frame) is worth
//! something only until the next one of its kind replaces it. Resent by a
//! reliable transport after a loss, it arrives late and holds back every
//! message behind it on the same stream: on TCP, one lost segment delays
//! the next ticks by the retransmission timeout (200 ms at least on Linux,
//! six ticks of 33 ms). On the best-effort path a loss costs that one
//! message, and the cores already go on without it as they do without a
//! late one.
//!
//! What the swarm cannot rebuild from the next message stays reliable:
//! hellos, id claims, density updates and their queries, operator edits,
//! the `Finished` clock. Lockstep runs are reproducible only if every
//! message arrives, so in lockstep everything is reliable.

use crate::{Message, Phase, Topic};

/// How a message travels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Path {
    /// Delivered or the link is declared lost (TCP, QUIC streams).
    Reliable,
    /// Sent once; a loss costs this message only (UDP, QUIC datagrams).
    BestEffort,
}

/// The path of `message` put on `topic`, in a run that is in lockstep or
/// not.
pub fn path(topic: &Topic, message: &Message, lockstep: bool) -> Path {
    if lockstep {
        return Path::Reliable;
    }
    let per_tick = match (topic, message) {
        (Topic::Clock, Message::Clock(c)) => c.phase != Phase::Finished,
        (Topic::Pose(_), Message::Pose(_)) | (Topic::Command(_), Message::Command(_)) => true,
        (Topic::Neighbourhood(..), m) => {
            matches!(m, Message::Position(_) | Message::W(_) | Message::Terms(_))
        }
        (Topic::View, Message::View(_)) => true,
        _ => false,
    };
    if per_tick {
        Path::BestEffort
    } else {
        Path::Reliable
    }
}

/// How many copies of a best-effort message a sender puts where the link
/// is best effort: [`REDUNDANT_COPIES`] of a pose or a command, one of
/// anything else.
///
/// A robot's tick is on time only if its pose reached it and its command
/// reached the world: with one copy of each and a share `p` of packets
/// lost, at most `(1 - p)²` of the robot-ticks are (0.90 at 5%). With two
/// copies, each in a datagram of its own, `(1 - p²)²` (0.995). A lost
/// position or clock costs less: a neighbour builds its cell with the
/// position before, and a robot takes the next pose without the clock
/// before it (two clocks lost in a row hold a pose for a tick).
pub fn copies(topic: &Topic, message: &Message, lockstep: bool) -> usize {
    match (path(topic, message, lockstep), message) {
        (Path::BestEffort, Message::Pose(_) | Message::Command(_)) => REDUNDANT_COPIES,
        _ => 1,
    }
}

/// Copies of a pose or a command on a best-effort link ([`copies`]).
pub const REDUNDANT_COPIES: usize = 2;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ClockMsg, CommandMsg, HelloMsg, PoseMsg, PositionMsg};

    #[test]
    fn per_tick_messages_are_best_effort_in_real_time_only() {
        let clock = Message::Clock(ClockMsg::new(3, 0.1, 0, Phase::Poses, false));
        let pose = Message::Pose(PoseMsg::new(3, 0.1, [0.0; 3], 0));
        let cmd = Message::Command(CommandMsg::velocity(1, 3, [0.1, 0.0]));
        let pos = Message::Position(PositionMsg::new(1, 3, [0.0, 0.0]));
        let cell = crate::CellKey { x: 0, y: 0 };
        for (t, m) in [
            (Topic::Clock, &clock),
            (Topic::Pose(1), &pose),
            (Topic::Command(1), &cmd),
            (Topic::Neighbourhood(cell, 1), &pos),
        ] {
            assert_eq!(path(&t, m, false), Path::BestEffort, "{t:?}");
            assert_eq!(path(&t, m, true), Path::Reliable, "{t:?}");
        }
    }

    #[test]
    fn poses_and_commands_go_twice_on_a_best_effort_link() {
        let pose = Message::Pose(PoseMsg::new(3, 0.1, [0.0; 3], 0));
        let cmd = Message::Command(CommandMsg::velocity(1, 3, [0.1, 0.0]));
        let pos = Message::Position(PositionMsg::new(1, 3, [0.0, 0.0]));
        let cell = crate::CellKey { x: 0, y: 0 };
        assert_eq!(copies(&Topic::Pose(1), &pose, false), REDUNDANT_COPIES);
        assert_eq!(copies(&Topic::Command(1), &cmd, false), REDUNDANT_COPIES);
        assert_eq!(copies(&Topic::Pose(1), &pose, true), 1);
        assert_eq!(copies(&Topic::Neighbourhood(cell, 1), &pos, false), 1);
    }

    #[test]
    fn what_cannot_be_rebuilt_is_reliable() {
        let finished = Message::Clock(ClockMsg::new(9, 0.3, 0, Phase::Finished, false));
        assert_eq!(path(&Topic::Clock, &finished, false), Path::Reliable);
        let hello = Message::Hello(HelloMsg::new(2, None));
        assert_eq!(path(&Topic::Hello(2), &hello, false), Path::Reliable);
        // A message on a key not of its kind keeps the safe path.
        let pose = Message::Pose(PoseMsg::new(3, 0.1, [0.0; 3], 0));
        assert_eq!(path(&Topic::Clock, &pose, false), Path::Reliable);
    }
}
