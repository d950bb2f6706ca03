//! A distance field kept between calls while its traversable cells only go away.
//!
//! The planners' goal field (from the goal through unknown space to the frontier
//! points) is searched again every step, although between two steps only the cells the
//! robots have just seen leave it. [`ShrinkingField`] keeps the search itself: the cells
//! it has settled, each with its parent (the cell whose step set its distance), and the
//! open list of cells reached but not settled. [`ShrinkingField::distances_at`] goes on
//! with Dijkstra's algorithm only until the cells asked for are settled, as a stopped
//! search does; [`ShrinkingField::update`] takes away the cells that left, forgets the
//! cells whose parent chain ran through them and reaches them again from their settled
//! neighbours.
//!
//! The distances are bit for bit those of a fresh search ([`super::distance_field`]).
//! A fresh search's distance at a cell is the smallest, over all 8-connected paths
//! from a source, of the path's steps added up in order in floating point (adding a
//! step is monotone and cells settle in order of distance). Taking cells away removes
//! paths, so no distance falls; a settled cell whose parent chain is intact keeps a
//! path of its distance, so its distance is unchanged; every other cell reached is
//! reached again from settled cells only, so the open list again holds, for each cell,
//! the best step from a settled neighbour, and settling in order of distance from there
//! gives the smallest sum over the paths that are left.
//!
//! Two shortcuts keep single steps cheap and change no result: a forgetting of more
//! than [`FORGET_LIMIT`] cells and half the settled ones starts over instead (cells
//! seen near the source take most of the field with them), and a cell asked for that
//! lies in a pocket of at most [`POCKET_LIMIT`] open cells with none of them reached is
//! given up at once (no path enters it), where the search would otherwise settle all
//! it can reach.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::{check_sources, Shape, DIAGONAL_COST};
use crate::error::CoreError;

/// No parent: a source, or a cell not reached.
const NONE: u32 = u32::MAX;

/// A forgetting of more than this many cells and more than half the settled ones starts
/// the search over instead: when the cells just seen lie near a source, most of the
/// field hangs below them, and walking all of it costs more than searching afresh to the
/// few cells asked for (results are the same either way).
pub const FORGET_LIMIT: usize = 8192;

/// A cell asked for and not reached is given up (infinite) when the open cells around it
/// number at most this many and none of them is reached: a pocket no path enters.
pub const POCKET_LIMIT: usize = 4096;

/// How [`ShrinkingField::update`] changed the field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Update {
    /// Started again (the first call, other sources or shape, or cells that became
    /// traversable).
    Full,
    /// The cells that left took `forgotten` reached cells with them (their own
    /// included); those are reached again from their settled neighbours.
    Partial { forgotten: usize },
    /// Nothing changed.
    Unchanged,
}

/// An open-list entry: the smallest distance first, then the lowest cell index.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry(f64, u32);

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// A stopped Dijkstra search from fixed sources, kept between calls, over cells that
/// only stop being traversable.
///
/// Paths are those of [`super::distance_field`]: 8-connected, side step 1, diagonal
/// `sqrt(2)`, leaving the sources whether or not they are traversable.
#[derive(Debug, Default)]
pub struct ShrinkingField {
    shape: Option<Shape>,
    /// Framed flat indices of the sources, sorted.
    sources: Vec<u32>,
    /// Traversable cells (1, else 0), framed by one ring of blocked cells.
    open: Vec<u8>,
    /// Distance of each framed cell: final where settled, the best step from a settled
    /// neighbour where reached, infinite elsewhere.
    dist: Vec<f64>,
    /// Framed index of each reached cell's parent, or [`NONE`].
    parent: Vec<u32>,
    settled: Vec<bool>,
    /// The open list: a heap for the entries of a restart or a forgetting (whose order
    /// is arbitrary), and one FIFO per step cost for the search's own steps, which
    /// arrive in order of distance (as in [`super::DistanceWorkspace`]); the smallest
    /// of the heap's top and the FIFOs' heads is the next to settle.
    heap: BinaryHeap<Entry>,
    fifos: [Vec<Entry>; 2],
    heads: [usize; 2],
    /// Cells settled now.
    settled_cells: usize,
    /// The forgetting limit (see [`FORGET_LIMIT`]).
    forget_limit: usize,
    /// Scratch: cells being forgotten, per cell the last query that asked for it and the
    /// last pocket look that saw it.
    seen: Vec<u32>,
    looks: u32,
    invalid: Vec<bool>,
    asked: Vec<u32>,
    queries: u32,
    stack: Vec<u32>,
    touched: Vec<u32>,
}

impl ShrinkingField {
    /// An empty field; the first [`update`](Self::update) starts the search.
    pub fn new() -> Self {
        Self {
            forget_limit: FORGET_LIMIT,
            ..Self::default()
        }
    }

    /// Make this the field of `traversable` (one byte per cell, non-zero: open) from
    /// `sources`, keeping what is still valid of the search so far.
    ///
    /// # Errors
    /// `traversable` does not have one byte per cell of `shape`, no source is given, or
    /// a source lies outside the grid. The field is then left as it was.
    pub fn update(
        &mut self,
        traversable: &[u8],
        shape: Shape,
        sources: &[(usize, usize)],
    ) -> Result<Update, CoreError> {
        shape.check_len("traversable", traversable.len())?;
        check_sources(shape, sources)?;
        let width = shape.cols + 2;
        if (shape.rows + 2) * width >= NONE as usize {
            return Err(CoreError::invalid(
                "traversable",
                "has too many cells (at most about 4e9)",
            ));
        }
        let framed = |row: usize, col: usize| ((row + 1) * width + col + 1) as u32;
        let mut wanted: Vec<u32> = sources.iter().map(|&(r, c)| framed(r, c)).collect();
        wanted.sort_unstable();
        wanted.dedup();
        let mut grew = false;
        let mut removed = Vec::new();
        let same_grid = self.shape == Some(shape) && self.sources == wanted;
        if same_grid {
            for row in 0..shape.rows {
                let src = &traversable[row * shape.cols..(row + 1) * shape.cols];
                let base = (row + 1) * width + 1;
                let kept = &self.open[base..base + shape.cols];
                if src == kept {
                    continue; // the usual row: unchanged (compared as bytes, fast)
                }
                for (col, (&value, &before)) in src.iter().zip(kept).enumerate() {
                    let (now, before) = (value != 0, before != 0);
                    if now && !before {
                        grew = true;
                        break;
                    } else if before && !now {
                        removed.push((base + col) as u32);
                    }
                }
                if grew {
                    break;
                }
            }
        }
        if !same_grid || grew {
            self.restart(traversable, shape, wanted);
            return Ok(Update::Full);
        }
        if removed.is_empty() {
            return Ok(Update::Unchanged);
        }
        for &cell in &removed {
            self.open[cell as usize] = 0;
        }
        match self.forget(width, &removed) {
            Some(forgotten) => Ok(Update::Partial { forgotten }),
            None => {
                self.restart(traversable, shape, wanted);
                Ok(Update::Full)
            }
        }
    }

    /// The distances at `cells` [cells], infinite where no path reaches: the search goes
    /// on until each of them is settled (or nothing is left to settle).
    ///
    /// # Errors
    /// No field yet ([`update`](Self::update) first), or a cell lies outside it.
    pub fn distances_at(&mut self, cells: &[(usize, usize)]) -> Result<Vec<f64>, CoreError> {
        let shape = self.shape.ok_or_else(|| {
            CoreError::invalid("field", "has not been computed yet (call update first)")
        })?;
        for &(row, col) in cells {
            shape.check_cell("cells", row, col)?;
        }
        let width = shape.cols + 2;
        let flat: Vec<usize> = cells
            .iter()
            .map(|&(row, col)| (row + 1) * width + col + 1)
            .collect();
        if self.queries == u32::MAX {
            self.asked.iter_mut().for_each(|v| *v = 0);
            self.queries = 0;
        }
        self.queries += 1;
        let stamp = self.queries;
        let offsets = Self::offsets(width);
        self.settle_sources(&offsets);
        let mut waiting = 0usize;
        for &cell in &flat {
            // A cell that is neither open nor a source is never reached (as in a fresh
            // search, its infinity is final from the start); nor is one walled into a
            // small pocket that no reached cell borders.
            let reachable =
                self.open[cell] != 0 || self.sources.binary_search(&(cell as u32)).is_ok();
            if reachable
                && !self.settled[cell]
                && self.asked[cell] != stamp
                && !(self.dist[cell].is_infinite() && self.in_pocket(cell, &offsets))
            {
                self.asked[cell] = stamp;
                waiting += 1;
            }
        }
        while waiting > 0 {
            let Some(Entry(d, cell)) = self.pop() else {
                break;
            };
            if self.settle(d, cell, &offsets) && self.asked[cell as usize] == stamp {
                waiting -= 1;
            }
        }
        Ok(flat
            .iter()
            .map(|&cell| {
                if self.settled[cell] {
                    self.dist[cell]
                } else {
                    f64::INFINITY
                }
            })
            .collect())
    }

    /// Settle the sources first (distance 0, so they lead the open list), so that
    /// every cell a path can enter by has been reached before pockets are judged.
    fn settle_sources(&mut self, offsets: &[(isize, f64, usize); 8]) {
        while self.sources.iter().any(|&s| !self.settled[s as usize]) {
            let Some(Entry(d, cell)) = self.pop() else {
                return;
            };
            self.settle(d, cell, offsets);
        }
    }

    /// Whether the 8-connected open cells around `start` number at most
    /// [`POCKET_LIMIT`] and none of them is reached: with the sources settled, every
    /// cell next to a settled cell is reached, so no path enters such a pocket.
    fn in_pocket(&mut self, start: usize, offsets: &[(isize, f64, usize); 8]) -> bool {
        if self.looks == u32::MAX {
            self.seen.iter_mut().for_each(|v| *v = 0);
            self.looks = 0;
        }
        self.looks += 1;
        let look = self.looks;
        self.stack.clear();
        self.stack.push(start as u32);
        self.seen[start] = look;
        let mut count = 0;
        while let Some(cell) = self.stack.pop() {
            let cell = cell as usize;
            count += 1;
            if self.dist[cell].is_finite() || count > POCKET_LIMIT {
                return false;
            }
            for &(offset, _, _) in offsets {
                let next = (cell as isize + offset) as usize;
                if self.open[next] != 0 && self.seen[next] != look {
                    self.seen[next] = look;
                    self.stack.push(next as u32);
                }
            }
        }
        true
    }

    /// Settle `cell` at distance `d` (taken off the open list) and reach its neighbours.
    fn settle(&mut self, d: f64, cell: u32, offsets: &[(isize, f64, usize); 8]) -> bool {
        let index = cell as usize;
        if self.settled[index] || d != self.dist[index] {
            return false; // stale
        }
        self.settled[index] = true;
        self.settled_cells += 1;
        for &(offset, cost, fifo) in offsets {
            let next = (index as isize + offset) as usize;
            if self.open[next] == 0 || self.settled[next] {
                continue;
            }
            let candidate = d + cost;
            if candidate < self.dist[next] {
                self.dist[next] = candidate;
                self.parent[next] = cell;
                self.fifos[fifo].push(Entry(candidate, next as u32));
            }
        }
        true
    }

    /// The smallest entry of the open list, taken off it.
    fn pop(&mut self) -> Option<Entry> {
        let head = |k: usize| {
            self.fifos[k]
                .get(self.heads[k])
                .map_or(f64::INFINITY, |e| e.0)
        };
        let (side, diagonal) = (head(0), head(1));
        let top = self.heap.peek().map_or(f64::INFINITY, |e| e.0);
        if top <= side && top <= diagonal {
            return self.heap.pop();
        }
        let k = usize::from(diagonal < side);
        let entry = self.fifos[k].get(self.heads[k]).copied();
        self.heads[k] += 1;
        entry
    }

    /// The side and diagonal neighbour offsets of a framed grid of `width` columns,
    /// with the step cost and the FIFO that takes the step.
    fn offsets(width: usize) -> [(isize, f64, usize); 8] {
        let w = width as isize;
        [
            (-w, 1.0, 0),
            (-1, 1.0, 0),
            (1, 1.0, 0),
            (w, 1.0, 0),
            (-w - 1, DIAGONAL_COST, 1),
            (-w + 1, DIAGONAL_COST, 1),
            (w - 1, DIAGONAL_COST, 1),
            (w + 1, DIAGONAL_COST, 1),
        ]
    }

    /// Move what is left in the FIFOs into the heap: entries that arrive out of order
    /// (a forgetting's) would break the FIFOs' order.
    fn flush_fifos(&mut self) {
        for k in 0..2 {
            let start = self.heads[k];
            self.heap.extend(self.fifos[k].drain(..).skip(start));
            self.heads[k] = 0;
        }
    }

    fn restart(&mut self, traversable: &[u8], shape: Shape, sources: Vec<u32>) {
        let width = shape.cols + 2;
        let framed_len = (shape.rows + 2) * width;
        self.shape = Some(shape);
        self.open.clear();
        self.open.resize(framed_len, 0);
        for row in 0..shape.rows {
            let src = &traversable[row * shape.cols..(row + 1) * shape.cols];
            let dst = &mut self.open[(row + 1) * width + 1..(row + 1) * width + 1 + shape.cols];
            for (d, &s) in dst.iter_mut().zip(src) {
                *d = u8::from(s != 0);
            }
        }
        self.dist.clear();
        self.dist.resize(framed_len, f64::INFINITY);
        self.parent.clear();
        self.parent.resize(framed_len, NONE);
        self.settled.clear();
        self.settled.resize(framed_len, false);
        self.settled_cells = 0;
        self.invalid.clear();
        self.invalid.resize(framed_len, false);
        self.asked.clear();
        self.asked.resize(framed_len, 0);
        self.queries = 0;
        self.seen.clear();
        self.seen.resize(framed_len, 0);
        self.looks = 0;
        self.heap.clear();
        for k in 0..2 {
            self.fifos[k].clear();
            self.heads[k] = 0;
        }
        for &source in &sources {
            self.dist[source as usize] = 0.0;
            self.heap.push(Entry(0.0, source));
        }
        self.sources = sources;
    }

    /// Forget the reached cells whose parent chain runs through a `removed` cell and
    /// reach them again from their settled neighbours; returns how many were forgotten,
    /// or `None` past the forgetting limit (the caller then starts over).
    fn forget(&mut self, width: usize, removed: &[u32]) -> Option<usize> {
        let offsets = Self::offsets(width);
        self.flush_fifos();
        self.stack.clear();
        self.touched.clear();
        for &cell in removed {
            // A source keeps distance 0 (paths leave it whatever it holds).
            if self.sources.binary_search(&cell).is_err() && !self.invalid[cell as usize] {
                self.invalid[cell as usize] = true;
                self.stack.push(cell);
            }
        }
        let limit = self.forget_limit.max(self.settled_cells / 2);
        while let Some(cell) = self.stack.pop() {
            self.touched.push(cell);
            if self.touched.len() > limit {
                return None;
            }
            for &(offset, _, _) in &offsets {
                let next = (cell as isize + offset) as usize;
                if self.parent[next] == cell && !self.invalid[next] {
                    self.invalid[next] = true;
                    self.stack.push(next as u32);
                }
            }
        }
        for &cell in &self.touched {
            let cell = cell as usize;
            self.dist[cell] = f64::INFINITY;
            self.parent[cell] = NONE;
            if self.settled[cell] {
                self.settled[cell] = false;
                self.settled_cells -= 1;
            }
        }
        for &cell in &self.touched {
            let cell = cell as usize;
            if self.open[cell] == 0 {
                continue;
            }
            let (mut best, mut from) = (f64::INFINITY, NONE);
            for &(offset, cost, _) in &offsets {
                let next = (cell as isize - offset) as usize;
                if !self.settled[next] {
                    continue;
                }
                let candidate = self.dist[next] + cost;
                if candidate < best {
                    best = candidate;
                    from = next as u32;
                }
            }
            if best.is_finite() {
                self.dist[cell] = best;
                self.parent[cell] = from;
                self.heap.push(Entry(best, cell as u32));
            }
        }
        for &cell in &self.touched {
            self.invalid[cell as usize] = false;
        }
        Some(self.touched.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::distance_field;

    /// xorshift64: a deterministic stream for the random grids.
    struct Stream(u64);

    impl Stream {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }

        fn below(&mut self, n: usize) -> usize {
            (self.next() % n as u64) as usize
        }
    }

    fn all_cells(shape: Shape) -> Vec<(usize, usize)> {
        (0..shape.rows)
            .flat_map(|row| (0..shape.cols).map(move |col| (row, col)))
            .collect()
    }

    fn field(field: &mut ShrinkingField, shape: Shape) -> Vec<f64> {
        field.distances_at(&all_cells(shape)).unwrap()
    }

    fn assert_same_bits(a: &[f64], b: &[f64], context: &str) {
        assert_eq!(a.len(), b.len());
        for (k, (x, y)) in a.iter().zip(b).enumerate() {
            assert_eq!(x.to_bits(), y.to_bits(), "{context}: cell {k}: {x} vs {y}");
        }
    }

    #[test]
    fn a_hand_worked_corridor_is_searched_again_past_the_cell_that_left() {
        // One row of five open cells, the source at the left end: 0 1 2 3 4. Closing the
        // middle cell cuts off the right end, which becomes unreachable; the left stays.
        let shape = Shape::new(1, 5);
        let mut f = ShrinkingField::new();
        assert_eq!(f.update(&[1; 5], shape, &[(0, 0)]).unwrap(), Update::Full);
        assert_eq!(field(&mut f, shape), vec![0.0, 1.0, 2.0, 3.0, 4.0]);
        let cut = [1, 1, 0, 1, 1];
        assert_eq!(
            f.update(&cut, shape, &[(0, 0)]).unwrap(),
            Update::Partial { forgotten: 3 }
        );
        let inf = f64::INFINITY;
        assert_eq!(field(&mut f, shape), vec![0.0, 1.0, inf, inf, inf]);
        assert_eq!(f.update(&cut, shape, &[(0, 0)]).unwrap(), Update::Unchanged);
        // In two rows the right end is reached around the closed cell instead: (0, 3)
        // by a diagonal from (1, 2), which is 1 + sqrt(2) from the source.
        let shape = Shape::new(2, 5);
        let mut open = vec![1u8; 10];
        f.update(&open, shape, &[(0, 0)]).unwrap();
        open[2] = 0;
        f.update(&open, shape, &[(0, 0)]).unwrap();
        assert_eq!(
            f.distances_at(&[(0, 3)]).unwrap(),
            vec![1.0 + DIAGONAL_COST + DIAGONAL_COST]
        );
        assert_same_bits(
            &field(&mut f, shape),
            &distance_field(&open, shape, &[(0, 0)]).unwrap(),
            "two rows",
        );
    }

    #[test]
    fn every_update_equals_a_fresh_search_bit_for_bit() {
        let mut stream = Stream(0x9e37_79b9_7f4a_7c15);
        let mut restarts = 0;
        for case in 0..80 {
            // Half the cases forget without a limit; half start over past half the
            // settled cells, as large fields do.
            let limited = case % 2 == 1;
            let shape = Shape::new(5 + stream.below(40), 5 + stream.below(40));
            let blocked = 10 + stream.below(50); // percent of cells closed at the start
            let mut open: Vec<u8> = (0..shape.len())
                .map(|_| u8::from(stream.below(100) >= blocked))
                .collect();
            let sources: Vec<(usize, usize)> = (0..1 + stream.below(2))
                .map(|_| (stream.below(shape.rows), stream.below(shape.cols)))
                .collect();
            let mut f = ShrinkingField::new();
            f.forget_limit = if limited { 0 } else { usize::MAX };
            f.update(&open, shape, &sources).unwrap();
            for step in 0..25 {
                // Close a random blob of cells (a source among them, sometimes); now and
                // then open some again, which needs a full search.
                let (row, col) = (stream.below(shape.rows), stream.below(shape.cols));
                let radius = stream.below(4);
                for r in row.saturating_sub(radius)..(row + radius + 1).min(shape.rows) {
                    for c in col.saturating_sub(radius)..(col + radius + 1).min(shape.cols) {
                        if stream.below(3) > 0 {
                            open[shape.index(r, c)] = 0;
                        }
                    }
                }
                let reopen = step % 9 == 8;
                if reopen {
                    let k = stream.below(shape.len());
                    open[k] = 1;
                }
                let kind = f.update(&open, shape, &sources).unwrap();
                let fresh = distance_field(&open, shape, &sources).unwrap();
                // Mostly a few cells, so that the search stays stopped between calls;
                // now and then every cell.
                let cells: Vec<(usize, usize)> = if step % 6 == 5 {
                    all_cells(shape)
                } else {
                    (0..1 + stream.below(4))
                        .map(|_| (stream.below(shape.rows), stream.below(shape.cols)))
                        .collect()
                };
                let want: Vec<f64> = cells
                    .iter()
                    .map(|&(r, c)| fresh[shape.index(r, c)])
                    .collect();
                assert_same_bits(
                    &f.distances_at(&cells).unwrap(),
                    &want,
                    &format!("case {case} step {step}"),
                );
                if !reopen && !limited {
                    assert!(
                        !matches!(kind, Update::Full),
                        "case {case} step {step}: {kind:?}"
                    );
                }
                restarts += usize::from(limited && !reopen && kind == Update::Full);
            }
        }
        assert!(restarts > 20, "{restarts} restarts past the limit");
    }

    #[test]
    fn a_cell_walled_into_a_pocket_is_given_up_without_searching_everything() {
        // A 200 x 200 open grid, the source in one corner, and a 3 x 3 pocket walled in
        // near the other: the pocket's cell is unreachable (infinite, as a fresh search
        // says), and the search stops at once rather than settling the 40,000 cells.
        let shape = Shape::new(200, 200);
        let open = crate::grid::tests::walled_pocket(shape, 150);
        let mut f = ShrinkingField::new();
        f.update(&open, shape, &[(0, 0)]).unwrap();
        let got = f.distances_at(&[(152, 152), (3, 4)]).unwrap();
        let fresh = distance_field(&open, shape, &[(0, 0)]).unwrap();
        assert_eq!(got[0], f64::INFINITY);
        assert_eq!(got[1].to_bits(), fresh[shape.index(3, 4)].to_bits());
        assert!(f.settled_cells < 100, "{} cells settled", f.settled_cells);
        // A pocket larger than POCKET_LIMIT is searched to the end instead (still right).
        let shape = Shape::new(100, 100);
        let mut open = vec![1u8; shape.len()];
        for k in 0..100 {
            open[shape.index(k, 30)] = 0; // a wall cuts off 69 columns: 6,900 cells
        }
        let mut f = ShrinkingField::new();
        f.update(&open, shape, &[(0, 0)]).unwrap();
        assert_eq!(f.distances_at(&[(50, 80)]).unwrap(), vec![f64::INFINITY]);
        assert_eq!(f.settled_cells, 30 * 100);
    }

    #[test]
    fn a_forgetting_past_the_limit_starts_over() {
        // A corridor of 9000 cells from a source at its left end, all settled: closing
        // cell 8990 forgets the last 10 cells; closing the second cell would forget
        // nearly all, past FORGET_LIMIT, so it starts over, and the result is still the
        // fresh field's.
        let shape = Shape::new(1, 9000);
        let mut open = vec![1u8; 9000];
        let mut f = ShrinkingField::new();
        f.update(&open, shape, &[(0, 0)]).unwrap();
        assert_eq!(f.distances_at(&[(0, 8999)]).unwrap(), vec![8999.0]);
        open[8990] = 0;
        assert_eq!(
            f.update(&open, shape, &[(0, 0)]).unwrap(),
            Update::Partial { forgotten: 10 }
        );
        open[1] = 0;
        assert_eq!(f.update(&open, shape, &[(0, 0)]).unwrap(), Update::Full);
        let inf = f64::INFINITY;
        assert_eq!(
            f.distances_at(&[(0, 0), (0, 2), (0, 8999)]).unwrap(),
            vec![0.0, inf, inf]
        );
    }

    #[test]
    fn new_sources_or_shape_search_everything_and_bad_input_changes_nothing() {
        let shape = Shape::new(3, 4);
        let open = vec![1u8; 12];
        let mut f = ShrinkingField::new();
        assert!(f.distances_at(&[(0, 0)]).is_err());
        assert!(f.update(&open, shape, &[]).is_err());
        assert!(f.update(&open, shape, &[(3, 0)]).is_err());
        assert!(f.update(&open[..11], shape, &[(0, 0)]).is_err());
        assert_eq!(f.update(&open, shape, &[(0, 0)]).unwrap(), Update::Full);
        assert_eq!(f.update(&open, shape, &[(2, 3)]).unwrap(), Update::Full);
        assert_eq!(f.distances_at(&[(2, 3)]).unwrap(), vec![0.0]);
        let before = field(&mut f, shape);
        assert!(f.update(&open, Shape::new(4, 3), &[(5, 0)]).is_err());
        assert_eq!(
            field(&mut f, shape),
            before,
            "a refused update leaves the field as it was"
        );
        assert!(f.distances_at(&[(3, 0)]).is_err());
        assert_eq!(
            f.update(&open, Shape::new(4, 3), &[(0, 0)]).unwrap(),
            Update::Full
        );
        // Any non-zero byte is open: 7s for 1s is no change, a 0 for a 7 is one.
        let shape = Shape::new(4, 3);
        let sevens = vec![7u8; 12];
        assert_eq!(
            f.update(&sevens, shape, &[(0, 0)]).unwrap(),
            Update::Unchanged
        );
        let mut fewer = sevens.clone();
        fewer[11] = 0;
        assert_eq!(
            f.update(&fewer, shape, &[(0, 0)]).unwrap(),
            Update::Partial { forgotten: 1 }
        );
        assert_eq!(f.update(&sevens, shape, &[(0, 0)]).unwrap(), Update::Full);
        // Closing a source keeps it at 0; paths still leave it.
        let mut closed = vec![1u8; 12];
        closed[0] = 0;
        f.update(&closed, Shape::new(4, 3), &[(0, 0)]).unwrap();
        assert_eq!(f.distances_at(&[(0, 0), (0, 1)]).unwrap(), vec![0.0, 1.0]);
    }
}
