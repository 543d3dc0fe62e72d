//! Why a process stops before its work is done, and the one exit-code
//! scheme of every binary: 0 done, 1 a failure while running, 2 bad input
//! (a flag, a file, a value out of range, an id already taken), 130 after
//! Ctrl-C, 143 after SIGTERM or when the launcher is gone (128 plus the
//! signal's number, as a shell reports it).

/// Exit status for bad input.
pub const EXIT_BAD_INPUT: i32 = 2;
/// Exit status for a failure while running.
pub const EXIT_FAILURE: i32 = 1;
/// Exit status after Ctrl-C (128 + SIGINT).
pub const INTERRUPTED_STATUS: i32 = 130;
/// Exit status after SIGTERM (128 + SIGTERM).
pub const TERMINATED_STATUS: i32 = 143;

/// Why a process of the swarm stopped before its work was over.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ProcessError {
    /// The user's input: a flag, a file, an id already taken, an address
    /// that cannot be bound. One line naming what was wrong and where.
    #[error("{0}")]
    BadInput(String),
    /// Anything else that went wrong while running.
    #[error("{0}")]
    Failed(String),
    /// SIGTERM (what `docker stop` and compose send).
    #[error("stopped by SIGTERM")]
    Terminated,
    /// The launcher that started it (pid) is gone.
    #[error("stopped: the launcher (pid {0}) is gone")]
    LauncherGone(u32),
    /// Ctrl-C, after which every process of the run was stopped.
    #[error("interrupted; every process of the run was stopped")]
    Interrupted,
}

impl ProcessError {
    /// Bad input, with its message.
    pub fn input(message: impl Into<String>) -> Self {
        ProcessError::BadInput(message.into())
    }

    /// A failure, with its message.
    pub fn failure(message: impl Into<String>) -> Self {
        ProcessError::Failed(message.into())
    }

    /// The process's exit status for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            ProcessError::BadInput(_) => EXIT_BAD_INPUT,
            ProcessError::Failed(_) => EXIT_FAILURE,
            ProcessError::Terminated | ProcessError::LauncherGone(_) => TERMINATED_STATUS,
            ProcessError::Interrupted => INTERRUPTED_STATUS,
        }
    }

    /// Whether the process was told to stop by a signal or by its
    /// launcher's end (not an error of its own).
    pub fn is_stop(&self) -> bool {
        matches!(
            self,
            ProcessError::Terminated | ProcessError::LauncherGone(_)
        )
    }
}

/// Anything displayable as a failure while running.
pub fn failed(e: impl std::fmt::Display) -> ProcessError {
    ProcessError::Failed(e.to_string())
}
