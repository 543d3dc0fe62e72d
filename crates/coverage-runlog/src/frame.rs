//! A tick's frame for the live view and the recording.

use coverage_wire::{ViewMsg, ViewRobot};

use coverage_core::TickState;

use crate::{Observation, Observer};

/// The frame of the tick the world began in `state`, with the points, cells
/// and centroids of its observation `seen` (made by `observer`).
pub fn view_frame(state: &TickState, seen: &Observation, observer: &Observer) -> ViewMsg {
    let robots: Vec<ViewRobot> = state
        .ids
        .iter()
        .zip(state.poses.iter().zip(&seen.points))
        .enumerate()
        .map(|(i, (id, (&pose, &p)))| {
            let centroid = observer
                .integrals
                .get(i)
                .map_or([p.x, p.y], |g| [g.centroid.x, g.centroid.y]);
            let (status, version) = state.last.get(i).copied().unwrap_or((0, 0));
            ViewRobot::new(
                *id,
                [pose.x, pose.y, pose.theta],
                [p.x, p.y],
                centroid,
                version,
                status,
            )
        })
        .collect();
    let cells: Vec<Vec<[f32; 2]>> = observer
        .cells
        .iter()
        .take(state.ids.len())
        .map(|c| {
            c.vertices
                .iter()
                .map(|v| [v.x as f32, v.y as f32])
                .collect()
        })
        .collect();
    ViewMsg::new(
        state.k,
        state.t,
        state.steps,
        state.density_version,
        seen.j,
        state.effort_total,
        robots,
        cells,
    )
}
