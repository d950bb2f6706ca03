//! Learning over Subgoals Planner (LSP): the expected cost of visiting subgoals in a given
//! order, and the exact search for the best order (Stein, Bradley and Roy, "Learning over
//! Subgoals for Efficient Navigation of Structured, Unknown Environments", CoRL 2018, eq. 2;
//! DESIGN.md section 6, "LSP single robot" and "LSA-LSP").
//!
//! Each subgoal `s` has `P_S` (probability that going through `s` reaches the goal), `R_S`
//! (success cost), `R_E` (exploration cost) and `d_goal` (frontier to goal distance); the
//! effective exploration cost is `R_E' = min(R_S + d_goal, R_E)`. Visiting subgoals in order
//! `s1, s2, ...` from a robot at distance `d(s1)` costs
//!
//! ```text
//! C = d(s1) + T(s1) + (1 - P1) [d(s1, s2) + T(s2)] + (1 - P1)(1 - P2) [d(s2, s3) + T(s3)] + ...
//! T(s) = P_S (R_S + d_goal) + (1 - P_S) R_E'
//! ```
//!
//! Term `j` is weighted by the remaining probability, the product of `1 - P` over the subgoals
//! before it; once that is below `prob_cutoff` the rest counts 0, and nothing is added after
//! the last subgoal (every subgoal failed). All costs are in cells.
//!
//! Which orderings count: every term is non-negative, so the shortest sequence would always
//! win if sequences could stop at will. An ordering therefore goes on while it can: it is a
//! sequence of distinct subgoals with finite consecutive distances that is *maximal*, i.e. it
//! ends only when every subgoal is visited, when the remaining probability falls below
//! `prob_cutoff`, or when no unvisited subgoal is reachable (finite distance) from the last
//! one. With every distance finite that is a permutation of all subgoals, as in the paper.
//!
//! The search: after the first subgoal, the cost still to come depends only on the set of
//! visited subgoals and the last one, and the remaining probability only on the set, so the
//! best ordering is a dynamic program over subsets (Held-Karp), exact and `O(2^m m^2)`. It
//! yields, for every first subgoal `s`, the *tail* `W(s) = T(s) + (1 - P_s) * (best
//! continuation from s)`, so robot `i`'s cost through `s` is `d_i(s) + W(s)`: one search
//! serves the whole team (LSA-LSP).

use crate::error::CoreError;

/// Most subgoals the search accepts (its tables hold `2^m * m` entries).
pub const MAX_SUBGOALS: usize = 16;

/// Default remaining probability below which an ordering's further terms count 0.
pub const DEFAULT_PROB_CUTOFF: f64 = 1e-12;

/// Marks "no next subgoal" in the search's choice table.
const NO_SUBGOAL: u8 = u8::MAX;

/// The properties of `m` subgoals, one entry each.
#[derive(Debug, Clone, Copy)]
pub struct SubgoalProps<'a> {
    /// `P_S`, in `[0, 1]`.
    pub prob_feasible: &'a [f64],
    /// `R_S`, expected cost beyond the subgoal on success [cells], finite and `>= 0`.
    pub success_cost: &'a [f64],
    /// `R_E`, expected cost of exploring beyond the subgoal and coming back [cells], finite
    /// and `>= 0`.
    pub exploration_cost: &'a [f64],
    /// `d_goal`, frontier to goal distance [cells], finite and `>= 0`.
    pub frontier_to_goal: &'a [f64],
}

/// A validated LSP problem: `m` subgoals and the distances between them.
#[derive(Debug, Clone)]
pub struct Lsp {
    /// `1 - P_S` of each subgoal.
    fail: Vec<f64>,
    /// `T(s) = P_S (R_S + d_goal) + (1 - P_S) R_E'` of each subgoal [cells].
    term: Vec<f64>,
    /// Row-major `m x m` subgoal to subgoal distances [cells], `inf` where unreachable.
    between: Vec<f64>,
    prob_cutoff: f64,
}

/// The best orderings by first subgoal, from [`Lsp::search`].
#[derive(Debug, Clone, PartialEq)]
pub struct Tails {
    /// `W(s)`: least expected cost of an ordering that begins with `s`, without the first
    /// leg to `s` [cells]; always finite.
    pub tail: Vec<f64>,
    /// A best ordering that begins with `s`, for each `s` (ties go to the lowest index).
    pub orderings: Vec<Vec<usize>>,
}

/// LSP costs of a team, from [`lsp_costs`] or [`Tails::costs`].
#[derive(Debug, Clone, PartialEq)]
pub struct LspCosts {
    /// Row-major `n x m`: `d_i(s) + W(s)`, robot `i`'s least expected cost of an ordering that
    /// begins with `s` [cells]; `inf` where robot `i` cannot reach `s`.
    pub cost: Vec<f64>,
    /// `W(s)` as in [`Tails::tail`].
    pub tail: Vec<f64>,
    /// Each robot's best ordering (the one through its cheapest first subgoal, ties to the
    /// lowest index); empty for a robot that reaches no subgoal.
    pub orderings: Vec<Vec<usize>>,
}

fn check_len(name: &'static str, values: &[f64], m: usize) -> Result<(), CoreError> {
    if values.len() != m {
        return Err(CoreError::invalid(
            name,
            format!(
                "has {} entries but prob_feasible has {m}; give one per subgoal",
                values.len()
            ),
        ));
    }
    Ok(())
}

fn check_finite_costs(name: &'static str, values: &[f64]) -> Result<(), CoreError> {
    if let Some((s, v)) = values
        .iter()
        .enumerate()
        .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
    {
        return Err(CoreError::invalid(
            name,
            format!("entry {s} is {v}; costs must be finite and >= 0 [cells]"),
        ));
    }
    Ok(())
}

/// Distances may be `inf` (unreachable) but neither NaN nor negative.
fn check_distances(name: &'static str, values: &[f64], width: usize) -> Result<(), CoreError> {
    if let Some((k, v)) = values
        .iter()
        .enumerate()
        .find(|(_, v)| v.is_nan() || **v < 0.0)
    {
        // `width` is not 0 here: a 0-wide matrix has no entries.
        let (row, col) = (k / width.max(1), k % width.max(1));
        return Err(CoreError::invalid(
            name,
            format!("entry ({row}, {col}) is {v}; distances must be >= 0 (inf: unreachable)"),
        ));
    }
    Ok(())
}

fn check_robot_to_frontier(
    robot_to_frontier: &[f64],
    num_robots: usize,
    m: usize,
) -> Result<(), CoreError> {
    if Some(robot_to_frontier.len()) != num_robots.checked_mul(m) {
        return Err(CoreError::invalid(
            "robot_to_frontier",
            format!(
                "has {} entries but must be {num_robots} x {m} (one row per robot, one column per subgoal)",
                robot_to_frontier.len()
            ),
        ));
    }
    check_distances("robot_to_frontier", robot_to_frontier, m)
}

fn check_first_distance(first_distance: f64) -> Result<(), CoreError> {
    if first_distance.is_nan() || first_distance < 0.0 {
        return Err(CoreError::invalid(
            "first_distance",
            format!("is {first_distance}; it must be >= 0 (inf: unreachable)"),
        ));
    }
    Ok(())
}

impl Lsp {
    /// Check the subgoals, the row-major `m x m` `frontier_to_frontier` distances (its
    /// diagonal is never read) and `prob_cutoff` in `[0, 1]`.
    pub fn new(
        props: SubgoalProps<'_>,
        frontier_to_frontier: &[f64],
        prob_cutoff: f64,
    ) -> Result<Self, CoreError> {
        let m = props.prob_feasible.len();
        if m > MAX_SUBGOALS {
            return Err(CoreError::invalid(
                "prob_feasible",
                format!("has {m} subgoals but the search takes at most {MAX_SUBGOALS}; select fewer subgoals first"),
            ));
        }
        check_len("success_cost", props.success_cost, m)?;
        check_len("exploration_cost", props.exploration_cost, m)?;
        check_len("frontier_to_goal", props.frontier_to_goal, m)?;
        if let Some((s, p)) = props
            .prob_feasible
            .iter()
            .enumerate()
            .find(|(_, p)| !(0.0..=1.0).contains(*p))
        {
            return Err(CoreError::invalid(
                "prob_feasible",
                format!("entry {s} is {p}; probabilities must be in [0, 1]"),
            ));
        }
        check_finite_costs("success_cost", props.success_cost)?;
        check_finite_costs("exploration_cost", props.exploration_cost)?;
        check_finite_costs("frontier_to_goal", props.frontier_to_goal)?;
        if frontier_to_frontier.len() != m * m {
            return Err(CoreError::invalid(
                "frontier_to_frontier",
                format!(
                    "has {} entries but must be {m} x {m} (one row and column per subgoal)",
                    frontier_to_frontier.len()
                ),
            ));
        }
        check_distances("frontier_to_frontier", frontier_to_frontier, m)?;
        if !(0.0..=1.0).contains(&prob_cutoff) {
            return Err(CoreError::invalid(
                "prob_cutoff",
                format!("is {prob_cutoff}; it must be in [0, 1]"),
            ));
        }
        let term = (0..m)
            .map(|s| {
                let p = props.prob_feasible[s];
                let success = props.success_cost[s] + props.frontier_to_goal[s];
                p * success + (1.0 - p) * success.min(props.exploration_cost[s])
            })
            .collect();
        Ok(Lsp {
            fail: props.prob_feasible.iter().map(|p| 1.0 - p).collect(),
            term,
            between: frontier_to_frontier.to_vec(),
            prob_cutoff,
        })
    }

    /// Number of subgoals `m`.
    pub fn num_subgoals(&self) -> usize {
        self.term.len()
    }

    /// Expected cost [cells] of visiting the distinct subgoals `order` in turn, starting
    /// `first_distance` away from the first; `inf` if a step taken before the cutoff is
    /// unreachable, 0 for an empty order.
    ///
    /// `order` may be any sequence (a prefix, or one that goes on past the cutoff, whose
    /// further subgoals count 0); [`Lsp::search`] minimises this over maximal orderings.
    pub fn ordering_cost(&self, order: &[usize], first_distance: f64) -> Result<f64, CoreError> {
        check_first_distance(first_distance)?;
        let m = self.num_subgoals();
        let mut seen = vec![false; m];
        for &s in order {
            if s >= m {
                return Err(CoreError::out_of_bounds(
                    "order",
                    format!("subgoal {s} is not in [0, {m})"),
                ));
            }
            if std::mem::replace(&mut seen[s], true) {
                return Err(CoreError::invalid(
                    "order",
                    format!("visits subgoal {s} twice; subgoals must be distinct"),
                ));
            }
        }
        let Some(&first) = order.first() else {
            return Ok(0.0);
        };
        if first_distance.is_infinite() {
            return Ok(f64::INFINITY);
        }
        let mut cost = first_distance + self.term[first];
        let mut remaining = self.fail[first];
        for pair in order.windows(2) {
            if remaining < self.prob_cutoff {
                break;
            }
            let step = self.between[pair[0] * m + pair[1]];
            if step.is_infinite() {
                return Ok(f64::INFINITY);
            }
            cost += remaining * (step + self.term[pair[1]]);
            remaining *= self.fail[pair[1]];
        }
        Ok(cost)
    }

    /// The exact best ordering beginning with each subgoal, and its tail `W(s)`.
    pub fn search(&self) -> Tails {
        let m = self.num_subgoals();
        if m == 0 {
            return Tails {
                tail: Vec::new(),
                orderings: Vec::new(),
            };
        }
        let sets = 1usize << m;
        // Remaining probability after visiting a set, built up in index order.
        let mut remaining = vec![1.0; sets];
        for set in 1..sets {
            remaining[set] = remaining[set & (set - 1)] * self.fail[set.trailing_zeros() as usize];
        }
        // to_go[set * m + last]: least expected cost still to come after visiting `set`,
        // ending at `last`; next[..]: the subgoal that achieves it. A superset is a larger
        // number, so counting down fills every successor before the sets that reach it.
        let mut to_go = vec![0.0; sets * m];
        let mut next = vec![NO_SUBGOAL; sets * m];
        for set in (1..sets - 1).rev() {
            let weight = remaining[set];
            if weight < self.prob_cutoff {
                continue;
            }
            for last in bits(set) {
                let steps = &self.between[last * m..(last + 1) * m];
                let mut best = f64::INFINITY;
                let mut choice = NO_SUBGOAL;
                for t in bits(!set & (sets - 1)).filter(|&t| steps[t].is_finite()) {
                    let after = set | (1 << t);
                    let cost = weight * (steps[t] + self.term[t]) + to_go[after * m + t];
                    if cost < best {
                        best = cost;
                        choice = t as u8;
                    }
                }
                // No reachable subgoal left: the ordering ends here, adding nothing.
                if choice != NO_SUBGOAL {
                    to_go[set * m + last] = best;
                    next[set * m + last] = choice;
                }
            }
        }
        let tail = (0..m)
            .map(|s| self.term[s] + to_go[(1 << s) * m + s])
            .collect();
        let orderings = (0..m)
            .map(|s| {
                let mut order = vec![s];
                let (mut set, mut last) = (1usize << s, s);
                while next[set * m + last] != NO_SUBGOAL {
                    last = usize::from(next[set * m + last]);
                    set |= 1 << last;
                    order.push(last);
                }
                order
            })
            .collect();
        Tails { tail, orderings }
    }
}

/// The members of `set`, in increasing order.
fn bits(mut set: usize) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (set != 0).then(|| {
            let s = set.trailing_zeros() as usize;
            set &= set - 1;
            s
        })
    })
}

impl Tails {
    /// Costs `d_i(s) + W(s)` of `num_robots` robots from their row-major `n x m` first-leg
    /// distances `robot_to_frontier` (`inf` where unreachable), and each robot's best ordering.
    pub fn costs(
        &self,
        robot_to_frontier: &[f64],
        num_robots: usize,
    ) -> Result<LspCosts, CoreError> {
        let m = self.tail.len();
        check_robot_to_frontier(robot_to_frontier, num_robots, m)?;
        let cost: Vec<f64> = robot_to_frontier
            .iter()
            .enumerate()
            .map(|(k, d)| d + self.tail[k % m.max(1)])
            .collect();
        let orderings = (0..num_robots)
            .map(|i| {
                let row = &cost[i * m..(i + 1) * m];
                let mut best: Option<usize> = None;
                for (s, c) in row.iter().enumerate() {
                    if c.is_finite() && best.map_or(true, |b| *c < row[b]) {
                        best = Some(s);
                    }
                }
                best.map_or_else(Vec::new, |s| self.orderings[s].clone())
            })
            .collect();
        Ok(LspCosts {
            cost,
            tail: self.tail.clone(),
            orderings,
        })
    }
}

/// Expected cost of one ordering; see [`Lsp::ordering_cost`].
pub fn ordering_cost(
    props: SubgoalProps<'_>,
    frontier_to_frontier: &[f64],
    prob_cutoff: f64,
    order: &[usize],
    first_distance: f64,
) -> Result<f64, CoreError> {
    Lsp::new(props, frontier_to_frontier, prob_cutoff)?.ordering_cost(order, first_distance)
}

/// One exact search for the whole team: the `n x m` cost matrix, the tails and each
/// robot's best ordering; see [`Lsp::search`] and [`Tails::costs`].
pub fn lsp_costs(
    props: SubgoalProps<'_>,
    frontier_to_frontier: &[f64],
    robot_to_frontier: &[f64],
    num_robots: usize,
    prob_cutoff: f64,
) -> Result<LspCosts, CoreError> {
    let lsp = Lsp::new(props, frontier_to_frontier, prob_cutoff)?;
    // Checked before the search too, so that a bad call fails fast.
    check_robot_to_frontier(robot_to_frontier, num_robots, lsp.num_subgoals())?;
    lsp.search().costs(robot_to_frontier, num_robots)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Owned subgoal properties for the tests.
    struct Instance {
        p: Vec<f64>,
        rs: Vec<f64>,
        re: Vec<f64>,
        dg: Vec<f64>,
        between: Vec<f64>,
    }

    impl Instance {
        fn props(&self) -> SubgoalProps<'_> {
            SubgoalProps {
                prob_feasible: &self.p,
                success_cost: &self.rs,
                exploration_cost: &self.re,
                frontier_to_goal: &self.dg,
            }
        }

        fn lsp(&self, cutoff: f64) -> Lsp {
            Lsp::new(self.props(), &self.between, cutoff).unwrap()
        }
    }

    /// DESIGN.md's worked example: a1 (0.5, 40, 6), a2 (0.5, 10, 30), d(a1, a2) = 20.
    fn hand_example() -> Instance {
        Instance {
            p: vec![0.5, 0.5],
            rs: vec![40.0, 10.0],
            re: vec![6.0, 30.0],
            dg: vec![0.0, 0.0],
            between: vec![0.0, 20.0, 20.0, 0.0],
        }
    }

    /// A tiny linear congruential generator (Knuth's MMIX constants), uniform in [0, 1).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn random_instance(rng: &mut Lcg, m: usize) -> Instance {
        let p = (0..m)
            .map(|_| match rng.next() {
                u if u < 0.1 => 0.0,
                u if u < 0.2 => 1.0,
                _ => rng.next(),
            })
            .collect();
        let costs = |rng: &mut Lcg| (0..m).map(|_| 100.0 * rng.next()).collect::<Vec<_>>();
        let (rs, re, dg) = (costs(rng), costs(rng), costs(rng));
        let mut between = vec![0.0; m * m];
        for a in 0..m {
            for b in a + 1..m {
                let d = if rng.next() < 0.15 {
                    f64::INFINITY
                } else {
                    50.0 * rng.next()
                };
                between[a * m + b] = d;
                between[b * m + a] = d;
            }
        }
        Instance {
            p,
            rs,
            re,
            dg,
            between,
        }
    }

    /// Least cost over every maximal ordering that begins with `prefix`, by enumeration.
    fn brute_force(lsp: &Lsp, prefix: &mut Vec<usize>, remaining: f64) -> f64 {
        let m = lsp.num_subgoals();
        let last = *prefix.last().unwrap();
        let mut best = f64::INFINITY;
        let mut extended = false;
        if remaining >= lsp.prob_cutoff {
            for t in 0..m {
                if prefix.contains(&t) || lsp.between[last * m + t].is_infinite() {
                    continue;
                }
                extended = true;
                prefix.push(t);
                best = best.min(brute_force(lsp, prefix, remaining * lsp.fail[t]));
                prefix.pop();
            }
        }
        if extended {
            best
        } else {
            lsp.ordering_cost(prefix, 0.0).unwrap()
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
    }

    #[test]
    fn hand_example_costs_both_orderings() {
        let lsp = hand_example().lsp(DEFAULT_PROB_CUTOFF);
        // 10 + 0.5*40 + 0.5*6 + 0.5*(20 + 0.5*10 + 0.5*10) = 48.
        assert!(close(lsp.ordering_cost(&[0, 1], 10.0).unwrap(), 48.0));
        // 15 + 0.5*10 + 0.5*10 + 0.5*(20 + 0.5*40 + 0.5*6) = 46.5.
        assert!(close(lsp.ordering_cost(&[1, 0], 15.0).unwrap(), 46.5));
        let tails = lsp.search();
        assert!(
            close(tails.tail[0], 38.0) && close(tails.tail[1], 31.5),
            "{:?}",
            tails.tail
        );
        assert_eq!(tails.orderings, vec![vec![0, 1], vec![1, 0]]);
        let costs = tails.costs(&[10.0, 15.0, 1.0, 30.0], 2).unwrap();
        assert!(close(costs.cost[0], 48.0) && close(costs.cost[1], 46.5));
        assert!(close(costs.cost[2], 39.0) && close(costs.cost[3], 61.5));
        assert_eq!(costs.orderings, vec![vec![1, 0], vec![0, 1]]);
    }

    #[test]
    fn search_matches_brute_force_on_random_instances() {
        let mut rng = Lcg(2018);
        for m in 1..=8 {
            for _ in 0..12 {
                let instance = random_instance(&mut rng, m);
                let lsp = instance.lsp(DEFAULT_PROB_CUTOFF);
                let tails = lsp.search();
                for s in 0..m {
                    let expected = brute_force(&lsp, &mut vec![s], lsp.fail[s]);
                    assert!(
                        close(tails.tail[s], expected),
                        "m={m} s={s}: {} vs {expected}",
                        tails.tail[s]
                    );
                    let order = &tails.orderings[s];
                    assert_eq!(order[0], s);
                    assert!(close(lsp.ordering_cost(order, 0.0).unwrap(), tails.tail[s]));
                }
            }
        }
    }

    #[test]
    fn cutoff_drops_terms_after_a_sure_subgoal() {
        // Subgoal 0 surely succeeds: nothing after it counts, and the ordering stops there.
        let instance = Instance {
            p: vec![1.0, 0.3, 0.2],
            rs: vec![5.0, 1.0, 1.0],
            re: vec![7.0, 2.0, 2.0],
            dg: vec![1.0, 1.0, 1.0],
            between: vec![0.0, 3.0, 4.0, 3.0, 0.0, 5.0, 4.0, 5.0, 0.0],
        };
        let lsp = instance.lsp(DEFAULT_PROB_CUTOFF);
        assert_eq!(lsp.ordering_cost(&[0, 1, 2], 2.0).unwrap(), 2.0 + 6.0);
        let tails = lsp.search();
        assert_eq!(tails.tail[0], 6.0);
        assert_eq!(tails.orderings[0], vec![0]);
        // Remaining probability 0.7 after subgoal 1: a cutoff above it ends every ordering there.
        let lsp = instance.lsp(0.75);
        let t1 = 0.3 * 2.0 + 0.7 * 2.0;
        assert!(close(lsp.ordering_cost(&[1, 0, 2], 0.0).unwrap(), t1));
        assert!(close(lsp.search().tail[1], t1));
        // With no cutoff the zero-weight terms still count 0 and the search visits every subgoal.
        let tails = instance.lsp(0.0).search();
        assert_eq!(tails.orderings[0].len(), 3);
        assert_eq!(tails.tail[0], 6.0);
    }

    #[test]
    fn unreachable_steps_end_an_ordering() {
        let mut instance = hand_example();
        instance.between = vec![0.0, f64::INFINITY, f64::INFINITY, 0.0];
        let lsp = instance.lsp(DEFAULT_PROB_CUTOFF);
        assert_eq!(lsp.ordering_cost(&[0, 1], 1.0).unwrap(), f64::INFINITY);
        assert_eq!(
            lsp.ordering_cost(&[0], f64::INFINITY).unwrap(),
            f64::INFINITY
        );
        let tails = lsp.search();
        assert_eq!(
            (tails.tail.clone(), tails.orderings.clone()),
            (vec![23.0, 10.0], vec![vec![0], vec![1]])
        );
        let costs = tails.costs(&[f64::INFINITY, f64::INFINITY], 1).unwrap();
        assert_eq!(costs.orderings, vec![Vec::<usize>::new()]);
    }

    #[test]
    fn empty_problems() {
        let instance = Instance {
            p: vec![],
            rs: vec![],
            re: vec![],
            dg: vec![],
            between: vec![],
        };
        let costs = lsp_costs(instance.props(), &[], &[], 3, DEFAULT_PROB_CUTOFF).unwrap();
        assert_eq!(
            costs,
            LspCosts {
                cost: vec![],
                tail: vec![],
                orderings: vec![vec![]; 3]
            }
        );
        assert_eq!(
            instance
                .lsp(DEFAULT_PROB_CUTOFF)
                .ordering_cost(&[], 3.0)
                .unwrap(),
            0.0
        );
    }

    fn error_name(err: CoreError) -> &'static str {
        match err {
            CoreError::InvalidArgument { name, .. } | CoreError::OutOfBounds { name, .. } => name,
        }
    }

    #[test]
    fn bad_arguments_name_the_argument() {
        let base = hand_example();
        let check = |instance: &Instance, cutoff: f64, name: &str| {
            let err = Lsp::new(instance.props(), &instance.between, cutoff).unwrap_err();
            assert_eq!(error_name(err), name);
        };
        let mut bad = hand_example();
        bad.p[1] = 1.5;
        check(&bad, 1e-12, "prob_feasible");
        bad.p[1] = f64::NAN;
        check(&bad, 1e-12, "prob_feasible");
        let mut bad = hand_example();
        bad.rs[0] = -1.0;
        check(&bad, 1e-12, "success_cost");
        let mut bad = hand_example();
        bad.re[0] = f64::INFINITY;
        check(&bad, 1e-12, "exploration_cost");
        let mut bad = hand_example();
        bad.dg.pop();
        check(&bad, 1e-12, "frontier_to_goal");
        let mut bad = hand_example();
        bad.between[1] = f64::NAN;
        check(&bad, 1e-12, "frontier_to_frontier");
        bad.between.pop();
        check(&bad, 1e-12, "frontier_to_frontier");
        check(&base, -0.1, "prob_cutoff");
        check(&base, f64::NAN, "prob_cutoff");
        let big = Instance {
            p: vec![0.5; 17],
            rs: vec![1.0; 17],
            re: vec![1.0; 17],
            dg: vec![1.0; 17],
            between: vec![1.0; 17 * 17],
        };
        check(&big, 1e-12, "prob_feasible");

        let lsp = base.lsp(1e-12);
        assert_eq!(
            error_name(lsp.ordering_cost(&[0, 2], 1.0).unwrap_err()),
            "order"
        );
        assert_eq!(
            error_name(lsp.ordering_cost(&[0, 0], 1.0).unwrap_err()),
            "order"
        );
        assert_eq!(
            error_name(lsp.ordering_cost(&[0], -1.0).unwrap_err()),
            "first_distance"
        );
        assert_eq!(
            error_name(lsp.ordering_cost(&[0], f64::NAN).unwrap_err()),
            "first_distance"
        );
        let err = lsp_costs(base.props(), &base.between, &[1.0, 2.0, 3.0], 2, 1e-12).unwrap_err();
        assert_eq!(error_name(err), "robot_to_frontier");
        let err = lsp_costs(base.props(), &base.between, &[1.0, f64::NAN], 1, 1e-12).unwrap_err();
        assert_eq!(error_name(err), "robot_to_frontier");
    }

    #[test]
    fn sixteen_subgoals_search_all_orderings() {
        let mut rng = Lcg(16);
        let instance = random_instance(&mut rng, MAX_SUBGOALS);
        let lsp = instance.lsp(DEFAULT_PROB_CUTOFF);
        let tails = lsp.search();
        for (s, order) in tails.orderings.iter().enumerate() {
            assert!(close(lsp.ordering_cost(order, 0.0).unwrap(), tails.tail[s]));
        }
    }

    /// `cargo test -p mrlsp-core --release -- --ignored --nocapture lsp_timing`
    #[test]
    #[ignore = "timing print, not a test of behaviour"]
    fn lsp_timing() {
        let mut rng = Lcg(12);
        for m in [8, 12, 16] {
            let instance = random_instance(&mut rng, m);
            let robots: Vec<f64> = (0..3 * m).map(|_| 100.0 * rng.next()).collect();
            let start = std::time::Instant::now();
            let runs = 20;
            for _ in 0..runs {
                std::hint::black_box(
                    lsp_costs(
                        instance.props(),
                        &instance.between,
                        &robots,
                        3,
                        DEFAULT_PROB_CUTOFF,
                    )
                    .unwrap(),
                );
            }
            println!(
                "lsp_costs m={m}, 3 robots: {:.3} ms per call",
                start.elapsed().as_secs_f64() * 1e3 / runs as f64
            );
        }
    }
}
