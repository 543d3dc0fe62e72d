//! A robot process whose law is written in Python: robot-node's driver and
//! Zenoh link, with the Python callable inside the robot's core.

use std::sync::Arc;

use pyo3::prelude::*;

use crate::law::{PyLaw, Report};

/// Runs robot-node with the command line `argv` (its first item the
/// program's name; every robot-node flag), the law `law(view) -> [ux,
/// uy]` deciding each tick; returns the exit status robot-node would (0
/// done, 1 failure, 2 bad input, 130/143 signals). A tick whose law raises
/// is reported on standard error and commands no motion.
#[pyfunction]
pub fn run_robot(py: Python<'_>, argv: Vec<String>, law: Py<PyAny>) -> PyResult<i32> {
    if !law.bind(py).is_callable() {
        return Err(crate::value_error("--law: expected a callable"));
    }
    let law: Arc<dyn coverage_robot::ExternalLaw> = Arc::new(PyLaw::new(Some(law), Report::Print));
    Ok(py.detach(|| robot_node::main_with_law(argv, Some(law))))
}
