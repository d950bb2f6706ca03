//! What the bindings share: Python buffers in and numpy arrays out, core errors as
//! Python exceptions, and work run without the GIL.

use std::panic::{catch_unwind, AssertUnwindSafe};

use mrlsp_core::grid::Shape;
use mrlsp_core::CoreError;
use pyo3::buffer::{Element, PyBuffer};
use pyo3::exceptions::{PyIndexError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

pub(crate) fn core_err(err: CoreError) -> PyErr {
    match err {
        CoreError::InvalidArgument { .. } => PyValueError::new_err(err.to_string()),
        CoreError::OutOfBounds { .. } => PyIndexError::new_err(err.to_string()),
    }
}

/// Run `work` without the GIL and turn a panic into a `RuntimeError`.
pub(crate) fn run<T: Send>(
    py: Python<'_>,
    work: impl FnOnce() -> Result<T, CoreError> + Send,
) -> PyResult<T> {
    py.allow_threads(|| catch_unwind(AssertUnwindSafe(work)))
        .map_err(|_| {
            PyRuntimeError::new_err(
                "internal error in mrlsp_env._core (a Rust panic); please report it",
            )
        })?
        .map_err(core_err)
}

/// A C-contiguous array read out of a Python buffer.
pub(crate) struct Array<T> {
    pub(crate) data: Vec<T>,
    pub(crate) shape: Vec<usize>,
}

/// A C-contiguous `ndim`-D array of `dtype` copied into Rust memory.
pub(crate) fn read_array<T: Element + Copy>(
    py: Python<'_>,
    name: &str,
    obj: &PyAny,
    dtype: &str,
    ndim: usize,
) -> PyResult<Array<T>> {
    let buffer = checked_buffer::<T>(name, obj, dtype, ndim)?;
    let data = buffer.to_vec(py)?;
    Ok(Array {
        data,
        shape: buffer.shape().to_vec(),
    })
}

pub(crate) fn grid_shape(array_shape: &[usize]) -> Shape {
    Shape::new(array_shape[0], array_shape[1])
}

/// A fresh, uninitialised numpy array of `dtype` and `shape`.
pub(crate) fn empty_array<'py>(
    py: Python<'py>,
    shape: &[usize],
    dtype: &str,
) -> PyResult<&'py PyAny> {
    py.import("numpy")?
        .call_method1("empty", (PyTuple::new(py, shape), dtype))
}

/// A fresh numpy array of `dtype` and `shape` filled from `data`.
pub(crate) fn new_array<'py, T: Element + Copy>(
    py: Python<'py>,
    data: &[T],
    shape: &[usize],
    dtype: &str,
) -> PyResult<&'py PyAny> {
    let out = empty_array(py, shape, dtype)?;
    let buffer = PyBuffer::<T>::get(out)?;
    buffer.copy_from_slice(py, data)?;
    Ok(out)
}

pub(crate) fn read_cells(py: Python<'_>, name: &str, obj: &PyAny) -> PyResult<Vec<(usize, usize)>> {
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
        .map(
            |rc| match (usize::try_from(rc[0]), usize::try_from(rc[1])) {
                (Ok(r), Ok(c)) => Ok((r, c)),
                _ => Err(PyIndexError::new_err(format!(
                    "{name}: cell ({}, {}) is outside the grid",
                    rc[0], rc[1]
                ))),
            },
        )
        .collect()
}

/// A fresh numpy array of `dtype` and `shape`, filled by `fill` (which may release the
/// GIL) before Python sees it.
///
/// The mutable view of the elements lives only inside `fill`, while the `PyBuffer` that
/// keeps the array's memory exported and alive is held, so no reference outlives it.
pub(crate) fn with_fresh_array<'py, T: Element, F>(
    py: Python<'py>,
    shape: &[usize],
    dtype: &str,
    fill: F,
) -> PyResult<&'py PyAny>
where
    F: FnOnce(&mut [T]) -> PyResult<()>,
{
    let out = empty_array(py, shape, dtype)?;
    let buffer = PyBuffer::<T>::get(out)?;
    let cells = buffer
        .as_mut_slice(py)
        .ok_or_else(|| PyRuntimeError::new_err("numpy.empty returned a read-only array"))?;
    // SAFETY: `Cell<T>` has the layout of `T`; the array was created just above and is
    // not yet visible to any Python code, so this is the only reference to its elements,
    // and `buffer` (which keeps them alive and exported) outlives `data`.
    let data = unsafe { std::slice::from_raw_parts_mut(cells.as_ptr() as *mut T, cells.len()) };
    fill(data)?;
    drop(buffer);
    Ok(out)
}

/// The buffer of a C-contiguous `ndim`-D array of `dtype`, or a `TypeError` /
/// `ValueError` that names `name` and says what is allowed.
pub(crate) fn checked_buffer<T: Element>(
    name: &str,
    obj: &PyAny,
    dtype: &str,
    ndim: usize,
) -> PyResult<PyBuffer<T>> {
    let buffer = PyBuffer::<T>::get(obj).map_err(|_| {
        let got = obj
            .getattr("dtype")
            .map(|d| d.to_string())
            .unwrap_or_else(|_| obj.get_type().name().unwrap_or("?").to_string());
        PyTypeError::new_err(format!(
            "{name} must be a numpy array of dtype {dtype}, got {got}"
        ))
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
    Ok(buffer)
}

/// A non-negative Python integer as a `usize`, or a `ValueError` naming `name`.
pub(crate) fn count(name: &str, value: i64) -> PyResult<usize> {
    usize::try_from(value)
        .map_err(|_| PyValueError::new_err(format!("{name} must be non-negative, got {value}")))
}

/// `float64[n, 2]` `(row, col)` positions.
pub(crate) fn read_positions(py: Python<'_>, name: &str, obj: &PyAny) -> PyResult<Vec<(f64, f64)>> {
    let array = read_array::<f64>(py, name, obj, "float64", 2)?;
    if array.shape[1] != 2 {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (n, 2) of (row, col) positions, got {:?}",
            array.shape
        )));
    }
    Ok(array.data.chunks_exact(2).map(|p| (p[0], p[1])).collect())
}
