//! Robot → world: a robot's hello, its command with its counts of the
//! tick, and the world's answer to a claim for an id.

use serde::{Deserialize, Serialize};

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
    /// Messages of a tick it never took (lost, or replaced by a newer one
    /// before it could take them).
    pub losses: Losses,
}

/// A receiver's count of the messages of a tick it never took, by kind
/// (cumulative, saturating at `u32::MAX`; PROTOCOL.md, "Two paths"). A
/// best-effort message lost costs its tick only: the next one replaces it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[non_exhaustive]
pub struct Losses {
    /// The robot's own poses skipped: ticks between two poses it took.
    pub pose: u32,
    /// Of those, the ones that came but were replaced by a newer pose
    /// before the robot could take them.
    pub pose_replaced: u32,
    /// The world's clocks skipped: ticks between two clocks it took.
    pub clock: u32,
    /// Neighbours' positions missed: a neighbour's next position came more
    /// than its publishing period after the one before.
    pub position: u32,
}

impl Losses {
    /// All of them but the replaced poses (which the poses count).
    pub fn total(&self) -> u64 {
        [self.pose, self.clock, self.position]
            .iter()
            .fold(0u64, |a, b| a.saturating_add(u64::from(*b)))
    }
}

/// A receiver's messages refused after decoding, by reason (cumulative,
/// saturating at `u32::MAX`: it rides on every command, so it stays small),
/// named as in `network.json`: the reasons of `coverage_core::Rejection`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[non_exhaustive]
pub struct Rejections {
    /// Its kind or sender does not fit the key it came on.
    pub wrong_key: u32,
    /// A tick further ahead than any genuine one.
    pub future_tick: u32,
    /// A tick further behind than any that still counts.
    pub stale_tick: u32,
    /// A `Finished` clock that was not plausible yet.
    pub early_finish: u32,
    /// A new sender past the most a robot keeps.
    pub too_many_senders: u32,
    /// A neighbour's message from an id the world's clock does not name.
    pub not_member: u32,
    /// An id the swarm does not admit.
    pub unknown_id: u32,
    /// A density update no pose of the world confirmed.
    pub unconfirmed_density: u32,
    /// A neighbour's position no robot could be at.
    pub implausible_position: u32,
    /// An operator's edit from the network that the world does not take.
    pub edit_without_authority: u32,
    /// A second, different clock of a lockstep tick.
    pub conflicting_clock: u32,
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
            self.unknown_id,
            self.unconfirmed_density,
            self.implausible_position,
            self.edit_without_authority,
            self.conflicting_clock,
        ]
        .iter()
        .fold(0u64, |a, b| a.saturating_add(u64::from(*b)))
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
            losses: Losses::default(),
        }
    }

    /// These counters with the messages of a tick never taken.
    #[must_use]
    pub fn with_losses(mut self, losses: Losses) -> Self {
        self.losses = losses;
        self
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
