//! The run's child processes: where their binaries are, their log files,
//! and stopping them whatever happens.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::Child;

use crate::ProcessError;

/// `sim-world` or `robot-node` next to this executable.
pub fn sibling(name: &str) -> Result<PathBuf, ProcessError> {
    let exe = std::env::current_exe()
        .map_err(|e| ProcessError::failure(format!("cannot locate this executable: {e}")))?;
    let dir = exe.parent().map(Path::to_path_buf).unwrap_or_default();
    // Integration tests run from target/<profile>/deps.
    for d in [
        dir.clone(),
        dir.parent().map(Path::to_path_buf).unwrap_or_default(),
    ] {
        let p = d.join(name);
        if p.exists() {
            return Ok(p);
        }
    }
    Err(ProcessError::failure(format!(
        "cannot find `{name}` next to {}; build every binary with `cargo build --release` at the workspace root",
        exe.display()
    )))
}

/// The processes of one run; dropping it kills whatever is still running.
pub(super) struct Processes {
    pub(super) world: Child,
    pub(super) robots: Vec<(u32, Child)>,
}

impl Drop for Processes {
    fn drop(&mut self) {
        let _ = self.world.kill();
        let _ = self.world.wait();
        for (_, r) in &mut self.robots {
            let _ = r.kill();
            let _ = r.wait();
        }
    }
}

/// The run's `logs/` folder: a file per process for its standard error
/// and, beside it, what Zenoh writes to standard output (its own log, by
/// `RUST_LOG`).
pub(super) struct Logs(PathBuf);

impl Logs {
    /// `dir`, made if it is not there.
    pub(super) fn new(dir: PathBuf) -> Result<Self, ProcessError> {
        std::fs::create_dir_all(&dir)
            .map_err(|e| ProcessError::failure(format!("{}: {e}", dir.display())))?;
        Ok(Self(dir))
    }

    /// Where `name`'s log is (`robot-3`: `logs/robot-3.log`).
    pub(super) fn path(&self, name: &str) -> PathBuf {
        self.0.join(format!("{name}.log"))
    }

    /// `name`'s log, made empty, as two handles on one open file: writes
    /// through either go on at its end, neither over the other's.
    pub(super) fn open(&self, name: &str) -> Result<(File, File), ProcessError> {
        let p = self.path(name);
        let fail = |e: std::io::Error| ProcessError::failure(format!("{}: {e}", p.display()));
        let file = File::create(&p).map_err(fail)?;
        let twin = file.try_clone().map_err(fail)?;
        Ok((file, twin))
    }
}
