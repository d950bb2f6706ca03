//! Camera bindings (`mrlsp_env.sensing`): the first-person camera and its palette tables.

use mrlsp_core::camera::{self, CameraConfig, Palette};
use pyo3::buffer::Element;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{
    core_err, count, grid_shape, new_array, read_array, read_positions, run, with_fresh_array,
};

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

/// Camera(height, width, vertical_fov_deg, camera_height_m, wall_height_m, resolution_m,
/// solid, facing, approach_wall, wall_rgb, floor_rgb, ceiling_rgb).
#[pyclass(name = "Camera", module = "mrlsp_env._core", frozen)]
pub(crate) struct PyCamera {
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
