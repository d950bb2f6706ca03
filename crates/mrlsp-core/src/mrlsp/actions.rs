//! Joint actions: their enumeration under the spreading rule (DESIGN.md section 6,
//! rule 2) and their codes (4 bits per robot).

use super::model::{Model, State};
use super::{bits, IDLE, MAX_ACTIONS, MAX_ROBOTS, MAX_SUBGOALS, NO_SUB};
use crate::error::CoreError;

impl Model {
    /// The joint actions of `s` (rule 2), appended to `out` as codes (4 bits per robot).
    pub(super) fn actions(&self, s: &State, out: &mut Vec<u32>) {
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

    pub(super) fn root_actions(&self) -> Result<Vec<u32>, CoreError> {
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

    pub(super) fn decode(&self, code: u32) -> Vec<u8> {
        (0..self.n).map(|i| action_of(code, i) as u8).collect()
    }
}

#[inline]
pub(super) fn action_of(code: u32, robot: usize) -> usize {
    ((code >> (4 * robot)) & 0xF) as usize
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
