//! What the network does to each delivery: the policy the bus asks for
//! every message (zero latency in process; seeded delays, drops and
//! duplicates in the fault simulator).

use std::time::Duration;

use coverage_core::Time;

use coverage_wire::Path;

use super::NodeId;

/// What the network does to one delivery.
pub trait Links: Send {
    /// What happens to a message from `from` to `to` on `path` (the path
    /// a real-time run puts it on: [`coverage_wire::path`]; queries and
    /// replies are reliable).
    fn deliver(&mut self, now: Time, from: NodeId, to: NodeId, path: Path) -> Delivery;
    /// How long after a node dies its liveliness tokens are seen to go.
    fn token_loss(&mut self) -> Duration {
        Duration::ZERO
    }
}

/// What the network does to one message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delivery {
    /// Lost.
    Dropped,
    /// Arrives after this latency.
    Once(Duration),
    /// Arrives twice.
    Twice(Duration, Duration),
}

impl Delivery {
    /// The latencies of the copies that arrive, in order.
    pub fn latencies(self) -> impl Iterator<Item = Duration> {
        let (a, b) = match self {
            Delivery::Dropped => (None, None),
            Delivery::Once(d) => (Some(d), None),
            Delivery::Twice(d, e) => (Some(d), Some(e)),
        };
        a.into_iter().chain(b)
    }

    /// The same, each copy `extra` later.
    #[must_use]
    pub fn later(self, extra: Duration) -> Self {
        match self {
            Delivery::Dropped => Delivery::Dropped,
            Delivery::Once(d) => Delivery::Once(d + extra),
            Delivery::Twice(d, e) => Delivery::Twice(d + extra, e + extra),
        }
    }

    /// The latency of the first copy, if any arrives.
    pub fn first(self) -> Option<Duration> {
        self.latencies().next()
    }
}

/// Every message arrives at once, exactly once: the in-process simulation.
#[derive(Debug, Clone, Copy, Default)]
pub struct Instant;

impl Links for Instant {
    fn deliver(&mut self, _: Time, _: NodeId, _: NodeId, _: Path) -> Delivery {
        Delivery::Once(Duration::ZERO)
    }
}
