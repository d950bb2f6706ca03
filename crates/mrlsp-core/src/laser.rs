//! 2-D laser scanner: which cells robots observe, merged into the team's shared map.
//!
//! The sensor sits at the centre of the robot's cell. Beam `k` of `N` has bearing
//! `2 pi k / N` (radians from `+col` towards `+row`). A beam visits the cells of its ray
//! ([`crate::raycast::Traversal`]) in order while the distance from the sensor to where
//! the ray enters the cell is at most `range_cells`:
//!
//! * a cell outside the grid ends the beam;
//! * a cell entered through a corner whose two side cells are both occupied ends the
//!   beam, and both side cells are observed occupied (the corner rule for light);
//! * otherwise the cell is observed: free cells are observed free; the first occupied
//!   cell is observed occupied and ends the beam.
//!
//! Because the sensor is always at a cell centre, every beam is the same list of cell
//! offsets wherever the robot stands. [`Laser::new`] computes the lists once and merges
//! them into a prefix tree of offsets, so that a scan visits every distinct prefix once
//! and skips a whole subtree below an occupied cell.
//!
//! Merging into the team map: occupied wins over free wins over unknown, that is
//! `known = max(known, observed)` with the values -1, 0, 1.

use crate::error::CoreError;
use crate::grid::Shape;
use crate::raycast::Traversal;

/// Longest supported range [cells]; offsets are stored in 16 bits.
pub const MAX_RANGE_CELLS: f64 = 4096.0;
/// Most beams per scan.
pub const MAX_BEAMS: usize = 1 << 16;
/// Bound on `num_beams * range_cells`, the size of the beam lists before merging.
const MAX_BEAM_CELLS: f64 = (1u64 << 25) as f64;

/// A node of the flattened prefix tree, stored in depth-first order in 8 bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Node {
    d_row: i16,
    d_col: i16,
    /// Bits 0-28: index one past the node's subtree, where the scan goes when it stops
    /// descending. Bit 31: the beam entered this cell through a corner; bits 30 and
    /// 29: it stepped up (-1) rather than down in rows, and left in columns.
    end_and_flags: u32,
}

const CORNER: u32 = 1 << 31;
const UP: u32 = 1 << 30;
const LEFT: u32 = 1 << 29;
const END: u32 = LEFT - 1;

impl Node {
    fn new(offset: (i16, i16), parent: (i16, i16)) -> Self {
        let corner = offset.0 != parent.0 && offset.1 != parent.1;
        let mut flags = 0;
        if corner {
            flags |= CORNER;
            flags |= if offset.0 < parent.0 { UP } else { 0 };
            flags |= if offset.1 < parent.1 { LEFT } else { 0 };
        }
        Node {
            d_row: offset.0,
            d_col: offset.1,
            end_and_flags: flags,
        }
    }

    #[inline]
    fn end(&self) -> usize {
        (self.end_and_flags & END) as usize
    }

    #[inline]
    fn is_corner(&self) -> bool {
        self.end_and_flags & CORNER != 0
    }

    /// The row and column steps into a corner cell, each -1 or 1.
    #[inline]
    fn corner_steps(&self) -> (isize, isize) {
        let up = (self.end_and_flags & UP != 0) as isize;
        let left = (self.end_and_flags & LEFT != 0) as isize;
        (1 - 2 * up, 1 - 2 * left)
    }
}

/// A laser scanner with `num_beams` beams over 360 degrees and a range in cells.
///
/// The beams are precomputed, so build one `Laser` and reuse it for every scan.
#[derive(Debug, Clone)]
pub struct Laser {
    num_beams: usize,
    range_cells: f64,
    nodes: Vec<Node>,
    /// Largest `|d_row|` or `|d_col|` of any node.
    reach: usize,
}

impl Laser {
    /// A laser with `num_beams` beams (bearing `2 pi k / num_beams` for beam `k`) that
    /// see up to `range_cells` cells away.
    pub fn new(num_beams: usize, range_cells: f64) -> Result<Self, CoreError> {
        if num_beams == 0 || num_beams > MAX_BEAMS {
            return Err(CoreError::invalid(
                "num_beams",
                format!("must be in [1, {MAX_BEAMS}], got {num_beams}"),
            ));
        }
        if !(0.0..=MAX_RANGE_CELLS).contains(&range_cells) {
            return Err(CoreError::invalid(
                "range_cells",
                format!("must be a finite number in [0, {MAX_RANGE_CELLS}], got {range_cells}"),
            ));
        }
        if num_beams as f64 * (range_cells + 1.0) > MAX_BEAM_CELLS {
            return Err(CoreError::invalid(
                "range_cells",
                format!("{num_beams} beams of {range_cells} cells are too many (num_beams * range_cells must stay below {MAX_BEAM_CELLS})"),
            ));
        }
        // Build the tree with child lists; a cell has at most three children in practice.
        let mut offsets: Vec<(i16, i16)> = vec![(0, 0)];
        let mut parents: Vec<u32> = vec![0];
        let mut children: Vec<Vec<u32>> = vec![Vec::new()];
        for k in 0..num_beams {
            let bearing = std::f64::consts::TAU * k as f64 / num_beams as f64;
            let mut node = 0u32;
            for visit in
                Traversal::unchecked((0.0, 0.0), (bearing.sin(), bearing.cos()), range_cells)
                    .skip(1)
            {
                let offset = (visit.row as i16, visit.col as i16);
                let existing = children[node as usize]
                    .iter()
                    .copied()
                    .find(|&c| offsets[c as usize] == offset);
                node = match existing {
                    Some(child) => child,
                    None => {
                        let child = offsets.len() as u32;
                        offsets.push(offset);
                        parents.push(node);
                        children.push(Vec::new());
                        children[node as usize].push(child);
                        child
                    }
                };
            }
        }
        // Flatten in depth-first order, children in insertion (bearing) order.
        let mut nodes: Vec<Node> = Vec::with_capacity(offsets.len());
        let mut stack: Vec<(u32, bool)> = vec![(0, false)];
        let mut position = vec![0usize; offsets.len()];
        while let Some((id, finished)) = stack.pop() {
            let id = id as usize;
            if finished {
                let end = nodes.len() as u32;
                nodes[position[id]].end_and_flags |= end;
                continue;
            }
            position[id] = nodes.len();
            nodes.push(Node::new(offsets[id], offsets[parents[id] as usize]));
            stack.push((id as u32, true));
            stack.extend(children[id].iter().rev().map(|&c| (c, false)));
        }
        let reach = nodes
            .iter()
            .map(|n| n.d_row.unsigned_abs().max(n.d_col.unsigned_abs()) as usize)
            .max()
            .unwrap_or(0);
        Ok(Laser {
            num_beams,
            range_cells,
            nodes,
            reach,
        })
    }

    /// Number of beams.
    pub fn num_beams(&self) -> usize {
        self.num_beams
    }

    /// Range [cells].
    pub fn range_cells(&self) -> f64 {
        self.range_cells
    }

    /// Number of distinct beam prefixes a scan may visit (nodes of the prefix tree).
    pub fn num_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Cell offsets `(d_row, d_col)` of beam `k`, in order from the sensor's own cell,
    /// as far as the range reaches in an empty, unbounded grid.
    pub fn beam_offsets(&self, k: usize) -> Result<Vec<(isize, isize)>, CoreError> {
        if k >= self.num_beams {
            return Err(CoreError::out_of_bounds(
                "k",
                format!("beam {k} of {} does not exist", self.num_beams),
            ));
        }
        let bearing = std::f64::consts::TAU * k as f64 / self.num_beams as f64;
        Ok(
            Traversal::unchecked((0.0, 0.0), (bearing.sin(), bearing.cos()), self.range_cells)
                .map(|v| (v.row, v.col))
                .collect(),
        )
    }

    /// Merge what a robot in `cell` observes in the true map `occupancy` into `known`.
    ///
    /// Inputs are trusted (see [`Laser::scan`] for the checked version): `occupancy`
    /// and `known` have `shape.len()` cells and `cell` lies inside the grid.
    fn merge_one(&self, occupancy: &[i8], known: &mut [i8], shape: Shape, cell: (usize, usize)) {
        // Far enough from the edges, no beam can leave the grid: skip the bounds checks.
        let reach = self.reach;
        let inside = cell.0 >= reach
            && cell.1 >= reach
            && cell.0 + reach < shape.rows
            && cell.1 + reach < shape.cols;
        if inside {
            self.walk::<false>(occupancy, known, shape, cell);
        } else {
            self.walk::<true>(occupancy, known, shape, cell);
        }
    }

    /// The tree walk of [`Laser::merge_one`], with or without grid bounds checks.
    #[inline]
    fn walk<const CHECK_BOUNDS: bool>(
        &self,
        occupancy: &[i8],
        known: &mut [i8],
        shape: Shape,
        cell: (usize, usize),
    ) {
        let (rows, cols) = (shape.rows as isize, shape.cols as isize);
        let (row, col) = (cell.0 as isize, cell.1 as isize);
        let centre = row * cols + col;
        let nodes = &self.nodes[..];
        let mut i = 0;
        while i < nodes.len() {
            let node = nodes[i];
            let (d_row, d_col) = (node.d_row as isize, node.d_col as isize);
            if CHECK_BOUNDS {
                let (r, c) = (row + d_row, col + d_col);
                if r < 0 || c < 0 || r >= rows || c >= cols {
                    i = node.end();
                    continue;
                }
            }
            let index = centre + d_row * cols + d_col;
            if node.is_corner() {
                // Side cells (r, c - step_c) and (r - step_r, c).
                let (step_r, step_c) = node.corner_steps();
                let side_a = (index - step_c) as usize;
                let side_b = (index - step_r * cols) as usize;
                if occupancy[side_a] != 0 && occupancy[side_b] != 0 {
                    known[side_a] = 1;
                    known[side_b] = 1;
                    i = node.end();
                    continue;
                }
            }
            let index = index as usize;
            if occupancy[index] != 0 {
                known[index] = 1;
                i = node.end();
            } else {
                known[index] = known[index].max(0);
                i += 1;
            }
        }
    }

    /// Merge into `known` (in place) what robots at `cells` observe in `occupancy`.
    ///
    /// `occupancy` is the true map (values 0 free and 1 occupied) and `known` a map of
    /// -1 unknown, 0 free and 1 occupied, both of `shape`.
    pub fn scan_into(
        &self,
        occupancy: &[i8],
        known: &mut [i8],
        shape: Shape,
        cells: &[(usize, usize)],
    ) -> Result<(), CoreError> {
        check_grid("occupancy", occupancy, shape, 0)?;
        check_grid("known", known, shape, -1)?;
        for &(row, col) in cells {
            if row >= shape.rows || col >= shape.cols {
                return Err(CoreError::out_of_bounds(
                    "cells",
                    format!(
                        "cell ({row}, {col}) is outside the {} x {} grid",
                        shape.rows, shape.cols
                    ),
                ));
            }
        }
        for &cell in cells {
            self.merge_one(occupancy, known, shape, cell);
        }
        Ok(())
    }

    /// A fresh map: `known` merged with what robots at `cells` observe in `occupancy`.
    pub fn scan(
        &self,
        occupancy: &[i8],
        known: &[i8],
        shape: Shape,
        cells: &[(usize, usize)],
    ) -> Result<Vec<i8>, CoreError> {
        let mut out = known.to_vec();
        self.scan_into(occupancy, &mut out, shape, cells)?;
        Ok(out)
    }
}

/// Check that `grid` has `shape.len()` cells, each in `[lowest, 1]`.
fn check_grid(name: &'static str, grid: &[i8], shape: Shape, lowest: i8) -> Result<(), CoreError> {
    if grid.len() != shape.len() {
        return Err(CoreError::invalid(
            name,
            format!(
                "has {} cells but the grid is {} x {} = {}",
                grid.len(),
                shape.rows,
                shape.cols,
                shape.len()
            ),
        ));
    }
    // Shift the allowed values to 0..=1 or 0..=2 and take the unsigned maximum: one
    // pass that vectorises.
    let top = grid
        .iter()
        .map(|&v| v.wrapping_sub(lowest) as u8)
        .max()
        .unwrap_or(0);
    if top > (1 - lowest) as u8 {
        let allowed = if lowest < 0 {
            "-1 (unknown), 0 (free) and 1 (occupied)"
        } else {
            "0 (free) and 1 (occupied)"
        };
        return Err(CoreError::invalid(
            name,
            format!("must hold only {allowed}"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Per-beam reference: walk each beam's offsets with the rules, no tree.
    fn per_beam(laser: &Laser, occupancy: &[i8], shape: Shape, cell: (usize, usize)) -> Vec<i8> {
        let mut out = vec![-1i8; shape.len()];
        let inside = |r: isize, c: isize| {
            r >= 0 && c >= 0 && r < shape.rows as isize && c < shape.cols as isize
        };
        let index = |r: isize, c: isize| r as usize * shape.cols + c as usize;
        for k in 0..laser.num_beams() {
            let bearing = std::f64::consts::TAU * k as f64 / laser.num_beams() as f64;
            let start = (cell.0 as f64, cell.1 as f64);
            for v in
                Traversal::ray(start, (bearing.sin(), bearing.cos()), laser.range_cells()).unwrap()
            {
                if !inside(v.row, v.col) {
                    break;
                }
                if v.is_corner() {
                    let [a, b] = v.sides();
                    if occupancy[index(a.0, a.1)] == 1 && occupancy[index(b.0, b.1)] == 1 {
                        out[index(a.0, a.1)] = 1;
                        out[index(b.0, b.1)] = 1;
                        break;
                    }
                }
                let i = index(v.row, v.col);
                out[i] = out[i].max(occupancy[i]);
                if occupancy[i] == 1 {
                    break;
                }
            }
        }
        out
    }

    /// A deterministic pseudo-random grid (xorshift) with the given fraction occupied.
    fn random_grid(shape: Shape, seed: u64, occupied_per_mille: u64) -> Vec<i8> {
        let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        (0..shape.len())
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                i8::from(state % 1000 < occupied_per_mille)
            })
            .collect()
    }

    #[test]
    fn tree_scan_equals_per_beam_walk() {
        for (beams, range) in [(1, 5.0), (7, 3.3), (64, 10.0), (360, 12.5), (1024, 24.0)] {
            let laser = Laser::new(beams, range).unwrap();
            for seed in 0..4 {
                let shape = Shape::new(31, 27);
                let occ = random_grid(shape, seed, 150);
                let cell = ((seed as usize * 7) % 31, (seed as usize * 11) % 27);
                let tree = laser
                    .scan(&occ, &vec![-1; shape.len()], shape, &[cell])
                    .unwrap();
                assert_eq!(
                    tree,
                    per_beam(&laser, &occ, shape, cell),
                    "beams {beams} range {range} seed {seed}"
                );
            }
        }
    }

    #[test]
    fn open_grid_reveals_a_disc() {
        let shape = Shape::new(61, 61);
        let laser = Laser::new(1024, 20.0).unwrap();
        let seen = laser
            .scan(
                &vec![0; shape.len()],
                &vec![-1; shape.len()],
                shape,
                &[(30, 30)],
            )
            .unwrap();
        for r in 0..61 {
            for c in 0..61 {
                let (dr, dc) = (r as f64 - 30.0, c as f64 - 30.0);
                let d = dr.hypot(dc);
                // Cells well inside are seen, cells whose nearest point is beyond range are not.
                if d <= 19.0 {
                    assert_eq!(seen[shape.index(r, c)], 0, "({r}, {c})");
                }
                if d - std::f64::consts::FRAC_1_SQRT_2 > 20.0 {
                    assert_eq!(seen[shape.index(r, c)], -1, "({r}, {c})");
                }
            }
        }
    }

    #[test]
    fn merge_is_max_and_corner_rule_blocks_light() {
        let shape = Shape::new(3, 3);
        // Diagonal wall: light from (0, 0) cannot pass the corner between (0, 1) and (1, 0).
        let occ = vec![0, 1, 0, 1, 0, 0, 0, 0, 0];
        let laser = Laser::new(8, 5.0).unwrap();
        let seen = laser.scan(&occ, &[-1; 9], shape, &[(0, 0)]).unwrap();
        assert_eq!(seen, vec![0, 1, -1, 1, -1, -1, -1, -1, -1]);
        // Occupied wins over free wins over unknown.
        let known = vec![1, 0, -1, -1, -1, -1, -1, -1, 1];
        let merged = laser.scan(&occ, &known, shape, &[(0, 0)]).unwrap();
        assert_eq!(merged, vec![1, 1, -1, 1, -1, -1, -1, -1, 1]);
    }

    #[test]
    fn bad_inputs_are_errors_not_panics() {
        assert!(Laser::new(0, 5.0).is_err());
        assert!(Laser::new(8, -1.0).is_err());
        assert!(Laser::new(8, f64::NAN).is_err());
        assert!(Laser::new(8, f64::INFINITY).is_err());
        assert!(Laser::new(MAX_BEAMS, MAX_RANGE_CELLS).is_err());
        let laser = Laser::new(8, 2.0).unwrap();
        let shape = Shape::new(2, 2);
        assert!(matches!(
            laser.scan(&[0; 4], &[-1; 4], shape, &[(2, 0)]),
            Err(CoreError::OutOfBounds { name: "cells", .. })
        ));
        assert!(matches!(
            laser.scan(&[0; 3], &[-1; 4], shape, &[]),
            Err(CoreError::InvalidArgument {
                name: "occupancy",
                ..
            })
        ));
        assert!(matches!(
            laser.scan(&[0, 0, 0, -1], &[-1; 4], shape, &[]),
            Err(CoreError::InvalidArgument {
                name: "occupancy",
                ..
            })
        ));
        assert!(matches!(
            laser.scan(&[0; 4], &[-1, 2, 0, 0], shape, &[]),
            Err(CoreError::InvalidArgument { name: "known", .. })
        ));
        assert!(laser.beam_offsets(8).is_err());
        assert_eq!(laser.beam_offsets(0).unwrap(), vec![(0, 0), (0, 1), (0, 2)]);
    }
}
