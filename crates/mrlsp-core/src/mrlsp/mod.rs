//! Multi-Robot Learning over Subgoals Planner (MR-LSP): the abstract model, an exact
//! evaluator of its Bellman equation and PO-UCT over it (Khanal and Stein, "Learning
//! Augmented, Multi-Robot Long-Horizon Navigation in Partially Mapped Environments",
//! ICRA 2023, eqs. 3-5; DESIGN.md section 6, "MR-LSP" and "MR-LSP transition, precisely").
//!
//! State: the open (unexplored) subgoals, the subgoals known to lead to the goal, and for
//! each robot its distances to every subgoal and its progress beyond at most one subgoal.
//! A joint action gives each robot a subgoal; the first robot to reveal its subgoal's
//! outcome ends the step after `D'`, and the outcome is success with probability `P_S`.
//! `Q(b, a) = D' + P_S(s') V(b_S) + (1 - P_S(s')) V(b_F)` (eq. 5), `V = min_a Q`.
//!
//! The numbered rules of DESIGN.md are followed in the paper's semantics (so that one robot
//! gives exactly LSP's expected cost, paper footnote 2), with these choices where the rules
//! are silent, all about unreachable (`inf`) distances:
//! - a robot only takes subgoals it can reach; a robot that reaches no candidate is idle
//!   (it stays where it is; code [`IDLE`]) and the spreading rule counts the others only;
//! - when the spreading rule (distinct subgoals, or every candidate used at most
//!   `ceil(n / k)` times) leaves no joint action because of unreachable subgoals, every
//!   active robot may take any subgoal it reaches (at most [`MAX_ACTIONS`] actions);
//! - a state without any joint action ends, adding nothing, as LSP's recursion does.
//!
//! The revealing robot on success is committed to its subgoal even when its progress there
//! is 0 (`R_E' = 0`), which keeps the one-robot equality in that corner case.

mod actions;
mod exact;
mod model;
mod pouct;
mod transition;

#[cfg(test)]
mod tests;

pub use exact::Exact;
pub use model::Model;
pub use pouct::Plan;
pub use transition::triangle_distance;

/// Most subgoals a planning call takes.
pub const MAX_SUBGOALS: usize = 12;
/// Most robots a planning call takes.
pub const MAX_ROBOTS: usize = 8;
/// Default PO-UCT samples per planning call (the paper's 15,000).
pub const DEFAULT_SAMPLES: usize = 15_000;
/// Default UCB exploration constant [cells] (the authors' 500).
pub const DEFAULT_EXPLORATION: f64 = 500.0;
/// Most joint actions of one state; a root with more is an error.
pub const MAX_ACTIONS: usize = 1 << 18;
/// Action code of a robot that takes no subgoal (it reaches none).
pub const IDLE: u8 = 15;
/// Most states the exact evaluator visits before it gives up.
pub const EXACT_BUDGET: u64 = 20_000_000;

const NO_SUB: u8 = u8::MAX;

/// Statistics of one root action, from [`Model::plan`] or [`Model::exact`].
#[derive(Clone, Debug, PartialEq)]
pub struct RootAction {
    /// Subgoal of each robot ([`IDLE`] for a robot that reaches none).
    pub action: Vec<u8>,
    /// PO-UCT visits (0 for the exact evaluator).
    pub visits: u64,
    /// Mean (PO-UCT) or exact expected cost of the action [cells]; `inf` if never tried.
    pub value: f64,
}

/// Indices of the set bits of `mask`, lowest first.
#[inline]
fn bits(mask: u16) -> impl Iterator<Item = usize> {
    let mut mask = mask;
    std::iter::from_fn(move || {
        if mask == 0 {
            return None;
        }
        let s = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        Some(s)
    })
}
