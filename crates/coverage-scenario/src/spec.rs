use serde::{Deserialize, Serialize};

use coverage_density::Density;
use coverage_dynamics::{DynamicsParams, Pose};
use coverage_geometry::{FreeSpace, GeometryTolerances, Obstacle, Rect};
use coverage_integrals::QuadratureSettings;
use coverage_laws::{LawParams, SafetyParams};

use crate::ScenarioError;

/// The most robots a scenario may have: memory and time grow with N (the
/// in-process N = 1000 run of BENCHMARKS.md, "In-process scale", takes tens
/// of seconds per
/// simulated minute), and every robot is a process in a swarm.
pub const MAX_ROBOTS: usize = 10_000;

/// The most robots Lee's centralized law runs: its restarted GMRES keeps a
/// dense basis of 2N vectors of length 2N (about 16 N² bytes, 32 MB at
/// this size), and its cost per tick grows faster than N².
pub const LEE_CENTRALIZED_MAX_ROBOTS: usize = 1_000;

/// The most obstacles an arena may have (each is a constraint row for the
/// robots near it and a clip of every cell it meets).
pub const MAX_OBSTACLES: usize = 256;

/// The most vertices an obstacle may have.
pub const MAX_OBSTACLE_VERTICES: usize = 64;

/// `[arena]`: the rectangle `x × y` (m), and the obstacles in it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arena {
    /// `[x_min, x_max]`.
    pub x: [f64; 2],
    /// `[y_min, y_max]`.
    pub y: [f64; 2],
    /// `[[arena.obstacle]]`: convex polygons, inside the arena, not
    /// overlapping each other. Nothing in them is covered, and robots keep
    /// out of them (by `safety.wall_margin`).
    #[serde(default, rename = "obstacle", skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<ObstacleSpec>,
}

/// One `[[arena.obstacle]]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// The vertices `[x, y]` (m) of a convex polygon, in either orientation.
    pub polygon: Vec<[f64; 2]>,
}

/// `[time]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// Control period (s).
    pub dt: f64,
    /// Length of the run (s); the run has `round(duration / dt)` steps.
    pub duration: f64,
}

/// `[robots]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Robots {
    /// Initial poses `[x, y, θ]` of the axle centres; robot id = index.
    pub initial: Vec<[f64; 3]>,
}

/// `[quadrature]` (optional).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadratureSpec {
    /// Gauss–Legendre nodes per edge segment.
    #[serde(default = "defaults::nodes")]
    pub nodes_per_segment: usize,
    /// Segment length in units of `sqrt(min bump width)`.
    #[serde(default = "defaults::segment")]
    pub segment_per_sqrt_width: f64,
}

impl Default for QuadratureSpec {
    fn default() -> Self {
        let d = QuadratureSettings::default();
        Self {
            nodes_per_segment: d.nodes_per_segment,
            segment_per_sqrt_width: d.segment_per_sqrt_width,
        }
    }
}

mod defaults {
    pub fn nodes() -> usize {
        super::QuadratureSpec::default().nodes_per_segment
    }
    pub fn segment() -> f64 {
        super::QuadratureSpec::default().segment_per_sqrt_width
    }
}

/// A whole scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// A short name, used in output folders and reports.
    pub name: String,
    /// The arena.
    pub arena: Arena,
    /// Time step and duration.
    pub time: TimeSpec,
    /// The robots' initial poses.
    pub robots: Robots,
    /// The robots' dynamics and limits.
    pub dynamics: DynamicsParams,
    /// The importance density.
    pub density: Density,
    /// The control law and its parameters.
    pub law: LawParams,
    /// Quadrature resolution.
    #[serde(default)]
    pub quadrature: QuadratureSpec,
    /// Optional safety constraints (collision and wall barriers, speed bound).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safety: Option<SafetyParams>,
}

impl Scenario {
    /// Parses and validates a scenario from TOML text; `origin` (usually the
    /// file name) prefixes every error.
    ///
    /// # Errors
    /// [`ScenarioError`] for a syntax error, an unknown or missing field, or
    /// a value out of range, naming the field and what was expected.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        Self::from_toml_with(text, origin, &[])
    }

    /// As [`Scenario::from_toml`], after applying `overrides`, each
    /// `dotted.key=value` with a TOML value (`law.kind="lloyd"`,
    /// `time.duration=5`, `dynamics.model=single_integrator`; a bare word is
    /// taken as a string, and `none` removes an optional field, e.g.
    /// `dynamics.max_speed=none`).
    ///
    /// # Errors
    /// As [`Scenario::from_toml`]; a malformed override names itself.
    pub fn from_toml_with(
        text: &str,
        origin: &str,
        overrides: &[String],
    ) -> Result<Self, ScenarioError> {
        if overrides.is_empty() {
            return Self::parse(text, origin);
        }
        let doc: toml::Table =
            toml::from_str(text).map_err(|e| ScenarioError::new(origin, e.message().trim()))?;
        let mut all = doc.clone();
        for o in overrides {
            Self::apply(&mut all, o, origin)?;
        }
        let with = format!("{origin} (with --set)");
        let text = toml::to_string(&all).map_err(|e| ScenarioError::new(origin, e.to_string()))?;
        match toml::from_str::<Scenario>(&text) {
            Ok(s) => {
                s.validate(&with)?;
                Ok(s)
            }
            // The line of the text made from the overrides means nothing to
            // the user: name the override that breaks the scenario alone.
            Err(e) => {
                let msg = e.message().trim().to_owned();
                for o in overrides {
                    let mut one = doc.clone();
                    Self::apply(&mut one, o, origin)?;
                    let alone = toml::to_string(&one).unwrap_or_default();
                    if toml::from_str::<Scenario>(&alone).is_err() {
                        return Err(ScenarioError::new(origin, format!("--set {o}: {msg}")));
                    }
                }
                Err(ScenarioError::new(&with, msg))
            }
        }
    }

    /// Applies one `KEY=VALUE` override to a parsed scenario.
    fn apply(doc: &mut toml::Table, o: &str, origin: &str) -> Result<(), ScenarioError> {
        let (key, value) = o
            .split_once('=')
            .ok_or_else(|| ScenarioError::new(origin, format!("--set {o}: expected KEY=VALUE")))?;
        let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(value.trim().to_owned()));
        let parts: Vec<&str> = key.trim().split('.').collect();
        let mut table = doc;
        for part in &parts[..parts.len() - 1] {
            table = table
                .entry(part.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .ok_or_else(|| {
                    ScenarioError::new(origin, format!("--set {o}: `{part}` is not a table"))
                })?;
        }
        let leaf = parts[parts.len() - 1].to_owned();
        if value.as_str() == Some("none") {
            // `KEY=none` removes an optional field.
            table.remove(&leaf);
        } else {
            table.insert(leaf, value);
        }
        Ok(())
    }

    fn parse(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        let s: Scenario = toml::from_str(text).map_err(|e| {
            let msg = e.message().trim().to_owned();
            let at = e
                .span()
                .map(|sp| {
                    let line = text[..sp.start.min(text.len())].matches('\n').count() + 1;
                    format!("line {line}: ")
                })
                .unwrap_or_default();
            ScenarioError::new(origin, format!("{at}{msg}"))
        })?;
        s.validate(origin)?;
        Ok(s)
    }

    /// Checks every value.
    ///
    /// # Errors
    /// [`ScenarioError`] naming the first invalid field.
    pub fn validate(&self, origin: &str) -> Result<(), ScenarioError> {
        let err = |m: String| ScenarioError::new(origin, m);
        if self.name.trim().is_empty() {
            return Err(err("name: expected a non-empty string".into()));
        }
        let arena =
            Rect::new(self.arena.x, self.arena.y).map_err(|e| err(format!("arena: {e}")))?;
        let obstacles = self.check_obstacles(&arena).map_err(err)?;
        let TimeSpec { dt, duration } = self.time;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(err(format!(
                "time.dt: expected a positive finite number (s), got {dt}"
            )));
        }
        if !(duration.is_finite() && duration >= dt) {
            return Err(err(format!(
                "time.duration: expected a finite number ≥ time.dt = {dt} (s), got {duration}"
            )));
        }
        if self.steps() > 100_000_000 {
            return Err(err(format!(
                "time: duration / dt = {} steps is more than 1e8",
                self.steps()
            )));
        }
        if self.robots.initial.is_empty() {
            return Err(err("robots.initial: expected at least one [x, y, θ]".into()));
        }
        if self.robots.initial.len() > MAX_ROBOTS {
            return Err(err(format!(
                "robots.initial: {} robots; at most {MAX_ROBOTS} are supported",
                self.robots.initial.len()
            )));
        }
        self.check_law_size(self.law.kind)
            .map_err(|m| err(format!("law.kind: {m}")))?;
        for (i, p) in self.robots.initial.iter().enumerate() {
            if p.iter().any(|v| !v.is_finite()) {
                return Err(err(format!(
                    "robots.initial[{i}]: expected finite [x, y, θ], got {p:?}"
                )));
            }
            if !arena.contains(coverage_geometry::Vec2::new(p[0], p[1]), 0.0) {
                return Err(err(format!(
                    "robots.initial[{i}]: ({}, {}) is outside the arena x = {:?}, y = {:?}",
                    p[0], p[1], self.arena.x, self.arena.y
                )));
            }
            let q = coverage_geometry::Vec2::new(p[0], p[1]);
            if let Some(o) = obstacles.iter().find(|o| o.clearance(q).0 < 0.0) {
                return Err(err(format!(
                    "robots.initial[{i}]: ({}, {}) is inside arena.obstacle[{}]",
                    p[0],
                    p[1],
                    o.index()
                )));
            }
        }
        self.dynamics.validate().map_err(|e| err(e.to_string()))?;
        self.density.validate().map_err(|e| err(e.to_string()))?;
        self.law.validate().map_err(|e| err(e.to_string()))?;
        self.quadrature_settings()
            .validate()
            .map_err(|e| err(e.to_string()))?;
        Ok(())
    }

    /// The obstacles, each checked (see [`Obstacle::new`]), inside the
    /// arena, not overlapping another; the message names the first at fault.
    fn check_obstacles(&self, arena: &Rect) -> Result<Vec<Obstacle>, String> {
        if self.arena.obstacles.len() > MAX_OBSTACLES {
            return Err(format!(
                "arena.obstacle: {} obstacles; at most {MAX_OBSTACLES} are supported",
                self.arena.obstacles.len()
            ));
        }
        // Areas below this (m², relative to the arena's) are rounding.
        let overlap = 1e-12 * arena.area();
        let mut out: Vec<Obstacle> = Vec::with_capacity(self.arena.obstacles.len());
        let mut covered = 0.0;
        for (k, spec) in self.arena.obstacles.iter().enumerate() {
            let at = format!("arena.obstacle[{k}].polygon");
            if spec.polygon.len() > MAX_OBSTACLE_VERTICES {
                return Err(format!(
                    "{at}: {} vertices; at most {MAX_OBSTACLE_VERTICES} are supported",
                    spec.polygon.len()
                ));
            }
            let points: Vec<coverage_geometry::Vec2> = spec
                .polygon
                .iter()
                .map(|p| coverage_geometry::Vec2::new(p[0], p[1]))
                .collect();
            let o = Obstacle::new(k as u32, &points).map_err(|e| format!("{at}: {e}"))?;
            if let Some((v, p)) = spec
                .polygon
                .iter()
                .enumerate()
                .find(|(_, p)| !arena.contains(coverage_geometry::Vec2::new(p[0], p[1]), 0.0))
            {
                return Err(format!(
                    "{at}: outside the arena (vertex {v}, ({}, {}), is not in x = {:?}, y = {:?})",
                    p[0], p[1], self.arena.x, self.arena.y
                ));
            }
            if let Some(other) = out.iter().find(|p| o.overlaps(p, overlap)) {
                return Err(format!("{at}: overlaps arena.obstacle[{}]", other.index()));
            }
            covered += o.area();
            out.push(o);
        }
        if covered >= arena.area() * (1.0 - 1e-9) {
            return Err("arena.obstacle: the obstacles cover the whole arena".into());
        }
        Ok(out)
    }

    /// The obstacles (those of a scenario that passed
    /// [`Scenario::validate`]; an invalid one is left out).
    pub fn obstacles(&self) -> Vec<Obstacle> {
        self.arena
            .obstacles
            .iter()
            .enumerate()
            .filter_map(|(k, spec)| {
                let points: Vec<coverage_geometry::Vec2> = spec
                    .polygon
                    .iter()
                    .map(|p| coverage_geometry::Vec2::new(p[0], p[1]))
                    .collect();
                Obstacle::new(k as u32, &points).ok()
            })
            .collect()
    }

    /// The obstacles' polygons as written in the scenario.
    pub fn obstacle_polygons(&self) -> Vec<Vec<[f64; 2]>> {
        self.arena
            .obstacles
            .iter()
            .map(|o| o.polygon.clone())
            .collect()
    }

    /// The free space: the arena around its obstacles, with the cells'
    /// tolerances.
    pub fn free_space(&self) -> FreeSpace {
        FreeSpace::new(
            &self.rect(),
            self.obstacles(),
            &GeometryTolerances::default(),
        )
    }

    /// The arena as a validated rectangle.
    ///
    /// # Panics
    /// Never for a scenario that passed [`Scenario::validate`]; otherwise it
    /// falls back to the unit square rather than panic.
    pub fn rect(&self) -> Rect {
        Rect::new(self.arena.x, self.arena.y).unwrap_or(Rect {
            min: coverage_geometry::Vec2::new(0.0, 0.0),
            max: coverage_geometry::Vec2::new(1.0, 1.0),
        })
    }

    /// `K = round(duration / dt)`: the number of steps.
    pub fn steps(&self) -> usize {
        (self.time.duration / self.time.dt).round() as usize
    }

    /// Whether `kind` can run this many robots (Lee's centralized law keeps
    /// a dense Krylov basis of 2N vectors of length 2N: its memory grows as
    /// N²).
    ///
    /// # Errors
    /// A message naming the law, the count and the limit.
    pub fn check_law_size(&self, kind: coverage_laws::LawKind) -> Result<(), String> {
        let n = self.robot_count();
        if kind == coverage_laws::LawKind::LeeCentralized && n > LEE_CENTRALIZED_MAX_ROBOTS {
            return Err(format!(
                "lee_centralized runs at most {LEE_CENTRALIZED_MAX_ROBOTS} robots (its GMRES keeps a dense 2N × 2N basis), this scenario has {n}"
            ));
        }
        Ok(())
    }

    /// Refuses a scenario that cannot run as separate robot processes
    /// (`swarm run`, `sim-world`, `robot-node`): Lee's centralized law needs
    /// every robot's state in one place.
    ///
    /// # Errors
    /// A [`ScenarioError`] naming `origin` and `law.kind`.
    pub fn check_distributable(&self, origin: &str) -> Result<(), ScenarioError> {
        if self.law.kind == coverage_laws::LawKind::LeeCentralized {
            return Err(ScenarioError::new(
                origin,
                "law.kind = \"lee_centralized\" needs every robot's state and cannot run as separate robot processes; use `swarm compare` for it",
            ));
        }
        Ok(())
    }

    /// Number of robots.
    pub fn robot_count(&self) -> usize {
        self.robots.initial.len()
    }

    /// The initial poses.
    pub fn initial_poses(&self) -> Vec<Pose> {
        self.robots
            .initial
            .iter()
            .map(|p| Pose::from_array(*p))
            .collect()
    }

    /// The quadrature settings.
    pub fn quadrature_settings(&self) -> QuadratureSettings {
        QuadratureSettings {
            nodes_per_segment: self.quadrature.nodes_per_segment,
            segment_per_sqrt_width: self.quadrature.segment_per_sqrt_width,
            ..QuadratureSettings::default()
        }
    }

    /// Renders the scenario back to TOML (what a run folder records).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }
}
