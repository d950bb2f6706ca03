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

use crate::error::CoreError;
use crate::lsp::{Lsp, SubgoalProps};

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
/// Most bytes of tree edges PO-UCT allocates; past that, nodes stay leaves.
const EDGE_BYTES_BUDGET: usize = 128 << 20;

const NO_SUB: u8 = u8::MAX;
const NONE: u32 = u32::MAX;
const MAX_DEPTH: usize = MAX_SUBGOALS + 2;

/// One abstract state (fixed arrays, no allocation).
#[derive(Clone, Copy, Debug)]
struct State {
    open: u16,
    goal: u16,
    /// Subgoal each robot has progress on (committed to), or `NO_SUB`.
    sub: [u8; MAX_ROBOTS],
    /// Progress beyond `sub` [cells]; 0 without one.
    prog: [f64; MAX_ROBOTS],
    /// Distances [cells] from the robot's place (from `sub` when it has one) to each subgoal.
    dist: [[f64; MAX_SUBGOALS]; MAX_ROBOTS],
}

/// The outcome of one joint action.
#[derive(Clone, Copy, Debug)]
enum Step {
    /// The goal is reached after this time [cells].
    Goal(f64),
    /// A subgoal with `P_S = prob` is revealed after `time`.
    Reveal { time: f64, prob: f64 },
}

/// A validated MR-LSP problem: subgoals, distances and the robots' start.
#[derive(Clone, Debug)]
pub struct Model {
    m: usize,
    n: usize,
    prob: [f64; MAX_SUBGOALS],
    /// `R_S + d_goal`.
    success: [f64; MAX_SUBGOALS],
    /// `R_E' = min(R_S + d_goal, R_E)`.
    explore: [f64; MAX_SUBGOALS],
    goal_dist: [f64; MAX_SUBGOALS],
    /// `d(a, b)`, 0 on the diagonal.
    between: [[f64; MAX_SUBGOALS]; MAX_SUBGOALS],
    root: State,
}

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

/// The result of [`Model::plan`].
#[derive(Clone, Debug)]
pub struct Plan {
    /// Chosen joint action (all [`IDLE`] when the root has none).
    pub action: Vec<u8>,
    /// Every root action, in enumeration order.
    pub root: Vec<RootAction>,
    /// Decision nodes in the tree.
    pub nodes: usize,
    /// Bytes the tree held.
    pub tree_bytes: usize,
}

/// The result of [`Model::exact`].
#[derive(Clone, Debug)]
pub struct Exact {
    /// Optimal expected cost `V(root)` [cells] (0 with no action).
    pub cost: f64,
    /// `Q(root, a)` of every root action, in enumeration order.
    pub root: Vec<RootAction>,
}

/// Distance from a point `t` along the way from `O` to `f` (length `len`) to a third place
/// `h`, `a` from `O` and `b` from `f`: the triangle with `O` at the origin and `f` on the x
/// axis (ref), or the shorter way round through `O` or `f` when the triangle is impossible.
pub fn triangle_distance(a: f64, b: f64, len: f64, t: f64) -> f64 {
    if t <= 0.0 {
        return a;
    }
    let around = (a + t).min(b + (len - t).max(0.0));
    if !(a.is_finite() && b.is_finite()) || len <= 0.0 {
        return around;
    }
    let x = (a * a + len * len - b * b) / (2.0 * len);
    let y2 = a * a - x * x;
    if y2 < -1e-9 * (a * a + len * len) {
        return around;
    }
    let dx = x - t;
    (dx * dx + y2.max(0.0)).sqrt().min(around)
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
    fn eff_dist(&self, s: &State, i: usize, f: usize) -> f64 {
        if s.sub[i] as usize == f {
            0.0
        } else {
            s.prog[i] + s.dist[i][f]
        }
    }

    /// Progress of robot `i` on `f`.
    #[inline]
    fn progress(s: &State, i: usize, f: usize) -> f64 {
        if s.sub[i] as usize == f {
            s.prog[i]
        } else {
            0.0
        }
    }

    /// Time for robot `i` to reach the goal through goal subgoal `g` (rule 3).
    #[inline]
    fn arrival(&self, s: &State, i: usize, g: usize) -> f64 {
        (self.eff_dist(s, i, g) + self.success[g] - Self::progress(s, i, g)).max(0.0)
    }

    /// Time for robot `i` to reveal open subgoal `f` (rule 3).
    #[inline]
    fn reveal(&self, s: &State, i: usize, f: usize) -> f64 {
        (self.eff_dist(s, i, f) + self.explore[f] - Self::progress(s, i, f)).max(0.0)
    }

    /// Value of a state with no open subgoal (rule 6), or of one without actions (0).
    fn goal_term(&self, s: &State) -> f64 {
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
    fn heuristic(&self, s: &State) -> f64 {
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

    /// The joint actions of `s` (rule 2), appended to `out` as codes (4 bits per robot).
    fn actions(&self, s: &State, out: &mut Vec<u32>) {
        let cand = s.open | s.goal;
        let k = cand.count_ones() as usize;
        let mut choices = [0u16; MAX_ROBOTS];
        let mut active = 0;
        for (i, choice) in choices.iter_mut().enumerate().take(self.n) {
            let g = s.sub[i];
            if g != NO_SUB && cand & (1 << g) != 0 {
                *choice = 1 << g;
            } else {
                for f in bits(cand) {
                    if self.eff_dist(s, i, f).is_finite() {
                        *choice |= 1 << f;
                    }
                }
            }
            if *choice != 0 {
                active += 1;
            }
        }
        if active == 0 {
            return;
        }
        let start = out.len();
        let (cap, cover) = if k >= active {
            (1, 0)
        } else {
            ((active + k - 1) / k, cand)
        };
        let mut enumerator = Enumerator {
            n: self.n,
            choices,
            kept: [false; MAX_ROBOTS],
            cap,
            cover,
            used: [0; MAX_SUBGOALS],
            out,
        };
        // Kept robots count first, so that no free robot takes a kept subgoal (any robot).
        for i in 0..self.n {
            if s.sub[i] != NO_SUB && cand & (1 << s.sub[i]) != 0 {
                enumerator.kept[i] = true;
                enumerator.used[s.sub[i] as usize] += 1;
            }
        }
        enumerator.visit(0, 0);
        if enumerator.out.len() == start {
            enumerator.cap = usize::MAX;
            enumerator.cover = 0;
            enumerator.visit(0, 0);
        }
    }

    /// The outcome of joint action `code` from `s`; on a reveal, `success` and `failure`
    /// receive the children (rules 3-5).
    fn transition(&self, s: &State, code: u32, success: &mut State, failure: &mut State) -> Step {
        let (mut best_arrival, mut best_reveal, mut revealer) =
            (f64::INFINITY, f64::INFINITY, usize::MAX);
        for i in 0..self.n {
            let f = action_of(code, i);
            if f == IDLE as usize {
                continue;
            }
            if s.goal & (1 << f) != 0 {
                best_arrival = best_arrival.min(self.arrival(s, i, f));
            } else {
                let t = self.reveal(s, i, f);
                if t < best_reveal {
                    best_reveal = t;
                    revealer = i;
                }
            }
        }
        if best_arrival <= best_reveal {
            return Step::Goal(best_arrival);
        }
        let elapsed = best_reveal;
        let sp = action_of(code, revealer);
        let mut next = *s;
        for i in 0..self.n {
            let f = action_of(code, i);
            if f != IDLE as usize && i != revealer {
                self.advance(&mut next, i, f, elapsed);
            }
        }
        next.open &= !(1 << sp);
        *failure = next;
        failure.sub[revealer] = NO_SUB;
        failure.prog[revealer] = 0.0;
        failure.dist[revealer] = self.between[sp];
        *success = *failure;
        success.goal |= 1 << sp;
        success.sub[revealer] = sp as u8;
        success.prog[revealer] = self.explore[sp];
        Step::Reveal {
            time: elapsed,
            prob: self.prob[sp],
        }
    }

    /// Move robot `i` by `t` along its action toward `f` (rule 4).
    fn advance(&self, s: &mut State, i: usize, f: usize, t: f64) {
        let g = s.sub[i];
        if g as usize == f {
            s.prog[i] += t;
            return;
        }
        let mut t = t;
        if g != NO_SUB {
            if t < s.prog[i] {
                s.prog[i] -= t;
                return;
            }
            t -= s.prog[i];
            s.sub[i] = NO_SUB;
            s.prog[i] = 0.0;
        }
        // From known space (`dist` is measured from the robot's place).
        let len = s.dist[i][f];
        if t > len {
            s.sub[i] = f as u8;
            s.prog[i] = t - len;
            s.dist[i] = self.between[f];
        } else if t == len {
            s.dist[i] = self.between[f];
        } else if t > 0.0 {
            for h in 0..self.m {
                s.dist[i][h] = if h == f {
                    len - t
                } else {
                    triangle_distance(s.dist[i][h], self.between[f][h], len, t)
                };
            }
        }
    }

    fn root_actions(&self) -> Result<Vec<u32>, CoreError> {
        let mut codes = Vec::new();
        self.actions(&self.root, &mut codes);
        if codes.len() > MAX_ACTIONS {
            return Err(CoreError::invalid(
                "robot_to_frontier",
                format!(
                    "{} robots over {} subgoals give more than {MAX_ACTIONS} joint actions; plan over fewer subgoals",
                    self.n, self.m
                ),
            ));
        }
        Ok(codes)
    }

    fn decode(&self, code: u32) -> Vec<u8> {
        (0..self.n).map(|i| action_of(code, i) as u8).collect()
    }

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

    /// PO-UCT over the model: `samples` rollouts with cost-minimising UCB (constant
    /// `exploration` [cells]) and outcomes drawn from Bernoulli(`P_S`) with a generator
    /// seeded by `seed`. The chosen action is the most visited root action; among those
    /// within one visit of it, the least total robot distance wins (then more visits, then
    /// enumeration order).
    pub fn plan(&self, samples: usize, exploration: f64, seed: u64) -> Result<Plan, CoreError> {
        if samples == 0 {
            return Err(CoreError::invalid(
                "samples",
                "is 0; give at least 1 sample",
            ));
        }
        if !(exploration.is_finite() && exploration >= 0.0) {
            return Err(CoreError::invalid(
                "exploration",
                format!("is {exploration}; it must be finite and >= 0 [cells]"),
            ));
        }
        let root_codes = self.root_actions()?;
        let mut tree = Tree::new(self, samples, exploration, seed);
        // The root is expanded at once, so that every sample goes through a root action.
        tree.nodes[0].visits = 1;
        if self.root.open != 0 && !root_codes.is_empty() {
            for _ in 0..samples {
                tree.sample();
            }
        }
        let root_node = &tree.nodes[0];
        let mut root = Vec::with_capacity(root_codes.len());
        if root_node.num_edges != NONE {
            for e in root_node.first_edge..root_node.first_edge + root_node.num_edges {
                let edge = &tree.edges[e as usize];
                let value = if edge.visits == 0 {
                    f64::INFINITY
                } else {
                    edge.mean
                };
                root.push(RootAction {
                    action: self.decode(tree.codes[e as usize]),
                    visits: edge.visits as u64,
                    value,
                });
            }
        } else {
            root.extend(root_codes.iter().map(|&c| RootAction {
                action: self.decode(c),
                visits: 0,
                value: f64::INFINITY,
            }));
        }
        let action = self.choose(&root).unwrap_or_else(|| vec![IDLE; self.n]);
        Ok(Plan {
            action,
            root,
            nodes: tree.nodes.len(),
            tree_bytes: tree.bytes(),
        })
    }

    fn choose(&self, root: &[RootAction]) -> Option<Vec<u8>> {
        let most = root.iter().map(|r| r.visits).max()?;
        let distance = |r: &RootAction| -> f64 {
            r.action
                .iter()
                .enumerate()
                .filter(|(_, &f)| f != IDLE)
                .map(|(i, &f)| self.eff_dist(&self.root, i, f as usize))
                .sum()
        };
        let mut best: Option<(&RootAction, f64)> = None;
        for r in root.iter().filter(|r| r.visits + 1 >= most) {
            let d = distance(r);
            if best.map_or(true, |(b, bd)| d < bd || (d == bd && r.visits > b.visits)) {
                best = Some((r, d));
            }
        }
        best.map(|(r, _)| r.action.clone())
    }
}

#[inline]
fn action_of(code: u32, robot: usize) -> usize {
    ((code >> (4 * robot)) & 0xF) as usize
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

/// Depth-first enumeration of joint actions under rule 2.
struct Enumerator<'a> {
    n: usize,
    choices: [u16; MAX_ROBOTS],
    kept: [bool; MAX_ROBOTS],
    cap: usize,
    cover: u16,
    used: [usize; MAX_SUBGOALS],
    out: &'a mut Vec<u32>,
}

impl Enumerator<'_> {
    fn visit(&mut self, robot: usize, code: u32) {
        if self.out.len() > MAX_ACTIONS {
            return;
        }
        if robot == self.n {
            if bits(self.cover).all(|f| self.used[f] > 0) {
                self.out.push(code);
            }
            return;
        }
        if self.choices[robot] == 0 {
            self.visit(robot + 1, code | (IDLE as u32) << (4 * robot));
            return;
        }
        if self.kept[robot] {
            let f = self.choices[robot].trailing_zeros();
            self.visit(robot + 1, code | f << (4 * robot));
            return;
        }
        for f in bits(self.choices[robot]) {
            if self.used[f] >= self.cap {
                continue;
            }
            self.used[f] += 1;
            self.visit(robot + 1, code | (f as u32) << (4 * robot));
            self.used[f] -= 1;
        }
    }
}

/// The xoshiro256** generator seeded through splitmix64 (Blackman and Vigna).
struct Rng([u64; 4]);

impl Rng {
    fn new(seed: u64) -> Self {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        Rng([next(), next(), next(), next()])
    }

    /// Uniform in `[0, 1)`.
    #[inline]
    fn uniform(&mut self) -> f64 {
        let s = &mut self.0;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        (result >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// A decision node of the PO-UCT tree; its state lives in the tree's flat arrays.
#[derive(Clone, Copy)]
struct Node {
    visits: u32,
    /// First edge and edge count; `num_edges == NONE` until expanded.
    first_edge: u32,
    num_edges: u32,
    tried: u32,
    open: u16,
    goal: u16,
    terminal: bool,
    /// Terminal value, or the leaf heuristic [cells].
    value: f64,
}

/// One (node, joint action) pair: mean cost-to-go from the node and visits.
#[derive(Clone, Copy)]
struct Edge {
    mean: f64,
    visits: u32,
    /// Index into `outcomes`, `NONE` until first tried.
    outcome: u32,
}

/// The deterministic part of an edge's transition.
#[derive(Clone, Copy)]
struct Outcome {
    step: f64,
    prob: f64,
    /// Success child node (failure is the next one), `NONE` when the goal is reached.
    child: u32,
}

/// Size of the lookup tables of `sqrt(ln N)` and `1 / sqrt(n)`.
const TABLE: usize = 1 << 17;

struct Tree<'a> {
    model: &'a Model,
    nodes: Vec<Node>,
    sub: Vec<u8>,
    prog: Vec<f64>,
    dist: Vec<f64>,
    edges: Vec<Edge>,
    codes: Vec<u32>,
    outcomes: Vec<Outcome>,
    exploration: f64,
    sqrt_ln: Vec<f64>,
    inv_sqrt: Vec<f64>,
    rng: Rng,
    scratch: Vec<u32>,
}

impl<'a> Tree<'a> {
    fn new(model: &'a Model, samples: usize, exploration: f64, seed: u64) -> Self {
        let size = (samples + 2).min(TABLE);
        let expected = samples.min(1 << 20);
        let (n, m) = (model.n, model.m);
        let mut tree = Tree {
            model,
            nodes: Vec::with_capacity(expected),
            sub: Vec::with_capacity(expected * n),
            prog: Vec::with_capacity(expected * n),
            dist: Vec::with_capacity(expected * n * m),
            edges: Vec::new(),
            codes: Vec::new(),
            outcomes: Vec::with_capacity(expected),
            exploration,
            sqrt_ln: (0..size).map(|k| (k.max(1) as f64).ln().sqrt()).collect(),
            inv_sqrt: (0..size).map(|k| 1.0 / (k.max(1) as f64).sqrt()).collect(),
            rng: Rng::new(seed),
            scratch: Vec::new(),
        };
        tree.push_node(&model.root);
        tree
    }

    fn bytes(&self) -> usize {
        use std::mem::size_of;
        self.nodes.capacity() * size_of::<Node>()
            + self.sub.capacity()
            + (self.prog.capacity() + self.dist.capacity()) * size_of::<f64>()
            + self.edges.capacity() * size_of::<Edge>()
            + self.codes.capacity() * size_of::<u32>()
            + self.outcomes.capacity() * size_of::<Outcome>()
            + (self.sqrt_ln.capacity() + self.inv_sqrt.capacity()) * size_of::<f64>()
    }

    fn push_node(&mut self, s: &State) -> u32 {
        let (n, m) = (self.model.n, self.model.m);
        let terminal = s.open == 0;
        let value = if terminal {
            self.model.goal_term(s)
        } else {
            self.model.heuristic(s)
        };
        self.nodes.push(Node {
            visits: 0,
            first_edge: 0,
            num_edges: NONE,
            tried: 0,
            open: s.open,
            goal: s.goal,
            terminal,
            value,
        });
        self.sub.extend_from_slice(&s.sub[..n]);
        self.prog.extend_from_slice(&s.prog[..n]);
        for row in &s.dist[..n] {
            self.dist.extend_from_slice(&row[..m]);
        }
        (self.nodes.len() - 1) as u32
    }

    fn load(&self, id: u32) -> State {
        let (n, m) = (self.model.n, self.model.m);
        let id = id as usize;
        let node = &self.nodes[id];
        let mut s = self.model.root;
        s.open = node.open;
        s.goal = node.goal;
        s.sub[..n].copy_from_slice(&self.sub[id * n..(id + 1) * n]);
        s.prog[..n].copy_from_slice(&self.prog[id * n..(id + 1) * n]);
        for (i, row) in s.dist[..n].iter_mut().enumerate() {
            row[..m].copy_from_slice(&self.dist[(id * n + i) * m..(id * n + i + 1) * m]);
        }
        s
    }

    fn expand(&mut self, id: u32) {
        let s = self.load(id);
        let mut codes = std::mem::take(&mut self.scratch);
        codes.clear();
        self.model.actions(&s, &mut codes);
        codes.truncate(MAX_ACTIONS);
        let node = &mut self.nodes[id as usize];
        let edge_size = std::mem::size_of::<Edge>() + std::mem::size_of::<u32>();
        if (self.edges.len() + codes.len()) * edge_size > EDGE_BYTES_BUDGET && id != 0 {
            // Out of room: this node stays a leaf (the scratch stays for later).
            self.scratch = codes;
            return;
        }
        node.first_edge = self.edges.len() as u32;
        node.num_edges = codes.len() as u32;
        if codes.is_empty() {
            node.terminal = true;
            node.value = 0.0;
        }
        self.edges.extend(codes.iter().map(|_| Edge {
            mean: 0.0,
            visits: 0,
            outcome: NONE,
        }));
        self.codes.extend_from_slice(&codes);
        self.scratch = codes;
    }

    fn select(&mut self, id: u32) -> usize {
        let node = &mut self.nodes[id as usize];
        if node.tried < node.num_edges {
            node.tried += 1;
            return (node.first_edge + node.tried - 1) as usize;
        }
        let visits = node.visits as usize;
        let scale = self.exploration
            * if visits < self.sqrt_ln.len() {
                self.sqrt_ln[visits]
            } else {
                (visits as f64).ln().sqrt()
            };
        let first = node.first_edge as usize;
        let edges = &self.edges[first..first + node.num_edges as usize];
        let mut best = 0;
        let mut best_score = f64::INFINITY;
        for (k, e) in edges.iter().enumerate() {
            let v = e.visits as usize;
            let inv = if v < self.inv_sqrt.len() {
                self.inv_sqrt[v]
            } else {
                1.0 / (v as f64).sqrt()
            };
            let score = e.mean - scale * inv;
            if score < best_score {
                best_score = score;
                best = k;
            }
        }
        first + best
    }

    fn make_outcome(&mut self, node: u32, edge: usize) -> u32 {
        let s = self.load(node);
        let (mut success, mut failure) = (s, s);
        let outcome = match self
            .model
            .transition(&s, self.codes[edge], &mut success, &mut failure)
        {
            Step::Goal(t) => Outcome {
                step: t,
                prob: 0.0,
                child: NONE,
            },
            Step::Reveal { time, prob, .. } => {
                let child = self.push_node(&success);
                self.push_node(&failure);
                Outcome {
                    step: time,
                    prob,
                    child,
                }
            }
        };
        self.outcomes.push(outcome);
        let index = (self.outcomes.len() - 1) as u32;
        self.edges[edge].outcome = index;
        index
    }

    fn sample(&mut self) {
        let mut path = [(0u32, 0usize, 0.0f64); MAX_DEPTH];
        let mut depth = 0;
        let mut node = 0u32;
        // The value below the last step, and the node it was read at (none when the last
        // step reached the goal).
        let (leaf_value, leaf) = loop {
            let nd = self.nodes[node as usize];
            if nd.terminal || nd.visits == 0 || depth == MAX_DEPTH {
                break (nd.value, Some(node));
            }
            if nd.num_edges == NONE {
                self.expand(node);
                let nd = self.nodes[node as usize];
                if nd.terminal || nd.num_edges == NONE {
                    break (nd.value, Some(node));
                }
            }
            let edge = self.select(node);
            let mut outcome = self.edges[edge].outcome;
            if outcome == NONE {
                outcome = self.make_outcome(node, edge);
            }
            let out = self.outcomes[outcome as usize];
            path[depth] = (node, edge, out.step);
            depth += 1;
            if out.child == NONE {
                break (0.0, None);
            }
            let success = out.prob >= 1.0 || (out.prob > 0.0 && self.rng.uniform() < out.prob);
            node = if success { out.child } else { out.child + 1 };
        };
        if let Some(leaf) = leaf {
            self.nodes[leaf as usize].visits += 1;
        }
        let mut value = leaf_value;
        for &(from, edge, step) in path[..depth].iter().rev() {
            value += step;
            let e = &mut self.edges[edge];
            e.visits += 1;
            e.mean += (value - e.mean) / e.visits as f64;
            self.nodes[from as usize].visits += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Instance {
        p: Vec<f64>,
        rs: Vec<f64>,
        re: Vec<f64>,
        dg: Vec<f64>,
        between: Vec<f64>,
        robots: Vec<f64>,
        n: usize,
    }

    impl Instance {
        fn model(&self) -> Model {
            let props = SubgoalProps {
                prob_feasible: &self.p,
                success_cost: &self.rs,
                exploration_cost: &self.re,
                frontier_to_goal: &self.dg,
            };
            Model::new(props, &self.between, &self.robots, self.n).unwrap()
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
    }

    fn value_of(exact: &Exact, action: &[u8]) -> f64 {
        exact
            .root
            .iter()
            .find(|r| r.action == action)
            .unwrap()
            .value
    }

    #[test]
    fn design_worked_example_one_robot() {
        let inst = Instance {
            p: vec![0.5, 0.5],
            rs: vec![40.0, 10.0],
            re: vec![6.0, 30.0],
            dg: vec![0.0, 0.0],
            between: vec![0.0, 20.0, 20.0, 0.0],
            robots: vec![10.0, 15.0],
            n: 1,
        };
        let exact = inst.model().exact().unwrap();
        assert!(close(value_of(&exact, &[0]), 48.0));
        assert!(close(value_of(&exact, &[1]), 46.5));
        assert!(close(exact.cost, 46.5));
    }

    /// Two robots, two subgoals; see tests/test_mrlsp_search.py for the hand computation.
    #[test]
    fn hand_two_robot_example() {
        let inst = Instance {
            p: vec![0.5, 0.5],
            rs: vec![20.0, 40.0],
            re: vec![10.0, 30.0],
            dg: vec![0.0, 0.0],
            between: vec![0.0, 20.0, 20.0, 0.0],
            robots: vec![10.0, 30.0, 30.0, 25.0],
            n: 2,
        };
        let exact = inst.model().exact().unwrap();
        assert_eq!(exact.root.len(), 2);
        assert!(close(value_of(&exact, &[0, 1]), 45.0), "{:?}", exact.root);
        assert!(close(value_of(&exact, &[1, 0]), 57.5), "{:?}", exact.root);
        let plan = inst.model().plan(2000, 500.0, 1).unwrap();
        assert_eq!(plan.action, vec![0, 1]);
    }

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

    fn random_instance(rng: &mut Lcg, m: usize, n: usize) -> Instance {
        let mut draw = |scale: f64| (0..m).map(|_| scale * rng.next()).collect::<Vec<_>>();
        let (p, rs, re, dg) = (draw(1.0), draw(60.0), draw(120.0), draw(40.0));
        let mut between = vec![0.0; m * m];
        for a in 0..m {
            for b in a + 1..m {
                let d = 5.0 + 40.0 * rng.next();
                between[a * m + b] = d;
                between[b * m + a] = d;
            }
        }
        let robots = (0..n * m).map(|_| 5.0 + 50.0 * rng.next()).collect();
        Instance {
            p,
            rs,
            re,
            dg,
            between,
            robots,
            n,
        }
    }

    #[test]
    fn one_robot_equals_lsp() {
        let mut rng = Lcg(7);
        for m in 1..=6 {
            for _ in 0..10 {
                let inst = random_instance(&mut rng, m, 1);
                let exact = inst.model().exact().unwrap();
                let props = SubgoalProps {
                    prob_feasible: &inst.p,
                    success_cost: &inst.rs,
                    exploration_cost: &inst.re,
                    frontier_to_goal: &inst.dg,
                };
                let lsp =
                    crate::lsp::lsp_costs(props, &inst.between, &inst.robots, 1, 0.0).unwrap();
                for r in &exact.root {
                    let s = r.action[0] as usize;
                    assert!(
                        close(r.value, lsp.cost[s]),
                        "m={m} s={s}: {} vs {}",
                        r.value,
                        lsp.cost[s]
                    );
                }
            }
        }
    }

    #[test]
    fn po_uct_converges_to_exact() {
        let mut rng = Lcg(11);
        for (m, n) in [(2, 2), (3, 2), (3, 3), (4, 2)] {
            let inst = random_instance(&mut rng, m, n);
            let model = inst.model();
            let exact = model.exact().unwrap();
            let plan = model.plan(30_000, 100.0, 3).unwrap();
            let chosen = value_of(&exact, &plan.action);
            assert!(
                chosen <= exact.cost * 1.02 + 1e-9,
                "m={m} n={n}: {chosen} vs {}",
                exact.cost
            );
            let best = plan.root.iter().max_by_key(|r| r.visits).unwrap();
            assert!(
                (best.value - value_of(&exact, &best.action)).abs() <= 0.03 * exact.cost,
                "{best:?} {exact:?}"
            );
        }
    }

    #[test]
    fn every_robot_with_progress_keeps_its_subgoal() {
        let mut rng = Lcg(3);
        let model = random_instance(&mut rng, 5, 3).model();
        let mut s = model.root;
        // Robots 0 and 2 are beyond open subgoals 3 and 1; robot 1 is beyond failed 4.
        s.open = 0b01111;
        for (i, g) in [(0, 3usize), (1, 4), (2, 1)] {
            s.sub[i] = g as u8;
            s.prog[i] = 2.0;
            s.dist[i] = model.between[g];
        }
        let mut codes = Vec::new();
        model.actions(&s, &mut codes);
        // Robot 1 takes any of the 2 open subgoals left: 0 or 2.
        assert_eq!(codes.len(), 2);
        for code in codes {
            assert_eq!((action_of(code, 0), action_of(code, 2)), (3, 1));
            assert!([0, 2].contains(&action_of(code, 1)));
        }
    }

    #[test]
    fn triangle_estimates() {
        // O at the origin, f at (25, 0), h at (22.5, 19.84): 20 from (20, 0).
        assert!(close(triangle_distance(30.0, 20.0, 25.0, 20.0), 20.0));
        // Collinear: h beyond f.
        assert!(close(triangle_distance(30.0, 10.0, 20.0, 5.0), 25.0));
        // Impossible triangle: the shorter way round.
        assert!(close(triangle_distance(1.0, 100.0, 10.0, 4.0), 5.0));
        assert_eq!(triangle_distance(f64::INFINITY, 3.0, 10.0, 4.0), 9.0);
        assert_eq!(triangle_distance(7.0, 3.0, 10.0, 0.0), 7.0);
    }

    #[test]
    fn rng_is_uniform_and_seeded() {
        let mut a = Rng::new(5);
        let mut b = Rng::new(5);
        let mean: f64 = (0..10_000).map(|_| a.uniform()).sum::<f64>() / 10_000.0;
        assert!((mean - 0.5).abs() < 0.02);
        let mut a = Rng::new(5);
        assert!((0..100).all(|_| a.uniform() == b.uniform()));
    }

    #[test]
    fn bad_inputs_are_errors() {
        let inst = Instance {
            p: vec![0.5],
            rs: vec![1.0],
            re: vec![1.0],
            dg: vec![0.0],
            between: vec![0.0],
            robots: vec![1.0],
            n: 1,
        };
        let props = SubgoalProps {
            prob_feasible: &inst.p,
            success_cost: &inst.rs,
            exploration_cost: &inst.re,
            frontier_to_goal: &inst.dg,
        };
        assert!(Model::new(props, &inst.between, &[1.0, 2.0], 1).is_err());
        assert!(Model::new(props, &inst.between, &[f64::NAN], 1).is_err());
        assert!(Model::new(props, &inst.between, &[], 0).is_err());
        let model = inst.model();
        assert!(model.plan(0, 500.0, 0).is_err());
        assert!(model.plan(10, f64::NAN, 0).is_err());
    }
}
