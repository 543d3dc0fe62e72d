//! `LocalView`: what one robot's core knows at a tick, handed to a law
//! written in Python.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use coverage_integrals::Mat2;

/// What one robot knows when its law runs: its pose, the time, its cell
/// and the cell's integrals, its Delaunay neighbours and their positions.
/// Nothing else of the swarm. Arrays are numpy arrays (float64).
#[pyclass(module = "coverage_swarm._core", frozen)]
#[derive(Debug, Clone)]
pub struct LocalView {
    id: u32,
    pose: [f64; 3],
    t: f64,
    position: [f64; 2],
    cell: Vec<[f64; 2]>,
    neighbors: Vec<u32>,
    neighbor_positions: Vec<[f64; 2]>,
    mass: f64,
    mass_rate: f64,
    centroid: [f64; 2],
    dg_dx_self: [[f64; 2]; 2],
    dg_dx_neighbors: Vec<(u32, [[f64; 2]; 2])>,
    dg_dt: [f64; 2],
    j: f64,
    h: f64,
}

fn rows(m: &Mat2) -> [[f64; 2]; 2] {
    [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]]
}

impl From<&coverage_robot::LocalView<'_>> for LocalView {
    fn from(v: &coverage_robot::LocalView<'_>) -> Self {
        let g = v.integrals;
        Self {
            id: v.id,
            pose: [v.pose.x, v.pose.y, v.pose.theta],
            t: v.t,
            position: [v.position.x, v.position.y],
            cell: v.cell.vertices.iter().map(|p| [p.x, p.y]).collect(),
            neighbors: v.neighbours.iter().map(|n| n.0).collect(),
            neighbor_positions: v.neighbours.iter().map(|n| [n.1.x, n.1.y]).collect(),
            mass: g.mass,
            mass_rate: g.mass_rate,
            centroid: [g.centroid.x, g.centroid.y],
            dg_dx_self: rows(&g.dg_dx_self),
            dg_dx_neighbors: g
                .dg_dx_neighbors
                .iter()
                .map(|(j, m)| (*j, rows(m)))
                .collect(),
            dg_dt: [g.dg_dt.x, g.dg_dt.y],
            j: g.j,
            h: g.h,
        }
    }
}

/// `numpy.array(value, dtype=float)`.
pub(crate) fn array<'py>(
    py: Python<'py>,
    value: impl IntoPyObject<'py>,
) -> PyResult<Bound<'py, PyAny>> {
    let np = py.import("numpy")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", np.getattr("float64")?)?;
    np.getattr("array")?.call((value,), Some(&kwargs))
}

/// A list of points as a numpy array of shape `(n, 2)`, `(0, 2)` when empty.
fn points<'py>(py: Python<'py>, p: &[[f64; 2]]) -> PyResult<Bound<'py, PyAny>> {
    array(py, p.to_vec())?.call_method1("reshape", (-1, 2))
}

#[pymethods]
impl LocalView {
    /// The robot's id.
    #[getter]
    fn id(&self) -> u32 {
        self.id
    }

    /// Its pose `[x, y, θ]` (the axle centre for a unicycle).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.pose)
    }

    /// The time the integrals were taken at (s).
    #[getter]
    fn t(&self) -> f64 {
        self.t
    }

    /// The point the law moves, the cell's site (`l` ahead of the axle for
    /// a unicycle).
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.position)
    }

    /// The cell's vertices, counter-clockwise, shape `(n, 2)`.
    #[getter]
    fn cell<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        points(py, &self.cell)
    }

    /// The Delaunay neighbours' ids, ascending.
    #[getter]
    fn neighbors(&self) -> Vec<u32> {
        self.neighbors.clone()
    }

    /// The neighbours' positions, in the order of `neighbors`, shape
    /// `(m, 2)`.
    #[getter]
    fn neighbor_positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        points(py, &self.neighbor_positions)
    }

    /// The cell's mass `M_i`.
    #[getter]
    fn mass(&self) -> f64 {
        self.mass
    }

    /// `dM_i/dt`.
    #[getter]
    fn mass_rate(&self) -> f64 {
        self.mass_rate
    }

    /// The centroid `G_i`.
    #[getter]
    fn centroid<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.centroid)
    }

    /// `∂G_i/∂x_i`, 2×2.
    #[getter(dG_dx_self)]
    fn dg_dx_self<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.dg_dx_self)
    }

    /// `∂G_i/∂x_j` for each Delaunay neighbour `j`: `{j: 2×2 array}`.
    #[getter(dG_dx_neighbors)]
    fn dg_dx_neighbors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (j, m) in &self.dg_dx_neighbors {
            d.set_item(j, array(py, *m)?)?;
        }
        Ok(d)
    }

    /// `∂G_i/∂t`.
    #[getter(dG_dt)]
    fn dg_dt<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.dg_dt)
    }

    /// The cell's cost `J_i`.
    #[getter(J_i)]
    fn j(&self) -> f64 {
        self.j
    }

    /// The cell's `H_i`.
    #[getter(H_i)]
    fn h(&self) -> f64 {
        self.h
    }

    fn __repr__(&self) -> String {
        format!(
            "LocalView(robot {} at t = {} s, {} neighbours, mass {:.4})",
            self.id,
            self.t,
            self.neighbors.len(),
            self.mass
        )
    }
}
