//! `Scenario`: the TOML schema with its checks, as the command line reads it.

use pyo3::prelude::*;

use coverage_laws::LawKind;
use coverage_scenario::Scenario as Spec;

use crate::value_error;

/// The paper's scenario (`configs/paper.toml`), the default of `swarm run`.
const PAPER: &str = include_str!("../../configs/paper.toml");

/// A validated scenario: arena, time, robots, dynamics, density, law.
#[pyclass(module = "coverage_swarm._core", frozen)]
#[derive(Debug, Clone)]
pub struct Scenario {
    pub(crate) spec: Spec,
    /// Where it came from: prefixes every error, as the file name does on
    /// the command line.
    pub(crate) origin: String,
}

impl Scenario {
    fn parse(text: &str, origin: &str, sets: &[String]) -> PyResult<Self> {
        let spec = Spec::from_toml_with(text, origin, sets).map_err(value_error)?;
        Ok(Self {
            spec,
            origin: origin.to_owned(),
        })
    }
}

#[pymethods]
impl Scenario {
    /// Reads and checks the scenario file at `path` (at most 16 MiB), with
    /// `--set`-style overrides `["law.kind=lloyd", ...]`.
    #[staticmethod]
    #[pyo3(signature = (path, sets = Vec::new()))]
    fn load(py: Python<'_>, path: std::path::PathBuf, sets: Vec<String>) -> PyResult<Self> {
        let origin = path.display().to_string();
        let spec = py
            .detach(|| coverage_cli::read_scenario(&path, &sets, false))
            .map_err(crate::process_error)?;
        Ok(Self { spec, origin })
    }

    /// Parses and checks a scenario from TOML text; `origin` prefixes every
    /// error.
    #[staticmethod]
    #[pyo3(signature = (text, origin = "<string>".to_owned(), sets = Vec::new()))]
    fn from_toml(text: &str, origin: String, sets: Vec<String>) -> PyResult<Self> {
        Self::parse(text, &origin, &sets)
    }

    /// The paper's scenario: six unicycles in the Robotarium's arena, two
    /// moving Gaussian bumps, 60 s at dt = 0.033 s.
    #[staticmethod]
    fn paper() -> PyResult<Self> {
        Self::parse(PAPER, "paper.toml", &[])
    }

    /// This scenario with `--set`-style overrides, each `"key=value"` with
    /// a TOML value (the same keys and checks as `--set`).
    fn with_sets(&self, sets: Vec<String>) -> PyResult<Self> {
        Self::parse(&self.spec.to_toml(), &self.origin, &sets)
    }

    /// The scenario as TOML (what `swarm compare` writes as
    /// `scenario.toml`).
    fn to_toml(&self) -> String {
        self.spec.to_toml()
    }

    /// The scenario as JSON text (every field, defaults filled in).
    fn to_json(&self) -> String {
        serde_json::to_string(&self.spec).unwrap_or_default()
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.spec.name.clone()
    }

    /// Where it came from.
    #[getter]
    fn origin(&self) -> String {
        self.origin.clone()
    }

    /// How many robots it starts with.
    #[getter]
    fn robot_count(&self) -> usize {
        self.spec.robot_count()
    }

    /// The time step (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.spec.time.dt
    }

    /// The run's last tick `K` (ticks `0..=K`).
    #[getter]
    fn steps(&self) -> usize {
        self.spec.steps()
    }

    /// The scenario's law (`law.kind`).
    #[getter]
    fn law(&self) -> &'static str {
        self.spec.law.kind.name()
    }

    /// `"unicycle"` or `"single_integrator"`.
    #[getter]
    fn model(&self) -> String {
        serde_json::to_value(self.spec.dynamics.model)
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_default()
    }

    /// The arena, `(x_min, x_max, y_min, y_max)`.
    #[getter]
    fn arena(&self) -> (f64, f64, f64, f64) {
        let r = self.spec.rect();
        (r.min.x, r.max.x, r.min.y, r.max.y)
    }

    /// The initial poses, flat `[x0, y0, θ0, x1, ...]`.
    fn initial_poses_flat(&self) -> Vec<f64> {
        self.spec
            .initial_poses()
            .iter()
            .flat_map(|p| [p.x, p.y, p.theta])
            .collect()
    }

    /// The density `phi(q, t)` at the points `xy` (flat `[x0, y0, ...]`),
    /// with the scenario's updates in force at `t`.
    fn density_flat(&self, py: Python<'_>, xy: Vec<f64>, t: f64) -> PyResult<Vec<f64>> {
        if xy.len() % 2 != 0 {
            return Err(value_error("points: expected pairs [x, y]"));
        }
        if !t.is_finite() {
            return Err(value_error(format!("t: expected a finite time, got {t}")));
        }
        let frame = self.spec.density.at(t);
        Ok(py.detach(|| {
            xy.chunks_exact(2)
                .map(|p| frame.phi(coverage_geometry::Vec2::new(p[0], p[1])))
                .collect()
        }))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}: {} robots, {} ticks of {} s, law {})",
            self.spec.name,
            self.spec.robot_count(),
            self.spec.steps(),
            self.spec.time.dt,
            self.spec.law.kind.name()
        )
    }
}

/// The law of a name, or a `ValueError` listing the names.
pub(crate) fn law_kind(name: &str) -> PyResult<LawKind> {
    LawKind::from_name(name).ok_or_else(|| {
        let known: Vec<&str> = LawKind::ALL.iter().map(|k| k.name()).collect();
        value_error(format!(
            "law: unknown law `{name}`; expected one of {}",
            known.join(", ")
        ))
    })
}
