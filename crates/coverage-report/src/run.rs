//! A run's files from its [`RunLog`]s: the same writer for `swarm compare`
//! (several laws in-process) and `sim-world` (one law over the network).

use std::collections::BTreeMap;
use std::path::Path;

use coverage_runlog::{RunLog, TickRow};
use coverage_scenario::Scenario;

use crate::files::io_err;
use crate::{
    line_plots, snapshot_plot, summary_table, write_metrics, write_timeseries, LawReport,
    ReportError,
};

/// Which files to write besides `metrics.json`, `timeseries.csv` and
/// `scenario.toml`.
#[derive(Debug, Clone, Default)]
pub struct RunFiles {
    /// The PNG/SVG figures.
    pub plots: bool,
    /// Every pose at every tick: `poses.csv` for a single distributed run,
    /// `poses_<law>.csv` per law otherwise.
    pub poses: Option<PosesFile>,
    /// The distributed run's timing fields in `metrics.json`, and
    /// `network.json` with the world's count of rejected payloads.
    pub network: Option<u64>,
    /// Extra top-level fields of `metrics.json`.
    pub top: BTreeMap<String, serde_json::Value>,
}

/// How the poses file is named.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PosesFile {
    /// `poses.csv` (one law).
    Single,
    /// `poses_<law>.csv`.
    PerLaw,
}

/// Each law's report and the top-level fields of `metrics.json` for a run
/// (what [`write_run`] writes there; [`crate::metrics_text`] makes the
/// file's text of them).
pub fn run_reports<'a>(
    scenario: &Scenario,
    runs: &[(&'a str, &RunLog)],
    files: &RunFiles,
) -> (
    Vec<(&'a str, LawReport)>,
    BTreeMap<String, serde_json::Value>,
) {
    let reports: Vec<(&str, LawReport)> = runs
        .iter()
        .map(|(law, log)| {
            let mut extra = log.swarm_fields();
            if files.network.is_some() {
                extra.extend(log.timing_fields());
            }
            (
                *law,
                LawReport {
                    metrics: log.summary(),
                    statuses: log.statuses(),
                    extra,
                },
            )
        })
        .collect();
    let mut top = files.top.clone();
    top.insert("robots".into(), scenario.robot_count().into());
    top.insert("dt".into(), scenario.time.dt.into());
    top.insert("steps".into(), scenario.steps().into());
    top.insert(
        "dynamics".into(),
        serde_json::to_value(scenario.dynamics.model).unwrap_or_default(),
    );
    (reports, top)
}

/// Writes every file of a run into `dir` and returns the summary table.
/// The scenario written is `scenario` with the density as the run ended
/// (operator edits included as `[[density.update]]`), so `swarm compare`
/// on it replays the run.
///
/// # Errors
/// [`ReportError`] naming a file that could not be written.
pub fn write_run(
    dir: &Path,
    scenario: &Scenario,
    runs: &[(&str, &RunLog)],
    files: &RunFiles,
) -> Result<String, ReportError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let (reports, top) = run_reports(scenario, runs, files);
    write_metrics(dir, &scenario.name, &reports, &top)?;
    let series: Vec<(&str, &[TickRow])> = runs
        .iter()
        .map(|(law, log)| (*law, log.metrics().rows()))
        .collect();
    write_timeseries(dir, &series)?;
    let mut ended = scenario.clone();
    if let Some(end) = runs.first().and_then(|(_, log)| log.end()) {
        ended.density = end.density.clone();
    }
    let path = dir.join("scenario.toml");
    std::fs::write(&path, ended.to_toml()).map_err(io_err(&path))?;
    if let Some(naming) = files.poses {
        for (law, log) in runs {
            let name = match naming {
                PosesFile::Single => "poses.csv".to_owned(),
                PosesFile::PerLaw => format!("poses_{law}.csv"),
            };
            let path = dir.join(name);
            let csv = log.poses_csv().unwrap_or_else(|| "k,id,x,y,theta\n".into());
            std::fs::write(&path, csv).map_err(io_err(&path))?;
        }
    }
    if let (Some(world_rejected), Some((_, log))) = (files.network, runs.first()) {
        let path = dir.join("network.json");
        let text = serde_json::to_string_pretty(&log.network(world_rejected)).unwrap_or_default();
        std::fs::write(&path, text + "\n").map_err(io_err(&path))?;
    }
    if files.plots {
        line_plots(dir, &series)?;
        for (law, log) in runs {
            for s in log.snapshots() {
                let base = dir.join(format!("snapshot_{law}_t{:03.0}s", s.t));
                snapshot_plot(&base, &ended, law, s)?;
            }
        }
    }
    Ok(summary_table(&scenario.name, &reports))
}
