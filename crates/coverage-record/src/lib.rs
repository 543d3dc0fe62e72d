//! Recordings of coverage runs in MCAP, and reading them back.
//!
//! A recording has one JSON channel per topic (see [`records`]): poses,
//! cells, metrics (per tick), the density and its updates, and each
//! command. Message log times are the run's simulated time in nanoseconds,
//! so Foxglove plays a recording at the run's own pace. [`read`] rebuilds
//! the per-tick [`ViewMsg`] frames and the density schedule from it, which
//! is what `swarm replay` serves and `swarm snapshot --from` draws.

pub mod check;
mod read;
pub mod records;

pub use read::{read, Recording};

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use coverage_density::{Density, DensityUpdate};
use coverage_wire::{CommandMsg, ViewMsg, WireCommand};
use records::{
    CellRecord, CellsRecord, CommandRecord, DensityRecord, MetricsRecord, PosesRecord, RobotPose,
    ScenarioRecord, CELLS, COMMANDS, DENSITY, METRICS, POSES, SCENARIO,
};

/// The MCAP profile of our recordings.
pub const PROFILE: &str = "coverage-swarm";
/// Latest simulated time a recording may hold (s; about 115 days): a
/// larger one is refused as corrupt rather than trusted by a player.
pub const MAX_TIME: f64 = 1e7;
/// Largest recording [`read`] accepts (bytes, 4 GiB): it reads the whole
/// file and keeps a frame per tick, so the cap bounds what it allocates.
/// A 60 s run of 1 000 robots at 30 ticks/s records about 1 GB.
pub const MAX_FILE_BYTES: u64 = 4 << 30;
/// Nanoseconds per second of simulated time (the log time's unit).
const NANOS: f64 = 1e9;
const TOPICS: [&str; 6] = [SCENARIO, POSES, CELLS, METRICS, DENSITY, COMMANDS];

/// Why a recording could not be written or read. Each names the file.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file could not be created, written or read.
    #[error("{path}: {source}")]
    Io {
        /// The recording.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// The MCAP layer refused.
    #[error("{path}: MCAP: {message}")]
    Mcap {
        /// The recording.
        path: PathBuf,
        /// What the MCAP library said.
        message: String,
    },
    /// The file is larger than [`MAX_FILE_BYTES`].
    #[error("{path}: {len} bytes, more than the {MAX_FILE_BYTES} a recording may hold")]
    TooLarge {
        /// The recording.
        path: PathBuf,
        /// Its size.
        len: u64,
    },
    /// The file's framing is broken: a length or offset outside the bytes
    /// that should hold it, a truncated file, a compressed chunk.
    #[error("{path}: not a readable MCAP recording: {fault}")]
    Malformed {
        /// The recording.
        path: PathBuf,
        /// Where and what.
        fault: check::Malformed,
    },
    /// A message of the recording is not what its topic promises.
    #[error("{path}: message {index} on {topic}: {message}")]
    Content {
        /// The recording.
        path: PathBuf,
        /// Its topic.
        topic: String,
        /// Its index in the file.
        index: usize,
        /// What is wrong.
        message: String,
    },
}

/// Writes a run's recording.
pub struct Recorder {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    channels: BTreeMap<&'static str, u16>,
    sequence: u32,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("path", &self.path)
            .finish()
    }
}

fn nanos(t: f64) -> u64 {
    (t.max(0.0) * NANOS).round() as u64
}

impl Recorder {
    /// Creates `path` (and its folder), records the scenario's text and its
    /// density as version 0.
    ///
    /// # Errors
    /// [`RecordError`] naming the file.
    pub fn create(
        path: &Path,
        scenario_toml: &str,
        density: &Density,
    ) -> Result<Self, RecordError> {
        let io = |source| RecordError::Io {
            path: path.to_owned(),
            source,
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let file = File::create(path).map_err(io)?;
        let mcap_err = |e: mcap::McapError| RecordError::Mcap {
            path: path.to_owned(),
            message: e.to_string(),
        };
        let mut writer = mcap::WriteOptions::new()
            .compression(None)
            .profile(PROFILE)
            .create(BufWriter::new(file))
            .map_err(mcap_err)?;
        let mut channels = BTreeMap::new();
        for topic in TOPICS {
            let schema = records::schema(topic);
            let name = format!("coverage{}", topic.replace('/', "."));
            let sid = writer
                .add_schema(&name, "jsonschema", schema.as_bytes())
                .map_err(mcap_err)?;
            let cid = writer
                .add_channel(sid, topic, "json", &BTreeMap::new())
                .map_err(mcap_err)?;
            channels.insert(topic, cid);
        }
        let mut r = Self {
            path: path.to_owned(),
            writer,
            channels,
            sequence: 0,
        };
        r.write(
            SCENARIO,
            0.0,
            &ScenarioRecord {
                toml: scenario_toml.to_owned(),
            },
        )?;
        r.write(
            DENSITY,
            0.0,
            &DensityRecord {
                version: 0,
                start: 0.0,
                duration: 0.0,
                base: density.base,
                bumps: density.bumps.clone(),
            },
        )?;
        for u in &density.updates {
            r.density_update(u.start, density.base, u)?;
        }
        Ok(r)
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn write<T: serde::Serialize>(
        &mut self,
        topic: &'static str,
        time: f64,
        record: &T,
    ) -> Result<(), RecordError> {
        let data = serde_json::to_vec(record).map_err(|e| RecordError::Mcap {
            path: self.path.clone(),
            message: e.to_string(),
        })?;
        self.sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[topic],
            sequence: self.sequence,
            log_time: nanos(time),
            publish_time: nanos(time),
        };
        self.writer
            .write_to_known_channel(&header, &data)
            .map_err(|e| RecordError::Mcap {
                path: self.path.clone(),
                message: e.to_string(),
            })
    }

    /// Records a tick: poses, cells and metrics from the world's frame.
    ///
    /// # Errors
    /// [`RecordError`] naming the file.
    pub fn frame(&mut self, f: &ViewMsg) -> Result<(), RecordError> {
        let robots = f
            .robots
            .iter()
            .map(|r| RobotPose {
                id: r.id,
                pose: r.pose,
                point: r.point,
                density_version: r.density_version,
                status: r.status,
            })
            .collect();
        self.write(
            POSES,
            f.time,
            &PosesRecord {
                tick: f.tick,
                time: f.time,
                steps: f.steps,
                robots,
            },
        )?;
        let cells = f
            .robots
            .iter()
            .zip(&f.cells)
            .map(|(r, c)| CellRecord {
                id: r.id,
                vertices: c.clone(),
                centroid: r.centroid,
            })
            .collect();
        self.write(
            CELLS,
            f.time,
            &CellsRecord {
                tick: f.tick,
                time: f.time,
                cells,
            },
        )?;
        self.write(
            METRICS,
            f.time,
            &MetricsRecord {
                tick: f.tick,
                time: f.time,
                j: f.j,
                effort: f.effort,
                density_version: f.density_version,
            },
        )
    }

    /// Records a command the world applied at `time`.
    ///
    /// # Errors
    /// [`RecordError`] naming the file.
    pub fn command(&mut self, time: f64, c: &CommandMsg) -> Result<(), RecordError> {
        let unicycle = match c.command {
            WireCommand::Unicycle { v, omega } => Some([v, omega]),
            _ => None,
        };
        self.write(
            COMMANDS,
            time,
            &CommandRecord {
                tick: c.tick,
                time,
                id: c.id,
                u: c.u,
                nominal: c.nominal,
                unicycle,
                j_i: c.j,
                status: c.status,
                certified: c.certified,
                density_version: c.density_version,
            },
        )
    }

    /// Records a density update announced at `time`.
    ///
    /// # Errors
    /// [`RecordError`] naming the file.
    pub fn density_update(
        &mut self,
        time: f64,
        base: f64,
        u: &DensityUpdate,
    ) -> Result<(), RecordError> {
        self.write(
            DENSITY,
            time,
            &DensityRecord {
                version: u.version,
                start: u.start,
                duration: u.duration,
                base,
                bumps: u.bumps.clone(),
            },
        )
    }

    /// Writes the summary and closes the file.
    ///
    /// # Errors
    /// [`RecordError`] naming the file.
    pub fn finish(mut self) -> Result<PathBuf, RecordError> {
        let mcap_err = |e: mcap::McapError| RecordError::Mcap {
            path: self.path.clone(),
            message: e.to_string(),
        };
        self.writer.finish().map_err(mcap_err)?;
        let mut inner = self.writer.into_inner();
        inner.flush().map_err(|source| RecordError::Io {
            path: self.path.clone(),
            source,
        })?;
        Ok(self.path)
    }
}
