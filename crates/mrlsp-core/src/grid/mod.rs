//! Grid toolkit: distance fields, shortest paths, obstacle inflation, connected components.

mod distance;
mod masks;
mod shrinking;

#[cfg(test)]
mod tests;

pub use distance::{distance_field, shortest_path, DistanceWorkspace};
pub use masks::{connected_components, inflate};
pub use shrinking::{ShrinkingField, Update};

use crate::error::CoreError;

/// Cost of a diagonal step [cells].
pub const DIAGONAL_COST: f64 = std::f64::consts::SQRT_2;

/// Side and diagonal neighbour offsets `(d_row, d_col, step cost)`, in a fixed order
/// so that every tie is broken the same way on every run.
const NEIGHBOURS_8: [(isize, isize, f64); 8] = [
    (-1, 0, 1.0),
    (0, -1, 1.0),
    (0, 1, 1.0),
    (1, 0, 1.0),
    (-1, -1, DIAGONAL_COST),
    (-1, 1, DIAGONAL_COST),
    (1, -1, DIAGONAL_COST),
    (1, 1, DIAGONAL_COST),
];

/// Check that `sources` holds at least one cell, all inside `shape`.
pub(crate) fn check_sources(shape: Shape, sources: &[(usize, usize)]) -> Result<(), CoreError> {
    if sources.is_empty() {
        return Err(CoreError::invalid(
            "sources",
            "needs at least one (row, col) cell",
        ));
    }
    for &(row, col) in sources {
        shape.check_cell("sources", row, col)?;
    }
    Ok(())
}

/// Size of a row-major grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shape {
    pub rows: usize,
    pub cols: usize,
}

impl Shape {
    /// A shape of `rows x cols` cells.
    pub fn new(rows: usize, cols: usize) -> Self {
        Shape { rows, cols }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.rows * self.cols
    }

    /// Whether the grid has no cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Row-major index of `(row, col)`.
    #[inline]
    pub fn index(&self, row: usize, col: usize) -> usize {
        row * self.cols + col
    }

    /// The neighbour of `(row, col)` at offset `(d_row, d_col)`, if it lies inside the grid.
    #[inline]
    fn offset(&self, row: usize, col: usize, d_row: isize, d_col: isize) -> Option<(usize, usize)> {
        let r = row.checked_add_signed(d_row)?;
        let c = col.checked_add_signed(d_col)?;
        (r < self.rows && c < self.cols).then_some((r, c))
    }

    /// The 8-neighbours `(row, col, step cost)` of `(row, col)` inside the grid, in
    /// [`NEIGHBOURS_8`] order.
    pub(crate) fn neighbours(
        self,
        row: usize,
        col: usize,
    ) -> impl Iterator<Item = (usize, usize, f64)> {
        NEIGHBOURS_8
            .iter()
            .filter_map(move |&(d_row, d_col, step)| {
                self.offset(row, col, d_row, d_col)
                    .map(|(r, c)| (r, c, step))
            })
    }

    fn check_len(&self, name: &'static str, len: usize) -> Result<(), CoreError> {
        if len != self.len() {
            return Err(CoreError::invalid(
                name,
                format!(
                    "has {len} cells but the grid is {} x {} = {}",
                    self.rows,
                    self.cols,
                    self.len()
                ),
            ));
        }
        Ok(())
    }

    fn check_cell(&self, name: &'static str, row: usize, col: usize) -> Result<(), CoreError> {
        if row >= self.rows || col >= self.cols {
            return Err(CoreError::out_of_bounds(
                name,
                format!(
                    "cell ({row}, {col}) is outside the {} x {} grid",
                    self.rows, self.cols
                ),
            ));
        }
        Ok(())
    }
}
