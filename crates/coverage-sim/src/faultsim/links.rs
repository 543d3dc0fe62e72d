//! The simulated network a schedule runs on: latency on every delivery,
//! the schedule's spells, and loss that lasts the whole run.

use std::time::Duration;

use coverage_core::Time;
use coverage_wire::Path;

use super::schedule::{Episode, Rng};
use crate::bus::{Delivery, Links, NodeId};

/// Loss that lasts the whole run: on every link, or on one robot's link to
/// the world (both ways). A best-effort message on it is lost; a reliable
/// one is resent, [`RETRANSMIT`] later each time it is lost, as TCP does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Loss {
    /// The probability that a delivery is lost.
    pub rate: f64,
    /// Only robot `id`'s link (`None`: every link).
    pub robot: Option<u32>,
}

/// The most a run's sustained loss is drawn to be.
pub const MAX_LOSS: f64 = 0.3;

/// How long a reliable link takes to resend a lost message: Linux's
/// smallest TCP retransmission timeout.
pub const RETRANSMIT: Duration = Duration::from_millis(200);

/// The simulated network: a small random latency on every delivery, worse
/// (and lossy) during the schedule's spells.
#[derive(Debug, Clone)]
pub struct FaultLinks {
    rng: Rng,
    episodes: Vec<Episode>,
    loss: Option<Loss>,
    /// The node of the robot whose link loses ([`Loss::robot`]), once
    /// known.
    lossy_node: Option<NodeId>,
}

/// Every delivery takes between these (µs): loopback Zenoh through a router.
const BASE_LATENCY_US: (f64, f64) = (100.0, 1000.0);
/// A dead process's liveliness token is seen to go after this (ms): what
/// ZENOH-NOTES measured for SIGKILL.
const TOKEN_LOSS_MS: (f64, f64) = (3.0, 11.0);

impl FaultLinks {
    /// The network of a schedule.
    pub fn new(seed: u64, episodes: Vec<Episode>) -> Self {
        Self {
            rng: Rng::new(seed.wrapping_mul(0x2545_f491_4f6c_dd1d) ^ 0xabcd),
            episodes,
            loss: None,
            lossy_node: None,
        }
    }

    /// The same network, losing messages all along as `loss` says.
    pub fn with_loss(mut self, loss: Option<Loss>) -> Self {
        self.loss = loss;
        self
    }

    /// The node of the robot whose link loses.
    pub fn set_lossy_node(&mut self, node: NodeId) {
        self.lossy_node = Some(node);
    }

    /// The sustained loss of a delivery from `from` to `to`, if any.
    fn sustained(&self, from: NodeId, to: NodeId) -> Option<f64> {
        let loss = self.loss?;
        match loss.robot {
            None => Some(loss.rate),
            Some(_) => self
                .lossy_node
                .filter(|n| *n == from || *n == to)
                .map(|_| loss.rate),
        }
    }

    fn latency(&mut self) -> Duration {
        let us = self.rng.range(BASE_LATENCY_US.0, BASE_LATENCY_US.1);
        Duration::from_nanos((us * 1e3) as u64)
    }
}

impl Links for FaultLinks {
    fn deliver(&mut self, now: Time, from: NodeId, to: NodeId, path: Path) -> Delivery {
        let delivery = self.spell_delivery(now);
        let Some(rate) = self.sustained(from, to) else {
            return delivery;
        };
        match (delivery, path) {
            (Delivery::Dropped, _) => Delivery::Dropped,
            (_, Path::BestEffort) if self.rng.chance(rate) => Delivery::Dropped,
            (d, Path::BestEffort) => d,
            (d, Path::Reliable) => {
                // Resent until it goes through (at most a few times: the
                // rate is at most MAX_LOSS).
                let mut extra = Duration::ZERO;
                while extra < RETRANSMIT * 8 && self.rng.chance(rate) {
                    extra += RETRANSMIT;
                }
                d.later(extra)
            }
        }
    }

    fn token_loss(&mut self) -> Duration {
        Duration::from_secs_f64(self.rng.range(TOKEN_LOSS_MS.0, TOKEN_LOSS_MS.1) / 1e3)
    }
}

impl FaultLinks {
    /// What the schedule's spells do to a delivery at `now`.
    fn spell_delivery(&mut self, now: Time) -> Delivery {
        let spell = self
            .episodes
            .iter()
            .find(|e| e.start <= now && now < e.end)
            .copied();
        match spell {
            None => Delivery::Once(self.latency()),
            Some(e) => {
                if self.rng.chance(e.drop) {
                    return Delivery::Dropped;
                }
                let twice = self.rng.chance(e.duplicate);
                let mut late = || {
                    let extra = e.delay.mul_f64(self.rng.unit());
                    self.latency() + extra
                };
                let first = late();
                if twice {
                    Delivery::Twice(first, late())
                } else {
                    Delivery::Once(first)
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tally(links: &mut FaultLinks, from: NodeId, to: NodeId, path: Path) -> (usize, usize) {
        let (mut lost, mut late) = (0, 0);
        for _ in 0..10_000 {
            match links.deliver(Time::ZERO, from, to, path) {
                Delivery::Dropped => lost += 1,
                d if d.first().is_some_and(|l| l >= RETRANSMIT) => late += 1,
                _ => {}
            }
        }
        (lost, late)
    }

    #[test]
    fn sustained_loss_drops_best_effort_and_resends_reliable() {
        let loss = Loss {
            rate: 0.2,
            robot: None,
        };
        let mut links = FaultLinks::new(7, Vec::new()).with_loss(Some(loss));
        let (lost, late) = tally(&mut links, 0, 1, Path::BestEffort);
        assert!((1700..2300).contains(&lost), "{lost} of 10 000 lost");
        assert_eq!(late, 0);
        let (lost, late) = tally(&mut links, 0, 1, Path::Reliable);
        assert_eq!(lost, 0, "a reliable message is never lost");
        assert!((1700..2300).contains(&late), "{late} of 10 000 resent");
    }

    #[test]
    fn a_lossy_robot_link_loses_only_to_and_from_that_robot() {
        let loss = Loss {
            rate: 0.3,
            robot: Some(4),
        };
        let mut links = FaultLinks::new(7, Vec::new()).with_loss(Some(loss));
        links.set_lossy_node(5);
        assert!(tally(&mut links, 0, 5, Path::BestEffort).0 > 2000);
        assert!(tally(&mut links, 5, 0, Path::BestEffort).0 > 2000);
        assert_eq!(tally(&mut links, 0, 3, Path::BestEffort).0, 0);
    }
}
