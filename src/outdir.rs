//! Output folders: a fresh one under `runs/` unless the user names one.

use std::path::{Path, PathBuf};

use crate::ProcessError;

/// `YYYYMMDD-HHMMSS` in UTC for a Unix time (civil-from-days).
pub fn utc_stamp(unix_seconds: u64) -> String {
    let days = (unix_seconds / 86_400) as i64;
    let secs = unix_seconds % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = if m <= 2 { y + 1 } else { y };
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        secs / 3600,
        secs / 60 % 60,
        secs % 60
    )
}

/// The folder to write into: `explicit`, or a new `runs/<kind>-<name>-<stamp>`.
/// It is created if needed.
///
/// # Errors
/// [`ProcessError`] if the folder cannot be created.
pub fn prepare(explicit: Option<&Path>, kind: &str, name: &str) -> Result<PathBuf, ProcessError> {
    let dir = match explicit {
        Some(d) => d.to_owned(),
        None => {
            let now = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0);
            let base = PathBuf::from("runs").join(format!("{kind}-{name}-{}", utc_stamp(now)));
            let mut dir = base.clone();
            let mut n = 1;
            while dir.exists() {
                n += 1;
                dir = PathBuf::from(format!("{}-{n}", base.display()));
            }
            dir
        }
    };
    std::fs::create_dir_all(&dir).map_err(|e| {
        ProcessError::failure(format!(
            "{}: cannot create the output folder: {e}",
            dir.display()
        ))
    })?;
    Ok(dir)
}

#[cfg(test)]
mod tests {
    #[test]
    fn stamps_are_civil_dates() {
        assert_eq!(super::utc_stamp(0), "19700101-000000");
        assert_eq!(super::utc_stamp(1_781_451_045), "20260614-153045");
        assert_eq!(super::utc_stamp(951_782_400), "20000229-000000");
    }
}
