//! The fields of `metrics.json` a run's record adds per law: the swarm's
//! life (joins, failures, recovery, the partition check) and the timing of
//! a run over a network (late ticks, latency, wall time).

use std::collections::BTreeMap;

use super::{RunLog, RECOVERY_MARGIN};

impl RunLog {
    /// The per-law figures of a run about the swarm's life: joins,
    /// failures, recovery and the partition check (both kinds of run write
    /// them).
    pub fn swarm_fields(&self) -> BTreeMap<String, serde_json::Value> {
        let mut extra = BTreeMap::new();
        let (members, failures) = match &self.end {
            Some(e) => (e.members.clone(), e.failures.clone()),
            None => (Vec::new(), Vec::new()),
        };
        extra.insert(
            "robots_final".to_owned(),
            serde_json::json!(members.iter().map(|m| m.id).collect::<Vec<_>>()),
        );
        extra.insert(
            "joins".to_owned(),
            serde_json::json!(members
                .iter()
                .filter(|m| m.joined_at > 0)
                .map(|m| serde_json::json!({"id": m.id, "joined_at_tick": m.joined_at}))
                .collect::<Vec<_>>()),
        );
        extra.insert(
            "failures".to_owned(),
            serde_json::json!(failures
                .iter()
                .map(|f| serde_json::json!({
                    "id": f.id,
                    "killed_at": f.killed_at,
                    "detected_after_s": f.detected_at.map(|d| d - f.killed_at),
                }))
                .collect::<Vec<_>>()),
        );
        // From the first failure until J is back within the margin of its
        // level before it (null if it never is).
        let recovery = failures.first().and_then(|first| {
            let t0 = failures
                .iter()
                .map(|f| f.killed_at)
                .fold(f64::INFINITY, f64::min);
            // J's level when the first went.
            let j_before = self.j_at(first.killed_at);
            // A swarm with nobody left has J = 0 and recovered nothing.
            self.metrics
                .rows()
                .iter()
                .zip(&self.robot_counts)
                .find(|(r, n)| **n > 0 && r.t > t0 && r.j <= j_before + RECOVERY_MARGIN)
                .map(|(r, _)| r.t - t0)
        });
        extra.insert(
            "robots_left".to_owned(),
            serde_json::json!(self.robot_counts.last()),
        );
        extra.insert("recovery_time_s".to_owned(), serde_json::json!(recovery));
        extra.insert(
            "recovery_margin".to_owned(),
            serde_json::json!(RECOVERY_MARGIN),
        );
        extra.insert(
            "partition_error_max".to_owned(),
            serde_json::json!(self.partition_error),
        );
        extra.insert(
            "partition_checked_ticks".to_owned(),
            serde_json::json!(self.partition_ticks),
        );
        extra
    }

    /// The per-law figures about timing that only a run over a network
    /// measures (wall time, late ticks, latency).
    pub fn timing_fields(&self) -> BTreeMap<String, serde_json::Value> {
        let mut extra = BTreeMap::new();
        let mode = if self.lockstep {
            "lockstep"
        } else {
            "realtime"
        };
        extra.insert("mode".to_owned(), serde_json::json!(mode));
        if let Some(wall) = self
            .end
            .as_ref()
            .map(|e| e.tick_wall)
            .filter(|w| !w.is_zero())
        {
            extra.insert(
                "tick_wall_seconds".to_owned(),
                serde_json::json!(wall.as_secs_f64()),
            );
            extra.insert(
                "ticks_per_second".to_owned(),
                serde_json::json!(self.ticks as f64 / wall.as_secs_f64()),
            );
        }
        let mut lat = self.latencies_ms.clone();
        let percentile = crate::network::percentile::<f64>;
        lat.sort_by(f64::total_cmp);
        extra.insert("ticks".to_owned(), serde_json::json!(self.ticks));
        extra.insert("late_ticks".to_owned(), serde_json::json!(self.late_ticks));
        if !self.lockstep {
            extra.insert(
                "late_ticks_first".to_owned(),
                serde_json::json!(self.late_first),
            );
        }
        extra.insert(
            "late_robot_ticks".to_owned(),
            serde_json::json!(self.late_robot_ticks),
        );
        extra.insert(
            "ticks_with_missing_robots".to_owned(),
            serde_json::json!(self.missing_ticks),
        );
        // A robot-tick is on time when the tick's own command was in when
        // the world applied it (a silent member's ticks count as late).
        extra.insert(
            "robot_ticks".to_owned(),
            serde_json::json!(self.robot_ticks),
        );
        extra.insert(
            "robot_on_time_share".to_owned(),
            serde_json::json!(on_time(self.robot_ticks_without_command, self.robot_ticks)),
        );
        let lost = self.net.losses();
        extra.insert(
            "messages_lost".to_owned(),
            serde_json::json!({
                "pose": lost.pose.saturating_sub(lost.pose_replaced),
                "clock": lost.clock,
                "position": lost.position,
                "command": self.robot_ticks_without_command,
            }),
        );
        extra.insert(
            "messages_replaced".to_owned(),
            serde_json::json!({ "pose": lost.pose_replaced }),
        );
        extra.insert(
            "on_time_share".to_owned(),
            serde_json::json!(on_time(self.late_ticks, self.ticks)),
        );
        for (name, q) in [("p50", 0.5), ("p90", 0.9), ("p99", 0.99)] {
            extra.insert(
                format!("latency_ms_{name}"),
                serde_json::json!(percentile(&lat, q)),
            );
        }
        extra.insert("latency_ms_max".to_owned(), serde_json::json!(lat.last()));
        extra
    }
}

/// The share of `all` that was not `late` (1 when there was nothing).
fn on_time(late: u64, all: u64) -> f64 {
    if all > 0 {
        1.0 - late as f64 / all as f64
    } else {
        1.0
    }
}
