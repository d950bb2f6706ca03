//! The exact evaluator: recursion over the Bellman equation (eq. 5) for small instances.

use super::model::{Model, State};
use super::transition::Step;
use super::{RootAction, EXACT_BUDGET};
use crate::error::CoreError;

/// The result of [`Model::exact`].
#[derive(Clone, Debug)]
pub struct Exact {
    /// Optimal expected cost `V(root)` [cells] (0 with no action).
    pub cost: f64,
    /// `Q(root, a)` of every root action, in enumeration order.
    pub root: Vec<RootAction>,
}

impl Model {
    /// Exact `V(root)` and `Q(root, a)` of every root action by recursion over eq. 5 (small
    /// instances: at most [`EXACT_BUDGET`] states).
    pub fn exact(&self) -> Result<Exact, CoreError> {
        let codes = self.root_actions()?;
        let mut budget = EXACT_BUDGET;
        let mut root = Vec::with_capacity(codes.len());
        let mut cost = if codes.is_empty() { 0.0 } else { f64::INFINITY };
        if self.root.open == 0 {
            cost = self.goal_term(&self.root);
        } else {
            for &code in &codes {
                let q = self.exact_q(&self.root, code, &mut budget)?;
                cost = cost.min(q);
                root.push(RootAction {
                    action: self.decode(code),
                    visits: 0,
                    value: q,
                });
            }
        }
        Ok(Exact { cost, root })
    }

    fn exact_value(&self, s: &State, budget: &mut u64) -> Result<f64, CoreError> {
        if s.open == 0 {
            return Ok(self.goal_term(s));
        }
        let mut codes = Vec::new();
        self.actions(s, &mut codes);
        let mut best = if codes.is_empty() { 0.0 } else { f64::INFINITY };
        for code in codes {
            best = best.min(self.exact_q(s, code, budget)?);
        }
        Ok(best)
    }

    fn exact_q(&self, s: &State, code: u32, budget: &mut u64) -> Result<f64, CoreError> {
        if *budget == 0 {
            return Err(CoreError::invalid(
                "robot_to_frontier",
                format!("the instance needs more than {EXACT_BUDGET} states; the exact evaluator is for small ones"),
            ));
        }
        *budget -= 1;
        let (mut success, mut failure) = (*s, *s);
        Ok(match self.transition(s, code, &mut success, &mut failure) {
            Step::Goal(t) => t,
            Step::Reveal { time, prob, .. } => {
                let mut q = time;
                if prob > 0.0 {
                    q += prob * self.exact_value(&success, budget)?;
                }
                if prob < 1.0 {
                    q += (1.0 - prob) * self.exact_value(&failure, budget)?;
                }
                q
            }
        })
    }
}
