//! `swarm faultsim`: the robot and world cores in real time on a simulated
//! network, under seeded fault schedules, with invariants checked at every
//! tick. A failing seed replays exactly with `--seed S`.

use std::collections::BTreeMap;
use std::path::PathBuf;

use rayon::prelude::*;

use coverage_cli::flags;
use coverage_core::robot::POSITION_EVERY;
use coverage_scenario::Scenario;
use coverage_sim::faultsim::{run_seed_tuned, Fault, SeedReport, Tuned};

use crate::{input, ProcessError};

/// The scenario `swarm faultsim` uses when none is given.
pub const EMBEDDED_DEFAULT: &str = include_str!("../../configs/faults.toml");

/// Most schedules one command runs.
const MAX_SEEDS: u64 = 10_000_000;

/// `swarm faultsim [--seeds N | --seed S] [--scenario FILE] [--set K=V]`
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Run the schedules 0 to N−1 (1 to 10 000 000).
    #[arg(long, default_value_t = 100, conflicts_with = "seed")]
    pub seeds: u64,
    /// Run (replay) one schedule, printing its faults.
    #[arg(long)]
    pub seed: Option<u64>,
    /// The scenario (TOML); default: configs/faults.toml (12 robots, built in).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Override a scenario value (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The robots publish their positions every this many ticks (1 to 3,
    /// as `robot-node --position-every`).
    #[arg(long, value_name = "TICKS", default_value_t = POSITION_EVERY, value_parser = flags::position_every)]
    pub position_every: u64,
    /// Run every robot with the default tuning, as processes run, instead
    /// of the constants each seed draws within their ranges (the network
    /// counts then compare with another build's run of the defaults).
    #[arg(long)]
    pub default_tuning: bool,
}

fn load(args: &Args) -> Result<Scenario, ProcessError> {
    let embedded = (EMBEDDED_DEFAULT, "configs/faults.toml (built in)");
    input::distributable(args.scenario.as_deref(), embedded, &args.set)
}

fn kind(f: &Fault) -> &'static str {
    match f {
        Fault::Kill(_) => "kills",
        Fault::Restart(_) => "restarts",
        Fault::Join { .. } => "joins",
        Fault::PauseWorld(_) => "world stalls",
        Fault::ResumeWorld => "world resumes",
        Fault::Hang(_) => "robots hung",
        Fault::Unhang(_) => "robots unhung",
        Fault::RestartWorld => "world restarts",
        Fault::Edit(_) => "edits",
        Fault::Network(_) => "network spells",
        Fault::Forge(_) => "forged messages",
    }
}

/// Runs the subcommand: exit 0 when every invariant held, 1 otherwise.
///
/// # Errors
/// Bad input (status 2), or [`ProcessError`] with status 1 listing the seeds
/// that broke an invariant.
pub fn run(args: &Args) -> Result<(), ProcessError> {
    let scenario = load(args)?;
    let seeds: Vec<u64> = match args.seed {
        Some(s) => vec![s],
        None => {
            if !(1..=MAX_SEEDS).contains(&args.seeds) {
                return Err(ProcessError::input(format!(
                    "--seeds {}: expected 1 to {MAX_SEEDS}",
                    args.seeds
                )));
            }
            (0..args.seeds).collect()
        }
    };
    let started = std::time::Instant::now();
    let bar = indicatif::ProgressBar::new(seeds.len() as u64);
    if args.seed.is_some() {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let mut reports: Vec<SeedReport> = seeds
        .par_iter()
        .map(|&s| {
            let tuned = if args.default_tuning {
                Tuned::Default
            } else {
                Tuned::Drawn
            };
            let r = run_seed_tuned(&scenario, s, args.position_every, tuned);
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    reports.sort_by_key(|r| r.seed);
    let mut faults: BTreeMap<&str, usize> = BTreeMap::new();
    let mut ticks = 0;
    let (mut deliveries, mut subscriptions) = (0u64, 0u64);
    let unjudged = reports.iter().filter(|r| r.loss_unjudged()).count();
    for r in &reports {
        ticks += r.ticks;
        deliveries += r.traffic.deliveries;
        subscriptions += r.traffic.subscriptions;
        for (_, f) in &r.schedule.faults {
            *faults.entry(kind(f)).or_default() += 1;
        }
        if let Some(l) = r.schedule.loss {
            let kind = match l.robot {
                None => "runs lossy on every link",
                Some(_) => "runs lossy on one robot's link",
            };
            *faults.entry(kind).or_default() += 1;
        }
    }
    if let Some(r) = reports.first().filter(|_| args.seed.is_some()) {
        crate::say_line!(
            "seed {}: {} faults, run to t = {:.2} s",
            r.seed,
            r.schedule.faults.len(),
            r.schedule.end.as_secs_f64()
        );
        for (t, f) in &r.schedule.faults {
            crate::say_line!("  t = {:.3} s: {f:?}", t.as_secs_f64());
        }
        if let Some(l) = r.schedule.loss {
            let on = l
                .robot
                .map_or("every link".to_owned(), |id| format!("robot {id}'s link"));
            crate::say_line!(
                "  the whole run: {:.1}% of deliveries lost on {on} (reliable ones resent)",
                l.rate * 100.0
            );
        }
        crate::say_line!("  robots' tuning: {:?}", r.schedule.tuning);
        if let Some(j) = r.final_j {
            crate::say_line!("  {} ticks observed, final J = {j:.5}", r.ticks);
        }
        if let (Some(j), Some(clean)) = (r.mean_j, r.lossless_mean_j) {
            crate::say_line!("  mean J: {j:.5}, without the loss {clean:.5}");
        }
        if let (Some(j), Some(clean)) = (r.last_second_j, r.lossless_last_second_j) {
            crate::say_line!("  J in the last second: {j:.5}, without the loss {clean:.5}");
        }
        if let Some(clean) = r.lossless_density_version.filter(|_| r.loss_unjudged()) {
            crate::say_line!(
                "  J not judged against the lossless run: it ends at density version {clean}, this one at {} (an edit lost in a spell in one run only)",
                r.density_version
            );
        }
        let js: Vec<String> = r
            .j_per_second
            .iter()
            .map(|(t, j)| format!("{t:.0} s: {j:.4}"))
            .collect();
        crate::say_line!("  J: {}", js.join(", "));
    }
    let failing: Vec<&SeedReport> = reports
        .iter()
        .filter(|r| !r.violations.is_empty())
        .collect();
    for r in &failing {
        for v in &r.violations {
            crate::say_line!("seed {}: {v}", r.seed);
        }
    }
    let summary: Vec<String> = faults.iter().map(|(k, n)| format!("{n} {k}")).collect();
    let every = match args.position_every {
        1 => String::new(),
        k => format!(", positions every {k} ticks"),
    };
    let every = if args.default_tuning {
        format!("{every}, default tuning")
    } else {
        format!("{every}, tuning drawn per seed")
    };
    crate::say_line!(
        "{} schedules on {} ({} robots, {}{every}): {}; {ticks} ticks in {:.1} s",
        reports.len(),
        scenario.name,
        scenario.robot_count(),
        scenario.law.kind,
        summary.join(", "),
        started.elapsed().as_secs_f64()
    );
    if unjudged > 0 {
        crate::say_line!(
            "{unjudged} lossy runs not judged against their lossless run: an edit lost in a spell in one run only"
        );
    }
    // The same for every run of the same seeds: the network load a change
    // of the protocol adds or saves, free of the machine's noise.
    crate::say_line!("network: {deliveries} deliveries, {subscriptions} subscriptions");
    if failing.is_empty() {
        crate::say_line!("every invariant held");
        Ok(())
    } else {
        Err(ProcessError::failure(format!(
            "{} of {} schedules broke an invariant; replay one with `swarm faultsim --seed {}`",
            failing.len(),
            reports.len(),
            failing[0].seed
        )))
    }
}
