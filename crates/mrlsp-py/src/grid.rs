//! Grid bindings (`mrlsp_env.grid`): distance fields, shortest paths, obstacle inflation
//! and connected components.

use std::cell::RefCell;

use mrlsp_core::grid::{self, DistanceWorkspace};
use pyo3::exceptions::PyIndexError;
use pyo3::prelude::*;

use crate::convert::{grid_shape, new_array, read_array, read_cells, run, with_fresh_array};

thread_local! {
    /// Scratch memory of the distance field, kept per thread between calls.
    static WORKSPACE: RefCell<DistanceWorkspace> = RefCell::new(DistanceWorkspace::new());
    /// The field behind `distances_at`, kept per thread between calls.
    static FIELD: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// distance_field(traversable, sources) -> float64[rows, cols]
///
/// traversable: uint8[rows, cols] C-contiguous (non-zero: passable);
/// sources: int64[k, 2] C-contiguous (row, col) cells.
#[pyfunction]
pub(crate) fn distance_field<'py>(
    py: Python<'py>,
    traversable: &PyAny,
    sources: &PyAny,
) -> PyResult<&'py PyAny> {
    let mask = read_array::<u8>(py, "traversable", traversable, "uint8", 2)?;
    let cells = read_cells(py, "sources", sources)?;
    let shape = grid_shape(&mask.shape);
    // Written straight into the numpy array: one fresh buffer instead of two copies.
    with_fresh_array::<f64, _>(py, &mask.shape, "float64", |dist| {
        run(py, || {
            WORKSPACE.with(|ws| {
                ws.borrow_mut()
                    .distance_field_into(&mask.data, shape, &cells, dist)
            })
        })
    })
}

/// distances_at(traversable, sources, targets) -> float64[k]
///
/// The distance field's values at `targets` (int64[k, 2]), from a search that stops
/// once they are final.
#[pyfunction]
pub(crate) fn distances_at<'py>(
    py: Python<'py>,
    traversable: &PyAny,
    sources: &PyAny,
    targets: &PyAny,
) -> PyResult<&'py PyAny> {
    let mask = read_array::<u8>(py, "traversable", traversable, "uint8", 2)?;
    let cells = read_cells(py, "sources", sources)?;
    let wanted = read_cells(py, "targets", targets)?;
    let shape = grid_shape(&mask.shape);
    let values = run(py, || {
        WORKSPACE.with(|ws| {
            FIELD.with(|field| {
                let mut field = field.borrow_mut();
                field.resize(shape.len(), 0.0);
                ws.borrow_mut()
                    .distances_until_into(&mask.data, shape, &cells, &wanted, &mut field)?;
                Ok(wanted
                    .iter()
                    .map(|&(row, col)| field[shape.index(row, col)])
                    .collect::<Vec<f64>>())
            })
        })
    })?;
    new_array(py, &values, &[values.len()], "float64")
}

/// shortest_path(distances, row, col) -> int64[k, 2]
#[pyfunction]
pub(crate) fn shortest_path<'py>(
    py: Python<'py>,
    distances: &PyAny,
    row: i64,
    col: i64,
) -> PyResult<&'py PyAny> {
    let dist = read_array::<f64>(py, "distances", distances, "float64", 2)?;
    let (Ok(r), Ok(c)) = (usize::try_from(row), usize::try_from(col)) else {
        return Err(PyIndexError::new_err(format!(
            "target: cell ({row}, {col}) is outside the grid"
        )));
    };
    let shape = grid_shape(&dist.shape);
    let path = run(py, || grid::shortest_path(&dist.data, shape, (r, c)))?;
    let flat: Vec<i64> = path
        .iter()
        .flat_map(|&(r, c)| [r as i64, c as i64])
        .collect();
    new_array(py, &flat, &[path.len(), 2], "int64")
}

/// inflate(occupied, radius_cells) -> uint8[rows, cols]
#[pyfunction]
pub(crate) fn inflate<'py>(
    py: Python<'py>,
    occupied: &PyAny,
    radius_cells: f64,
) -> PyResult<&'py PyAny> {
    let occ = read_array::<u8>(py, "occupied", occupied, "uint8", 2)?;
    let shape = grid_shape(&occ.shape);
    let out = run(py, || grid::inflate(&occ.data, shape, radius_cells))?;
    new_array(py, &out, &occ.shape, "uint8")
}

/// connected_components(mask, connectivity) -> (int32[rows, cols], count)
#[pyfunction]
pub(crate) fn connected_components<'py>(
    py: Python<'py>,
    mask: &PyAny,
    connectivity: u32,
) -> PyResult<(&'py PyAny, usize)> {
    let cells = read_array::<u8>(py, "mask", mask, "uint8", 2)?;
    let shape = grid_shape(&cells.shape);
    let (labels, count) = run(py, || {
        grid::connected_components(&cells.data, shape, connectivity)
    })?;
    Ok((new_array(py, &labels, &cells.shape, "int32")?, count))
}
