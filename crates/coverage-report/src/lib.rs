//! A run's outputs on disk: `metrics.json`, `timeseries.csv`, the figures of
//! the paper (PNG and SVG), and a summary table for the terminal.
//!
//! This is the only library crate that writes files; the simulation hands it
//! plain data.

mod files;
mod plot;
mod run;
mod table;

pub use files::{metrics_text, write_metrics, write_timeseries, LawReport, ReportError};
pub use plot::{cost_effort_plot, line_plots, snapshot_plot, SweepPoint};
pub use run::{run_reports, write_run, PosesFile, RunFiles};
pub use table::summary_table;
