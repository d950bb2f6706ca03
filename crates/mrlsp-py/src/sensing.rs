//! Sensing and motion bindings (`mrlsp_env.sensing`): the laser, robot motion and
//! segment casts.

use std::panic::{catch_unwind, AssertUnwindSafe};

use mrlsp_core::grid::Shape;
use mrlsp_core::laser;
use mrlsp_core::motion::{self, Moves};
use mrlsp_core::raycast;
use mrlsp_core::CoreError;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyType;

use crate::convert::{
    checked_buffer, core_err, count, grid_shape, new_array, read_array, read_cells, read_positions,
    run, with_fresh_array,
};

/// Laser(num_beams, range_cells): beams precomputed into a prefix tree of cell offsets.
#[pyclass(name = "Laser", module = "mrlsp_env._core", frozen)]
pub(crate) struct PyLaser {
    inner: laser::Laser,
}

#[pymethods]
impl PyLaser {
    #[new]
    fn new(num_beams: i64, range_cells: f64) -> PyResult<Self> {
        let inner =
            laser::Laser::new(count("num_beams", num_beams)?, range_cells).map_err(core_err)?;
        Ok(PyLaser { inner })
    }

    #[getter]
    fn num_beams(&self) -> usize {
        self.inner.num_beams()
    }

    #[getter]
    fn range_cells(&self) -> f64 {
        self.inner.range_cells()
    }

    #[getter]
    fn num_nodes(&self) -> usize {
        self.inner.num_nodes()
    }

    /// scan(occupancy, known, cells) -> int8[rows, cols]: a fresh copy of `known` merged
    /// with what robots at `cells` observe in the true map `occupancy`.
    fn scan<'py>(
        &self,
        py: Python<'py>,
        occupancy: &PyAny,
        known: &PyAny,
        cells: &PyAny,
    ) -> PyResult<&'py PyAny> {
        let occ = read_array::<i8>(py, "occupancy", occupancy, "int8", 2)?;
        let seen = checked_buffer::<i8>("known", known, "int8", 2)?;
        if seen.shape() != occ.shape {
            return Err(PyValueError::new_err(format!(
                "known has shape {:?} but occupancy has shape {:?}; they must match",
                seen.shape(),
                occ.shape
            )));
        }
        let cells = read_cells(py, "cells", cells)?;
        let shape = grid_shape(&occ.shape);
        // `known` is copied once, straight into the fresh result, and merged there.
        with_fresh_array::<i8, _>(py, &occ.shape, "int8", |data| {
            seen.copy_to_slice(py, data)?;
            run(py, || self.inner.scan_into(&occ.data, data, shape, &cells))
        })
    }

    /// beam_offsets(k) -> int64[m, 2]: cell offsets of beam `k` from the sensor's cell.
    fn beam_offsets<'py>(&self, py: Python<'py>, k: i64) -> PyResult<&'py PyAny> {
        let offsets = self.inner.beam_offsets(count("k", k)?).map_err(core_err)?;
        let flat: Vec<i64> = offsets
            .iter()
            .flat_map(|&(r, c)| [r as i64, c as i64])
            .collect();
        new_array(py, &flat, &[offsets.len(), 2], "int64")
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> (&'py PyType, (usize, f64)) {
        (
            py.get_type::<PyLaser>(),
            (self.inner.num_beams(), self.inner.range_cells()),
        )
    }
}

/// Run `work` on a borrowed view of the `int8[rows, cols]` grid `obj`, holding the GIL.
///
/// For the motion calls, whose work (a few cells per robot) costs far less than
/// copying a whole grid, so they neither copy it nor release the GIL.
fn with_grid_view<T>(
    _gil: Python<'_>, // proof that the GIL is held
    name: &str,
    obj: &PyAny,
    work: impl FnOnce(&[i8], Shape) -> Result<T, CoreError>,
) -> PyResult<T> {
    let buffer = checked_buffer::<i8>(name, obj, "int8", 2)?;
    let shape = grid_shape(buffer.shape());
    let len = buffer.item_count();
    let view: &[i8] = if len == 0 {
        &[]
    } else {
        // SAFETY: the buffer is C-contiguous with `len` elements of `i8` and is kept
        // alive by `buffer` until this function returns; the GIL is held throughout,
        // so no Python code can write to it while `work` reads it.
        unsafe { std::slice::from_raw_parts(buffer.buf_ptr() as *const i8, len) }
    };
    catch_unwind(AssertUnwindSafe(|| work(view, shape)))
        .map_err(|_| {
            PyRuntimeError::new_err(
                "internal error in mrlsp_env._core (a Rust panic); please report it",
            )
        })?
        .map_err(core_err)
}

/// move_robots(grid, positions, actions, step_cells, num_headings)
/// -> (float64[n, 2] new positions, float64[n] travelled cells).
#[pyfunction]
pub(crate) fn move_robots<'py>(
    py: Python<'py>,
    grid: &PyAny,
    positions: &PyAny,
    actions: &PyAny,
    step_cells: f64,
    num_headings: i64,
) -> PyResult<(&'py PyAny, &'py PyAny)> {
    let positions = read_positions(py, "positions", positions)?;
    let actions = read_array::<i64>(py, "actions", actions, "int64", 1)?;
    let moves = Moves::new(step_cells, count("num_headings", num_headings)?).map_err(core_err)?;
    let outcome = with_grid_view(py, "grid", grid, |grid, shape| {
        moves.step(grid, shape, &positions, &actions.data)
    })?;
    let flat: Vec<f64> = outcome
        .positions
        .iter()
        .flat_map(|&(r, c)| [r, c])
        .collect();
    let n = outcome.travelled_cells.len();
    Ok((
        new_array(py, &flat, &[n, 2], "float64")?,
        new_array(py, &outcome.travelled_cells, &[n], "float64")?,
    ))
}

/// action_masks(grid, positions, step_cells, num_headings) -> int8[n, num_headings + 1].
#[pyfunction]
pub(crate) fn action_masks<'py>(
    py: Python<'py>,
    grid: &PyAny,
    positions: &PyAny,
    step_cells: f64,
    num_headings: i64,
) -> PyResult<&'py PyAny> {
    let positions = read_positions(py, "positions", positions)?;
    let moves = Moves::new(step_cells, count("num_headings", num_headings)?).map_err(core_err)?;
    let masks = with_grid_view(py, "grid", grid, |grid, shape| {
        moves.masks(grid, shape, &positions)
    })?;
    new_array(py, &masks, &[positions.len(), moves.num_actions()], "int8")
}

/// segment_clear(grid, start_row, start_col, end_row, end_col) -> bool.
#[pyfunction]
pub(crate) fn segment_clear(
    py: Python<'_>,
    grid: &PyAny,
    start_row: f64,
    start_col: f64,
    end_row: f64,
    end_col: f64,
) -> PyResult<bool> {
    with_grid_view(py, "grid", grid, |grid, shape| {
        motion::segment_clear(grid, shape, (start_row, start_col), (end_row, end_col))
    })
}

/// segment_cells(start_row, start_col, end_row, end_col)
/// -> (int64[k, 2] cells, float64[k] entry distances, bool[k] entered through a corner).
#[pyfunction]
pub(crate) fn segment_cells<'py>(
    py: Python<'py>,
    start_row: f64,
    start_col: f64,
    end_row: f64,
    end_col: f64,
) -> PyResult<(&'py PyAny, &'py PyAny, &'py PyAny)> {
    let visits = run(py, || {
        raycast::segment_cells((start_row, start_col), (end_row, end_col))
    })?;
    let cells: Vec<i64> = visits
        .iter()
        .flat_map(|v| [v.row as i64, v.col as i64])
        .collect();
    let entry: Vec<f64> = visits.iter().map(|v| v.entry).collect();
    let corner: Vec<u8> = visits.iter().map(|v| u8::from(v.is_corner())).collect();
    let k = visits.len();
    let corner = new_array(py, &corner, &[k], "uint8")?.call_method1("astype", ("bool",))?;
    Ok((
        new_array(py, &cells, &[k, 2], "int64")?,
        new_array(py, &entry, &[k], "float64")?,
        corner,
    ))
}
