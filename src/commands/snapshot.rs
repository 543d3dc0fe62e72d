//! `swarm snapshot`: every robot's cell and integrals at one time, as JSON.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use coverage_geometry::{CellBuilder, Vec2};
use coverage_integrals::{CellIntegrals, Integrator, Mat2};
use coverage_laws::{lee_centralized, Controller, Heard, LawKind, LawParams};

use crate::{input, ProcessError};

/// `swarm snapshot --scenario FILE --positions FILE.json --time T`
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scenario (TOML): arena, density, law parameters.
    #[arg(long)]
    pub scenario: PathBuf,
    /// `{"positions": [[x, y], ...]}`: the controlled points, robot id = index.
    #[arg(long)]
    pub positions: PathBuf,
    /// Override a scenario value: `--set dynamics.model=single_integrator`
    /// (repeatable; TOML values, bare words are strings).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The time t at which the density is evaluated (s, 0 to 1e9).
    #[arg(long, default_value_t = 0.0, value_parser = snapshot_time)]
    pub time: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Positions {
    positions: Vec<[f64; 2]>,
}

#[derive(Debug, Serialize)]
struct RobotOut {
    id: u32,
    position: [f64; 2],
    cell: Vec<[f64; 2]>,
    /// The parts of the cell that obstacles cover (the free region is the
    /// cell minus these); absent without obstacles.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    holes: Vec<Vec<[f64; 2]>>,
    neighbors: Vec<u32>,
    mass: f64,
    mass_rate: f64,
    centroid: [f64; 2],
    #[serde(rename = "dG_dx_self")]
    dg_dx_self: [[f64; 2]; 2],
    #[serde(rename = "dG_dx_neighbors")]
    dg_dx_neighbors: BTreeMap<String, [[f64; 2]; 2]>,
    #[serde(rename = "dG_dt")]
    dg_dt: [f64; 2],
    #[serde(rename = "J")]
    j: f64,
    #[serde(rename = "H")]
    h: f64,
    u: BTreeMap<&'static str, [f64; 2]>,
    delta: f64,
}

#[derive(Debug, Serialize)]
struct Out {
    time: f64,
    robots: Vec<RobotOut>,
}

fn rows(m: &Mat2) -> [[f64; 2]; 2] {
    [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]]
}

/// Every robot's cell and integrals from every position (robot `i` knows
/// all others: the snapshot is an outside view).
///
/// # Errors
/// [`coverage_geometry::CellError`] for a position outside the arena.
pub fn compute(
    scenario: &coverage_scenario::Scenario,
    points: &[Vec2],
    t: f64,
) -> Result<Vec<(coverage_geometry::Cell, CellIntegrals)>, coverage_geometry::CellError> {
    let domain = scenario.rect();
    let frame = scenario.density.at(t);
    let mut builder = CellBuilder::default();
    let mut integ =
        Integrator::new(scenario.quadrature_settings()).with_free_space(scenario.free_space());
    let all: Vec<(u32, Vec2)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| (i as u32, *p))
        .collect();
    let mut out = Vec::with_capacity(points.len());
    let mut others = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        others.clear();
        others.extend(all.iter().filter(|(j, _)| *j as usize != i).copied());
        let cell = builder.cell(&domain, i as u32, *p, &others)?;
        let g = integ.integrate(&cell, &frame);
        out.push((cell, g));
    }
    Ok(out)
}

/// Runs the subcommand.
///
/// # Errors
/// [`ProcessError`] naming the file and the problem.
pub fn run(args: &Args) -> Result<(), ProcessError> {
    let scenario = input::scenario(&args.scenario, &args.set)?;
    if !args.time.is_finite() {
        return Err(ProcessError::input(format!(
            "--time: expected a finite number of seconds, got {}",
            args.time
        )));
    }
    let name = args.positions.display().to_string();
    let text = read_capped(&args.positions)
        .map_err(|e| ProcessError::input(format!("{name}: cannot read: {e}")))?;
    let pos: Positions =
        serde_json::from_str(&text).map_err(|e| ProcessError::input(format!("{name}: {e}")))?;
    let json = snapshot_json(&scenario, &pos.positions, args.time, &name)?;
    crate::say_line!("{json}");
    Ok(())
}

/// What `swarm snapshot` prints for `positions` (robot id = index) at time
/// `t`: every robot's cell, integrals and every law's command, as JSON.
/// `name` (the positions' file) prefixes every error.
///
/// # Errors
/// [`ProcessError::BadInput`] for no position, too many, one outside the
/// arena or inside an obstacle, or a time that is not finite.
pub fn snapshot_json(
    scenario: &coverage_scenario::Scenario,
    positions: &[[f64; 2]],
    t: f64,
    name: &str,
) -> Result<String, ProcessError> {
    if !t.is_finite() {
        return Err(ProcessError::input(format!(
            "--time: expected a finite number of seconds, got {t}"
        )));
    }
    if positions.is_empty() {
        return Err(ProcessError::input(format!(
            "{name}: positions: expected at least one [x, y]"
        )));
    }
    // Every law's command is computed, Lee's centralized one included.
    let max = coverage_scenario::LEE_CENTRALIZED_MAX_ROBOTS;
    if positions.len() > max {
        return Err(ProcessError::input(format!(
            "{name}: positions: {} robots; a snapshot computes every law, and lee_centralized runs at most {max}",
            positions.len()
        )));
    }
    let domain = scenario.rect();
    let points: Vec<Vec2> = positions.iter().map(|p| Vec2::new(p[0], p[1])).collect();
    for (i, p) in points.iter().enumerate() {
        if !(p.x.is_finite() && p.y.is_finite() && domain.contains(*p, 0.0)) {
            return Err(ProcessError::input(format!(
                "{name}: positions[{i}] = [{}, {}] is outside the arena x = {:?}, y = {:?}",
                p.x, p.y, scenario.arena.x, scenario.arena.y
            )));
        }
    }
    let mut free = scenario.free_space();
    for (i, p) in points.iter().enumerate() {
        if let Some(o) = free.obstacles().iter().find(|o| o.clearance(*p).0 < 0.0) {
            return Err(ProcessError::input(format!(
                "{name}: positions[{i}] = [{}, {}] is inside arena.obstacle[{}]",
                p.x,
                p.y,
                o.index()
            )));
        }
    }
    let cells =
        compute(scenario, &points, t).map_err(|e| ProcessError::input(format!("{name}: {e}")))?;
    let ints: Vec<CellIntegrals> = cells.iter().map(|c| c.1.clone()).collect();
    let laws = laws_at(&scenario.law, &ints);
    let robots = cells
        .iter()
        .enumerate()
        .map(|(i, (cell, g))| RobotOut {
            id: i as u32,
            position: [points[i].x, points[i].y],
            cell: cell.vertices.iter().map(|v| [v.x, v.y]).collect(),
            holes: free
                .holes(cell)
                .iter()
                .map(|h| h.vertices.iter().map(|v| [v.x, v.y]).collect())
                .collect(),
            neighbors: cell.neighbors(),
            mass: g.mass,
            mass_rate: g.mass_rate,
            centroid: [g.centroid.x, g.centroid.y],
            dg_dx_self: rows(&g.dg_dx_self),
            dg_dx_neighbors: g
                .dg_dx_neighbors
                .iter()
                .map(|(j, m)| (j.to_string(), rows(m)))
                .collect(),
            dg_dt: [g.dg_dt.x, g.dg_dt.y],
            j: g.j,
            h: g.h,
            u: laws
                .iter()
                .map(|(k, u, _)| (k.name(), [u[i].x, u[i].y]))
                .collect(),
            delta: laws
                .iter()
                .find(|l| l.0 == LawKind::MinEnergy)
                .map(|l| l.2[i])
                .unwrap_or(0.0),
        })
        .collect();
    let out = Out { time: t, robots };
    serde_json::to_string_pretty(&out).map_err(|e| ProcessError::failure(e.to_string()))
}

/// Every law's command for every robot (with the scenario's parameters).
fn laws_at(params: &LawParams, ints: &[CellIntegrals]) -> Vec<(LawKind, Vec<Vec2>, Vec<f64>)> {
    LawKind::ALL
        .iter()
        .map(|&kind| {
            let p = LawParams { kind, ..*params };
            if kind == LawKind::LeeCentralized {
                let sol = lee_centralized(ints, p.kappa);
                return (kind, sol.u, vec![0.0; ints.len()]);
            }
            let mut c = Controller::new(p);
            let ws: Vec<Heard> = ints.iter().map(|g| Heard::new(g.id, c.w(g))).collect();
            // min_energy_swarm: robot i hears (∂G_j/∂x_i)ᵀ e_j and ∂G_j/∂t
            // from each j.
            let terms: Vec<Vec<Heard>> = ints
                .iter()
                .map(|gi| {
                    ints.iter()
                        .filter_map(|gj| {
                            let to_i = c.neighbour_terms(gj).into_iter().find(|t| t.0 == gi.id);
                            to_i.map(|(_, v)| Heard::new(gj.id, v).with_rate(c.shared_rate(gj)))
                        })
                        .collect()
                })
                .collect();
            let outs: Vec<_> = ints
                .iter()
                .zip(&terms)
                .map(|(g, t)| match kind {
                    LawKind::MinEnergySwarm => c.step(g, t),
                    _ => c.step(g, &ws),
                })
                .collect();
            (
                kind,
                outs.iter().map(|o| o.u).collect(),
                outs.iter().map(|o| o.delta).collect(),
            )
        })
        .collect()
}

/// `--time`: a finite time from 0 to 1e9 s.
fn snapshot_time(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(t) if (0.0..=1e9).contains(&t) => Ok(t),
        _ => Err(format!("expected a time from 0 to 1e9 s, got {s:?}")),
    }
}

/// The positions file, refused past [`coverage_cli::MAX_SCENARIO_BYTES`]
/// (a thousand positions take a few tens of kilobytes).
fn read_capped(path: &std::path::Path) -> std::io::Result<String> {
    use std::io::Read;
    let cap = coverage_cli::MAX_SCENARIO_BYTES;
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(cap + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > cap {
        return Err(std::io::Error::other(format!("larger than {cap} bytes")));
    }
    Ok(text)
}
