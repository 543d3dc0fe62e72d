//! What a robot hears from its Delaunay neighbours in a tick's second
//! exchange (Lee–Neumann and `min_energy_swarm`).

use crate::Vec2;

/// One Delaunay neighbour's share of a tick's second exchange.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heard {
    /// The neighbour's id.
    pub id: u32,
    /// Lee–Neumann: the neighbour's `w_j`. `min_energy_swarm`: its term for
    /// this robot, `(∂G_j/∂x_i)ᵀ e_j`.
    pub v: Vec2,
    /// `min_energy_swarm`: the neighbour's shared rate `∂G_j/∂t - κ_f e_j`
    /// ([`crate::swarm_law::shared_rate`]; zero otherwise).
    pub dg_dt: Vec2,
}

impl Heard {
    /// A share without a rate (Lee–Neumann's `w_j`).
    pub fn new(id: u32, v: Vec2) -> Self {
        Self {
            id,
            v,
            dg_dt: Vec2::zeros(),
        }
    }

    /// The same share with the neighbour's shared rate.
    pub fn with_rate(self, dg_dt: Vec2) -> Self {
        Self { dg_dt, ..self }
    }

    /// The share of neighbour `id` in `heard`, if there is one.
    pub fn find(heard: &[Heard], id: u32) -> Option<&Heard> {
        heard.iter().find(|h| h.id == id)
    }
}
