//! Holonomic motion: `num_headings` straight moves of `step_cells` plus "stay".
//!
//! Action `a < num_headings` moves by `step_cells` in direction `2 pi a / num_headings`
//! (radians from `+col` towards `+row`, so `(d_row, d_col) = (sin, cos)`); action
//! `num_headings` stays. A move is blocked, and the robot stays put having travelled 0,
//! unless every cell of the segment from the start to the end position is inside the
//! grid and free (value 0), with the motion corner rule of [`crate::raycast`]: a corner
//! crossing needs both side cells free. Robots do not collide with each other.

use crate::error::CoreError;
use crate::grid::Shape;
use crate::raycast::{cell_of, segment_free, Traversal};

/// Most headings supported.
pub const MAX_HEADINGS: usize = 1 << 16;

/// Where a step of the team left the robots.
#[derive(Debug, Clone, PartialEq)]
pub struct StepOutcome {
    /// New `(row, col)` of each robot [cells].
    pub positions: Vec<(f64, f64)>,
    /// Distance each robot travelled [cells]: `step_cells` for a move, 0 for "stay" or
    /// a blocked move.
    pub travelled_cells: Vec<f64>,
}

/// The move set: `num_headings` directions of `step_cells` each, plus "stay".
#[derive(Debug, Clone, PartialEq)]
pub struct Moves {
    step_cells: f64,
    /// Unit direction `(sin, cos)` of each heading.
    directions: Vec<(f64, f64)>,
}

impl Moves {
    /// The move set of `num_headings` headings and steps of `step_cells` cells.
    pub fn new(step_cells: f64, num_headings: usize) -> Result<Self, CoreError> {
        if !(step_cells.is_finite() && step_cells > 0.0) {
            return Err(CoreError::invalid(
                "step_cells",
                format!("must be a positive finite number, got {step_cells}"),
            ));
        }
        if num_headings == 0 || num_headings > MAX_HEADINGS {
            return Err(CoreError::invalid(
                "num_headings",
                format!("must be in [1, {MAX_HEADINGS}], got {num_headings}"),
            ));
        }
        let directions = (0..num_headings)
            .map(|a| {
                let heading = std::f64::consts::TAU * a as f64 / num_headings as f64;
                (heading.sin(), heading.cos())
            })
            .collect();
        Ok(Moves {
            step_cells,
            directions,
        })
    }

    /// Number of headings; the stay action is `num_headings()`.
    pub fn num_headings(&self) -> usize {
        self.directions.len()
    }

    /// Number of actions, `num_headings() + 1`.
    pub fn num_actions(&self) -> usize {
        self.directions.len() + 1
    }

    /// Where action `action` leads from `position` if it is not blocked.
    fn target(&self, position: (f64, f64), action: usize) -> (f64, f64) {
        let (dr, dc) = self.directions[action];
        (
            position.0 + self.step_cells * dr,
            position.1 + self.step_cells * dc,
        )
    }

    /// Whether `action` from the checked `position` keeps to free cells of `grid`.
    fn allowed(&self, grid: &[i8], shape: Shape, position: (f64, f64), action: usize) -> bool {
        if action == self.num_headings() {
            return true;
        }
        // The same segment as `segment_clear(position, target)`, so masks and moves agree.
        let end = self.target(position, action);
        Traversal::segment(position, end)
            .is_ok_and(|segment| segment_free(grid, shape.rows, shape.cols, segment))
    }

    /// Apply one action per robot on `grid` (value 0 free, anything else blocks).
    ///
    /// `actions` has one entry per position, each in `[0, num_headings()]`.
    pub fn step(
        &self,
        grid: &[i8],
        shape: Shape,
        positions: &[(f64, f64)],
        actions: &[i64],
    ) -> Result<StepOutcome, CoreError> {
        check_grid(grid, shape)?;
        check_positions(positions, shape)?;
        if actions.len() != positions.len() {
            return Err(CoreError::invalid(
                "actions",
                format!(
                    "has {} entries but there are {} positions",
                    actions.len(),
                    positions.len()
                ),
            ));
        }
        let stay = self.num_headings();
        let mut moved = Vec::with_capacity(positions.len());
        let mut travelled = Vec::with_capacity(positions.len());
        for (&position, &action) in positions.iter().zip(actions) {
            let action = usize::try_from(action)
                .ok()
                .filter(|&a| a <= stay)
                .ok_or_else(|| {
                    CoreError::invalid(
                        "actions",
                        format!("must be in [0, {stay}] ({stay} = stay), got {action}"),
                    )
                })?;
            if action != stay && self.allowed(grid, shape, position, action) {
                moved.push(self.target(position, action));
                travelled.push(self.step_cells);
            } else {
                moved.push(position);
                travelled.push(0.0);
            }
        }
        Ok(StepOutcome {
            positions: moved,
            travelled_cells: travelled,
        })
    }

    /// Row-major `[positions.len(), num_actions()]` masks: 1 where the action keeps to
    /// free cells of `grid` (typically the known map), and always 1 for "stay".
    pub fn masks(
        &self,
        grid: &[i8],
        shape: Shape,
        positions: &[(f64, f64)],
    ) -> Result<Vec<i8>, CoreError> {
        check_grid(grid, shape)?;
        check_positions(positions, shape)?;
        let mut out = Vec::with_capacity(positions.len() * self.num_actions());
        for &position in positions {
            out.extend(
                (0..self.num_actions()).map(|a| i8::from(self.allowed(grid, shape, position, a))),
            );
        }
        Ok(out)
    }
}

/// Whether every cell of the segment from `start` to `end` is inside `grid` and free,
/// with the motion corner rule.
pub fn segment_clear(
    grid: &[i8],
    shape: Shape,
    start: (f64, f64),
    end: (f64, f64),
) -> Result<bool, CoreError> {
    check_grid(grid, shape)?;
    Ok(segment_free(
        grid,
        shape.rows,
        shape.cols,
        Traversal::segment(start, end)?,
    ))
}

fn check_grid(grid: &[i8], shape: Shape) -> Result<(), CoreError> {
    if grid.len() != shape.len() {
        return Err(CoreError::invalid(
            "grid",
            format!(
                "has {} cells but the grid is {} x {} = {}",
                grid.len(),
                shape.rows,
                shape.cols,
                shape.len()
            ),
        ));
    }
    Ok(())
}

/// Check that every position is finite and inside the grid.
pub(crate) fn check_positions(positions: &[(f64, f64)], shape: Shape) -> Result<(), CoreError> {
    for &(row, col) in positions {
        if !(row.is_finite() && col.is_finite()) {
            return Err(CoreError::invalid(
                "positions",
                format!("must be finite, got ({row}, {col})"),
            ));
        }
        let (r, c) = cell_of(row, col);
        if r < 0 || c < 0 || r as usize >= shape.rows || c as usize >= shape.cols {
            return Err(CoreError::out_of_bounds(
                "positions",
                format!(
                    "({row}, {col}) lies outside the {} x {} grid",
                    shape.rows, shape.cols
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn open(shape: Shape) -> Vec<i8> {
        vec![0; shape.len()]
    }

    #[test]
    fn free_moves_go_step_cells_in_their_direction() {
        let shape = Shape::new(10, 10);
        let moves = Moves::new(1.8, 16).unwrap();
        let start = (5.0, 5.0);
        for a in 0..16 {
            let StepOutcome {
                positions: out,
                travelled_cells: travelled,
            } = moves.step(&open(shape), shape, &[start], &[a]).unwrap();
            let heading = std::f64::consts::TAU * a as f64 / 16.0;
            assert!((out[0].0 - (5.0 + 1.8 * heading.sin())).abs() < 1e-12);
            assert!((out[0].1 - (5.0 + 1.8 * heading.cos())).abs() < 1e-12);
            assert_eq!(travelled[0], 1.8);
        }
        let StepOutcome {
            positions: out,
            travelled_cells: travelled,
        } = moves.step(&open(shape), shape, &[start], &[16]).unwrap();
        assert_eq!((out[0], travelled[0]), (start, 0.0));
    }

    #[test]
    fn blocked_moves_stay_put() {
        let shape = Shape::new(5, 5);
        let mut grid = open(shape);
        grid[shape.index(2, 4)] = 1;
        let moves = Moves::new(1.8, 4).unwrap();
        // East from (2, 2) ends in (2, 4): blocked; south is fine; north leaves at row 0.2.
        let StepOutcome {
            positions: out,
            travelled_cells: travelled,
        } = moves
            .step(&grid, shape, &[(2.0, 2.0); 3], &[0, 1, 3])
            .unwrap();
        assert_eq!(out[0], (2.0, 2.0));
        assert_eq!(travelled, vec![0.0, 1.8, 1.8]);
        // North from row 1.0 would end at -0.8: outside the grid.
        let out = moves.step(&grid, shape, &[(1.0, 1.0)], &[3]).unwrap();
        assert_eq!(out.positions[0], (1.0, 1.0));
        let masks = moves
            .masks(&grid, shape, &[(2.0, 2.0), (1.0, 1.0)])
            .unwrap();
        assert_eq!(masks, vec![0, 1, 1, 1, 1, 1, 1, 0, 0, 1]);
    }

    #[test]
    fn diagonal_corner_needs_both_sides_free() {
        let shape = Shape::new(4, 4);
        let mut grid = open(shape);
        grid[shape.index(1, 2)] = 1;
        // From (1, 1) heading pi/4 by sqrt(2): through the corner between (1, 2) and (2, 1).
        let moves = Moves::new(std::f64::consts::SQRT_2, 8).unwrap();
        assert_eq!(
            moves
                .step(&grid, shape, &[(1.0, 1.0)], &[1])
                .unwrap()
                .travelled_cells,
            vec![0.0]
        );
        assert!(!segment_clear(&grid, shape, (1.0, 1.0), (2.0, 2.0)).unwrap());
        grid[shape.index(1, 2)] = 0;
        assert!(segment_clear(&grid, shape, (1.0, 1.0), (2.0, 2.0)).unwrap());
        assert_eq!(
            moves
                .step(&grid, shape, &[(1.0, 1.0)], &[1])
                .unwrap()
                .travelled_cells,
            vec![std::f64::consts::SQRT_2]
        );
    }

    #[test]
    fn bad_inputs_are_errors_not_panics() {
        let shape = Shape::new(3, 3);
        assert!(Moves::new(0.0, 16).is_err());
        assert!(Moves::new(f64::NAN, 16).is_err());
        assert!(Moves::new(1.0, 0).is_err());
        let moves = Moves::new(1.0, 4).unwrap();
        let grid = open(shape);
        assert!(matches!(
            moves.step(&grid, shape, &[(1.0, 1.0)], &[5]),
            Err(CoreError::InvalidArgument {
                name: "actions",
                ..
            })
        ));
        assert!(matches!(
            moves.step(&grid, shape, &[(1.0, 1.0)], &[-1]),
            Err(CoreError::InvalidArgument {
                name: "actions",
                ..
            })
        ));
        assert!(matches!(
            moves.step(&grid, shape, &[(1.0, 1.0)], &[]),
            Err(CoreError::InvalidArgument {
                name: "actions",
                ..
            })
        ));
        assert!(matches!(
            moves.step(&grid, shape, &[(f64::NAN, 1.0)], &[0]),
            Err(CoreError::InvalidArgument {
                name: "positions",
                ..
            })
        ));
        assert!(matches!(
            moves.step(&grid, shape, &[(2.6, 1.0)], &[0]),
            Err(CoreError::OutOfBounds {
                name: "positions",
                ..
            })
        ));
        assert!(matches!(
            moves.masks(&grid[..4], shape, &[]),
            Err(CoreError::InvalidArgument { name: "grid", .. })
        ));
        assert!(segment_clear(&grid, shape, (0.0, 0.0), (f64::NAN, 0.0)).is_err());
    }
}
