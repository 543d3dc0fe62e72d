//! `Simulation`: the in-process run of `swarm compare`, stepped from Python.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard};

use pyo3::prelude::*;

use coverage_dynamics::{Command, Model};
use coverage_geometry::Vec2;
use coverage_laws::{LawKind, LawParams};
use coverage_report::{metrics_text, run_reports, write_run, PosesFile, RunFiles};
use coverage_runlog::RunLog;
use coverage_sim::{InProcess, SimOptions};

use crate::law::{PyLaw, Report};
use crate::scenario::{law_kind, Scenario};
use crate::{value_error, LawError};

/// The closed loop in this process: the world's core and one robot core
/// per robot on the in-memory bus, in lockstep, as `swarm compare` runs
/// them. Between two steps the robots have the tick's poses and have not
/// yet computed.
#[pyclass(module = "coverage_swarm._core")]
#[derive(Debug)]
pub struct Simulation {
    scenario: Scenario,
    law: LawParams,
    name: String,
    py_law: Arc<PyLaw>,
    /// Behind a lock so that the class is `Sync`, as pyo3 asks (the run's
    /// nodes are `Send` only); Python's own lock on `&mut self` makes it
    /// uncontended.
    run: Mutex<InProcess>,
}

impl Simulation {
    fn start(scenario: &Scenario, law: LawParams, py_law: &Arc<PyLaw>) -> InProcess {
        let options = SimOptions {
            record_trajectory: true,
            ..SimOptions::default()
        };
        let external: Arc<dyn coverage_robot::ExternalLaw> = py_law.clone();
        let mut run = InProcess::new(&scenario.spec, law, &options, Some(external));
        // Tick 0 begun: the poses, cells and cost at t = 0 are there.
        run.advance();
        run
    }

    fn run_mut(&mut self) -> &mut InProcess {
        self.run.get_mut().unwrap_or_else(|e| e.into_inner())
    }

    fn run_ref(&self) -> MutexGuard<'_, InProcess> {
        self.run.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Runs `f` on the record so far.
    fn with_log<R>(&self, f: impl FnOnce(&RunLog) -> R) -> R {
        let run = self.run_ref();
        let log = run.log();
        f(&log)
    }

    /// The caller's velocities as commands by robot id.
    fn given_commands(&self, flat: &[f64]) -> PyResult<Vec<Option<Command>>> {
        if self.law.kind == LawKind::LeeCentralized {
            return Err(value_error(
                "velocities: lee_centralized runs no robot cores to command; choose a law each robot runs",
            ));
        }
        let ids = self.with_log(|l| l.last_ids().to_vec());
        if flat.len() != 2 * ids.len() {
            return Err(value_error(format!(
                "velocities: expected an array of shape ({}, 2), got {} numbers",
                ids.len(),
                flat.len()
            )));
        }
        let model = self.scenario.spec.dynamics.model;
        let size = ids.iter().max().map_or(0, |m| *m as usize + 1);
        let mut out = vec![None; size];
        for (i, (id, v)) in ids.iter().zip(flat.chunks_exact(2)).enumerate() {
            if !(v[0].is_finite() && v[1].is_finite()) {
                return Err(value_error(format!(
                    "velocities[{i}] = [{}, {}]: expected finite numbers",
                    v[0], v[1]
                )));
            }
            out[*id as usize] = Some(match model {
                Model::SingleIntegrator => Command::Velocity(Vec2::new(v[0], v[1])),
                Model::Unicycle => Command::Unicycle {
                    v: v[0],
                    omega: v[1],
                },
            });
        }
        Ok(out)
    }

    fn raise_failure(&self) -> PyResult<()> {
        match self.py_law.take_failure() {
            None => Ok(()),
            Some(f) => {
                let e = LawError::new_err(f.message);
                Python::attach(|py| e.set_cause(py, f.cause));
                Err(e)
            }
        }
    }
}

#[pymethods]
impl Simulation {
    /// `law`: a law's name, a Python callable `law(view) -> [ux, uy]`, or
    /// `None` for the scenario's law. `name` names the run in its files
    /// (the law's name by default, `"python"` for a callable).
    #[new]
    #[pyo3(signature = (scenario, law = None, name = None))]
    fn new(
        scenario: &Scenario,
        law: Option<&Bound<'_, PyAny>>,
        name: Option<String>,
    ) -> PyResult<Self> {
        let (kind, callable) = match law {
            None => (scenario.spec.law.kind, None),
            Some(l) if l.is_callable() => {
                // Lloyd's protocol (no second exchange); the callable gives
                // every command.
                (LawKind::Lloyd, Some(l.clone().unbind()))
            }
            Some(l) => {
                let name: String = l
                    .extract()
                    .map_err(|_| value_error("law: expected a law's name, a callable or None"))?;
                (law_kind(&name)?, None)
            }
        };
        scenario
            .spec
            .check_law_size(kind)
            .map_err(|m| value_error(format!("law: {m}")))?;
        let name = name.unwrap_or_else(|| {
            if callable.is_some() {
                "python".to_owned()
            } else {
                kind.name().to_owned()
            }
        });
        if name.is_empty() || name.contains(['/', '\\', '\0']) {
            return Err(value_error(format!(
                "name {name:?}: expected a non-empty name without slashes"
            )));
        }
        let law = LawParams {
            kind,
            ..scenario.spec.law
        };
        let py_law = Arc::new(PyLaw::new(callable, Report::Keep));
        let run = Mutex::new(Self::start(scenario, law, &py_law));
        Ok(Self {
            scenario: scenario.clone(),
            law,
            name,
            py_law,
            run,
        })
    }

    /// One tick: every robot computes its command (the law's, the
    /// callable's, or `velocities` as given, flat `[a0, b0, a1, ...]`:
    /// `(v, ω)` per robot for a unicycle, `(vx, vy)` for a single
    /// integrator), the world applies its limits and one step, and begins
    /// the next tick. Returns whether a tick was taken (`False` once the
    /// run is over).
    #[pyo3(signature = (velocities = None))]
    fn step(&mut self, py: Python<'_>, velocities: Option<Vec<f64>>) -> PyResult<bool> {
        if self.run_mut().is_finished() {
            return Ok(false);
        }
        let commands = velocities.map(|v| self.given_commands(&v)).transpose()?;
        let given = commands.is_some();
        self.py_law.set_commands(commands);
        let run = self.run_mut();
        let stepped = py.detach(|| run.advance()).is_some();
        if given {
            self.py_law.set_commands(None);
        }
        self.raise_failure()?;
        Ok(stepped)
    }

    /// Up to `steps` ticks (all that are left with `None`); returns how
    /// many were taken.
    #[pyo3(signature = (steps = None))]
    fn run(&mut self, py: Python<'_>, steps: Option<usize>) -> PyResult<usize> {
        let mut n = 0;
        while steps.is_none_or(|s| n < s) && !self.run_mut().is_finished() {
            let run = self.run_mut();
            let stepped = py.detach(|| run.advance()).is_some();
            self.raise_failure()?;
            if !stepped {
                break;
            }
            n += 1;
        }
        Ok(n)
    }

    /// Back to t = 0 (the same law).
    fn reset(&mut self, py: Python<'_>) {
        self.py_law.set_commands(None);
        let _ = self.py_law.take_failure();
        let (scenario, law, py_law) = (&self.scenario, self.law, &self.py_law);
        let fresh = py.detach(|| Self::start(scenario, law, py_law));
        *self.run_mut() = fresh;
    }

    /// The tick the world began last.
    #[getter]
    fn tick(&self) -> u64 {
        self.run_ref().tick().unwrap_or(0)
    }

    /// The time of that tick, `tick · dt` (s).
    #[getter]
    fn t(&self) -> f64 {
        self.with_log(|l| l.seen().map_or(0.0, |(o, _)| o.t))
    }

    /// The run's last tick `K`.
    #[getter]
    fn steps(&self) -> usize {
        self.run_ref().steps()
    }

    /// Whether the run is over.
    #[getter]
    fn finished(&self) -> bool {
        self.run_ref().is_finished()
    }

    /// The law that runs (its name; `lloyd`'s protocol for a callable).
    #[getter]
    fn law(&self) -> &'static str {
        self.law.kind.name()
    }

    /// The run's name in its files.
    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }

    /// The robots of the tick, ascending ids.
    fn ids(&self) -> Vec<u32> {
        self.with_log(|l| l.last_ids().to_vec())
    }

    /// Their poses, flat `[x0, y0, θ0, ...]`.
    fn poses_flat(&self) -> Vec<f64> {
        self.with_log(|l| {
            l.last_poses()
                .iter()
                .flat_map(|p| [p.x, p.y, p.theta])
                .collect()
        })
    }

    /// Their controlled points (what the cells are made of), flat.
    fn positions_flat(&self) -> Vec<f64> {
        self.with_log(|l| {
            l.seen().map_or_else(Vec::new, |(o, _)| {
                o.points.iter().flat_map(|p| [p.x, p.y]).collect()
            })
        })
    }

    /// Each robot's cell, flat vertices.
    fn cells_flat(&self) -> Vec<Vec<f64>> {
        self.with_log(|l| {
            l.observer()
                .cells
                .iter()
                .map(|c| c.vertices.iter().flat_map(|v| [v.x, v.y]).collect())
                .collect()
        })
    }

    /// Each robot's Delaunay neighbours.
    fn neighbours(&self) -> Vec<Vec<u32>> {
        self.with_log(|l| {
            l.observer()
                .cells
                .iter()
                .map(coverage_geometry::Cell::neighbors)
                .collect()
        })
    }

    /// The cells' integrals: `mass`, `mass_rate`, `J`, `H` (n), `centroid`,
    /// `dG_dt` (2n) and `dG_dx_self` (4n, row-major), flat.
    fn integrals_flat(&self) -> BTreeMap<&'static str, Vec<f64>> {
        let run = self.run_ref();
        let log = run.log();
        let g = &log.observer().integrals;
        let mut out = BTreeMap::new();
        out.insert("mass", g.iter().map(|g| g.mass).collect());
        out.insert("mass_rate", g.iter().map(|g| g.mass_rate).collect());
        out.insert("J", g.iter().map(|g| g.j).collect());
        out.insert("H", g.iter().map(|g| g.h).collect());
        out.insert(
            "centroid",
            g.iter()
                .flat_map(|g| [g.centroid.x, g.centroid.y])
                .collect(),
        );
        out.insert(
            "dG_dt",
            g.iter().flat_map(|g| [g.dg_dt.x, g.dg_dt.y]).collect(),
        );
        out.insert(
            "dG_dx_self",
            g.iter()
                .flat_map(|g| {
                    let m = g.dg_dx_self;
                    [m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]]
                })
                .collect(),
        );
        out
    }

    /// The commands of the last step, by robot: `(id, a, b)` with `(v, ω)`
    /// for a unicycle or `(vx, vy)` for a single integrator as the robot
    /// asked (before the world's limits); NaN where a robot sent none.
    fn commands(&self) -> Vec<(u32, f64, f64)> {
        self.with_log(|l| {
            l.last_commands()
                .iter()
                .map(|(id, c)| {
                    let [a, b] = c.unwrap_or([f64::NAN; 2]);
                    (*id, a, b)
                })
                .collect()
        })
    }

    /// The cost `J` at the tick.
    fn cost(&self) -> f64 {
        self.with_log(|l| l.seen().map_or(f64::NAN, |(o, _)| o.j))
    }

    /// The time series so far: `(k, t, J, H, cumulative_J,
    /// cumulative_effort, cumulative_effort_applied)` per tick.
    fn timeseries(&self) -> Vec<(usize, f64, f64, f64, f64, f64, f64)> {
        self.with_log(|l| {
            l.metrics()
                .rows()
                .iter()
                .map(|r| {
                    (
                        r.k,
                        r.t,
                        r.j,
                        r.h,
                        r.cumulative_j,
                        r.cumulative_effort,
                        r.cumulative_effort_applied,
                    )
                })
                .collect()
        })
    }

    /// `metrics.json` of the run so far, as text.
    fn metrics_json(&self) -> String {
        let run = self.run_ref();
        let log = run.log();
        let runs = [(self.name.as_str(), &*log)];
        let (reports, top) = run_reports(&self.scenario.spec, &runs, &RunFiles::default());
        metrics_text(&self.scenario.spec.name, &reports, &top)
    }

    /// Writes `metrics.json`, `timeseries.csv`, `poses.csv` and
    /// `scenario.toml` (and the figures with `plots`) into `dir`, as
    /// `swarm compare --poses` writes them for one law.
    #[pyo3(signature = (dir, plots = false))]
    fn write(&self, dir: PathBuf, plots: bool) -> PyResult<()> {
        let run = self.run_ref();
        let log = run.log();
        let runs = [(self.name.as_str(), &*log)];
        let files = RunFiles {
            plots,
            poses: Some(PosesFile::Single),
            network: None,
            top: BTreeMap::new(),
        };
        let spec = &self.scenario.spec;
        write_run(&dir, spec, &runs, &files)
            .map(|_| ())
            .map_err(|e| pyo3::exceptions::PyOSError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation({:?}, law {}, tick {} of {})",
            self.scenario.spec.name,
            self.name,
            self.tick(),
            self.steps()
        )
    }
}
