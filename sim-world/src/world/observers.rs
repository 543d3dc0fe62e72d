//! What the world does for observers: operator edits become versioned
//! density updates, and each tick becomes a frame for the live view and the
//! recording.

use coverage_density::DensityUpdate;
use coverage_dynamics::Pose;
use coverage_geometry::Vec2;
use coverage_sim::Observer;
use coverage_wire::{DensityMsg, Message, ViewMsg, ViewRobot, MAX_PAYLOAD};

use super::{World, EDIT_LEAD_TICKS};

impl World {
    /// Schedules the operator's pending edit as the next density update,
    /// once the previous update has started: it starts at the earliest
    /// [`EDIT_LEAD_TICKS`] ticks from now, and not before the previous
    /// transition is over. Announced before this tick's poses, which name
    /// its version, so every robot computes with it from the same tick.
    pub(super) async fn schedule_edit(&mut self, tick: u64) -> Result<(), String> {
        let dt = self.scenario.time.dt;
        let now = tick as f64 * dt;
        let density = &self.scenario.density;
        if density.updates.last().is_some_and(|u| u.start > now) {
            return Ok(()); // the previous one has not started yet
        }
        let Some(edit) = self.pending_edit.take() else {
            return Ok(());
        };
        let earliest = density.updates.last().map_or(0.0, |u| u.end());
        let update = DensityUpdate {
            version: density.latest_version() + 1,
            start: (now + EDIT_LEAD_TICKS * dt).max(earliest),
            duration: edit.transition.clamp(dt, coverage_view::TRANSITION_RANGE.1),
            bumps: edit.to_bumps(),
        };
        let summary = format!(
            "density version {}: {} bumps from t = {:.3} s over {:.2} s",
            update.version,
            update.bumps.len(),
            update.start,
            update.duration
        );
        if let Err(e) = self.scenario.density.push_update(update.clone()) {
            eprintln!("sim-world: operator edit refused: {e}");
            return Ok(());
        }
        eprintln!("sim-world: {summary}");
        if let Some(rec) = &mut self.recorder {
            rec.density_update(now, self.scenario.density.base, &update)
                .map_err(|e| e.to_string())?;
        }
        self.put(
            self.keys.density(),
            &Message::Density(DensityMsg::from(&update)),
        )
        .await
    }

    /// The tick's frame for observers: on the view key if anyone listens,
    /// and into the recording.
    #[allow(clippy::too_many_arguments)]
    pub(super) async fn publish_view(
        &mut self,
        tick: u64,
        steps: u64,
        j: f64,
        ids: &[u32],
        poses: &[Pose],
        points: &[Vec2],
        observer: &Observer,
    ) -> Result<(), String> {
        let listened = self
            .view_pub
            .matching_status()
            .await
            .map(|m| m.matching())
            .unwrap_or(false);
        if !listened && self.recorder.is_none() {
            return Ok(());
        }
        let domain = self.scenario.rect();
        let robots: Vec<ViewRobot> = ids
            .iter()
            .enumerate()
            .map(|(i, id)| {
                let p = domain.project(points[i]);
                let last = self.commands.get(id);
                let centroid = observer
                    .integrals
                    .get(i)
                    .map_or([p.x, p.y], |g| [g.centroid.x, g.centroid.y]);
                ViewRobot::new(
                    *id,
                    [poses[i].x, poses[i].y, poses[i].theta],
                    [p.x, p.y],
                    centroid,
                    last.map_or(0, |c| c.density_version),
                    last.map_or(0, |c| c.status),
                )
            })
            .collect();
        let cells: Vec<Vec<[f32; 2]>> = observer
            .cells
            .iter()
            .take(ids.len())
            .map(|c| {
                c.vertices
                    .iter()
                    .map(|v| [v.x as f32, v.y as f32])
                    .collect()
            })
            .collect();
        let t = tick as f64 * self.scenario.time.dt;
        let mut frame = ViewMsg::new(
            tick,
            t,
            steps,
            self.scenario.density.version_at(t),
            j,
            self.effort_total,
            robots,
            cells,
        );
        if let Some(rec) = &mut self.recorder {
            rec.frame(&frame).map_err(|e| e.to_string())?;
        }
        if listened {
            let mut bytes = self.traffic.encode(&Message::View(frame.clone()));
            if bytes.len() > MAX_PAYLOAD {
                // Too many cells for one payload: the poses still go.
                frame.cells.clear();
                bytes = self.traffic.encode(&Message::View(frame));
            }
            self.view_pub.put(bytes).await.map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}
