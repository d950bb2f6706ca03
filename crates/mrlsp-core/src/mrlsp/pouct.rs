//! PO-UCT over the model: the search tree, its sampling and the choice of the root action.

use super::model::{Model, State};
use super::transition::Step;
use super::{RootAction, IDLE, MAX_ACTIONS, MAX_SUBGOALS};
use crate::error::CoreError;

/// Most bytes of tree edges PO-UCT allocates; past that, nodes stay leaves.
const EDGE_BYTES_BUDGET: usize = 128 << 20;

const NONE: u32 = u32::MAX;
const MAX_DEPTH: usize = MAX_SUBGOALS + 2;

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

impl Model {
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

    #[test]
    fn rng_is_uniform_and_seeded() {
        let mut a = Rng::new(5);
        let mut b = Rng::new(5);
        let mean: f64 = (0..10_000).map(|_| a.uniform()).sum::<f64>() / 10_000.0;
        assert!((mean - 0.5).abs() < 0.02);
        let mut a = Rng::new(5);
        assert!((0..100).all(|_| a.uniform() == b.uniform()));
    }
}
