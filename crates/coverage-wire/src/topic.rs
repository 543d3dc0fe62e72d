//! The typed form of every key expression: what the protocol cores speak.
//!
//! The cores (`coverage-core`) name where a message goes with a [`Topic`]
//! and what they listen to with a [`Pattern`]; the Zenoh drivers turn them
//! into key expressions with [`Keys::key`] and [`Keys::pattern`], and a
//! received key back into a [`Topic`] with [`Keys::topic`]. The in-memory
//! bus routes them without building a string.

use crate::keys::{CellKey, Keys};
use crate::messages::Message;

/// One key: where one message travels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Topic {
    /// `<p>/world/clock`.
    Clock,
    /// `<p>/world/claim` (the world's queryable).
    Claim,
    /// `<p>/world/density` (puts and the world's queryable).
    Density,
    /// `<p>/world/view`.
    View,
    /// `<p>/world/alive` (the world's liveliness token).
    WorldAlive,
    /// `<p>/operator/edit`.
    Edit,
    /// `<p>/robot/<id>/pose`.
    Pose(u32),
    /// `<p>/robot/<id>/cmd`.
    Command(u32),
    /// `<p>/robot/<id>/hello`.
    Hello(u32),
    /// `<p>/alive/<id>` (a liveliness token).
    Alive(u32),
    /// `<p>/nb/<cx>/<cy>/<id>`: robot `id`'s key in a neighbourhood cell.
    Neighbourhood(CellKey, u32),
}

/// What a subscriber listens to: one topic, or a family of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Pattern {
    /// Exactly one topic.
    Exact(Topic),
    /// Every robot's key in one neighbourhood cell (`<p>/nb/<cx>/<cy>/*`).
    Cell(CellKey),
    /// Every robot's commands (`<p>/robot/*/cmd`).
    AllCommands,
    /// Every robot's hello (`<p>/robot/*/hello`).
    AllHellos,
    /// Every robot's pose (`<p>/robot/*/pose`): an in-process central
    /// controller only; no robot listens to another's pose.
    AllPoses,
    /// Every robot's liveliness token (`<p>/alive/*`).
    AllAlive,
}

impl Topic {
    /// The robot a topic belongs to (the id in its key), if any.
    pub fn robot(&self) -> Option<u32> {
        match *self {
            Topic::Pose(id)
            | Topic::Command(id)
            | Topic::Hello(id)
            | Topic::Alive(id)
            | Topic::Neighbourhood(_, id) => Some(id),
            Topic::Clock
            | Topic::Claim
            | Topic::Density
            | Topic::View
            | Topic::WorldAlive
            | Topic::Edit => None,
        }
    }

    /// The family pattern this topic belongs to besides [`Pattern::Exact`]
    /// (at most one): what a router must also look up to route it.
    pub fn family(&self) -> Option<Pattern> {
        match *self {
            Topic::Neighbourhood(cell, _) => Some(Pattern::Cell(cell)),
            Topic::Command(_) => Some(Pattern::AllCommands),
            Topic::Hello(_) => Some(Pattern::AllHellos),
            Topic::Pose(_) => Some(Pattern::AllPoses),
            Topic::Alive(_) => Some(Pattern::AllAlive),
            Topic::Clock
            | Topic::Claim
            | Topic::Density
            | Topic::View
            | Topic::WorldAlive
            | Topic::Edit => None,
        }
    }
}

impl Pattern {
    /// Whether `topic` matches.
    pub fn matches(&self, topic: &Topic) -> bool {
        match self {
            Pattern::Exact(t) => t == topic,
            other => topic.family().as_ref() == Some(other),
        }
    }
}

impl Message {
    /// Whether this message may travel on `topic`: its kind is the one the
    /// key carries, and a robot's message names as its sender the robot
    /// whose key it came on (with access control a robot may put only on its
    /// own keys; this stops it from speaking for another inside them).
    pub fn fits(&self, topic: &Topic) -> bool {
        let kind = matches!(
            (self, topic),
            (Message::Clock(_), Topic::Clock)
                | (Message::Claim(_), Topic::Claim)
                | (Message::Density(_), Topic::Density)
                | (Message::View(_), Topic::View)
                | (Message::Edit(_), Topic::Edit)
                | (Message::Pose(_), Topic::Pose(_))
                | (Message::Command(_), Topic::Command(_))
                | (Message::Hello(_), Topic::Hello(_))
                | (
                    Message::Position(_) | Message::W(_) | Message::Terms(_),
                    Topic::Neighbourhood(..)
                )
        );
        let sender = match self.sender() {
            Some(id) => topic.robot() == Some(id),
            None => true,
        };
        kind && sender
    }
}

impl Keys {
    /// The key expression of `topic`.
    pub fn key(&self, topic: &Topic) -> String {
        match *topic {
            Topic::Clock => self.clock(),
            Topic::Claim => self.claim(),
            Topic::Density => self.density(),
            Topic::View => self.view(),
            Topic::WorldAlive => self.world_alive(),
            Topic::Edit => self.edit(),
            Topic::Pose(id) => self.pose(id),
            Topic::Command(id) => self.command(id),
            Topic::Hello(id) => self.hello(id),
            Topic::Alive(id) => self.alive(id),
            Topic::Neighbourhood(cell, id) => self.neighbourhood(cell, id),
        }
    }

    /// The key expression of `pattern`.
    pub fn pattern(&self, pattern: &Pattern) -> String {
        match pattern {
            Pattern::Exact(t) => self.key(t),
            Pattern::Cell(c) => self.neighbourhood_cell(*c),
            Pattern::AllCommands => self.all_commands(),
            Pattern::AllHellos => self.all_hellos(),
            Pattern::AllPoses => format!("{}/robot/*/pose", self.prefix()),
            Pattern::AllAlive => self.all_alive(),
        }
    }

    /// The topic of a concrete key of this run, or `None` for a key that is
    /// not one of the protocol's (or another run's).
    pub fn topic(&self, key: &str) -> Option<Topic> {
        let rest = key.strip_prefix(self.prefix())?.strip_prefix('/')?;
        let parts: Vec<&str> = rest.split('/').collect();
        let id = |s: &str| s.parse::<u32>().ok();
        let cell = |x: &str, y: &str| {
            Some(CellKey {
                x: x.parse().ok()?,
                y: y.parse().ok()?,
            })
        };
        Some(match parts.as_slice() {
            ["world", "clock"] => Topic::Clock,
            ["world", "claim"] => Topic::Claim,
            ["world", "density"] => Topic::Density,
            ["world", "view"] => Topic::View,
            ["world", "alive"] => Topic::WorldAlive,
            ["operator", "edit"] => Topic::Edit,
            ["robot", i, "pose"] => Topic::Pose(id(i)?),
            ["robot", i, "cmd"] => Topic::Command(id(i)?),
            ["robot", i, "hello"] => Topic::Hello(id(i)?),
            ["alive", i] => Topic::Alive(id(i)?),
            ["nb", x, y, i] => Topic::Neighbourhood(cell(x, y)?, id(i)?),
            _ => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::{HelloMsg, PositionMsg};

    #[test]
    fn every_topic_round_trips_through_its_key() {
        let keys = Keys::new("coverage/run-1");
        let c = CellKey { x: 3, y: -1 };
        for t in [
            Topic::Clock,
            Topic::Claim,
            Topic::Density,
            Topic::View,
            Topic::WorldAlive,
            Topic::Edit,
            Topic::Pose(4),
            Topic::Command(0),
            Topic::Hello(u32::MAX),
            Topic::Alive(7),
            Topic::Neighbourhood(c, 9),
        ] {
            assert_eq!(keys.topic(&keys.key(&t)), Some(t), "{t:?}");
        }
        assert_eq!(keys.topic("coverage/run-2/world/clock"), None);
        assert_eq!(keys.topic("coverage/run-1/robot/x/pose"), None);
        assert_eq!(keys.topic("coverage/run-1/nb/1/2"), None);
    }

    #[test]
    fn families_match_their_members_only() {
        let c = CellKey { x: 1, y: 2 };
        assert!(Pattern::Cell(c).matches(&Topic::Neighbourhood(c, 5)));
        assert!(!Pattern::Cell(c).matches(&Topic::Neighbourhood(CellKey { x: 2, y: 2 }, 5)));
        assert!(Pattern::AllCommands.matches(&Topic::Command(3)));
        assert!(!Pattern::AllCommands.matches(&Topic::Hello(3)));
        assert!(Pattern::Exact(Topic::Clock).matches(&Topic::Clock));
        assert!(!Pattern::Exact(Topic::Pose(1)).matches(&Topic::Pose(2)));
    }

    #[test]
    fn a_message_fits_only_its_own_kind_of_key_and_sender() {
        let c = CellKey { x: 0, y: 0 };
        let p = Message::Position(PositionMsg::new(5, 0, [0.0, 0.0]));
        assert!(p.fits(&Topic::Neighbourhood(c, 5)));
        assert!(!p.fits(&Topic::Neighbourhood(c, 6)));
        assert!(!p.fits(&Topic::Hello(5)));
        let h = Message::Hello(HelloMsg::new(2, None));
        assert!(h.fits(&Topic::Hello(2)));
        assert!(!h.fits(&Topic::Hello(3)));
        assert!(!h.fits(&Topic::Clock));
    }
}
