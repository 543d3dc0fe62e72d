//! `swarm sweep`: one law (the paper's minimum-energy law unless `--law`
//! says otherwise) over a grid of its parameters, with every other law as a
//! reference point on a cost–effort plot.

use std::path::PathBuf;

use coverage_laws::{LawKind, LawParams};
use coverage_report::{cost_effort_plot, SweepPoint};

use crate::commands::compare::run_laws;
use crate::{input, outdir, ProcessError};

/// `swarm sweep --scenario FILE --param law.slack_weight=0.01,0.1,1 [...]`
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scenario (TOML).
    #[arg(long)]
    pub scenario: PathBuf,
    /// `law.FIELD=v1,v2,...` with FIELD one of slack_weight, alpha_power,
    /// alpha_gain, decay_rate, relative_slack, neighbour_feed_forward,
    /// pull_gain (repeat for a grid).
    #[arg(long = "param", required = true)]
    pub params: Vec<String>,
    /// The law swept (a decentralized one).
    #[arg(long, default_value = "min_energy")]
    pub law: String,
    /// Which effort the plot's axis shows: what the laws ask for, or what
    /// the robots do after the actuator limits.
    #[arg(long, value_enum, default_value_t = Effort::Asked)]
    pub effort: Effort,
    /// Override a scenario value: `--set dynamics.model=single_integrator`
    /// (repeatable; TOML values, bare words are strings).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Output folder (default: a fresh folder under `runs/`).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The parameters a sweep may vary.
pub const SWEEPABLE: [&str; 7] = [
    "slack_weight",
    "alpha_power",
    "alpha_gain",
    "decay_rate",
    "relative_slack",
    "neighbour_feed_forward",
    "pull_gain",
];

/// The effort on the plot's axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Effort {
    /// `∫‖u‖²` of the commands asked for.
    Asked,
    /// `∫‖u‖²` of the controlled point's velocity after the limits.
    Applied,
}

/// Parses `law.FIELD=v1,v2,...`.
///
/// # Errors
/// [`ProcessError`] (bad input) naming the flag value and what was expected.
pub fn parse_param(s: &str) -> Result<(String, Vec<f64>), ProcessError> {
    let bad = |why: &str| ProcessError::input(format!("--param {s}: {why}"));
    let (key, values) = s
        .split_once('=')
        .ok_or_else(|| bad("expected law.FIELD=v1,v2,..."))?;
    let field = key
        .strip_prefix("law.")
        .ok_or_else(|| bad("expected a key starting with `law.`"))?;
    if !SWEEPABLE.contains(&field) {
        return Err(bad(&format!(
            "`{field}` cannot be swept; expected one of {}",
            SWEEPABLE.join(", ")
        )));
    }
    let mut out = Vec::new();
    for v in values.split(',') {
        let x: f64 = v
            .trim()
            .parse()
            .map_err(|_| bad(&format!("`{v}` is not a number")))?;
        // Each field's range is the scenario's own (LawParams::validate).
        let mut p = LawParams::paper(LawKind::MinEnergySwarm);
        set(&mut p, field, x);
        p.validate().map_err(|e| bad(&format!("`{v}`: {e}")))?;
        out.push(x);
    }
    Ok((field.to_owned(), out))
}

fn set(p: &mut LawParams, field: &str, v: f64) {
    match field {
        "slack_weight" => p.slack_weight = v,
        "alpha_power" => p.alpha_power = v,
        "decay_rate" => p.decay_rate = v,
        "relative_slack" => p.relative_slack = v,
        "neighbour_feed_forward" => p.neighbour_feed_forward = v,
        "pull_gain" => p.pull_gain = v,
        _ => p.alpha_gain = v,
    }
}

/// Runs the subcommand.
///
/// # Errors
/// [`ProcessError`] for bad input (status 2) or a file that cannot be written.
pub fn run(args: &Args) -> Result<(), ProcessError> {
    let mut scenario = input::scenario(&args.scenario, &args.set)?;
    let kind = LawKind::from_name(&args.law).ok_or_else(|| {
        let known: Vec<&str> = LawKind::ALL.iter().map(|k| k.name()).collect();
        ProcessError::input(format!(
            "--law: unknown law `{}`; expected one of {}",
            args.law,
            known.join(", ")
        ))
    })?;
    if !kind.is_decentralized() {
        return Err(ProcessError::input(format!(
            "--law {}: expected a decentralized law",
            args.law
        )));
    }
    let grid: Vec<(String, Vec<f64>)> = args
        .params
        .iter()
        .map(|s| parse_param(s))
        .collect::<Result<_, _>>()?;
    let dir = outdir::prepare(args.out.as_deref(), "sweep", &scenario.name)?;
    // Cartesian product of the grid.
    let mut combos: Vec<Vec<(String, f64)>> = vec![Vec::new()];
    for (field, values) in &grid {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push((field.clone(), *v));
                    c
                })
            })
            .collect();
    }
    let mut points = Vec::new();
    let mut table = String::from("label,law,slack_weight,alpha_power,alpha_gain,integral_J,integral_effort,integral_effort_applied,final_J,decay_rate,relative_slack,neighbour_feed_forward,pull_gain\n");
    let effort = |m: &coverage_runlog::LawMetrics| match args.effort {
        Effort::Asked => m.integral_effort,
        Effort::Applied => m.integral_effort_applied,
    };
    let base_law = scenario.law;
    for combo in &combos {
        let mut p = LawParams { kind, ..base_law };
        for (f, v) in combo {
            set(&mut p, f, *v);
        }
        scenario.law = p;
        let run = &run_laws(&scenario, &[kind], None, false)[0];
        let label = combo
            .iter()
            .map(|(f, v)| format!("{f}={v}"))
            .collect::<Vec<_>>()
            .join(" ");
        let m = &run.metrics;
        table.push_str(&format!(
            "{label},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            kind.name(),
            p.slack_weight,
            p.alpha_power,
            p.alpha_gain,
            m.integral_j,
            m.integral_effort,
            m.integral_effort_applied,
            m.final_j,
            p.decay_rate,
            p.relative_slack,
            p.neighbour_feed_forward,
            p.pull_gain
        ));
        points.push(SweepPoint {
            label,
            integral_j: m.integral_j,
            integral_effort: effort(m),
            swept: true,
        });
    }
    scenario.law = base_law;
    let others: Vec<LawKind> = LawKind::ALL
        .into_iter()
        .filter(|k| *k != kind && scenario.check_law_size(*k).is_ok())
        .collect();
    for run in run_laws(&scenario, &others, None, false) {
        let m = &run.metrics;
        let p = run.law;
        table.push_str(&format!(
            "{0},{0},{1},{2},{3},{4},{5},{6},{7},{8},{9},{10},{11}\n",
            p.kind.name(),
            p.slack_weight,
            p.alpha_power,
            p.alpha_gain,
            m.integral_j,
            m.integral_effort,
            m.integral_effort_applied,
            m.final_j,
            p.decay_rate,
            p.relative_slack,
            p.neighbour_feed_forward,
            p.pull_gain
        ));
        points.push(SweepPoint {
            label: p.kind.name().into(),
            integral_j: m.integral_j,
            integral_effort: effort(m),
            swept: false,
        });
    }
    let csv = dir.join("sweep.csv");
    std::fs::write(&csv, &table)
        .map_err(|e| ProcessError::failure(format!("{}: {e}", csv.display())))?;
    let title = format!(
        "{}: cost against {} effort, {} swept",
        scenario.name,
        match args.effort {
            Effort::Asked => "asked",
            Effort::Applied => "applied",
        },
        kind.name()
    );
    cost_effort_plot(&dir.join("cost_effort"), &title, &points).map_err(coverage_cli::failed)?;
    crate::say_fmt!("{}", table.replace(',', "\t"));
    crate::say_line!("outputs in {}", dir.display());
    Ok(())
}
