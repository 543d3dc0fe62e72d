//! Reading the files a user names, with errors that name them.

use std::path::Path;

use coverage_scenario::Scenario;

use crate::CliError;

/// Reads and validates a scenario file, after the `--set KEY=VALUE`
/// overrides.
///
/// # Errors
/// [`CliError`] (bad input) naming the file and the problem.
pub fn scenario(path: &Path, overrides: &[String]) -> Result<Scenario, CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        CliError::input(format!("{}: cannot read the scenario: {e}", path.display()))
    })?;
    Scenario::from_toml_with(&text, &path.display().to_string(), overrides)
        .map_err(|e| CliError::input(e.to_string()))
}

/// Parses a comma-separated list of law names.
///
/// # Errors
/// [`CliError`] (bad input) naming the unknown law and the known ones.
pub fn laws(list: &str) -> Result<Vec<coverage_laws::LawKind>, CliError> {
    let mut out = Vec::new();
    for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let kind = coverage_laws::LawKind::from_name(name).ok_or_else(|| {
            let known: Vec<&str> = coverage_laws::LawKind::ALL
                .iter()
                .map(|k| k.name())
                .collect();
            CliError::input(format!(
                "--laws: unknown law `{name}`; expected one of {}",
                known.join(", ")
            ))
        })?;
        if !out.contains(&kind) {
            out.push(kind);
        }
    }
    if out.is_empty() {
        return Err(CliError::input("--laws: expected at least one law"));
    }
    Ok(out)
}
