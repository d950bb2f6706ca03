//! MR-LSP bindings (`agents.mrlsp_search`): the model, exact evaluator and PO-UCT.

use mrlsp_core::mrlsp::{self, RootAction};
use pyo3::prelude::*;

use crate::convert::{new_array, run};
use crate::lsp::{read_matrix, PropArrays};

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
pub(crate) fn mrlsp_plan<'py>(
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
pub(crate) fn mrlsp_exact<'py>(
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
