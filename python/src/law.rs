//! A law written in Python, inside the robot core: [`PyLaw`] is the
//! [`ExternalLaw`] the brain asks each tick.

use std::sync::Mutex;

use pyo3::prelude::*;

use coverage_dynamics::Command;
use coverage_geometry::Vec2;
use coverage_robot::{ExternalCommand, ExternalLaw, LocalView};

/// Where a law's failure goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Report {
    /// Kept for the caller (the in-process `Simulation` raises it after
    /// the tick).
    Keep,
    /// Printed on standard error with its traceback (a robot process goes
    /// on, commanding no motion for that tick).
    Print,
}

/// The first failure of a tick.
#[derive(Debug)]
pub(crate) struct Failure {
    /// The one line: which robot, when, what.
    pub message: String,
    /// The Python exception, if the law raised one.
    pub cause: Option<PyErr>,
}

/// A Python callable as a robot's law, and the commands a caller gives for
/// one tick (`Simulation.step(velocities=...)`).
pub(crate) struct PyLaw {
    callable: Option<Py<PyAny>>,
    /// `commands[id]`: the caller's command for robot `id` this tick.
    commands: Mutex<Option<Vec<Option<Command>>>>,
    failure: Mutex<Option<Failure>>,
    report: Report,
}

impl std::fmt::Debug for PyLaw {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PyLaw")
            .field("callable", &self.callable.is_some())
            .field("report", &self.report)
            .finish_non_exhaustive()
    }
}

impl PyLaw {
    pub(crate) fn new(callable: Option<Py<PyAny>>, report: Report) -> Self {
        Self {
            callable,
            commands: Mutex::new(None),
            failure: Mutex::new(None),
            report,
        }
    }

    /// The caller's commands for the next tick, by robot id (`None`: back
    /// to the law).
    pub(crate) fn set_commands(&self, commands: Option<Vec<Option<Command>>>) {
        *self.commands.lock().unwrap_or_else(|e| e.into_inner()) = commands;
    }

    /// The first failure since the last call, if any.
    pub(crate) fn take_failure(&self) -> Option<Failure> {
        self.failure
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
    }

    fn fail(&self, message: String, cause: Option<PyErr>) {
        match self.report {
            Report::Print => Python::attach(|py| {
                eprintln!("{message}");
                if let Some(e) = &cause {
                    e.display(py);
                }
            }),
            Report::Keep => {
                let mut slot = self.failure.lock().unwrap_or_else(|e| e.into_inner());
                if slot.is_none() {
                    *slot = Some(Failure { message, cause });
                }
            }
        }
    }

    fn call(&self, f: &Py<PyAny>, view: &LocalView<'_>) -> Result<Vec2, (String, Option<PyErr>)> {
        let who = format!("robot {} at t = {} s", view.id, view.t);
        let answer = Python::attach(|py| -> PyResult<Result<Vec2, String>> {
            let v = Py::new(py, crate::view::LocalView::from(view))?;
            let r = f.call1(py, (v,))?;
            let r = r.bind(py);
            let n = r.len()?;
            if n != 2 {
                return Ok(Err(format!(
                    "the law returned {n} numbers; expected a velocity [ux, uy]"
                )));
            }
            let x: f64 = r.get_item(0)?.extract()?;
            let y: f64 = r.get_item(1)?.extract()?;
            Ok(Ok(Vec2::new(x, y)))
        });
        match answer {
            Ok(Ok(u)) if u.x.is_finite() && u.y.is_finite() => Ok(u),
            Ok(Ok(u)) => Err((
                format!(
                    "{who}: the law returned [{}, {}]; expected finite numbers",
                    u.x, u.y
                ),
                None,
            )),
            Ok(Err(m)) => Err((format!("{who}: {m}"), None)),
            Err(e) => Err((format!("{who}: the law raised {e}"), Some(e))),
        }
    }
}

impl ExternalLaw for PyLaw {
    /// A Python law sees the whole view; commands given for a tick need
    /// none of it.
    fn needs_derivatives(&self) -> bool {
        self.callable.is_some()
    }

    fn command(&self, view: &LocalView<'_>) -> Option<Result<ExternalCommand, String>> {
        let given = self
            .commands
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .as_ref()
            .map(|c| c.get(view.id as usize).copied().flatten());
        if let Some(given) = given {
            return Some(
                given
                    .map(ExternalCommand::Direct)
                    .ok_or_else(|| format!("robot {}: no command was given for it", view.id)),
            );
        }
        let f = self.callable.as_ref()?;
        Some(match self.call(f, view) {
            Ok(u) => Ok(ExternalCommand::Point(u)),
            Err((message, cause)) => {
                self.fail(message.clone(), cause);
                Err(message)
            }
        })
    }
}
