//! Thin PyO3 bindings of `mrlsp-core`, exposed as the private module `mrlsp_env._core`.
//!
//! Arrays come in through the buffer protocol and must be C-contiguous with the exact
//! element type; each is copied once into Rust memory, the work runs with the GIL
//! released, and fresh numpy arrays go out. Core errors map to `ValueError` or
//! `IndexError`; a panic, should one ever happen, becomes a `RuntimeError` instead of
//! aborting the interpreter.
//!
//! One module per area of the core holds its functions and classes (`grid`, `sensing`,
//! `camera`, `frontiers`, `lsp`, `mrlsp`), `convert` what they share; `_core` below
//! registers them all.

mod camera;
mod convert;
mod frontiers;
mod grid;
mod lsp;
mod mrlsp;
mod sensing;

use pyo3::prelude::*;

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
    m.add_function(wrap_pyfunction!(grid::distance_field, m)?)?;
    m.add_function(wrap_pyfunction!(grid::distances_at, m)?)?;
    m.add_function(wrap_pyfunction!(grid::shortest_path, m)?)?;
    m.add_function(wrap_pyfunction!(grid::inflate, m)?)?;
    m.add_function(wrap_pyfunction!(grid::connected_components, m)?)?;
    m.add_class::<sensing::PyLaser>()?;
    m.add_class::<camera::PyCamera>()?;
    m.add_function(wrap_pyfunction!(sensing::move_robots, m)?)?;
    m.add_function(wrap_pyfunction!(sensing::action_masks, m)?)?;
    m.add_function(wrap_pyfunction!(sensing::segment_clear, m)?)?;
    m.add_function(wrap_pyfunction!(sensing::segment_cells, m)?)?;
    m.add_function(wrap_pyfunction!(frontiers::frontier_mask, m)?)?;
    m.add_function(wrap_pyfunction!(frontiers::extract_frontiers, m)?)?;
    m.add_function(wrap_pyfunction!(frontiers::subgoal_distances, m)?)?;
    m.add_class::<frontiers::PyGoalField>()?;
    m.add_function(wrap_pyfunction!(lsp::lsp_ordering_cost, m)?)?;
    m.add_function(wrap_pyfunction!(lsp::lsp_costs, m)?)?;
    m.add_function(wrap_pyfunction!(mrlsp::mrlsp_plan, m)?)?;
    m.add_function(wrap_pyfunction!(mrlsp::mrlsp_exact, m)?)?;
    Ok(())
}
