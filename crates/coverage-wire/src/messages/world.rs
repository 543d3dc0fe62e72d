//! World → robots: the clock of each tick and each robot's own pose.

use serde::{Deserialize, Serialize};

/// Where the world is within a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Phase {
    /// Poses of tick `k` are out; robots publish their positions. In
    /// lockstep the clock carries the tick's occupancy counts.
    Poses,
    /// Lockstep: a robot was lost during tick `k`; the clock carries the
    /// tick's counts without it, so nobody waits for its position.
    Recount,
    /// The run is over: robots stop.
    Finished,
}

/// World → everyone: the clock.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct ClockMsg {
    /// Tick `k`.
    pub tick: u64,
    /// `t_k = k · dt` (s).
    pub time: f64,
    /// Version of the density in force (changes with operator edits).
    pub density_version: u32,
    /// Where the tick is.
    pub phase: Phase,
    /// Whether the world runs in lockstep (robots wait until they have
    /// heard everyone the counts announce) or in real time (robots compute
    /// at a deadline).
    pub lockstep: bool,
    /// Lockstep: how many robots publish their position of this tick in
    /// each neighbourhood grid cell (row-major, `nx · ny` counts; empty in
    /// real time). Counts, not positions: they let a robot know when it has
    /// heard every robot of the cells it watches, whatever order Zenoh
    /// delivers the samples of different publishers in.
    pub occupancy: Vec<u16>,
    /// The ids of the robots taking part in this tick, strictly ascending
    /// (the decoder refuses any other order). A robot takes neighbours'
    /// messages of this tick or older only from these ids: a flood of
    /// forged ids is refused before it takes room or counts as heard.
    pub members: Vec<u32>,
    /// Each member's neighbourhood grid cell (row-major index) where the
    /// tick begins, in the order of `members` (empty: not given; else as
    /// many, as the decoder checks). A robot refuses a neighbour's position
    /// far from the cell the world puts it in, so a forged position cannot
    /// place a robot where its receiver never heard it (since protocol 8).
    pub member_cells: Vec<u32>,
}

/// World → robot `i` only: its own pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct PoseMsg {
    /// Tick `k`.
    pub tick: u64,
    /// `t_k` (s).
    pub time: f64,
    /// `[x, y, θ]` of the axle centre.
    pub pose: [f64; 3],
    /// Version of the density in force.
    pub density_version: u32,
    /// [`crate::DensityMsg::digest`] of that version's update (0 for the
    /// scenario's own density, version 0).
    pub density_digest: u64,
}

impl ClockMsg {
    /// A clock message.
    pub fn new(tick: u64, time: f64, density_version: u32, phase: Phase, lockstep: bool) -> Self {
        Self {
            tick,
            time,
            density_version,
            phase,
            lockstep,
            occupancy: Vec::new(),
            members: Vec::new(),
            member_cells: Vec::new(),
        }
    }

    /// The same clock naming the tick's members (any order: they are
    /// sorted, and repeats dropped).
    pub fn with_members(mut self, members: impl IntoIterator<Item = u32>) -> Self {
        self.members = members.into_iter().collect();
        self.members.sort_unstable();
        self.members.dedup();
        self
    }

    /// The same clock naming the tick's members and the grid cell of each
    /// (any order: sorted by id, the first of a repeated id kept).
    pub fn with_members_in(mut self, members: impl IntoIterator<Item = (u32, u32)>) -> Self {
        let mut pairs: Vec<(u32, u32)> = members.into_iter().collect();
        pairs.sort_by_key(|p| p.0);
        pairs.dedup_by_key(|p| p.0);
        self.members = pairs.iter().map(|p| p.0).collect();
        self.member_cells = pairs.iter().map(|p| p.1).collect();
        self
    }

    /// The grid cell the clock puts member `id` in, if it gives cells.
    pub fn member_cell(&self, id: u32) -> Option<u32> {
        let i = self.members.binary_search(&id).ok()?;
        self.member_cells.get(i).copied()
    }

    /// Whether robot `id` is one of the tick's members.
    pub fn is_member(&self, id: u32) -> bool {
        self.members.binary_search(&id).is_ok()
    }

    /// The same clock carrying a lockstep tick's occupancy counts.
    pub fn with_occupancy(mut self, occupancy: Vec<u16>) -> Self {
        self.occupancy = occupancy;
        self
    }
}

impl PoseMsg {
    /// A pose message.
    pub fn new(tick: u64, time: f64, pose: [f64; 3], density_version: u32) -> Self {
        Self {
            tick,
            time,
            pose,
            density_version,
            density_digest: 0,
        }
    }

    /// The same pose naming the digest of its density version's update.
    pub fn with_density_digest(mut self, digest: u64) -> Self {
        self.density_digest = digest;
        self
    }
}
