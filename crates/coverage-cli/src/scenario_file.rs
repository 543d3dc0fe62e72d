//! The scenario file every process of a swarm reads at start.

use std::io::Read;
use std::path::Path;

use coverage_scenario::Scenario;

use crate::ProcessError;

/// The largest scenario file read (bytes): far more than any scenario
/// needs (a thousand robots and 64-bump updates fit in well under 1 MiB),
/// and a bound on what a wrong path (`/dev/zero`) can make a process read.
pub const MAX_SCENARIO_BYTES: u64 = 16 * 1024 * 1024;

/// Reads, parses and validates the scenario at `path` with the `--set`
/// overrides; with `distributable`, also refuses a law that cannot run as
/// separate robot processes.
///
/// # Errors
/// [`ProcessError::BadInput`]: one line naming the file and the problem.
pub fn read_scenario(
    path: &Path,
    sets: &[String],
    distributable: bool,
) -> Result<Scenario, ProcessError> {
    let origin = path.display().to_string();
    let file = std::fs::File::open(path)
        .map_err(|e| ProcessError::input(format!("{origin}: cannot read the scenario: {e}")))?;
    let mut text = String::new();
    file.take(MAX_SCENARIO_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|e| ProcessError::input(format!("{origin}: cannot read the scenario: {e}")))?;
    if text.len() as u64 > MAX_SCENARIO_BYTES {
        return Err(ProcessError::input(format!(
            "{origin}: the scenario is larger than {} MiB; is it the right file?",
            MAX_SCENARIO_BYTES / (1024 * 1024)
        )));
    }
    parse_scenario(&text, &origin, sets, distributable)
}

/// [`read_scenario`] for a scenario already in memory (an embedded default).
///
/// # Errors
/// [`ProcessError::BadInput`]: one line naming `origin` and the problem.
pub fn parse_scenario(
    text: &str,
    origin: &str,
    sets: &[String],
    distributable: bool,
) -> Result<Scenario, ProcessError> {
    let bad = |e: coverage_scenario::ScenarioError| ProcessError::input(e.to_string());
    let s = Scenario::from_toml_with(text, origin, sets).map_err(bad)?;
    if distributable {
        s.check_distributable(origin).map_err(bad)?;
    }
    Ok(s)
}
