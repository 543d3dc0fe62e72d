//! `swarm compare`: every law on one scenario, in-process, with the paper's
//! figures.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use coverage_laws::{LawKind, LawParams};
use coverage_report::{
    line_plots, snapshot_plot, summary_table, write_metrics, write_timeseries, LawReport,
};
use coverage_scenario::Scenario;
use coverage_sim::{simulate, SimOptions, SimRun};

use crate::{input, outdir, CliError};

/// `swarm compare --scenario FILE [--laws a,b,...] [--out DIR]`
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scenario (TOML).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Comma-separated laws (default: all six).
    #[arg(
        long,
        default_value = "lloyd,quasi_static,lee_centralized,lee_neumann,min_energy,min_energy_no_slack"
    )]
    pub laws: String,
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

/// The fractions of the run at which snapshots are drawn.
pub const SNAPSHOT_FRACTIONS: [f64; 4] = [0.0, 0.25, 0.5, 1.0];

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
    let duration = steps as f64 * scenario.time.dt;
    let runs: Vec<SimRun> = laws
        .par_iter()
        .map(|&kind| {
            let mut options = SimOptions {
                record_trajectory: trajectory,
                ..SimOptions::default()
            };
            if Some(kind) == snapshots_for {
                options.snapshot_times = SNAPSHOT_FRACTIONS.iter().map(|f| f * duration).collect();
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

/// Writes `metrics.json`, `timeseries.csv`, the figures and `scenario.toml`
/// into `dir`; returns the summary table.
///
/// # Errors
/// [`CliError`] naming a file that could not be written.
pub fn write_outputs(
    dir: &Path,
    scenario: &Scenario,
    runs: &[SimRun],
    plots: bool,
    extra: &BTreeMap<String, serde_json::Value>,
) -> Result<String, CliError> {
    let reports: Vec<(&str, LawReport)> = runs
        .iter()
        .map(|r| {
            (
                r.law.kind.name(),
                LawReport {
                    metrics: r.metrics.clone(),
                    statuses: r.statuses,
                    extra: BTreeMap::new(),
                },
            )
        })
        .collect();
    let mut extra = extra.clone();
    extra.insert("robots".into(), scenario.robot_count().into());
    extra.insert("dt".into(), scenario.time.dt.into());
    extra.insert("steps".into(), scenario.steps().into());
    extra.insert(
        "dynamics".into(),
        serde_json::to_value(scenario.dynamics.model).unwrap_or_default(),
    );
    write_metrics(dir, &scenario.name, &reports, &extra)?;
    let series: Vec<(&str, &[coverage_sim::TickRow])> = runs
        .iter()
        .map(|r| (r.law.kind.name(), r.rows.as_slice()))
        .collect();
    write_timeseries(dir, &series)?;
    let toml_path = dir.join("scenario.toml");
    std::fs::write(&toml_path, scenario.to_toml())
        .map_err(|e| CliError::failure(format!("{}: {e}", toml_path.display())))?;
    if plots {
        line_plots(dir, &series)?;
        for r in runs {
            for s in &r.snapshots {
                let base = dir.join(format!("snapshot_{}_t{:03.0}s", r.law.kind.name(), s.t));
                snapshot_plot(&base, scenario, r.law.kind.name(), s)?;
            }
        }
    }
    Ok(summary_table(&scenario.name, &reports))
}

/// Runs the subcommand.
///
/// # Errors
/// [`CliError`] for bad input (status 2) or a file that cannot be written.
pub fn run(args: &Args) -> Result<(), CliError> {
    let scenario = input::scenario(&args.scenario, &args.set)?;
    let laws = input::laws(&args.laws)?;
    let dir = outdir::prepare(args.out.as_deref(), "compare", &scenario.name)?;
    let snap_law = if laws.contains(&scenario.law.kind) {
        scenario.law.kind
    } else {
        laws[0]
    };
    let started = std::time::Instant::now();
    let runs = run_laws(&scenario, &laws, Some(snap_law), args.poses);
    let elapsed = started.elapsed();
    let table = write_outputs(&dir, &scenario, &runs, !args.no_plots, &BTreeMap::new())?;
    if args.poses {
        for r in &runs {
            write_poses(&dir.join(format!("poses_{}.csv", r.law.kind.name())), r)?;
        }
    }
    crate::say_fmt!("{table}");
    crate::say_line!(
        "{} laws × {} ticks × {} robots in {:.2} s; outputs in {}",
        laws.len(),
        scenario.steps(),
        scenario.robot_count(),
        elapsed.as_secs_f64(),
        dir.display()
    );
    Ok(())
}

/// Writes `k,id,x,y,theta` for every tick and robot (the format `sim-world
/// --poses` writes, so the two can be compared byte for byte).
///
/// # Errors
/// [`CliError`] naming the file.
pub fn write_poses(path: &Path, run: &SimRun) -> Result<(), CliError> {
    let mut csv = String::from("k,id,x,y,theta\n");
    for (k, poses) in run.trajectory.iter().enumerate() {
        for (id, q) in poses.iter().enumerate() {
            csv.push_str(&format!("{k},{id},{:e},{:e},{:e}\n", q.x, q.y, q.theta));
        }
    }
    std::fs::write(path, csv).map_err(|e| CliError::failure(format!("{}: {e}", path.display())))
}
