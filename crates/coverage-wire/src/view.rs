//! What the world publishes for observers (the live view, recorders).

use serde::{Deserialize, Serialize};

/// One robot as the world sees it at a tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct ViewRobot {
    /// Its id.
    pub id: u32,
    /// `[x, y, θ]` of the axle centre.
    pub pose: [f64; 3],
    /// Its controlled point `[x, y]`.
    pub point: [f64; 2],
    /// The centroid of its cell at this tick.
    pub centroid: [f64; 2],
    /// The density version of its last command (what it computed with).
    pub density_version: u32,
    /// Its last law status (see [`crate::CommandMsg::status`]).
    pub status: u8,
}

/// World → observers, once per tick: poses, cells and metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct ViewMsg {
    /// Tick.
    pub tick: u64,
    /// `t_k` (s).
    pub time: f64,
    /// Ticks in the whole run.
    pub steps: u64,
    /// Density version in force at `t_k`.
    pub density_version: u32,
    /// `J(t_k)`.
    pub j: f64,
    /// Cumulative effort `Σ dt ‖u‖²` up to `t_k`.
    pub effort: f64,
    /// The robots, by id.
    pub robots: Vec<ViewRobot>,
    /// Each robot's clipped cell (same order as `robots`; counter-clockwise
    /// vertices). Empty when the cells would not fit in one payload.
    pub cells: Vec<Vec<[f32; 2]>>,
}

impl ViewRobot {
    /// A robot's view.
    pub fn new(
        id: u32,
        pose: [f64; 3],
        point: [f64; 2],
        centroid: [f64; 2],
        density_version: u32,
        status: u8,
    ) -> Self {
        Self {
            id,
            pose,
            point,
            centroid,
            density_version,
            status,
        }
    }
}

impl ViewMsg {
    /// A frame.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        tick: u64,
        time: f64,
        steps: u64,
        density_version: u32,
        j: f64,
        effort: f64,
        robots: Vec<ViewRobot>,
        cells: Vec<Vec<[f32; 2]>>,
    ) -> Self {
        Self {
            tick,
            time,
            steps,
            density_version,
            j,
            effort,
            robots,
            cells,
        }
    }
}
