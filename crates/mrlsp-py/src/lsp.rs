//! LSP expected cost and ordering search bindings (`agents.lsp`).

use mrlsp_core::lsp::{self, SubgoalProps};
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;

use crate::convert::{new_array, read_array, run};

/// The four `float64[m]` subgoal property arrays.
pub(crate) struct PropArrays {
    pub(crate) prob_feasible: Vec<f64>,
    success_cost: Vec<f64>,
    exploration_cost: Vec<f64>,
    frontier_to_goal: Vec<f64>,
}

impl PropArrays {
    pub(crate) fn read(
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

    pub(crate) fn props(&self) -> SubgoalProps<'_> {
        SubgoalProps {
            prob_feasible: &self.prob_feasible,
            success_cost: &self.success_cost,
            exploration_cost: &self.exploration_cost,
            frontier_to_goal: &self.frontier_to_goal,
        }
    }
}

/// `float64[rows, m]` with `m` columns (and `m` rows too when `square`), as flat data and rows.
pub(crate) fn read_matrix(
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
pub(crate) fn lsp_ordering_cost(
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
pub(crate) fn lsp_costs<'py>(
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
