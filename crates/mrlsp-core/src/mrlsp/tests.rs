//! Tests of the model, the exact evaluator and PO-UCT against each other, LSP and hand
//! computations.

use super::actions::action_of;
use super::*;
use crate::lsp::SubgoalProps;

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
            let lsp = crate::lsp::lsp_costs(props, &inst.between, &inst.robots, 1, 0.0).unwrap();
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
