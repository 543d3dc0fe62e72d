//! One-shot calls: `snapshot` and `compare`, as the command line runs them.

use std::collections::BTreeMap;
use std::path::PathBuf;

use pyo3::prelude::*;

use coverage_laws::LawKind;
use coverage_report::{metrics_text, run_reports, RunFiles};

use crate::scenario::Scenario;
use crate::{process_error, value_error};

/// What `swarm snapshot` prints for the positions (flat `[x0, y0, ...]`,
/// robot id = index) at time `t`, as JSON text.
#[pyfunction]
pub fn snapshot_json(
    py: Python<'_>,
    scenario: &Scenario,
    positions: Vec<f64>,
    t: f64,
) -> PyResult<String> {
    if positions.len() % 2 != 0 {
        return Err(value_error(format!(
            "positions: expected an array of shape (n, 2), got {} numbers",
            positions.len()
        )));
    }
    let points: Vec<[f64; 2]> = positions.chunks_exact(2).map(|p| [p[0], p[1]]).collect();
    let spec = &scenario.spec;
    py.detach(|| swarm::commands::snapshot::snapshot_json(spec, &points, t, "positions"))
        .map_err(process_error)
}

/// Runs `laws` (names; every law that can run this many robots with
/// `None`) on the scenario in this process, as `swarm compare` does, and
/// returns its `metrics.json` as text; with `out`, also writes its files
/// there (`poses` adds `poses_<law>.csv`, `plots` the figures).
#[pyfunction]
#[pyo3(signature = (scenario, laws = None, out = None, poses = false, plots = false))]
pub fn compare_json(
    py: Python<'_>,
    scenario: &Scenario,
    laws: Option<Vec<String>>,
    out: Option<PathBuf>,
    poses: bool,
    plots: bool,
) -> PyResult<String> {
    let spec = &scenario.spec;
    let list = laws.map(|l| l.join(","));
    let kinds =
        swarm::commands::compare::chosen_laws(spec, list.as_deref()).map_err(process_error)?;
    let snap = if kinds.contains(&spec.law.kind) {
        spec.law.kind
    } else {
        kinds[0]
    };
    py.detach(|| {
        let runs = swarm::commands::compare::run_laws(spec, &kinds, Some(snap), poses);
        if let Some(dir) = &out {
            swarm::commands::compare::write_outputs(
                dir,
                spec,
                &runs,
                plots,
                poses,
                &BTreeMap::new(),
            )?;
        }
        let logs: Vec<(&str, &coverage_runlog::RunLog)> =
            runs.iter().map(|r| (r.law.kind.name(), &r.log)).collect();
        let (reports, top) = run_reports(spec, &logs, &RunFiles::default());
        Ok::<_, coverage_cli::ProcessError>(metrics_text(&spec.name, &reports, &top))
    })
    .map_err(process_error)
}

/// Every law's name, in the order of `swarm compare`'s table.
#[pyfunction]
pub fn law_names() -> Vec<&'static str> {
    LawKind::ALL.iter().map(|k| k.name()).collect()
}
