use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

use coverage_runlog::{LawMetrics, StatusCounts, TickRow};

/// Why an output could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file could not be created or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A plot could not be drawn.
    #[error("{path}: cannot draw the plot: {message}")]
    Plot {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
}

pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> ReportError + '_ {
    move |source| ReportError::Io {
        path: path.to_owned(),
        source,
    }
}

/// One law's figures, as `metrics.json` lists them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LawReport {
    /// The metrics.
    #[serde(flatten)]
    pub metrics: LawMetrics,
    /// Robot-ticks per law status.
    pub statuses: StatusCounts,
    /// Extra per-law fields (for example a distributed run's timing).
    #[serde(flatten)]
    pub extra: BTreeMap<String, serde_json::Value>,
}

#[derive(Serialize)]
struct MetricsFile<'a> {
    scenario: &'a str,
    laws: BTreeMap<&'a str, &'a LawReport>,
    #[serde(flatten)]
    extra: &'a BTreeMap<String, serde_json::Value>,
}

/// Writes `dir/metrics.json`: `{"scenario": ..., "laws": {law: {...}}, ...extra}`.
///
/// # Errors
/// [`ReportError::Io`] naming the file.
pub fn write_metrics(
    dir: &Path,
    scenario: &str,
    laws: &[(&str, LawReport)],
    extra: &BTreeMap<String, serde_json::Value>,
) -> Result<PathBuf, ReportError> {
    let path = dir.join("metrics.json");
    let text = metrics_text(scenario, laws, extra);
    std::fs::write(&path, text + "\n").map_err(io_err(&path))?;
    Ok(path)
}

/// The text of `metrics.json` (without its final newline).
pub fn metrics_text(
    scenario: &str,
    laws: &[(&str, LawReport)],
    extra: &BTreeMap<String, serde_json::Value>,
) -> String {
    let file = MetricsFile {
        scenario,
        laws: laws.iter().map(|(k, v)| (*k, v)).collect(),
        extra,
    };
    serde_json::to_string_pretty(&file).unwrap_or_else(|_| "{}".into())
}

/// Writes `dir/timeseries.csv`: one row per law and tick with `t`, `J`, `H`,
/// the cumulative cost and the cumulative effort (asked for and applied).
///
/// # Errors
/// [`ReportError::Io`] naming the file.
pub fn write_timeseries(dir: &Path, laws: &[(&str, &[TickRow])]) -> Result<PathBuf, ReportError> {
    let path = dir.join("timeseries.csv");
    let mut out =
        String::from("law,k,t,J,H,cumulative_J,cumulative_effort,cumulative_effort_applied\n");
    for (law, rows) in laws {
        for r in *rows {
            out.push_str(&format!(
                "{law},{},{},{:e},{:e},{:e},{:e},{:e}\n",
                r.k,
                r.t,
                r.j,
                r.h,
                r.cumulative_j,
                r.cumulative_effort,
                r.cumulative_effort_applied
            ));
        }
    }
    let mut f = std::fs::File::create(&path).map_err(io_err(&path))?;
    f.write_all(out.as_bytes()).map_err(io_err(&path))?;
    Ok(path)
}
