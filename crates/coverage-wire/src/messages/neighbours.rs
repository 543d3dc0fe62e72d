//! Robot → its neighbourhood: a robot's position, and the second exchange
//! (Lee–Neumann's `w`, `min_energy_swarm`'s terms).

use serde::{Deserialize, Serialize};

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
