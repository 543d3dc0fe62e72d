//! Reading the files a user names, with errors that name them.

use std::path::Path;

use coverage_scenario::Scenario;

use crate::ProcessError;

/// Reads and validates a scenario file, after the `--set KEY=VALUE`
/// overrides.
///
/// # Errors
/// [`ProcessError`] (bad input) naming the file and the problem.
pub fn scenario(path: &Path, overrides: &[String]) -> Result<Scenario, ProcessError> {
    coverage_cli::read_scenario(path, overrides, false)
}

/// The scenario of a swarm run (`--scenario`, else the embedded default
/// named `origin`): one whose law can run as separate robot processes.
///
/// # Errors
/// [`ProcessError`] (bad input) naming the file and the problem.
pub fn distributable(
    path: Option<&Path>,
    (text, origin): (&str, &str),
    overrides: &[String],
) -> Result<Scenario, ProcessError> {
    match path {
        Some(p) => coverage_cli::read_scenario(p, overrides, true),
        None => coverage_cli::parse_scenario(text, origin, overrides, true),
    }
}

/// Parses a comma-separated list of law names.
///
/// # Errors
/// [`ProcessError`] (bad input) naming the unknown law and the known ones.
pub fn laws(list: &str) -> Result<Vec<coverage_laws::LawKind>, ProcessError> {
    let mut out = Vec::new();
    for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let kind = coverage_laws::LawKind::from_name(name).ok_or_else(|| {
            let known: Vec<&str> = coverage_laws::LawKind::ALL
                .iter()
                .map(|k| k.name())
                .collect();
            ProcessError::input(format!(
                "--laws: unknown law `{name}`; expected one of {}",
                known.join(", ")
            ))
        })?;
        if !out.contains(&kind) {
            out.push(kind);
        }
    }
    if out.is_empty() {
        return Err(ProcessError::input("--laws: expected at least one law"));
    }
    Ok(out)
}
