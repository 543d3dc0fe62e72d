use serde::Serialize;

/// One row of `timeseries.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TickRow {
    /// Tick `k`.
    pub k: usize,
    /// `t_k = k · dt`.
    pub t: f64,
    /// `J(x_k, t_k)`.
    #[serde(rename = "J")]
    pub j: f64,
    /// `H(x_k, t_k)`.
    #[serde(rename = "H")]
    pub h: f64,
    /// `dt · Σ_{m<k} J_m` (left Riemann sum up to `t_k`).
    #[serde(rename = "cumulative_J")]
    pub cumulative_j: f64,
    /// `dt · Σ_{m<k} Σ_i ||u_i||²` (requested commands).
    pub cumulative_effort: f64,
    /// The same for the applied velocity of the controlled point.
    pub cumulative_effort_applied: f64,
}

/// The per-law figures of `metrics.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LawMetrics {
    /// `dt · Σ_{k<K} J(x_k, t_k)`.
    #[serde(rename = "integral_J")]
    pub integral_j: f64,
    /// `dt · Σ_{k<K} Σ_i ||u_i||²` of the single-integrator commands asked for.
    pub integral_effort: f64,
    /// The same for the controlled point's velocity after the limits
    /// (`v² + l²ω²` for the unicycle).
    pub integral_effort_applied: f64,
    /// `J(x_0, 0)`.
    #[serde(rename = "initial_J")]
    pub initial_j: f64,
    /// `J(x_K, t_K)`.
    #[serde(rename = "final_J")]
    pub final_j: f64,
    /// `max_k J(x_k, t_k)`.
    #[serde(rename = "max_J")]
    pub max_j: f64,
    /// `H(x_K, t_K)`.
    #[serde(rename = "final_H")]
    pub final_h: f64,
    /// Smallest distance between two robots' centres over the run (m).
    pub min_pairwise_distance: f64,
    /// Ticks at which some robot's centre was outside the arena.
    pub ticks_outside_arena: usize,
    /// The smallest signed distance from a robot's centre to an obstacle
    /// over the run (m; negative if one was inside). Absent without
    /// obstacles.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_obstacle_clearance: Option<f64>,
    /// Share of robot-ticks at which the safety constraints changed the
    /// command by more than [`SAFETY_CHANGE`] (0 without safety).
    pub safety_changed_share: f64,
    /// Mean `||u - u_nominal||` over all robot-ticks (m/s).
    pub safety_mean_deviation: f64,
    /// Number of steps `K`.
    pub steps: usize,
}

/// A command counts as changed by the safety constraints when it moved by
/// more than this (m/s): above the QP's own tolerance.
pub const SAFETY_CHANGE: f64 = 1e-6;

/// The observer's running bookkeeping.
#[derive(Debug, Clone)]
pub struct Metrics {
    dt: f64,
    rows: Vec<TickRow>,
    cum_j: f64,
    cum_effort: f64,
    cum_applied: f64,
    max_j: f64,
    min_distance: f64,
    outside: usize,
    clearance: f64,
    safety_changed: usize,
    safety_total: usize,
    safety_deviation: f64,
}

impl Metrics {
    /// Empty bookkeeping for a run with step `dt`.
    pub fn new(dt: f64) -> Self {
        Self {
            dt,
            rows: Vec::new(),
            cum_j: 0.0,
            cum_effort: 0.0,
            cum_applied: 0.0,
            max_j: f64::NEG_INFINITY,
            min_distance: f64::INFINITY,
            outside: 0,
            clearance: f64::INFINITY,
            safety_changed: 0,
            safety_total: 0,
            safety_deviation: 0.0,
        }
    }

    /// Records the state at tick `k`: `J`, `H`, the closest pair and whether
    /// a robot is outside. Call for `k = 0..=K`, before that tick's commands.
    pub fn record_state(&mut self, k: usize, j: f64, h: f64, min_distance: f64, any_outside: bool) {
        self.rows.push(TickRow {
            k,
            t: k as f64 * self.dt,
            j,
            h,
            cumulative_j: self.cum_j,
            cumulative_effort: self.cum_effort,
            cumulative_effort_applied: self.cum_applied,
        });
        self.cum_j += self.dt * j;
        self.max_j = self.max_j.max(j);
        self.min_distance = self.min_distance.min(min_distance);
        if any_outside {
            self.outside += 1;
        }
    }

    /// Records the smallest distance from a robot's centre to an obstacle
    /// at the tick last recorded (infinite without obstacles).
    pub fn record_clearance(&mut self, clearance: f64) {
        self.clearance = self.clearance.min(clearance);
    }

    /// Records the commands of the tick last recorded (`k < K`):
    /// `Σ_i ||u_i||²` asked for and applied.
    pub fn record_commands(&mut self, effort: f64, effort_applied: f64) {
        self.cum_effort += self.dt * effort;
        self.cum_applied += self.dt * effort_applied;
    }

    /// Records one robot's command against its nominal (pre-safety) one.
    pub fn record_safety(&mut self, u: nalgebra::Vector2<f64>, nominal: nalgebra::Vector2<f64>) {
        let d = (u - nominal).norm();
        self.safety_total += 1;
        self.safety_deviation += d;
        if d > SAFETY_CHANGE {
            self.safety_changed += 1;
        }
    }

    /// The rows so far.
    pub fn rows(&self) -> &[TickRow] {
        &self.rows
    }

    /// The figures of the run (call after the last `record_state`).
    pub fn summary(&self) -> LawMetrics {
        let first = self.rows.first();
        let last = self.rows.last();
        // The last state's J is not part of the left Riemann sum.
        let integral_j = last.map(|r| r.cumulative_j).unwrap_or(0.0);
        LawMetrics {
            integral_j,
            integral_effort: self.cum_effort,
            integral_effort_applied: self.cum_applied,
            initial_j: first.map(|r| r.j).unwrap_or(f64::NAN),
            final_j: last.map(|r| r.j).unwrap_or(f64::NAN),
            max_j: self.max_j,
            final_h: last.map(|r| r.h).unwrap_or(f64::NAN),
            min_pairwise_distance: self.min_distance,
            ticks_outside_arena: self.outside,
            min_obstacle_clearance: (self.clearance != f64::INFINITY).then_some(self.clearance),
            safety_changed_share: self.safety_changed as f64 / self.safety_total.max(1) as f64,
            safety_mean_deviation: self.safety_deviation / self.safety_total.max(1) as f64,
            steps: self.rows.len().saturating_sub(1),
        }
    }
}
