//! The JSON records of each topic, and their JSON schemas (so that
//! Foxglove lists the fields and plots them).

use coverage_density::Bump;
use serde::{Deserialize, Serialize};

/// `/world/poses`: every robot at a tick.
pub const POSES: &str = "/world/poses";
/// `/world/cells`: every robot's clipped cell and centroid at a tick.
pub const CELLS: &str = "/world/cells";
/// `/world/metrics`: J, cumulative effort and the density version.
pub const METRICS: &str = "/world/metrics";
/// `/world/density`: the scenario's density (version 0) and every update.
pub const DENSITY: &str = "/world/density";
/// `/world/scenario`: the scenario the run started from, as TOML.
pub const SCENARIO: &str = "/world/scenario";
/// `/robot/commands`: each command the world applied.
pub const COMMANDS: &str = "/robot/commands";

/// One robot in a [`PosesRecord`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RobotPose {
    /// Id.
    pub id: u32,
    /// `[x, y, θ]` of the axle centre.
    pub pose: [f64; 3],
    /// The controlled point.
    pub point: [f64; 2],
    /// The density version of its last command.
    pub density_version: u32,
    /// Its last law status.
    pub status: u8,
}

/// A [`POSES`] message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PosesRecord {
    /// Tick.
    pub tick: u64,
    /// `t_k` (s).
    pub time: f64,
    /// Ticks in the run.
    pub steps: u64,
    /// The robots.
    pub robots: Vec<RobotPose>,
}

/// One cell in a [`CellsRecord`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellRecord {
    /// The robot.
    pub id: u32,
    /// Counter-clockwise vertices.
    pub vertices: Vec<[f32; 2]>,
    /// The cell's centroid of the density.
    pub centroid: [f64; 2],
}

/// A [`CELLS`] message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellsRecord {
    /// Tick.
    pub tick: u64,
    /// `t_k` (s).
    pub time: f64,
    /// The cells.
    pub cells: Vec<CellRecord>,
}

/// A [`METRICS`] message.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MetricsRecord {
    /// Tick.
    pub tick: u64,
    /// `t_k` (s).
    pub time: f64,
    /// Locational cost `J(t_k)`.
    #[serde(rename = "J")]
    pub j: f64,
    /// Cumulative effort `Σ dt ‖u‖²`.
    pub effort: f64,
    /// The density version in force.
    pub density_version: u32,
}

/// A [`DENSITY`] message: version 0 is the scenario's density; later
/// versions replace the bumps from `start` over `duration` seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DensityRecord {
    /// Version.
    pub version: u32,
    /// Start of the transition (s; 0 for version 0).
    pub start: f64,
    /// Its duration (s; 0 for version 0).
    pub duration: f64,
    /// The density's floor.
    pub base: f64,
    /// The bumps once the transition is over.
    pub bumps: Vec<Bump>,
}

/// A [`SCENARIO`] message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioRecord {
    /// The scenario file's text.
    pub toml: String,
}

/// A [`COMMANDS`] message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CommandRecord {
    /// Tick.
    pub tick: u64,
    /// `t_k` (s).
    pub time: f64,
    /// The robot.
    pub id: u32,
    /// The single-integrator command of the law.
    pub u: [f64; 2],
    /// The command before safety constraints.
    pub nominal: [f64; 2],
    /// Unicycle `(v, ω)` if the robot is one.
    pub unicycle: Option<[f64; 2]>,
    /// The robot's `J_i`.
    #[serde(rename = "J_i")]
    pub j_i: f64,
    /// Law status.
    pub status: u8,
    /// Whether its cell was certified.
    pub certified: bool,
    /// The density version it computed with.
    pub density_version: u32,
}

const NUM: &str = r#"{"type":"number"}"#;
const INT: &str = r#"{"type":"integer"}"#;

fn array(items: &str) -> String {
    format!(r#"{{"type":"array","items":{items}}}"#)
}

fn object(fields: &[(&str, String)]) -> String {
    let props: Vec<String> = fields
        .iter()
        .map(|(k, v)| format!(r#""{k}":{v}"#))
        .collect();
    format!(
        r#"{{"type":"object","properties":{{{}}}}}"#,
        props.join(",")
    )
}

/// The JSON schema of each topic.
pub fn schema(topic: &str) -> String {
    let (n, i) = (NUM.to_owned(), INT.to_owned());
    let tick = || [("tick", i.clone()), ("time", n.clone())];
    match topic {
        POSES => {
            let robot = object(&[
                ("id", i.clone()),
                ("pose", array(NUM)),
                ("point", array(NUM)),
                ("density_version", i.clone()),
                ("status", i.clone()),
            ]);
            let [a, b] = tick();
            object(&[a, b, ("steps", i.clone()), ("robots", array(&robot))])
        }
        CELLS => {
            let cell = object(&[
                ("id", i.clone()),
                ("vertices", array(&array(NUM))),
                ("centroid", array(NUM)),
            ]);
            let [a, b] = tick();
            object(&[a, b, ("cells", array(&cell))])
        }
        METRICS => {
            let [a, b] = tick();
            object(&[
                a,
                b,
                ("J", n.clone()),
                ("effort", n.clone()),
                ("density_version", i.clone()),
            ])
        }
        SCENARIO => object(&[("toml", r#"{"type":"string"}"#.to_owned())]),
        DENSITY => object(&[
            ("version", i.clone()),
            ("start", n.clone()),
            ("duration", n.clone()),
            ("base", n.clone()),
            ("bumps", array(r#"{"type":"object"}"#)),
        ]),
        _ => {
            let [a, b] = tick();
            object(&[
                a,
                b,
                ("id", i.clone()),
                ("u", array(NUM)),
                ("nominal", array(NUM)),
                (
                    "unicycle",
                    r#"{"type":["array","null"],"items":{"type":"number"}}"#.to_owned(),
                ),
                ("J_i", n.clone()),
                ("status", i.clone()),
                ("certified", r#"{"type":"boolean"}"#.to_owned()),
                ("density_version", i),
            ])
        }
    }
}
