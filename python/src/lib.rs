//! `coverage_swarm._core`: the Rust half of the Python package. The Python
//! half (`coverage_swarm/`) turns what this module returns into numpy
//! arrays and Python objects; everything here is the workspace's own code:
//! the scenario and its checks, the in-process run of `swarm compare`, the
//! snapshot of `swarm snapshot`, and robot-node's driver.
//!
//! Arrays cross as flat lists of floats with their shape (abi3 has no
//! buffer protocol before 3.11); the Python layer reshapes them. The GIL is
//! released while Rust runs and taken again only to call a Python law.

use pyo3::prelude::*;

mod calls;
mod law;
mod robot;
mod scenario;
mod simulation;
mod view;

pyo3::create_exception!(
    coverage_swarm,
    LawError,
    pyo3::exceptions::PyRuntimeError,
    "A law written in Python raised; the robot commanded no motion for that tick."
);

/// The extension module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<simulation::Simulation>()?;
    m.add_class::<view::LocalView>()?;
    m.add_function(wrap_pyfunction!(calls::snapshot_json, m)?)?;
    m.add_function(wrap_pyfunction!(calls::compare_json, m)?)?;
    m.add_function(wrap_pyfunction!(calls::law_names, m)?)?;
    m.add_function(wrap_pyfunction!(robot::run_robot, m)?)?;
    m.add("LawError", m.py().get_type::<LawError>())?;
    Ok(())
}

/// A `ValueError` with the one line the command line prints for the same
/// bad input.
pub(crate) fn value_error(message: impl std::fmt::Display) -> PyErr {
    pyo3::exceptions::PyValueError::new_err(message.to_string())
}

/// A command-line error as Python's: bad input is a `ValueError`, a
/// failure while running a `RuntimeError`, with the same message.
pub(crate) fn process_error(e: coverage_cli::ProcessError) -> PyErr {
    match e {
        coverage_cli::ProcessError::BadInput(m) => value_error(m),
        other => pyo3::exceptions::PyRuntimeError::new_err(other.to_string()),
    }
}
