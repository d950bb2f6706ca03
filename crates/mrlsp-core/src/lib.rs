//! Pure-Rust core of mrlsp-env.
//!
//! Nothing here knows about Python: every function takes plain slices and sizes and
//! returns a `Result` with a typed [`CoreError`], never a panic on bad input.
//!
//! Conventions: grids are row-major `[row, col]` slices of length `rows * cols`;
//! distances are path lengths in cells on the 8-connected grid (side step 1,
//! diagonal step `sqrt(2)`), `f64::INFINITY` where unreachable.

pub mod camera;
pub mod error;
pub mod frontier;
pub mod grid;
pub mod laser;
pub mod lsp;
pub mod motion;
pub mod mrlsp;
pub mod raycast;

pub use error::CoreError;
pub use grid::Shape;
