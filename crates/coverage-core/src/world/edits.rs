//! Operator edits become versioned density updates.

use coverage_density::DensityUpdate;
use coverage_wire::{DensityMsg, Message, Topic, MAX_TRANSITION};

use super::{WorldCore, WorldNotice, WorldOutput, EDIT_LEAD_TICKS};
use crate::io::Net;

impl WorldCore {
    /// Schedules the operator's pending edit as the next density update,
    /// once the previous update has started: it starts at the earliest
    /// [`EDIT_LEAD_TICKS`] ticks from now, and not before the previous
    /// transition is over. Announced before this tick's poses, which name
    /// its version, so every robot computes with it from the same tick.
    pub(super) fn schedule_edit(&mut self, tick: u64, out: &mut Vec<WorldOutput>) {
        let dt = self.scenario.time.dt;
        let now = tick as f64 * dt;
        let density = &self.scenario.density;
        if density.updates.last().is_some_and(|u| u.start > now) {
            return; // the previous one has not started yet
        }
        let Some(edit) = self.pending_edit.take() else {
            return;
        };
        let earliest = density.updates.last().map_or(0.0, |u| u.end());
        let update = DensityUpdate {
            version: density.latest_version().saturating_add(1),
            start: (now + EDIT_LEAD_TICKS * dt).max(earliest),
            duration: edit.transition.clamp(dt, MAX_TRANSITION),
            bumps: edit.to_bumps(),
        };
        if let Err(e) = self.scenario.density.push_update(update.clone()) {
            out.push(WorldOutput::Notice(WorldNotice::EditRefused(e.to_string())));
            return;
        }
        out.push(WorldOutput::Notice(WorldNotice::Scheduled {
            version: update.version,
            bumps: update.bumps.len(),
            start: update.start,
            duration: update.duration,
        }));
        out.push(WorldOutput::Net(Net::Put(
            Topic::Density,
            Message::Density(DensityMsg::from(&update)),
        )));
        out.push(WorldOutput::Scheduled { t: now, update });
    }
}
