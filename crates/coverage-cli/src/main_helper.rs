//! The one `main` of every binary: parse, run, say why it stopped, exit.

use std::ffi::OsString;

use crate::{ProcessError, EXIT_BAD_INPUT};

/// Parses `args` as `A` (a parse error, `--help` and `--version` are
/// clap's: exit 2 for an error, 0 for the others), runs `run`, and returns
/// the exit status, after saying on standard error why the run stopped
/// early (`who: error: ...`, or `error: ...` for an empty `who`).
pub fn run_main<A, I, T>(
    args: I,
    who: impl FnOnce(&A) -> String,
    run: impl FnOnce(A) -> Result<(), ProcessError>,
) -> i32
where
    A: clap::Parser,
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let parsed = match A::try_parse_from(args) {
        Ok(a) => a,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_BAD_INPUT } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let who = who(&parsed);
    exit_status(&who, run(parsed))
}

/// The exit status of a process whose run ended with `result`, after
/// saying why on standard error.
pub fn exit_status(who: &str, result: Result<(), ProcessError>) -> i32 {
    let Err(e) = result else { return 0 };
    let lead = if who.is_empty() {
        String::new()
    } else {
        format!("{who}: ")
    };
    if e.is_stop() {
        eprintln!("{lead}{e}");
    } else {
        eprintln!("{lead}error: {e}");
    }
    e.exit_code()
}
