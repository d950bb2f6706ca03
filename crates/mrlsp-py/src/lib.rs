//! Thin PyO3 bindings of `mrlsp-core`, exposed as the private module `mrlsp_env._core`.
//!
//! Arrays come in through the buffer protocol and must be C-contiguous with the exact
//! element type; each is copied once into Rust memory, the work runs with the GIL
//! released, and fresh numpy arrays go out. Core errors map to `ValueError` or
//! `IndexError`; a panic, should one ever happen, becomes a `RuntimeError` instead of
//! aborting the interpreter.

use std::cell::RefCell;
use std::panic::{catch_unwind, AssertUnwindSafe};

use mrlsp_core::camera::{self, CameraConfig, Palette};
use mrlsp_core::frontier::{self, SubgoalQuery, SubgoalWorkspace};
use mrlsp_core::grid::{self, DistanceWorkspace, Shape};
use mrlsp_core::laser;
use mrlsp_core::lsp::{self, SubgoalProps};
use mrlsp_core::motion::{self, Moves};
use mrlsp_core::mrlsp::{self, RootAction};
use mrlsp_core::raycast;
use mrlsp_core::CoreError;
use pyo3::buffer::{Element, PyBuffer};
use pyo3::exceptions::{PyIndexError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyTuple, PyType};

thread_local! {
    /// Scratch memory of the distance field, kept per thread between calls.
    static WORKSPACE: RefCell<DistanceWorkspace> = RefCell::new(DistanceWorkspace::new());
    /// Scratch memory of the subgoal distances, kept per thread.
    static SUBGOAL_WORKSPACE: RefCell<SubgoalWorkspace> = RefCell::new(SubgoalWorkspace::new());
    /// The field behind `distances_at`, kept per thread between calls.
    static FIELD: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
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
        .map_err(|_| {
            PyRuntimeError::new_err(
                "internal error in mrlsp_env._core (a Rust panic); please report it",
            )
        })?
        .map_err(core_err)
}

/// A C-contiguous array read out of a Python buffer.
struct Array<T> {
    data: Vec<T>,
    shape: Vec<usize>,
}

/// A C-contiguous `ndim`-D array of `dtype` copied into Rust memory.
fn read_array<T: Element + Copy>(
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

fn grid_shape(array_shape: &[usize]) -> Shape {
    Shape::new(array_shape[0], array_shape[1])
}

/// A fresh, uninitialised numpy array of `dtype` and `shape`.
fn empty_array<'py>(py: Python<'py>, shape: &[usize], dtype: &str) -> PyResult<&'py PyAny> {
    py.import("numpy")?
        .call_method1("empty", (PyTuple::new(py, shape), dtype))
}

/// A fresh numpy array of `dtype` and `shape` filled from `data`.
fn new_array<'py, T: Element + Copy>(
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

/// distance_field(traversable, sources) -> float64[rows, cols]
///
/// traversable: uint8[rows, cols] C-contiguous (non-zero: passable);
/// sources: int64[k, 2] C-contiguous (row, col) cells.
#[pyfunction]
fn distance_field<'py>(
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
fn distances_at<'py>(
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
fn shortest_path<'py>(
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
fn inflate<'py>(py: Python<'py>, occupied: &PyAny, radius_cells: f64) -> PyResult<&'py PyAny> {
    let occ = read_array::<u8>(py, "occupied", occupied, "uint8", 2)?;
    let shape = grid_shape(&occ.shape);
    let out = run(py, || grid::inflate(&occ.data, shape, radius_cells))?;
    new_array(py, &out, &occ.shape, "uint8")
}

/// connected_components(mask, connectivity) -> (int32[rows, cols], count)
#[pyfunction]
fn connected_components<'py>(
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

// ---------------------------------------------------------------------------------
// Sensing and motion (`mrlsp_env.sensing`).

/// A fresh numpy array of `dtype` and `shape`, filled by `fill` (which may release the
/// GIL) before Python sees it.
///
/// The mutable view of the elements lives only inside `fill`, while the `PyBuffer` that
/// keeps the array's memory exported and alive is held, so no reference outlives it.
fn with_fresh_array<'py, T: Element, F>(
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
fn checked_buffer<T: Element>(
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
fn count(name: &str, value: i64) -> PyResult<usize> {
    usize::try_from(value)
        .map_err(|_| PyValueError::new_err(format!("{name} must be non-negative, got {value}")))
}

/// `float64[n, 2]` `(row, col)` positions.
fn read_positions(py: Python<'_>, name: &str, obj: &PyAny) -> PyResult<Vec<(f64, f64)>> {
    let array = read_array::<f64>(py, name, obj, "float64", 2)?;
    if array.shape[1] != 2 {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (n, 2) of (row, col) positions, got {:?}",
            array.shape
        )));
    }
    Ok(array.data.chunks_exact(2).map(|p| (p[0], p[1])).collect())
}

/// A `uint8[256]`-like table of `T` read from a 1-D array of exactly 256 entries.
fn read_table<T: Element + Copy>(
    py: Python<'_>,
    name: &str,
    obj: &PyAny,
    dtype: &str,
) -> PyResult<Vec<T>> {
    let array = read_array::<T>(py, name, obj, dtype, 1)?;
    if array.shape[0] != 256 {
        return Err(PyValueError::new_err(format!(
            "{name} must have 256 entries (one per class), got {}",
            array.shape[0]
        )));
    }
    Ok(array.data)
}

fn read_rgb_table(py: Python<'_>, name: &str, obj: &PyAny) -> PyResult<[[u8; 3]; 256]> {
    let array = read_array::<u8>(py, name, obj, "uint8", 2)?;
    if array.shape != [256, 3] {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (256, 3), got {:?}",
            array.shape
        )));
    }
    let mut table = [[0u8; 3]; 256];
    for (entry, rgb) in table.iter_mut().zip(array.data.chunks_exact(3)) {
        entry.copy_from_slice(rgb);
    }
    Ok(table)
}

/// Laser(num_beams, range_cells): beams precomputed into a prefix tree of cell offsets.
#[pyclass(name = "Laser", module = "mrlsp_env._core", frozen)]
struct PyLaser {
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

/// Camera(height, width, vertical_fov_deg, camera_height_m, wall_height_m, resolution_m,
/// solid, facing, approach_wall, wall_rgb, floor_rgb, ceiling_rgb).
#[pyclass(name = "Camera", module = "mrlsp_env._core", frozen)]
struct PyCamera {
    inner: camera::Camera,
}

#[pymethods]
impl PyCamera {
    #[new]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        height: i64,
        width: i64,
        vertical_fov_deg: f64,
        camera_height_m: f64,
        wall_height_m: f64,
        resolution_m: f64,
        solid: &PyAny,
        facing: &PyAny,
        approach_wall: &PyAny,
        wall_rgb: &PyAny,
        floor_rgb: &PyAny,
        ceiling_rgb: &PyAny,
    ) -> PyResult<Self> {
        let config = CameraConfig {
            height: count("height", height)?,
            width: count("width", width)?,
            vertical_fov_deg,
            camera_height_m,
            wall_height_m,
            resolution_m,
        };
        let flags = |name, obj| -> PyResult<[bool; 256]> {
            let table = read_table::<u8>(py, name, obj, "uint8")?;
            Ok(std::array::from_fn(|k| table[k] != 0))
        };
        let approach = read_table::<i16>(py, "approach_wall", approach_wall, "int16")?;
        let approach_wall = std::array::from_fn(|k| u8::try_from(approach[k]).ok());
        let ceiling = read_array::<u8>(py, "ceiling_rgb", ceiling_rgb, "uint8", 1)?;
        let [r, g, b] = ceiling.data[..] else {
            return Err(PyValueError::new_err(format!(
                "ceiling_rgb must have 3 entries, got {}",
                ceiling.data.len()
            )));
        };
        let palette = Palette {
            solid: flags("solid", solid)?,
            facing: flags("facing", facing)?,
            approach_wall,
            wall_rgb: read_rgb_table(py, "wall_rgb", wall_rgb)?,
            floor_rgb: read_rgb_table(py, "floor_rgb", floor_rgb)?,
            ceiling_rgb: [r, g, b],
        };
        let inner = camera::Camera::new(config, palette).map_err(core_err)?;
        Ok(PyCamera { inner })
    }

    #[getter]
    fn height(&self) -> usize {
        self.inner.config().height
    }

    #[getter]
    fn width(&self) -> usize {
        self.inner.config().width
    }

    /// render(semantic, positions, threads) -> uint8[n, height, width, 3].
    fn render<'py>(
        &self,
        py: Python<'py>,
        semantic: &PyAny,
        positions: &PyAny,
        threads: i64,
    ) -> PyResult<&'py PyAny> {
        let grid = read_array::<u8>(py, "semantic", semantic, "uint8", 2)?;
        let positions = read_positions(py, "positions", positions)?;
        let threads = count("threads", threads)?;
        let shape = grid_shape(&grid.shape);
        let config = self.inner.config();
        with_fresh_array::<u8, _>(
            py,
            &[positions.len(), config.height, config.width, 3],
            "uint8",
            |data| {
                run(py, || {
                    self.inner
                        .render_into(&grid.data, shape, &positions, threads, data)
                })
            },
        )
    }

    /// column_hits(semantic, row, col) -> (float64[width] distance_cells,
    /// uint8[width] hit_class, uint8[width] wall_class).
    fn column_hits<'py>(
        &self,
        py: Python<'py>,
        semantic: &PyAny,
        row: f64,
        col: f64,
    ) -> PyResult<(&'py PyAny, &'py PyAny, &'py PyAny)> {
        let grid = read_array::<u8>(py, "semantic", semantic, "uint8", 2)?;
        let shape = grid_shape(&grid.shape);
        let width = self.inner.config().width;
        let hits = run(py, || {
            (0..width)
                .map(|j| self.inner.column_hit(&grid.data, shape, (row, col), j))
                .collect::<Result<Vec<_>, _>>()
        })?;
        let distance: Vec<f64> = hits.iter().map(|h| h.distance_cells).collect();
        let hit_class: Vec<u8> = hits.iter().map(|h| h.hit_class).collect();
        let wall_class: Vec<u8> = hits.iter().map(|h| h.wall_class).collect();
        Ok((
            new_array(py, &distance, &[width], "float64")?,
            new_array(py, &hit_class, &[width], "uint8")?,
            new_array(py, &wall_class, &[width], "uint8")?,
        ))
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
fn move_robots<'py>(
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
fn action_masks<'py>(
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
fn segment_clear(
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
fn segment_cells<'py>(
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

// ---------------------------------------------------------------------------------
// Frontiers and subgoal distances (`mrlsp_env.subgoals`).

fn flat_cells(cells: &[(usize, usize)]) -> Vec<i64> {
    cells
        .iter()
        .flat_map(|&(r, c)| [r as i64, c as i64])
        .collect()
}

/// frontier_mask(known) -> uint8[rows, cols]: 1 on unknown cells with a free 8-neighbour.
#[pyfunction]
fn frontier_mask<'py>(py: Python<'py>, known: &PyAny) -> PyResult<&'py PyAny> {
    let grid = read_array::<i8>(py, "known", known, "int8", 2)?;
    let shape = grid_shape(&grid.shape);
    let mask = run(py, || frontier::frontier_mask(&grid.data, shape))?;
    new_array(py, &mask, &grid.shape, "uint8")
}

/// extract_frontiers(known) -> (int64[K, 2] cells of all frontiers, int64[m + 1] offsets
/// of each frontier's cells, float64[m, 2] centroids, int64[m, 2] frontier points).
#[pyfunction]
fn extract_frontiers<'py>(
    py: Python<'py>,
    known: &PyAny,
) -> PyResult<(&'py PyAny, &'py PyAny, &'py PyAny, &'py PyAny)> {
    let grid = read_array::<i8>(py, "known", known, "int8", 2)?;
    let shape = grid_shape(&grid.shape);
    let frontiers = run(py, || frontier::extract_frontiers(&grid.data, shape))?;
    let m = frontiers.len();
    let mut cells = Vec::new();
    let mut offsets = vec![0i64];
    for f in &frontiers {
        cells.extend(flat_cells(&f.cells));
        offsets.push((cells.len() / 2) as i64);
    }
    let centroids: Vec<f64> = frontiers
        .iter()
        .flat_map(|f| [f.centroid.0, f.centroid.1])
        .collect();
    let points: Vec<i64> = frontiers
        .iter()
        .flat_map(|f| [f.point.0 as i64, f.point.1 as i64])
        .collect();
    Ok((
        new_array(py, &cells, &[cells.len() / 2, 2], "int64")?,
        new_array(py, &offsets, &[m + 1], "int64")?,
        new_array(py, &centroids, &[m, 2], "float64")?,
        new_array(py, &points, &[m, 2], "int64")?,
    ))
}

/// subgoal_distances(known, robot_cells, frontier_points, frontier_cells, goal_cell,
/// between_frontiers) -> (float64[n, m] robot_to_frontier, float64[m] frontier_to_goal,
/// float64[m, m] frontier_to_frontier or None, float64[n] robot_to_goal).
#[pyfunction]
fn subgoal_distances<'py>(
    py: Python<'py>,
    known: &PyAny,
    robot_cells: &PyAny,
    frontier_points: &PyAny,
    frontier_cells: &PyAny,
    goal_cell: (i64, i64),
    between_frontiers: bool,
) -> PyResult<(&'py PyAny, &'py PyAny, Option<&'py PyAny>, &'py PyAny)> {
    let grid = read_array::<i8>(py, "known", known, "int8", 2)?;
    let robots = read_cells(py, "robot_cells", robot_cells)?;
    let points = read_cells(py, "frontier_points", frontier_points)?;
    let cells = read_cells(py, "frontier_cells", frontier_cells)?;
    let (Ok(goal_row), Ok(goal_col)) = (usize::try_from(goal_cell.0), usize::try_from(goal_cell.1))
    else {
        return Err(PyIndexError::new_err(format!(
            "goal_cell: cell {goal_cell:?} is outside the grid"
        )));
    };
    let shape = grid_shape(&grid.shape);
    let query = SubgoalQuery {
        robots: &robots,
        frontier_points: &points,
        frontier_cells: &cells,
        goal: (goal_row, goal_col),
        between_frontiers,
    };
    let d = run(py, || {
        SUBGOAL_WORKSPACE
            .with(|ws| frontier::subgoal_distances(&grid.data, shape, &query, &mut ws.borrow_mut()))
    })?;
    let (n, m) = (robots.len(), points.len());
    let between = d
        .frontier_to_frontier
        .map(|f| new_array(py, &f, &[m, m], "float64"))
        .transpose()?;
    Ok((
        new_array(py, &d.robot_to_frontier, &[n, m], "float64")?,
        new_array(py, &d.frontier_to_goal, &[m], "float64")?,
        between,
        new_array(py, &d.robot_to_goal, &[n], "float64")?,
    ))
}

// ---------------------------------------------------------------------------------
// LSP expected cost and ordering search (`agents.lsp`).

/// The four `float64[m]` subgoal property arrays.
struct PropArrays {
    prob_feasible: Vec<f64>,
    success_cost: Vec<f64>,
    exploration_cost: Vec<f64>,
    frontier_to_goal: Vec<f64>,
}

impl PropArrays {
    fn read(
        py: Python<'_>,
        prob_feasible: &PyAny,
        success_cost: &PyAny,
        exploration_cost: &PyAny,
        frontier_to_goal: &PyAny,
    ) -> PyResult<Self> {
        let read = |name, obj| read_array::<f64>(py, name, obj, "float64", 1).map(|a| a.data);
        Ok(PropArrays {
            prob_feasible: read("prob_feasible", prob_feasible)?,
            success_cost: read("success_cost", success_cost)?,
            exploration_cost: read("exploration_cost", exploration_cost)?,
            frontier_to_goal: read("frontier_to_goal", frontier_to_goal)?,
        })
    }

    fn props(&self) -> SubgoalProps<'_> {
        SubgoalProps {
            prob_feasible: &self.prob_feasible,
            success_cost: &self.success_cost,
            exploration_cost: &self.exploration_cost,
            frontier_to_goal: &self.frontier_to_goal,
        }
    }
}

/// `float64[rows, m]` with `m` columns (and `m` rows too when `square`), as flat data and rows.
fn read_matrix(
    py: Python<'_>,
    name: &str,
    obj: &PyAny,
    m: usize,
    square: bool,
) -> PyResult<(Vec<f64>, usize)> {
    let array = read_array::<f64>(py, name, obj, "float64", 2)?;
    let (rows, cols) = (array.shape[0], array.shape[1]);
    if cols != m || (square && rows != m) {
        let want = if square {
            format!("({m}, {m})")
        } else {
            format!("(n, {m})")
        };
        return Err(PyValueError::new_err(format!(
            "{name} must have shape {want}, one column per subgoal, got {:?}",
            array.shape
        )));
    }
    Ok((array.data, rows))
}

/// lsp_ordering_cost(order, first_distance, prob_feasible, success_cost, exploration_cost,
/// frontier_to_goal, frontier_to_frontier, prob_cutoff) -> float.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn lsp_ordering_cost(
    py: Python<'_>,
    order: &PyAny,
    first_distance: f64,
    prob_feasible: &PyAny,
    success_cost: &PyAny,
    exploration_cost: &PyAny,
    frontier_to_goal: &PyAny,
    frontier_to_frontier: &PyAny,
    prob_cutoff: f64,
) -> PyResult<f64> {
    let props = PropArrays::read(
        py,
        prob_feasible,
        success_cost,
        exploration_cost,
        frontier_to_goal,
    )?;
    let m = props.prob_feasible.len();
    let (between, _) = read_matrix(py, "frontier_to_frontier", frontier_to_frontier, m, true)?;
    let order = read_array::<i64>(py, "order", order, "int64", 1)?
        .data
        .iter()
        .map(|&s| {
            usize::try_from(s).map_err(|_| {
                PyIndexError::new_err(format!("order: subgoal {s} is not in [0, {m})"))
            })
        })
        .collect::<PyResult<Vec<usize>>>()?;
    run(py, || {
        lsp::ordering_cost(props.props(), &between, prob_cutoff, &order, first_distance)
    })
}

/// lsp_costs(prob_feasible, success_cost, exploration_cost, frontier_to_goal,
/// frontier_to_frontier, robot_to_frontier, prob_cutoff) -> (float64[n, m] cost,
/// float64[m] tail, int64[n, m] each robot's best ordering padded with -1).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn lsp_costs<'py>(
    py: Python<'py>,
    prob_feasible: &PyAny,
    success_cost: &PyAny,
    exploration_cost: &PyAny,
    frontier_to_goal: &PyAny,
    frontier_to_frontier: &PyAny,
    robot_to_frontier: &PyAny,
    prob_cutoff: f64,
) -> PyResult<(&'py PyAny, &'py PyAny, &'py PyAny)> {
    let props = PropArrays::read(
        py,
        prob_feasible,
        success_cost,
        exploration_cost,
        frontier_to_goal,
    )?;
    let m = props.prob_feasible.len();
    let (between, _) = read_matrix(py, "frontier_to_frontier", frontier_to_frontier, m, true)?;
    let (robots, n) = read_matrix(py, "robot_to_frontier", robot_to_frontier, m, false)?;
    let costs = run(py, || {
        lsp::lsp_costs(props.props(), &between, &robots, n, prob_cutoff)
    })?;
    let mut orderings = vec![-1i64; n * m];
    for (row, order) in orderings.chunks_exact_mut(m.max(1)).zip(&costs.orderings) {
        for (slot, &s) in row.iter_mut().zip(order) {
            *slot = s as i64;
        }
    }
    Ok((
        new_array(py, &costs.cost, &[n, m], "float64")?,
        new_array(py, &costs.tail, &[m], "float64")?,
        new_array(py, &orderings, &[n, m], "int64")?,
    ))
}

// ---------------------------------------------------------------------------------
// MR-LSP model, exact evaluator and PO-UCT (`agents.mrlsp_search`).

/// The MR-LSP model of one planning call from its arrays.
fn read_mrlsp_model(
    py: Python<'_>,
    props: (&PyAny, &PyAny, &PyAny, &PyAny),
    frontier_to_frontier: &PyAny,
    robot_to_frontier: &PyAny,
) -> PyResult<mrlsp::Model> {
    let props = PropArrays::read(py, props.0, props.1, props.2, props.3)?;
    let m = props.prob_feasible.len();
    let (between, _) = read_matrix(py, "frontier_to_frontier", frontier_to_frontier, m, true)?;
    let (robots, n) = read_matrix(py, "robot_to_frontier", robot_to_frontier, m, false)?;
    run(py, || {
        mrlsp::Model::new(props.props(), &between, &robots, n)
    })
}

/// Root actions as `int64[A, n]` (-1: idle), visits `int64[A]` and values `float64[A]`.
fn root_arrays<'py>(
    py: Python<'py>,
    root: &[RootAction],
    n: usize,
) -> PyResult<(&'py PyAny, &'py PyAny, &'py PyAny)> {
    let actions: Vec<i64> = root
        .iter()
        .flat_map(|r| r.action.iter().map(|&f| code_to_i64(f)))
        .collect();
    let visits: Vec<i64> = root.iter().map(|r| r.visits as i64).collect();
    let values: Vec<f64> = root.iter().map(|r| r.value).collect();
    Ok((
        new_array(py, &actions, &[root.len(), n], "int64")?,
        new_array(py, &visits, &[root.len()], "int64")?,
        new_array(py, &values, &[root.len()], "float64")?,
    ))
}

fn code_to_i64(f: u8) -> i64 {
    if f == mrlsp::IDLE {
        -1
    } else {
        i64::from(f)
    }
}

/// mrlsp_plan(prob_feasible, success_cost, exploration_cost, frontier_to_goal,
/// frontier_to_frontier, robot_to_frontier, samples, exploration, seed) -> (int64[n] action,
/// int64[A, n] root actions, int64[A] visits, float64[A] mean values, nodes, tree bytes).
#[pyfunction]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn mrlsp_plan<'py>(
    py: Python<'py>,
    prob_feasible: &PyAny,
    success_cost: &PyAny,
    exploration_cost: &PyAny,
    frontier_to_goal: &PyAny,
    frontier_to_frontier: &PyAny,
    robot_to_frontier: &PyAny,
    samples: usize,
    exploration: f64,
    seed: u64,
) -> PyResult<(&'py PyAny, &'py PyAny, &'py PyAny, &'py PyAny, usize, usize)> {
    let props = (
        prob_feasible,
        success_cost,
        exploration_cost,
        frontier_to_goal,
    );
    let model = read_mrlsp_model(py, props, frontier_to_frontier, robot_to_frontier)?;
    let n = model.num_robots();
    let plan = run(py, || model.plan(samples, exploration, seed))?;
    let action: Vec<i64> = plan.action.iter().map(|&f| code_to_i64(f)).collect();
    let (actions, visits, values) = root_arrays(py, &plan.root, n)?;
    Ok((
        new_array(py, &action, &[n], "int64")?,
        actions,
        visits,
        values,
        plan.nodes,
        plan.tree_bytes,
    ))
}

/// mrlsp_exact(prob_feasible, success_cost, exploration_cost, frontier_to_goal,
/// frontier_to_frontier, robot_to_frontier) -> (optimal cost, int64[A, n] root actions,
/// float64[A] values).
#[pyfunction]
fn mrlsp_exact<'py>(
    py: Python<'py>,
    prob_feasible: &PyAny,
    success_cost: &PyAny,
    exploration_cost: &PyAny,
    frontier_to_goal: &PyAny,
    frontier_to_frontier: &PyAny,
    robot_to_frontier: &PyAny,
) -> PyResult<(f64, &'py PyAny, &'py PyAny)> {
    let props = (
        prob_feasible,
        success_cost,
        exploration_cost,
        frontier_to_goal,
    );
    let model = read_mrlsp_model(py, props, frontier_to_frontier, robot_to_frontier)?;
    let n = model.num_robots();
    let exact = run(py, || model.exact())?;
    let (actions, _, values) = root_arrays(py, &exact.root, n)?;
    Ok((exact.cost, actions, values))
}

/// Private Rust core of mrlsp_env; use the public wrappers in ``mrlsp_env.grid``.
#[pymodule]
fn _core(_py: Python<'_>, m: &PyModule) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add(
        "__build__",
        if cfg!(debug_assertions) {
            "debug"
        } else {
            "release"
        },
    )?;
    m.add_function(wrap_pyfunction!(distance_field, m)?)?;
    m.add_function(wrap_pyfunction!(distances_at, m)?)?;
    m.add_function(wrap_pyfunction!(shortest_path, m)?)?;
    m.add_function(wrap_pyfunction!(inflate, m)?)?;
    m.add_function(wrap_pyfunction!(connected_components, m)?)?;
    m.add_class::<PyLaser>()?;
    m.add_class::<PyCamera>()?;
    m.add_function(wrap_pyfunction!(move_robots, m)?)?;
    m.add_function(wrap_pyfunction!(action_masks, m)?)?;
    m.add_function(wrap_pyfunction!(segment_clear, m)?)?;
    m.add_function(wrap_pyfunction!(segment_cells, m)?)?;
    m.add_function(wrap_pyfunction!(frontier_mask, m)?)?;
    m.add_function(wrap_pyfunction!(extract_frontiers, m)?)?;
    m.add_function(wrap_pyfunction!(subgoal_distances, m)?)?;
    m.add_function(wrap_pyfunction!(lsp_ordering_cost, m)?)?;
    m.add_function(wrap_pyfunction!(lsp_costs, m)?)?;
    m.add_function(wrap_pyfunction!(mrlsp_plan, m)?)?;
    m.add_function(wrap_pyfunction!(mrlsp_exact, m)?)?;
    Ok(())
}
