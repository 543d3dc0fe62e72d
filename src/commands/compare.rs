//! `swarm compare`: every law on one scenario, in-process, with the paper's
//! figures.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use coverage_laws::{LawKind, LawParams};
use coverage_report::{write_run, PosesFile, RunFiles};
use coverage_scenario::Scenario;
use coverage_sim::{simulate, SimOptions, SimRun};

use crate::{input, outdir, ProcessError};

/// `swarm compare --scenario FILE [--laws a,b,...] [--out DIR]`
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scenario (TOML).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Comma-separated laws (default: all seven, without lee_centralized above
    /// its 1000 robots).
    #[arg(long)]
    pub laws: Option<String>,
    /// Output folder (default: a fresh folder under `runs/`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a scenario value: `--set dynamics.model=single_integrator`
    /// (repeatable; TOML values, bare words are strings).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Also write every robot's pose at every tick to `poses_<law>.csv`.
    #[arg(long)]
    pub poses: bool,
    /// Skip the PNG/SVG figures (metrics and time series only).
    #[arg(long)]
    pub no_plots: bool,
}

/// Runs `laws` on `scenario` (in parallel across laws), with a progress bar.
pub fn run_laws(
    scenario: &Scenario,
    laws: &[LawKind],
    snapshots_for: Option<LawKind>,
    trajectory: bool,
) -> Vec<SimRun> {
    let steps = scenario.steps();
    let bar = indicatif::ProgressBar::new(((steps + 1) * laws.len()) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg:>10} [{bar:40}] {pos}/{len} ticks ({eta})")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message(scenario.name.clone());
    let runs: Vec<SimRun> = laws
        .par_iter()
        .map(|&kind| {
            let mut options = SimOptions {
                record_trajectory: trajectory,
                ..SimOptions::default()
            };
            if Some(kind) == snapshots_for {
                options = options.with_snapshots(scenario);
            }
            let law = LawParams {
                kind,
                ..scenario.law
            };
            let b = bar.clone();
            simulate(scenario, law, &options, &mut |_, _| b.inc(1))
        })
        .collect();
    bar.finish_and_clear();
    runs
}

/// Writes `metrics.json`, `timeseries.csv`, the figures, `scenario.toml`
/// and (with `poses`) `poses_<law>.csv` into `dir`; returns the summary
/// table.
///
/// # Errors
/// [`ProcessError`] naming a file that could not be written.
pub fn write_outputs(
    dir: &Path,
    scenario: &Scenario,
    runs: &[SimRun],
    plots: bool,
    poses: bool,
    top: &BTreeMap<String, serde_json::Value>,
) -> Result<String, ProcessError> {
    let logs: Vec<(&str, &coverage_runlog::RunLog)> =
        runs.iter().map(|r| (r.law.kind.name(), &r.log)).collect();
    let files = RunFiles {
        plots,
        poses: poses.then_some(PosesFile::PerLaw),
        network: None,
        top: top.clone(),
    };
    write_run(dir, scenario, &logs, &files).map_err(coverage_cli::failed)
}

/// Every law, in the order of the summary table.
pub const ALL_LAWS: &str =
    "lloyd,quasi_static,lee_centralized,lee_neumann,min_energy,min_energy_no_slack,min_energy_swarm";

/// The laws `--laws` names (a law that cannot run this many robots is bad
/// input), or all of them that can.
///
/// # Errors
/// [`ProcessError`] (bad input) naming the law and the limit.
pub fn chosen_laws(scenario: &Scenario, laws: Option<&str>) -> Result<Vec<LawKind>, ProcessError> {
    let mut kinds = input::laws(laws.unwrap_or(ALL_LAWS))?;
    if laws.is_some() {
        for k in &kinds {
            scenario
                .check_law_size(*k)
                .map_err(|m| ProcessError::input(format!("--laws: {m}")))?;
        }
    } else {
        kinds.retain(|k| match scenario.check_law_size(*k) {
            Ok(()) => true,
            Err(m) => {
                crate::say_line!("compare: leaving {} out: {m}", k.name());
                false
            }
        });
    }
    Ok(kinds)
}

/// Runs the subcommand.
///
/// # Errors
/// [`ProcessError`] for bad input (status 2) or a file that cannot be written.
pub fn run(args: &Args) -> Result<(), ProcessError> {
    let scenario = input::scenario(&args.scenario, &args.set)?;
    let laws = chosen_laws(&scenario, args.laws.as_deref())?;
    let dir = outdir::prepare(args.out.as_deref(), "compare", &scenario.name)?;
    let snap_law = if laws.contains(&scenario.law.kind) {
        scenario.law.kind
    } else {
        laws[0]
    };
    let started = std::time::Instant::now();
    let runs = run_laws(&scenario, &laws, Some(snap_law), args.poses);
    let elapsed = started.elapsed();
    let table = write_outputs(
        &dir,
        &scenario,
        &runs,
        !args.no_plots,
        args.poses,
        &BTreeMap::new(),
    )?;
    crate::say_fmt!("{table}");
    crate::say_line!(
        "{} laws × {} ticks × {} robots in {:.2} s; outputs in {}",
        laws.len(),
        scenario.steps(),
        scenario.robot_count(),
        elapsed.as_secs_f64(),
        dir.display()
    );
    // Written all the same (they show where the run went wrong), but the
    // run is no success.
    match runs
        .iter()
        .find_map(|r| r.error.as_ref().map(|e| (r.law.kind, e)))
    {
        Some((law, e)) => Err(ProcessError::failure(format!(
            "{law}: observing the run: {e}; its J and H are not numbers from then on"
        ))),
        None => Ok(()),
    }
}
