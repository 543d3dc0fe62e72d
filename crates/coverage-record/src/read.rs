//! Reading a recording back: its framing checked ([`crate::check`]), its
//! size capped, then its messages rebuilt into the per-tick frames and the
//! density schedule.

use std::collections::BTreeMap;
use std::fs::File;
use std::path::Path;

use coverage_density::{Density, DensityUpdate};
use coverage_wire::{ViewMsg, ViewRobot};

use crate::records::{
    CellRecord, CellsRecord, DensityRecord, MetricsRecord, PosesRecord, ScenarioRecord, CELLS,
    COMMANDS, DENSITY, METRICS, POSES, SCENARIO,
};
use crate::{check, RecordError, MAX_FILE_BYTES, MAX_TIME};

/// A recording read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The density with every update of the run.
    pub density: Density,
    /// One frame per tick, in order.
    pub frames: Vec<ViewMsg>,
    /// Commands recorded.
    pub commands: usize,
    /// The scenario the run started from (TOML), if recorded.
    pub scenario_toml: Option<String>,
}

/// Reads a recording written by [`Recorder`].
///
/// # Errors
/// [`RecordError`] naming the file and, for bad content, the message.
pub fn read(path: &Path) -> Result<Recording, RecordError> {
    let bytes = read_capped(path)?;
    check::check(&bytes).map_err(|e| RecordError::Malformed {
        path: path.to_owned(),
        fault: e,
    })?;
    // The check above frames every record for the mcap crate; should the
    // crate still panic on some input, the panic is a refusal, not a crash.
    std::panic::catch_unwind(|| parse_mcap(path, &bytes)).unwrap_or_else(|_| {
        Err(RecordError::Mcap {
            path: path.to_owned(),
            message: "the MCAP reader failed on this file (malformed)".into(),
        })
    })
}

/// The file's bytes, refused past [`MAX_FILE_BYTES`] before any is read.
fn read_capped(path: &Path) -> Result<Vec<u8>, RecordError> {
    use std::io::Read;
    let io = |source| RecordError::Io {
        path: path.to_owned(),
        source,
    };
    let file = File::open(path).map_err(io)?;
    let too_big = |len: u64| RecordError::TooLarge {
        path: path.to_owned(),
        len,
    };
    let len = file.metadata().map_err(io)?.len();
    if len > MAX_FILE_BYTES {
        return Err(too_big(len));
    }
    let mut bytes = Vec::with_capacity(len as usize); // len <= 4 GiB
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
}

fn parse_mcap(path: &Path, bytes: &[u8]) -> Result<Recording, RecordError> {
    let stream = mcap::MessageStream::new(bytes).map_err(|e| RecordError::Mcap {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    let mut density: Option<Density> = None;
    let mut poses: BTreeMap<u64, PosesRecord> = BTreeMap::new();
    let mut cells: BTreeMap<u64, CellsRecord> = BTreeMap::new();
    let mut metrics: BTreeMap<u64, MetricsRecord> = BTreeMap::new();
    let mut commands = 0;
    let mut scenario_toml = None;
    for (index, m) in stream.enumerate() {
        let m = m.map_err(|e| RecordError::Mcap {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        let topic = m.channel.topic.clone();
        let bad = |message: String| RecordError::Content {
            path: path.to_owned(),
            topic: topic.clone(),
            index,
            message,
        };
        fn parse<T: serde::de::DeserializeOwned>(data: &[u8]) -> Result<T, String> {
            serde_json::from_slice(data).map_err(|e| e.to_string())
        }
        match topic.as_str() {
            POSES => {
                let r: PosesRecord = parse(&m.data).map_err(bad)?;
                if !(0.0..=MAX_TIME).contains(&r.time) {
                    return Err(bad(format!(
                        "time {} s is outside 0..={MAX_TIME} s",
                        r.time
                    )));
                }
                poses.insert(r.tick, r);
            }
            CELLS => {
                let r: CellsRecord = parse(&m.data).map_err(bad)?;
                cells.insert(r.tick, r);
            }
            METRICS => {
                let r: MetricsRecord = parse(&m.data).map_err(bad)?;
                metrics.insert(r.tick, r);
            }
            DENSITY => {
                let r: DensityRecord = parse(&m.data).map_err(bad)?;
                match &mut density {
                    None if r.version == 0 => {
                        let d = Density {
                            base: r.base,
                            bumps: r.bumps,
                            updates: Vec::new(),
                        };
                        d.validate().map_err(|e| bad(e.to_string()))?;
                        density = Some(d);
                    }
                    None => return Err(bad("an update before the density itself".into())),
                    Some(d) => d
                        .push_update(DensityUpdate {
                            version: r.version,
                            start: r.start,
                            duration: r.duration,
                            bumps: r.bumps,
                        })
                        .map_err(|e| bad(e.to_string()))?,
                }
            }
            COMMANDS => commands += 1,
            SCENARIO => {
                let r: ScenarioRecord = parse(&m.data).map_err(bad)?;
                scenario_toml = Some(r.toml);
            }
            _ => {}
        }
    }
    let density = density.ok_or_else(|| RecordError::Content {
        path: path.to_owned(),
        topic: DENSITY.into(),
        index: 0,
        message: "the recording has no density".into(),
    })?;
    let frames = poses
        .into_values()
        .map(|p| {
            let c = cells.remove(&p.tick);
            let m = metrics.get(&p.tick).copied();
            let by_id: BTreeMap<u32, &CellRecord> = c
                .as_ref()
                .map(|c| c.cells.iter().map(|x| (x.id, x)).collect())
                .unwrap_or_default();
            let robots: Vec<ViewRobot> = p
                .robots
                .iter()
                .map(|r| {
                    let centroid = by_id.get(&r.id).map_or(r.point, |c| c.centroid);
                    ViewRobot::new(r.id, r.pose, r.point, centroid, r.density_version, r.status)
                })
                .collect();
            // Every robot's cell, or none (a frame's robots and cells may
            // disagree in a damaged file).
            let polys = robots
                .iter()
                .map(|r| by_id.get(&r.id).map(|c| c.vertices.clone()))
                .collect::<Option<Vec<_>>>()
                .unwrap_or_default();
            ViewMsg::new(
                p.tick,
                p.time,
                p.steps,
                m.map_or(0, |m| m.density_version),
                m.map_or(f64::NAN, |m| m.j),
                m.map_or(f64::NAN, |m| m.effort),
                robots,
                polys,
            )
        })
        .collect();
    Ok(Recording {
        density,
        frames,
        commands,
        scenario_toml,
    })
}
