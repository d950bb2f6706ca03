//! The abstract model: its state, the validated problem and the cost terms of the
//! transition rules (DESIGN.md section 6, rules 1, 3 and 6).

use super::{bits, MAX_ROBOTS, MAX_SUBGOALS, NO_SUB};
use crate::error::CoreError;
use crate::lsp::{Lsp, SubgoalProps};

/// One abstract state (fixed arrays, no allocation).
#[derive(Clone, Copy, Debug)]
pub(super) struct State {
    pub(super) open: u16,
    pub(super) goal: u16,
    /// Subgoal each robot has progress on (committed to), or `NO_SUB`.
    pub(super) sub: [u8; MAX_ROBOTS],
    /// Progress beyond `sub` [cells]; 0 without one.
    pub(super) prog: [f64; MAX_ROBOTS],
    /// Distances [cells] from the robot's place (from `sub` when it has one) to each subgoal.
    pub(super) dist: [[f64; MAX_SUBGOALS]; MAX_ROBOTS],
}

/// A validated MR-LSP problem: subgoals, distances and the robots' start.
#[derive(Clone, Debug)]
pub struct Model {
    pub(super) m: usize,
    pub(super) n: usize,
    pub(super) prob: [f64; MAX_SUBGOALS],
    /// `R_S + d_goal`.
    pub(super) success: [f64; MAX_SUBGOALS],
    /// `R_E' = min(R_S + d_goal, R_E)`.
    pub(super) explore: [f64; MAX_SUBGOALS],
    pub(super) goal_dist: [f64; MAX_SUBGOALS],
    /// `d(a, b)`, 0 on the diagonal.
    pub(super) between: [[f64; MAX_SUBGOALS]; MAX_SUBGOALS],
    pub(super) root: State,
}

fn check_len(name: &'static str, got: usize, want: usize, what: &str) -> Result<(), CoreError> {
    if got != want {
        return Err(CoreError::invalid(
            name,
            format!("has {got} entries but must be {what}"),
        ));
    }
    Ok(())
}

impl Model {
    /// Check and build a problem: `m` subgoals' properties, the row-major `m x m`
    /// `frontier_to_frontier` and `n x m` `robot_to_frontier` distances [cells] (`inf`:
    /// unreachable; the diagonal of the first is not read).
    pub fn new(
        props: SubgoalProps<'_>,
        frontier_to_frontier: &[f64],
        robot_to_frontier: &[f64],
        num_robots: usize,
    ) -> Result<Self, CoreError> {
        let m = props.prob_feasible.len();
        if m > MAX_SUBGOALS {
            return Err(CoreError::invalid(
                "prob_feasible",
                format!("has {m} subgoals but MR-LSP takes at most {MAX_SUBGOALS}; select fewer subgoals first"),
            ));
        }
        if !(1..=MAX_ROBOTS).contains(&num_robots) {
            return Err(CoreError::invalid(
                "robot_to_frontier",
                format!("has {num_robots} robots (rows) but MR-LSP takes 1 to {MAX_ROBOTS}"),
            ));
        }
        // The LSP model checks the subgoals and frontier_to_frontier with the same names.
        Lsp::new(props, frontier_to_frontier, 0.0)?;
        check_len(
            "robot_to_frontier",
            robot_to_frontier.len(),
            num_robots * m,
            &format!("{num_robots} x {m}"),
        )?;
        if let Some((k, v)) = robot_to_frontier
            .iter()
            .enumerate()
            .find(|(_, v)| v.is_nan() || **v < 0.0)
        {
            return Err(CoreError::invalid(
                "robot_to_frontier",
                format!(
                    "entry ({}, {}) is {v}; distances must be >= 0 (inf: unreachable)",
                    k / m.max(1),
                    k % m.max(1)
                ),
            ));
        }
        let mut model = Model {
            m,
            n: num_robots,
            prob: [0.0; MAX_SUBGOALS],
            success: [0.0; MAX_SUBGOALS],
            explore: [0.0; MAX_SUBGOALS],
            goal_dist: [0.0; MAX_SUBGOALS],
            between: [[0.0; MAX_SUBGOALS]; MAX_SUBGOALS],
            root: State {
                open: ((1u32 << m) - 1) as u16,
                goal: 0,
                sub: [NO_SUB; MAX_ROBOTS],
                prog: [0.0; MAX_ROBOTS],
                dist: [[f64::INFINITY; MAX_SUBGOALS]; MAX_ROBOTS],
            },
        };
        for s in 0..m {
            model.prob[s] = props.prob_feasible[s];
            model.success[s] = props.success_cost[s] + props.frontier_to_goal[s];
            model.explore[s] = model.success[s].min(props.exploration_cost[s]);
            model.goal_dist[s] = props.frontier_to_goal[s];
            for t in 0..m {
                model.between[s][t] = if s == t {
                    0.0
                } else {
                    frontier_to_frontier[s * m + t]
                };
            }
        }
        for i in 0..num_robots {
            model.root.dist[i][..m].copy_from_slice(&robot_to_frontier[i * m..(i + 1) * m]);
        }
        Ok(model)
    }

    /// Number of subgoals `m`.
    pub fn num_subgoals(&self) -> usize {
        self.m
    }

    /// Number of robots `n`.
    pub fn num_robots(&self) -> usize {
        self.n
    }

    /// Distance from robot `i` to subgoal `f` (rule 1).
    #[inline]
    pub(super) fn eff_dist(&self, s: &State, i: usize, f: usize) -> f64 {
        if s.sub[i] as usize == f {
            0.0
        } else {
            s.prog[i] + s.dist[i][f]
        }
    }

    /// Progress of robot `i` on `f`.
    #[inline]
    pub(super) fn progress(s: &State, i: usize, f: usize) -> f64 {
        if s.sub[i] as usize == f {
            s.prog[i]
        } else {
            0.0
        }
    }

    /// Time for robot `i` to reach the goal through goal subgoal `g` (rule 3).
    #[inline]
    pub(super) fn arrival(&self, s: &State, i: usize, g: usize) -> f64 {
        (self.eff_dist(s, i, g) + self.success[g] - Self::progress(s, i, g)).max(0.0)
    }

    /// Time for robot `i` to reveal open subgoal `f` (rule 3).
    #[inline]
    pub(super) fn reveal(&self, s: &State, i: usize, f: usize) -> f64 {
        (self.eff_dist(s, i, f) + self.explore[f] - Self::progress(s, i, f)).max(0.0)
    }

    /// Value of a state with no open subgoal (rule 6), or of one without actions (0).
    pub(super) fn goal_term(&self, s: &State) -> f64 {
        let mut best = f64::INFINITY;
        for g in bits(s.goal) {
            for i in 0..self.n {
                best = best.min(self.arrival(s, i, g));
            }
        }
        if best.is_finite() {
            best
        } else {
            0.0
        }
    }

    /// Leaf value: the cheapest robot's `d + d_goal + (1 - P) R_E'` over open subgoals, or
    /// its arrival over goal subgoals (ref's lower bound).
    pub(super) fn heuristic(&self, s: &State) -> f64 {
        let mut best = f64::INFINITY;
        for i in 0..self.n {
            for f in bits(s.open) {
                let v = self.eff_dist(s, i, f)
                    + self.goal_dist[f]
                    + (1.0 - self.prob[f]) * self.explore[f]
                    - Self::progress(s, i, f);
                best = best.min(v.max(0.0));
            }
            for g in bits(s.goal) {
                best = best.min(self.arrival(s, i, g));
            }
        }
        if best.is_finite() {
            best
        } else {
            0.0
        }
    }
}
