//! Thin PyO3 bindings of `mrlsp-core`, exposed as the private module `mrlsp_env._core`.
//!
//! Arrays come in through the buffer protocol and must be C-contiguous with the exact
//! element type; each is copied once into Rust memory, the work runs with the GIL
//! released, and fresh numpy arrays go out. Core errors map to `ValueError` or
//! `IndexError`; a panic, should one ever happen, becomes a `RuntimeError` instead of
//! aborting the interpreter.

use std::cell::RefCell;
use std::panic::{catch_unwind, AssertUnwindSafe};

use mrlsp_core::grid::{self, DistanceWorkspace, Shape};
use mrlsp_core::CoreError;
use pyo3::buffer::{Element, PyBuffer};
use pyo3::exceptions::{PyIndexError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

thread_local! {
    /// Scratch memory of the distance field, kept per thread between calls.
    static WORKSPACE: RefCell<DistanceWorkspace> = RefCell::new(DistanceWorkspace::new());
}

fn core_err(err: CoreError) -> PyErr {
    match err {
        CoreError::InvalidArgument { .. } => PyValueError::new_err(err.to_string()),
        CoreError::OutOfBounds { .. } => PyIndexError::new_err(err.to_string()),
    }
}

/// Run `work` without the GIL and turn a panic into a `RuntimeError`.
fn run<T: Send>(py: Python<'_>, work: impl FnOnce() -> Result<T, CoreError> + Send) -> PyResult<T> {
    py.allow_threads(|| catch_unwind(AssertUnwindSafe(work)))
        .map_err(|_| PyRuntimeError::new_err("internal error in mrlsp_env._core (a Rust panic); please report it"))?
        .map_err(core_err)
}

/// A C-contiguous array read out of a Python buffer.
struct Array<T> {
    data: Vec<T>,
    shape: Vec<usize>,
}

fn read_array<T: Element + Copy>(
    py: Python<'_>,
    name: &str,
    obj: &PyAny,
    dtype: &str,
    ndim: usize,
) -> PyResult<Array<T>> {
    let buffer = PyBuffer::<T>::get(obj).map_err(|_| {
        let got = obj
            .getattr("dtype")
            .map(|d| d.to_string())
            .unwrap_or_else(|_| obj.get_type().name().unwrap_or("?").to_string());
        PyTypeError::new_err(format!("{name} must be a numpy array of dtype {dtype}, got {got}"))
    })?;
    if buffer.dimensions() != ndim {
        return Err(PyValueError::new_err(format!(
            "{name} must be {ndim}-D, got {}-D with shape {:?}",
            buffer.dimensions(),
            buffer.shape()
        )));
    }
    if !buffer.is_c_contiguous() {
        return Err(PyValueError::new_err(format!(
            "{name} must be C-contiguous; pass numpy.ascontiguousarray({name})"
        )));
    }
    let data = buffer.to_vec(py)?;
    Ok(Array { data, shape: buffer.shape().to_vec() })
}

fn grid_shape(array_shape: &[usize]) -> Shape {
    Shape::new(array_shape[0], array_shape[1])
}

/// A fresh, uninitialised numpy array of `dtype` and `shape`.
fn empty_array<'py>(py: Python<'py>, shape: &[usize], dtype: &str) -> PyResult<&'py PyAny> {
    py.import("numpy")?.call_method1("empty", (PyTuple::new(py, shape), dtype))
}

/// A fresh numpy array of `dtype` and `shape` filled from `data`.
fn new_array<'py, T: Element + Copy>(py: Python<'py>, data: &[T], shape: &[usize], dtype: &str) -> PyResult<&'py PyAny> {
    let out = empty_array(py, shape, dtype)?;
    let buffer = PyBuffer::<T>::get(out)?;
    buffer.copy_from_slice(py, data)?;
    Ok(out)
}

fn read_cells(py: Python<'_>, name: &str, obj: &PyAny) -> PyResult<Vec<(usize, usize)>> {
    let cells = read_array::<i64>(py, name, obj, "int64", 2)?;
    if cells.shape[1] != 2 {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (k, 2) of (row, col) cells, got {:?}",
            cells.shape
        )));
    }
    cells
        .data
        .chunks_exact(2)
        .map(|rc| match (usize::try_from(rc[0]), usize::try_from(rc[1])) {
            (Ok(r), Ok(c)) => Ok((r, c)),
            _ => Err(PyIndexError::new_err(format!("{name}: cell ({}, {}) is outside the grid", rc[0], rc[1]))),
        })
        .collect()
}

/// distance_field(traversable, sources) -> float64[rows, cols]
///
/// traversable: uint8[rows, cols] C-contiguous (non-zero: passable);
/// sources: int64[k, 2] C-contiguous (row, col) cells.
#[pyfunction]
fn distance_field<'py>(py: Python<'py>, traversable: &PyAny, sources: &PyAny) -> PyResult<&'py PyAny> {
    let mask = read_array::<u8>(py, "traversable", traversable, "uint8", 2)?;
    let cells = read_cells(py, "sources", sources)?;
    let shape = grid_shape(&mask.shape);
    // Written straight into the numpy array: one fresh buffer instead of two copies.
    let out = empty_array(py, &mask.shape, "float64")?;
    let buffer = PyBuffer::<f64>::get(out)?;
    let cells_out = buffer
        .as_mut_slice(py)
        .ok_or_else(|| PyRuntimeError::new_err("numpy.empty returned a read-only array"))?;
    // SAFETY: `Cell<f64>` has the layout of `f64`, and the array was created just above
    // and is not yet visible to any Python code, so this is the only reference to it.
    let dist = unsafe { std::slice::from_raw_parts_mut(cells_out.as_ptr() as *mut f64, cells_out.len()) };
    run(py, || WORKSPACE.with(|ws| ws.borrow_mut().distance_field_into(&mask.data, shape, &cells, dist)))?;
    Ok(out)
}

/// shortest_path(distances, row, col) -> int64[k, 2]
#[pyfunction]
fn shortest_path<'py>(py: Python<'py>, distances: &PyAny, row: i64, col: i64) -> PyResult<&'py PyAny> {
    let dist = read_array::<f64>(py, "distances", distances, "float64", 2)?;
    let (Ok(r), Ok(c)) = (usize::try_from(row), usize::try_from(col)) else {
        return Err(PyIndexError::new_err(format!("target: cell ({row}, {col}) is outside the grid")));
    };
    let shape = grid_shape(&dist.shape);
    let path = run(py, || grid::shortest_path(&dist.data, shape, (r, c)))?;
    let flat: Vec<i64> = path.iter().flat_map(|&(r, c)| [r as i64, c as i64]).collect();
    new_array(py, &flat, &[path.len(), 2], "int64")
}

/// inflate(occupied, radius_cells) -> uint8[rows, cols]
#[pyfunction]
fn inflate<'py>(py: Python<'py>, occupied: &PyAny, radius_cells: f64) -> PyResult<&'py PyAny> {
    let occ = read_array::<u8>(py, "occupied", occupied, "uint8", 2)?;
    let shape = grid_shape(&occ.shape);
    let out = run(py, || grid::inflate(&occ.data, shape, radius_cells))?;
    new_array(py, &out, &occ.shape, "uint8")
}

/// connected_components(mask, connectivity) -> (int32[rows, cols], count)
#[pyfunction]
fn connected_components<'py>(py: Python<'py>, mask: &PyAny, connectivity: u32) -> PyResult<(&'py PyAny, usize)> {
    let cells = read_array::<u8>(py, "mask", mask, "uint8", 2)?;
    let shape = grid_shape(&cells.shape);
    let (labels, count) = run(py, || grid::connected_components(&cells.data, shape, connectivity))?;
    Ok((new_array(py, &labels, &cells.shape, "int32")?, count))
}

/// Private Rust core of mrlsp_env; use the public wrappers in ``mrlsp_env.grid``.
#[pymodule]
fn _core(_py: Python<'_>, m: &PyModule) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("__build__", if cfg!(debug_assertions) { "debug" } else { "release" })?;
    m.add_function(wrap_pyfunction!(distance_field, m)?)?;
    m.add_function(wrap_pyfunction!(shortest_path, m)?)?;
    m.add_function(wrap_pyfunction!(inflate, m)?)?;
    m.add_function(wrap_pyfunction!(connected_components, m)?)?;
    Ok(())
}
