//! Who gets a connection, so that the operator can always open the view.
//!
//! - **Readers.** At most [`MAX_CONNECTIONS`] connections at once are
//!   served without a check (pages, requests, handshakes, idle sockets),
//!   and at most [`MAX_PER_PEER`] of them from one address: one host that
//!   opens hundreds of read-only pages holds a few slots, not the view.
//! - **Kept slots.** Once those are taken, [`OPERATOR_SLOTS`] more are
//!   kept for the operator. A connection on one must send a request that
//!   carries the operator's token within [`KEPT_HEAD_TIMEOUT`], else it is
//!   told the view is busy and closed; one address may hold at most
//!   [`KEPT_PER_PEER`] of them while its head is read, so one host's idle
//!   sockets cannot hold them all.
//!
//! The token is in the request, so it is known only once the head is read:
//! the slot is given at accept and checked by the server's guard.
//! Addresses are what the kernel reports: many clients behind one address
//! share its share, and a local attacker who sends from many loopback
//! addresses, or shares the operator's own, is held only by the timeouts.

use std::collections::HashMap;
use std::net::IpAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use tokio::sync::{OwnedSemaphorePermit, Semaphore};

/// Connections served at once without the operator's token; more go to a
/// kept slot or are answered 503 and closed.
pub const MAX_CONNECTIONS: usize = 256;
/// Of those, the most from one address.
pub const MAX_PER_PEER: usize = 32;
/// Slots beyond [`MAX_CONNECTIONS`] kept for requests with the operator's
/// token.
pub const OPERATOR_SLOTS: usize = 8;
/// Kept slots one address may hold while their heads are read.
pub const KEPT_PER_PEER: usize = 2;
/// A connection on a kept slot must send its whole request head this fast.
pub const KEPT_HEAD_TIMEOUT: Duration = Duration::from_secs(2);

/// Which pool a connection's slot is from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Pool {
    /// Any request is served.
    Reader,
    /// Only a request with the operator's token is served.
    Kept,
}

/// A connection's slot: held by whatever serves it, a page's WebSocket
/// included (it outlives the HTTP exchange that upgraded it). Dropping
/// the last clone gives the slot back.
#[derive(Clone)]
pub(crate) struct Slot {
    pub(crate) pool: Pool,
    held: Arc<Held>,
}

/// What a slot holds: its pool's permit and its address's count.
struct Held {
    _permit: OwnedSemaphorePermit,
    peers: Arc<Mutex<Peers>>,
    ip: IpAddr,
    pool: Pool,
    /// Whether the address's count still holds this slot.
    counted: AtomicBool,
}

impl Held {
    fn uncount(&self) {
        if self.counted.swap(false, Ordering::AcqRel) {
            self.peers
                .lock()
                .unwrap_or_else(PoisonError::into_inner)
                .release(self.ip, self.pool);
        }
    }
}

impl Drop for Held {
    fn drop(&mut self) {
        self.uncount();
    }
}

impl Slot {
    /// A kept slot stops counting against its address once its request is
    /// known to be the operator's: the address's next idle sockets do not
    /// shut the operator out.
    pub(crate) fn vouched(&self) {
        if self.pool == Pool::Kept {
            self.held.uncount();
        }
    }
}

/// Slots held per address, by pool; an address with none has no entry.
#[derive(Default)]
struct Peers {
    held: HashMap<IpAddr, [usize; 2]>,
}

impl Peers {
    fn count(&self, ip: IpAddr, pool: Pool) -> usize {
        self.held.get(&ip).map_or(0, |c| c[pool as usize])
    }

    fn take(&mut self, ip: IpAddr, pool: Pool) {
        self.held.entry(ip).or_default()[pool as usize] += 1;
    }

    fn release(&mut self, ip: IpAddr, pool: Pool) {
        if let Some(c) = self.held.get_mut(&ip) {
            c[pool as usize] = c[pool as usize].saturating_sub(1);
            if *c == [0, 0] {
                self.held.remove(&ip);
            }
        }
    }
}

/// The server's slots.
pub(crate) struct Slots {
    readers: Arc<Semaphore>,
    kept: Arc<Semaphore>,
    peers: Arc<Mutex<Peers>>,
}

/// Why a connection got no slot.
pub(crate) const BUSY: &str = "busy: too many connections to this view\n";

impl Slots {
    pub(crate) fn new() -> Self {
        Self {
            readers: Arc::new(Semaphore::new(MAX_CONNECTIONS)),
            kept: Arc::new(Semaphore::new(OPERATOR_SLOTS)),
            peers: Arc::new(Mutex::new(Peers::default())),
        }
    }

    /// A slot for a connection from `ip`: a reader's if the address has
    /// its share left and one is free, else a kept one, else none.
    pub(crate) fn admit(&self, ip: IpAddr) -> Option<Slot> {
        let ip = ip.to_canonical();
        let mut peers = self.peers.lock().unwrap_or_else(PoisonError::into_inner);
        let (pool, permit) = if peers.count(ip, Pool::Reader) < MAX_PER_PEER {
            match self.readers.clone().try_acquire_owned() {
                Ok(p) => (Pool::Reader, p),
                Err(_) => (Pool::Kept, self.kept_permit(&peers, ip)?),
            }
        } else {
            (Pool::Kept, self.kept_permit(&peers, ip)?)
        };
        peers.take(ip, pool);
        drop(peers);
        Some(Slot {
            pool,
            held: Arc::new(Held {
                _permit: permit,
                peers: self.peers.clone(),
                ip,
                pool,
                counted: AtomicBool::new(true),
            }),
        })
    }

    fn kept_permit(&self, peers: &Peers, ip: IpAddr) -> Option<OwnedSemaphorePermit> {
        if peers.count(ip, Pool::Kept) >= KEPT_PER_PEER {
            return None;
        }
        self.kept.clone().try_acquire_owned().ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ip(last: u8) -> IpAddr {
        IpAddr::from([10, 0, 0, last])
    }

    #[test]
    fn one_address_gets_its_share_then_kept_slots_then_nothing() {
        let slots = Slots::new();
        let mut held: Vec<Slot> = (0..MAX_PER_PEER)
            .map(|_| slots.admit(ip(1)).unwrap())
            .collect();
        assert!(held.iter().all(|s| s.pool == Pool::Reader));
        let kept: Vec<Slot> = (0..KEPT_PER_PEER)
            .map(|_| slots.admit(ip(1)).unwrap())
            .collect();
        assert!(kept.iter().all(|s| s.pool == Pool::Kept));
        assert!(slots.admit(ip(1)).is_none());
        // Another address is served as a reader.
        assert_eq!(slots.admit(ip(2)).unwrap().pool, Pool::Reader);
        // A slot given back is a slot to take again.
        held.pop();
        held.push(slots.admit(ip(1)).unwrap());
        assert_eq!(held.last().unwrap().pool, Pool::Reader);
        // The operator's kept slots no longer count against the address.
        for k in &kept {
            k.vouched();
        }
        assert_eq!(slots.admit(ip(1)).unwrap().pool, Pool::Kept);
        drop(kept);
        assert!(slots.peers.lock().unwrap().count(ip(1), Pool::Kept) == 0);
    }

    #[test]
    fn when_readers_fill_the_view_the_kept_slots_remain() {
        let slots = Slots::new();
        let per = MAX_PER_PEER;
        let readers: Vec<Slot> = (0..MAX_CONNECTIONS)
            .map(|i| slots.admit(ip(u8::try_from(i / per).unwrap())).unwrap())
            .collect();
        assert!(readers.iter().all(|s| s.pool == Pool::Reader));
        let mut kept = Vec::new();
        for i in 0..OPERATOR_SLOTS {
            let s = slots.admit(ip(100 + u8::try_from(i).unwrap())).unwrap();
            assert_eq!(s.pool, Pool::Kept);
            kept.push(s);
        }
        assert!(slots.admit(ip(200)).is_none());
        drop(readers);
        assert!(slots.peers.lock().unwrap().held.len() == OPERATOR_SLOTS);
        drop(kept);
        assert!(slots.peers.lock().unwrap().held.is_empty());
    }

    #[test]
    fn mapped_addresses_are_one_peer() {
        let slots = Slots::new();
        let v4 = IpAddr::from([127, 0, 0, 1]);
        let mapped = IpAddr::V6(std::net::Ipv4Addr::new(127, 0, 0, 1).to_ipv6_mapped());
        let _a: Vec<Slot> = (0..MAX_PER_PEER / 2)
            .map(|_| slots.admit(v4).unwrap())
            .collect();
        let _b: Vec<Slot> = (0..MAX_PER_PEER / 2)
            .map(|_| slots.admit(mapped).unwrap())
            .collect();
        assert_eq!(slots.admit(v4).unwrap().pool, Pool::Kept);
    }
}
