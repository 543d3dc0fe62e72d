use serde::Serialize;

/// One robot in a snapshot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SnapshotRobot {
    /// Robot id.
    pub id: u32,
    /// The axle centre and heading `[x, y, θ]`.
    pub pose: [f64; 3],
    /// The controlled point (projected onto the arena).
    pub point: [f64; 2],
    /// Its cell's vertices, counter-clockwise.
    pub cell: Vec<[f64; 2]>,
    /// Its cell's centroid.
    pub centroid: [f64; 2],
    /// The last positions of the controlled point, oldest first.
    pub trail: Vec<[f64; 2]>,
}

/// The swarm at one tick (for Fig. 3-like plots).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Snapshot {
    /// Tick.
    pub k: usize,
    /// Time.
    pub t: f64,
    /// Every robot.
    pub robots: Vec<SnapshotRobot>,
}
