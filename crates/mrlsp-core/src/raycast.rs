//! Exact cell traversal of segments and rays, and the corner rule shared by every sensor.
//!
//! A position `(row, col)` is in grid cells; the centre of cell `(r, c)` is exactly
//! `(r, c)`, so the cell covers `[r - 0.5, r + 0.5) x [c - 0.5, c + 0.5)` and the cell that
//! holds a position is `(floor(row + 0.5), floor(col + 0.5))`.
//!
//! [`Traversal`] walks the cells a ray passes through, in order, as in Amanatides and Woo,
//! "A fast voxel traversal algorithm for ray tracing" (Eurographics 1987): at every step it
//! crosses whichever cell boundary (a row line or a column line) comes first along the
//! ray. Crossing distances are accumulated step by step, but whenever the two next
//! crossings come close they are recomputed from the boundaries' coordinates, so every
//! corner decision is taken on distances exact to an ulp or two.
//!
//! # Corner rule
//!
//! When the ray reaches a row line and a column line at the same point (within
//! [`CORNER_EPS`] cells of distance along the ray), it passes exactly through a cell
//! corner, as diagonal rays from cell centres do. It then steps diagonally from `(r, c)`
//! to `(r + s_r, c + s_c)` without visiting either side cell, `(r + s_r, c)` and
//! `(r, c + s_c)`, which only touch the ray at the corner. Whether the corner can be
//! crossed depends on the user:
//!
//! * light (laser and camera) is blocked if **both** side cells are occupied;
//! * motion is blocked if **either** side cell is not free.
//!
//! Every sensor and the motion model call [`Traversal`], so they agree on this rule.

use crate::error::CoreError;

/// Two crossings closer than this along the ray [cells] are one crossing of a corner.
///
/// Diagonal bearings such as `pi / 4` have `sin` and `cos` that differ in the last bit,
/// so the two crossings of a corner seldom come out bit-for-bit equal; the tolerance is
/// far above that rounding (about `1e-13` on grids of thousands of cells) and far below
/// any real gap between crossings.
pub const CORNER_EPS: f64 = 1e-9;

/// Crossing distances are accumulated by addition (fast), which drifts by about an ulp
/// per step; when the two axes' next crossings come closer than this [cells], both are
/// recomputed exactly before the corner test. The drift stays far below it for any ray
/// shorter than about `1e5` cells.
const NEAR_TIE: f64 = 1e-6;

/// One cell on a ray, with how the ray entered it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Visit {
    /// Row of the cell (may lie outside any grid: the traversal knows no grid).
    pub row: isize,
    /// Column of the cell.
    pub col: isize,
    /// Distance [cells] along the ray from the start to where it enters the cell;
    /// 0 for the start cell.
    pub entry: f64,
    /// Row step taken to enter the cell: -1, 0 or 1 (0 for the start cell).
    pub d_row: i8,
    /// Column step taken to enter the cell: -1, 0 or 1 (0 for the start cell).
    pub d_col: i8,
}

impl Visit {
    /// Whether the ray entered this cell diagonally, through a corner.
    #[inline]
    pub fn is_corner(&self) -> bool {
        self.d_row != 0 && self.d_col != 0
    }

    /// The two side cells of a corner step, `(row, col - d_col)` and `(row - d_row, col)`.
    ///
    /// Only meaningful when [`Visit::is_corner`]; otherwise both are the previous cell.
    #[inline]
    pub fn sides(&self) -> [(isize, isize); 2] {
        [
            (self.row, self.col - self.d_col as isize),
            (self.row - self.d_row as isize, self.col),
        ]
    }
}

/// The cell that holds position `(row, col)` [cells].
#[inline]
pub fn cell_of(row: f64, col: f64) -> (isize, isize) {
    ((row + 0.5).floor() as isize, (col + 0.5).floor() as isize)
}

/// Distances along the ray from `origin` to the next boundary on one axis.
#[derive(Debug, Clone, Copy)]
struct Axis {
    origin: f64,
    direction: f64,
    /// Coordinate of the next boundary line the ray crosses on this axis.
    boundary: f64,
    step: isize,
    /// Distance along the ray between two boundaries of this axis.
    delta: f64,
    /// Distance along the ray to `boundary`; infinite when the ray runs parallel.
    next: f64,
}

impl Axis {
    fn new(origin: f64, cell: isize, direction: f64) -> Self {
        let step = if direction > 0.0 { 1 } else { -1 };
        let boundary = cell as f64 + 0.5 * step as f64;
        let delta = if direction != 0.0 {
            1.0 / direction.abs()
        } else {
            f64::INFINITY
        };
        let mut axis = Axis {
            origin,
            direction,
            boundary,
            step,
            delta,
            next: f64::INFINITY,
        };
        axis.exact();
        axis
    }

    /// Recompute `next` from the boundary's coordinate, dropping accumulated rounding.
    #[inline]
    fn exact(&mut self) {
        if self.direction != 0.0 {
            self.next = (self.boundary - self.origin) / self.direction;
        }
    }

    #[inline]
    fn advance(&mut self) {
        self.boundary += self.step as f64;
        self.next += self.delta;
    }
}

/// The cells of a ray or segment in order, starting with the cell of the start point.
///
/// Yields every cell whose entry distance is at most `max_dist` (a segment's length),
/// so a segment ending exactly on a boundary includes the cell beyond it. The iterator
/// ends there, or never for an infinite ray: the caller stops at the first blocking
/// cell or at the edge of its grid.
#[derive(Debug, Clone)]
pub struct Traversal {
    rows: Axis,
    cols: Axis,
    row: isize,
    col: isize,
    max_dist: f64,
    started: bool,
    done: bool,
}

impl Traversal {
    /// The ray from `start` `(row, col)` [cells] along `direction` `(d_row, d_col)`
    /// (any non-zero length; it is normalised) for `max_dist` cells (may be infinite).
    pub fn ray(start: (f64, f64), direction: (f64, f64), max_dist: f64) -> Result<Self, CoreError> {
        check_point("start", start)?;
        let (dr, dc) = direction;
        let norm = dr.hypot(dc);
        if !norm.is_finite() || norm == 0.0 {
            return Err(CoreError::invalid(
                "direction",
                format!("must be finite and non-zero, got ({dr}, {dc})"),
            ));
        }
        if max_dist.is_nan() || max_dist < 0.0 {
            return Err(CoreError::invalid(
                "max_dist",
                format!("must be non-negative, got {max_dist}"),
            ));
        }
        Ok(Self::unchecked(start, (dr / norm, dc / norm), max_dist))
    }

    /// The segment from `start` to `end`, both `(row, col)` [cells].
    pub fn segment(start: (f64, f64), end: (f64, f64)) -> Result<Self, CoreError> {
        check_point("start", start)?;
        check_point("end", end)?;
        let (dr, dc) = (end.0 - start.0, end.1 - start.1);
        let length = dr.hypot(dc);
        if !length.is_finite() {
            return Err(CoreError::invalid("end", "is too far from start"));
        }
        let direction = if length > 0.0 {
            (dr / length, dc / length)
        } else {
            (0.0, 0.0)
        };
        Ok(Self::unchecked(start, direction, length))
    }

    /// A traversal from finite `start` along a unit (or zero) `direction`.
    #[inline]
    pub(crate) fn unchecked(start: (f64, f64), direction: (f64, f64), max_dist: f64) -> Self {
        let (row, col) = cell_of(start.0, start.1);
        Traversal {
            rows: Axis::new(start.0, row, direction.0),
            cols: Axis::new(start.1, col, direction.1),
            row,
            col,
            max_dist,
            started: false,
            done: false,
        }
    }
}

fn check_point(name: &'static str, (row, col): (f64, f64)) -> Result<(), CoreError> {
    // Far beyond any grid, and small enough that cell indices fit `isize` exactly.
    const LIMIT: f64 = 1e15;
    if !(row.abs() < LIMIT && col.abs() < LIMIT) {
        return Err(CoreError::invalid(
            name,
            format!("must be a finite (row, col) position, got ({row}, {col})"),
        ));
    }
    Ok(())
}

impl Traversal {
    /// The next step when both axes cross within [`NEAR_TIE`]: decided on exact
    /// distances, recomputed from the boundaries, instead of on accumulated sums.
    #[cold]
    fn near_tie(&mut self) -> (f64, isize, isize) {
        self.rows.exact();
        self.cols.exact();
        let (t_row, t_col) = (self.rows.next, self.cols.next);
        if t_row < t_col - CORNER_EPS {
            (t_row, self.rows.step, 0)
        } else if t_col < t_row - CORNER_EPS {
            (t_col, 0, self.cols.step)
        } else {
            (t_row.min(t_col), self.rows.step, self.cols.step)
        }
    }
}

impl Traversal {
    /// The start cell `(row, col)`.
    #[inline]
    pub fn start_cell(&self) -> (isize, isize) {
        (self.row, self.col)
    }

    /// Cross into the next cell: `(entry distance, d_row, d_col)` with each step -1, 0
    /// or 1 (both non-zero through a corner), or `None` past `max_dist`. The start cell
    /// is not reported; [`Iterator::next`] reports it first, then these steps.
    #[inline]
    pub fn step(&mut self) -> Option<(f64, isize, isize)> {
        let (t_row, t_col) = (self.rows.next, self.cols.next);
        let (entry, d_row, d_col) = if t_row < t_col - NEAR_TIE {
            (t_row, self.rows.step, 0)
        } else if t_col < t_row - NEAR_TIE {
            (t_col, 0, self.cols.step)
        } else {
            self.near_tie()
        };
        // Crossing distances are never NaN; infinite ones end a ray along no axis.
        if entry > self.max_dist || entry.is_infinite() {
            return None;
        }
        if d_row != 0 {
            self.row += d_row;
            self.rows.advance();
        }
        if d_col != 0 {
            self.col += d_col;
            self.cols.advance();
        }
        Some((entry, d_row, d_col))
    }
}

impl Iterator for Traversal {
    type Item = Visit;

    #[inline]
    fn next(&mut self) -> Option<Visit> {
        if self.done {
            return None;
        }
        if !self.started {
            self.started = true;
            return Some(Visit {
                row: self.row,
                col: self.col,
                entry: 0.0,
                d_row: 0,
                d_col: 0,
            });
        }
        match self.step() {
            Some((entry, d_row, d_col)) => Some(Visit {
                row: self.row,
                col: self.col,
                entry,
                d_row: d_row as i8,
                d_col: d_col as i8,
            }),
            None => {
                self.done = true;
                None
            }
        }
    }
}

/// The cells of the segment from `start` to `end`, in order (corner steps are diagonal;
/// their side cells are not listed).
pub fn segment_cells(start: (f64, f64), end: (f64, f64)) -> Result<Vec<Visit>, CoreError> {
    Ok(Traversal::segment(start, end)?.collect())
}

/// Whether a robot can move along the segment from `start` to `end` in `grid`.
///
/// Motion rule: every cell of the segment must lie inside the grid and be free
/// (value 0), and at every corner step both side cells must be free too.
pub(crate) fn segment_free(grid: &[i8], rows: usize, cols: usize, traversal: Traversal) -> bool {
    let free = |(r, c): (isize, isize)| {
        r >= 0
            && c >= 0
            && (r as usize) < rows
            && (c as usize) < cols
            && grid[r as usize * cols + c as usize] == 0
    };
    for visit in traversal {
        if !free((visit.row, visit.col)) {
            return false;
        }
        if visit.is_corner() && !visit.sides().into_iter().all(free) {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cells(visits: &[Visit]) -> Vec<(isize, isize)> {
        visits.iter().map(|v| (v.row, v.col)).collect()
    }

    #[test]
    fn axis_ray_enters_each_cell_at_half_integers() {
        let visits: Vec<Visit> = Traversal::ray((2.0, 3.0), (0.0, 1.0), 3.0)
            .unwrap()
            .collect();
        assert_eq!(cells(&visits), vec![(2, 3), (2, 4), (2, 5), (2, 6)]);
        let entries: Vec<f64> = visits.iter().map(|v| v.entry).collect();
        assert_eq!(entries, vec![0.0, 0.5, 1.5, 2.5]);
        // Range 3.5 also reaches the cell entered at exactly 3.5.
        assert_eq!(
            Traversal::ray((2.0, 3.0), (0.0, -1.0), 3.5)
                .unwrap()
                .count(),
            5
        );
    }

    #[test]
    fn diagonal_from_a_centre_steps_through_corners() {
        let angle = std::f64::consts::FRAC_PI_4;
        let visits: Vec<Visit> = Traversal::ray((0.0, 0.0), (angle.sin(), angle.cos()), 3.0)
            .unwrap()
            .collect();
        assert_eq!(cells(&visits), vec![(0, 0), (1, 1), (2, 2)]);
        assert!(visits[1].is_corner());
        assert_eq!(visits[1].sides(), [(1, 0), (0, 1)]);
        assert!((visits[1].entry - std::f64::consts::SQRT_2 / 2.0).abs() < 1e-12);
        // All four diagonals.
        for k in [1, 3, 5, 7] {
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            let v: Vec<Visit> = Traversal::ray((5.0, 5.0), (a.sin(), a.cos()), 2.2)
                .unwrap()
                .collect();
            assert_eq!(v.len(), 3, "bearing {k} pi/4");
            assert!(v[1].is_corner() && v[2].is_corner());
        }
    }

    #[test]
    fn slope_one_third_from_a_centre_hits_a_corner() {
        // From (0, 0) towards (1, 3): crosses the corner (0.5, 1.5).
        let visits = segment_cells((0.0, 0.0), (1.0, 3.0)).unwrap();
        assert_eq!(cells(&visits), vec![(0, 0), (0, 1), (1, 2), (1, 3)]);
        assert!(visits[2].is_corner());
    }

    #[test]
    fn general_segment_is_a_4_connected_supercover() {
        let visits = segment_cells((0.2, 0.1), (2.7, 4.4)).unwrap();
        assert_eq!(visits.first().map(|v| (v.row, v.col)), Some((0, 0)));
        assert_eq!(visits.last().map(|v| (v.row, v.col)), Some((3, 4)));
        for pair in visits.windows(2) {
            assert_eq!(
                (pair[1].row - pair[0].row).abs() + (pair[1].col - pair[0].col).abs(),
                1
            );
            assert!(pair[1].entry > pair[0].entry);
        }
    }

    #[test]
    fn zero_length_segment_is_its_cell() {
        assert_eq!(
            cells(&segment_cells((1.4, -0.6), (1.4, -0.6)).unwrap()),
            vec![(1, -1)]
        );
        // Cells are half-open: 0.5 belongs to cell 1.
        assert_eq!(cell_of(0.5, -0.5), (1, 0));
    }

    #[test]
    fn motion_corner_rule_needs_both_sides_free() {
        // 3 x 3, moving from (0, 0) to (2, 2) through corners.
        let mut grid = vec![0i8; 9];
        let go =
            |g: &[i8]| segment_free(g, 3, 3, Traversal::segment((0.0, 0.0), (2.0, 2.0)).unwrap());
        assert!(go(&grid));
        grid[1] = 1; // (0, 1): one side occupied
        assert!(!go(&grid));
        grid[1] = -1; // unknown is not free either
        assert!(!go(&grid));
        grid[1] = 0;
        grid[4] = 1; // the diagonal cell itself
        assert!(!go(&grid));
        // Leaving the grid blocks.
        assert!(!segment_free(
            &[0; 9],
            3,
            3,
            Traversal::segment((0.0, 0.0), (0.0, 2.6)).unwrap()
        ));
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(Traversal::ray((f64::NAN, 0.0), (1.0, 0.0), 1.0).is_err());
        assert!(Traversal::ray((0.0, 0.0), (0.0, 0.0), 1.0).is_err());
        assert!(Traversal::ray((0.0, 0.0), (1.0, 0.0), -1.0).is_err());
        assert!(Traversal::ray((0.0, 0.0), (1.0, 0.0), f64::NAN).is_err());
        assert!(Traversal::segment((0.0, 0.0), (f64::INFINITY, 0.0)).is_err());
        assert_eq!(
            Traversal::ray((0.0, 0.0), (1.0, 0.0), f64::INFINITY)
                .unwrap()
                .take(10)
                .count(),
            10
        );
    }
}
