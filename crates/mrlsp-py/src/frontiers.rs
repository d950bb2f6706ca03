//! Frontier and subgoal distance bindings (`mrlsp_env.subgoals`).

use std::cell::RefCell;

use mrlsp_core::frontier::{self, SubgoalQuery, SubgoalWorkspace};
use mrlsp_core::grid::{ShrinkingField, Update};
use pyo3::exceptions::PyIndexError;
use pyo3::prelude::*;

use crate::convert::{grid_shape, new_array, read_array, read_cells, run};

thread_local! {
    /// Scratch memory of the subgoal distances, kept per thread.
    static SUBGOAL_WORKSPACE: RefCell<SubgoalWorkspace> = RefCell::new(SubgoalWorkspace::new());
}

fn flat_cells(cells: &[(usize, usize)]) -> Vec<i64> {
    cells
        .iter()
        .flat_map(|&(r, c)| [r as i64, c as i64])
        .collect()
}

/// The goal cell as `(row, col)` indices; an `IndexError` if a coordinate is negative.
fn goal(goal_cell: (i64, i64)) -> PyResult<(usize, usize)> {
    match (usize::try_from(goal_cell.0), usize::try_from(goal_cell.1)) {
        (Ok(row), Ok(col)) => Ok((row, col)),
        _ => Err(PyIndexError::new_err(format!(
            "goal_cell: cell {goal_cell:?} is outside the grid"
        ))),
    }
}

/// frontier_mask(known) -> uint8[rows, cols]: 1 on unknown cells with a free 8-neighbour.
#[pyfunction]
pub(crate) fn frontier_mask<'py>(py: Python<'py>, known: &PyAny) -> PyResult<&'py PyAny> {
    let grid = read_array::<i8>(py, "known", known, "int8", 2)?;
    let shape = grid_shape(&grid.shape);
    let mask = run(py, || frontier::frontier_mask(&grid.data, shape))?;
    new_array(py, &mask, &grid.shape, "uint8")
}

/// extract_frontiers(known) -> (int64[K, 2] cells of all frontiers, int64[m + 1] offsets
/// of each frontier's cells, float64[m, 2] centroids, int64[m, 2] frontier points).
#[pyfunction]
pub(crate) fn extract_frontiers<'py>(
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

/// The arrays `subgoal_distances` returns: robot_to_frontier, then the optional
/// frontier_to_goal, frontier_to_frontier and robot_to_goal.
type Distances<'py> = (
    &'py PyAny,
    Option<&'py PyAny>,
    Option<&'py PyAny>,
    Option<&'py PyAny>,
);

/// subgoal_distances(known, robot_cells, frontier_points, frontier_cells, goal_cell,
/// between_frontiers, robots_to_goal, frontiers_to_goal) -> (float64[n, m]
/// robot_to_frontier, float64[m] frontier_to_goal or None, float64[m, m]
/// frontier_to_frontier or None, float64[n] robot_to_goal or None).
#[pyfunction]
#[allow(clippy::too_many_arguments)] // one per argument of the Python call
pub(crate) fn subgoal_distances<'py>(
    py: Python<'py>,
    known: &PyAny,
    robot_cells: &PyAny,
    frontier_points: &PyAny,
    frontier_cells: &PyAny,
    goal_cell: (i64, i64),
    between_frontiers: bool,
    robots_to_goal: bool,
    frontiers_to_goal: bool,
) -> PyResult<Distances<'py>> {
    let grid = read_array::<i8>(py, "known", known, "int8", 2)?;
    let robots = read_cells(py, "robot_cells", robot_cells)?;
    let points = read_cells(py, "frontier_points", frontier_points)?;
    let cells = read_cells(py, "frontier_cells", frontier_cells)?;
    let (goal_row, goal_col) = goal(goal_cell)?;
    let shape = grid_shape(&grid.shape);
    let query = SubgoalQuery {
        robots: &robots,
        frontier_points: &points,
        frontier_cells: &cells,
        goal: (goal_row, goal_col),
        between_frontiers,
        robots_to_goal,
        frontiers_to_goal,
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
    let frontier_to_goal = d
        .frontier_to_goal
        .map(|g| new_array(py, &g, &[m], "float64"))
        .transpose()?;
    let to_goal = d
        .robot_to_goal
        .map(|g| new_array(py, &g, &[n], "float64"))
        .transpose()?;
    Ok((
        new_array(py, &d.robot_to_frontier, &[n, m], "float64")?,
        frontier_to_goal,
        between,
        to_goal,
    ))
}

/// GoalField(): the goal -> frontier point distances through unknown cells (as
/// `subgoal_distances`' frontier_to_goal), from a stopped search kept between calls.
#[pyclass(name = "GoalField", module = "mrlsp_env._core")]
pub(crate) struct PyGoalField {
    inner: ShrinkingField,
    last: Option<Update>,
}

#[pymethods]
impl PyGoalField {
    #[new]
    fn new() -> Self {
        PyGoalField {
            inner: ShrinkingField::new(),
            last: None,
        }
    }

    /// distances(known, goal_cell, frontier_points) -> float64[m].
    fn distances<'py>(
        &mut self,
        py: Python<'py>,
        known: &PyAny,
        goal_cell: (i64, i64),
        frontier_points: &PyAny,
    ) -> PyResult<&'py PyAny> {
        let grid = read_array::<i8>(py, "known", known, "int8", 2)?;
        let points = read_cells(py, "frontier_points", frontier_points)?;
        let (goal_row, goal_col) = goal(goal_cell)?;
        let shape = grid_shape(&grid.shape);
        let field = &mut self.inner;
        let (distances, update) = run(py, || {
            frontier::goal_distances(&grid.data, shape, (goal_row, goal_col), &points, field)
        })?;
        self.last = Some(update);
        new_array(py, &distances, &[points.len()], "float64")
    }

    /// How the last call brought the field up to date: "full", "partial", "unchanged",
    /// or None before the first.
    #[getter]
    fn last_update(&self) -> Option<&'static str> {
        self.last.map(|update| match update {
            Update::Full => "full",
            Update::Partial { .. } => "partial",
            Update::Unchanged => "unchanged",
        })
    }

    /// Reached cells the last call forgot, their paths gone (0 unless "partial").
    #[getter]
    fn last_forgotten(&self) -> usize {
        match self.last {
            Some(Update::Partial { forgotten }) => forgotten,
            _ => 0,
        }
    }
}
