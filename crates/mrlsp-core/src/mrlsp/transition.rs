//! The outcome of a joint action: who reveals first, and where every robot then is
//! (DESIGN.md section 6, rules 3-5, "MR-LSP transition, precisely").

use super::actions::action_of;
use super::model::{Model, State};
use super::{IDLE, NO_SUB};

/// The outcome of one joint action.
#[derive(Clone, Copy, Debug)]
pub(super) enum Step {
    /// The goal is reached after this time [cells].
    Goal(f64),
    /// A subgoal with `P_S = prob` is revealed after `time`.
    Reveal { time: f64, prob: f64 },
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

impl Model {
    /// The outcome of joint action `code` from `s`; on a reveal, `success` and `failure`
    /// receive the children (rules 3-5).
    pub(super) fn transition(
        &self,
        s: &State,
        code: u32,
        success: &mut State,
        failure: &mut State,
    ) -> Step {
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
}
