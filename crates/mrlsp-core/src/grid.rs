//! Grid toolkit: distance fields, shortest paths, obstacle inflation, connected components.

use std::collections::VecDeque;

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

/// FIFO queue of `(distance, framed index, index)` entries with a read position.
#[derive(Debug, Default)]
struct Fifo {
    entries: Vec<(f64, u32, u32)>,
    head: usize,
}

impl Fifo {
    fn clear(&mut self) {
        self.entries.clear();
        self.head = 0;
    }

    #[inline]
    fn peek(&self) -> f64 {
        self.entries.get(self.head).map_or(f64::INFINITY, |e| e.0)
    }
}

/// Reusable memory for [`DistanceWorkspace::distance_field_into`].
///
/// A distance field on an office-sized grid needs a few megabytes of scratch space;
/// keeping it between calls saves the page faults of fresh allocations, which cost as
/// much as the search itself. The workspace holds no state that affects results.
#[derive(Debug, Default)]
pub struct DistanceWorkspace {
    open: Vec<bool>,
    queues: [Fifo; 3],
    pocket: PocketSearch,
}

/// Scratch memory of [`PocketSearch::closed`].
#[derive(Debug, Default)]
struct PocketSearch {
    /// Per cell, the number of the last search that visited it (0: none).
    seen: Vec<u32>,
    searches: u32,
    queue: Vec<usize>,
}

impl PocketSearch {
    /// Make room for `count` searches on a grid of `shape`; returns the number of the
    /// last search before them (those after it are new).
    fn start(&mut self, shape: Shape, count: usize) -> u32 {
        if self.seen.len() != shape.len() || self.searches as usize + count >= u32::MAX as usize {
            self.seen.clear();
            self.seen.resize(shape.len(), 0);
            self.searches = 0;
        }
        self.searches
    }

    /// Whether the 8-connected component of traversable cells around `start` has at
    /// most [`POCKET_LIMIT`] cells, none of them reached by the search (`out` finite).
    /// Once the sources are expanded, such a component holds no source and no cell
    /// next to one, so no path enters it. Call [`start`](Self::start) first.
    fn closed(&mut self, traversable: &[u8], shape: Shape, start: usize, out: &[f64]) -> bool {
        self.searches += 1;
        let stamp = self.searches;
        self.queue.clear();
        self.queue.push(start);
        self.seen[start] = stamp;
        let mut head = 0;
        while let Some(&index) = self.queue.get(head) {
            head += 1;
            if out[index].is_finite() || self.queue.len() > POCKET_LIMIT {
                return false;
            }
            let (row, col) = (index / shape.cols, index % shape.cols);
            for (r, c, _) in shape.neighbours(row, col) {
                let next = shape.index(r, c);
                if traversable[next] != 0 && self.seen[next] != stamp {
                    self.seen[next] = stamp;
                    self.queue.push(next);
                }
            }
        }
        true
    }
}

/// A target's component is searched for a way in only up to this many cells.
const POCKET_LIMIT: usize = 4096;
/// Pockets are looked for only in searches that have settled this many cells.
const POCKET_TRIGGER: usize = 4 * POCKET_LIMIT;

impl DistanceWorkspace {
    /// An empty workspace; it grows to the largest grid it is used on.
    pub fn new() -> Self {
        Self::default()
    }

    /// [`distance_field`] written into `out` (length `rows * cols`), which it overwrites.
    ///
    /// This is Dijkstra's algorithm with the priority queue replaced by one FIFO queue
    /// per step cost (1 and `sqrt(2)`, plus one for the sources): cells leave the search
    /// in order of distance, so each queue receives non-decreasing keys and the smallest
    /// head of the queues is the global minimum. That makes it exact and linear in the
    /// number of cells.
    pub fn distance_field_into(
        &mut self,
        traversable: &[u8],
        shape: Shape,
        sources: &[(usize, usize)],
        out: &mut [f64],
    ) -> Result<(), CoreError> {
        self.search(traversable, shape, sources, None, out)
    }

    /// The distances at `targets` only, written into `out`: the same search as
    /// [`distance_field_into`](Self::distance_field_into), stopped as soon as every
    /// target's distance is final.
    ///
    /// `out[t]` is exact (bit for bit the full field's value) at every target `t`; other
    /// cells hold the full field's value, a larger tentative distance, or infinity.
    /// Cells settle in order of distance, so the search stops once the nearest
    /// unsettled distance reaches the largest target distance. Targets that are walls
    /// (neither traversable nor a source) are infinite without a search. Once the
    /// search has settled [`POCKET_TRIGGER`] cells with only unreached targets left,
    /// those in a closed pocket of at most [`POCKET_LIMIT`] traversable cells are
    /// dropped (infinite); any other unreachable target makes it search everything it
    /// can reach.
    pub fn distances_until_into(
        &mut self,
        traversable: &[u8],
        shape: Shape,
        sources: &[(usize, usize)],
        targets: &[(usize, usize)],
        out: &mut [f64],
    ) -> Result<(), CoreError> {
        for &(row, col) in targets {
            shape.check_cell("targets", row, col)?;
        }
        shape.check_len("traversable", traversable.len())?;
        // A wall target (neither traversable nor a source) is never reached: its infinity
        // is final from the start, and waiting for it would search all the sources reach.
        let flat: Vec<usize> = targets
            .iter()
            .filter(|&&cell| {
                traversable[shape.index(cell.0, cell.1)] != 0 || sources.contains(&cell)
            })
            .map(|&(row, col)| shape.index(row, col))
            .collect();
        self.search(traversable, shape, sources, Some(flat), out)
    }

    /// The search behind both entry points; `targets` (flat indices) stops it early.
    fn search(
        &mut self,
        traversable: &[u8],
        shape: Shape,
        sources: &[(usize, usize)],
        mut targets: Option<Vec<usize>>,
        out: &mut [f64],
    ) -> Result<(), CoreError> {
        shape.check_len("traversable", traversable.len())?;
        shape.check_len("out", out.len())?;
        if sources.is_empty() {
            return Err(CoreError::invalid(
                "sources",
                "needs at least one (row, col) cell",
            ));
        }
        for &(row, col) in sources {
            shape.check_cell("sources", row, col)?;
        }
        let width = shape.cols + 2;
        let framed_len = (shape.rows + 2) * width;
        if framed_len > u32::MAX as usize {
            return Err(CoreError::invalid(
                "traversable",
                "has too many cells (at most about 4e9)",
            ));
        }
        // Traversability is read from a copy framed by one ring of blocked cells, so that
        // no neighbour needs a bounds check; `out` is indexed without the frame.
        let open = &mut self.open;
        open.clear();
        open.resize(framed_len, false);
        for row in 0..shape.rows {
            let src = &traversable[row * shape.cols..(row + 1) * shape.cols];
            let dst = &mut open[(row + 1) * width + 1..(row + 1) * width + 1 + shape.cols];
            for (d, &s) in dst.iter_mut().zip(src) {
                *d = s != 0;
            }
        }
        let (w, c) = (width as isize, shape.cols as isize);
        let side = [(-w, -c), (-1, -1), (1, 1), (w, c)];
        let diagonal = [
            (-w - 1, -c - 1),
            (-w + 1, -c + 1),
            (w - 1, c - 1),
            (w + 1, c + 1),
        ];
        out.fill(f64::INFINITY);
        let queues = &mut self.queues;
        for queue in queues.iter_mut() {
            queue.clear();
        }
        for &(row, col) in sources {
            let index = shape.index(row, col);
            out[index] = 0.0;
            queues[0]
                .entries
                .push((0.0, ((row + 1) * width + col + 1) as u32, index as u32));
        }
        let mut next_check = 0.0;
        let mut pockets_checked = false;
        let mut popped = 0usize;
        loop {
            let (d0, d1, d2) = (queues[0].peek(), queues[1].peek(), queues[2].peek());
            let which = if d0 <= d1 && d0 <= d2 {
                0
            } else if d1 <= d2 {
                1
            } else {
                2
            };
            let queue = &mut queues[which];
            let Some(&(d, framed, index)) = queue.entries.get(queue.head) else {
                break;
            };
            // `d` is the smallest distance left in the queues, and a relaxation adds at
            // least 1, so a target at or below it can no longer improve.
            if let Some(targets) = targets.as_mut() {
                if d >= next_check {
                    let largest = targets.iter().map(|&t| out[t]).fold(0.0, f64::max);
                    if largest.is_infinite() && !pockets_checked && popped >= POCKET_TRIGGER {
                        // A long search (the sources long expanded), every target reached so
                        // far final and the rest not reached yet: drop those walled in a
                        // small pocket that no path enters (unseen space enclosed by seen
                        // space, say), once. Targets of one component share its verdict.
                        let reached = targets
                            .iter()
                            .map(|&t| out[t])
                            .filter(|v| v.is_finite())
                            .fold(0.0, f64::max);
                        if reached <= d {
                            pockets_checked = true;
                            let pocket = &mut self.pocket;
                            let mut verdicts: Vec<(u32, bool)> = Vec::new();
                            let first = pocket.start(shape, targets.len());
                            targets.retain(|&t| {
                                if out[t].is_finite() {
                                    return true;
                                }
                                let seen = pocket.seen[t];
                                if let Some(&(_, closed)) =
                                    verdicts.iter().find(|v| v.0 == seen && seen > first)
                                {
                                    return !closed;
                                }
                                let closed = pocket.closed(traversable, shape, t, out);
                                verdicts.push((pocket.searches, closed));
                                !closed
                            });
                            continue;
                        }
                    }
                    if largest <= d {
                        break;
                    }
                    // An unreached target (infinite) is checked again one cell further on.
                    next_check = if largest.is_finite() {
                        largest
                    } else {
                        d + 1.0
                    };
                }
            }
            queue.head += 1;
            let (framed, index) = (framed as usize, index as usize);
            if d > out[index] {
                continue;
            }
            popped += 1;
            for (steps, cost, target) in [(&side, 1.0, 1), (&diagonal, DIAGONAL_COST, 2)] {
                let candidate = d + cost;
                for &(framed_offset, offset) in steps {
                    let next_framed = (framed as isize + framed_offset) as usize;
                    if !open[next_framed] {
                        continue;
                    }
                    let next = (index as isize + offset) as usize;
                    if candidate < out[next] {
                        out[next] = candidate;
                        queues[target]
                            .entries
                            .push((candidate, next_framed as u32, next as u32));
                    }
                }
            }
        }
        Ok(())
    }
}

/// Exact 8-connected distance [cells] from the nearest source to every cell.
///
/// `traversable` holds one byte per cell (non-zero: a path may pass). Sources are at
/// distance 0 whether or not they are traversable; paths leave them into traversable
/// cells. A diagonal step needs only its two end cells traversable (as scikit-image's
/// `MCP_Geometric`). Unreachable cells are `f64::INFINITY`. To compute many fields,
/// reuse a [`DistanceWorkspace`].
pub fn distance_field(
    traversable: &[u8],
    shape: Shape,
    sources: &[(usize, usize)],
) -> Result<Vec<f64>, CoreError> {
    let mut out = vec![0.0; traversable.len()];
    DistanceWorkspace::new().distance_field_into(traversable, shape, sources, &mut out)?;
    Ok(out)
}

/// A shortest path that ends at `target`, read off a distance field by descent.
///
/// Returns the cells from a source (distance 0) to `target`, each 8-adjacent to the
/// next. From each cell the path steps to the neighbour that minimises
/// `dist[neighbour] + step`, the predecessor on a shortest path when `dist` is exact.
pub fn shortest_path(
    dist: &[f64],
    shape: Shape,
    target: (usize, usize),
) -> Result<Vec<(usize, usize)>, CoreError> {
    shape.check_len("distances", dist.len())?;
    shape.check_cell("target", target.0, target.1)?;
    if dist.iter().any(|d| d.is_nan() || *d < 0.0) {
        return Err(CoreError::invalid(
            "distances",
            "must hold non-negative numbers or inf, found NaN or a negative",
        ));
    }
    let (mut row, mut col) = target;
    if !dist[shape.index(row, col)].is_finite() {
        return Err(CoreError::invalid(
            "target",
            format!("cell ({row}, {col}) is unreachable (distance inf)"),
        ));
    }
    let mut path = vec![(row, col)];
    while dist[shape.index(row, col)] > 0.0 {
        let here = dist[shape.index(row, col)];
        let mut best: Option<(f64, usize, usize)> = None;
        for &(d_row, d_col, step) in &NEIGHBOURS_8 {
            let Some((r, c)) = shape.offset(row, col, d_row, d_col) else {
                continue;
            };
            let via = dist[shape.index(r, c)] + step;
            if best.map_or(true, |(b, _, _)| via < b) {
                best = Some((via, r, c));
            }
        }
        match best {
            Some((_, r, c)) if dist[shape.index(r, c)] < here && path.len() <= shape.len() => {
                row = r;
                col = c;
                path.push((row, col));
            }
            _ => {
                return Err(CoreError::invalid(
                    "distances",
                    format!(
                        "is not a distance field: no descent from ({row}, {col}) towards a source"
                    ),
                ))
            }
        }
    }
    path.reverse();
    Ok(path)
}

/// Grow the occupied cells by a disc of `radius_cells` (Euclidean between cell centres).
pub fn inflate(occupied: &[u8], shape: Shape, radius_cells: f64) -> Result<Vec<u8>, CoreError> {
    shape.check_len("occupied", occupied.len())?;
    if !radius_cells.is_finite() || radius_cells < 0.0 {
        return Err(CoreError::invalid(
            "radius_cells",
            format!("must be finite and >= 0, got {radius_cells}"),
        ));
    }
    let reach = radius_cells.floor() as isize;
    let limit = radius_cells * radius_cells;
    let mut disc = Vec::new();
    for d_row in -reach..=reach {
        for d_col in -reach..=reach {
            if ((d_row * d_row + d_col * d_col) as f64) <= limit {
                disc.push((d_row, d_col));
            }
        }
    }
    let mut out: Vec<u8> = occupied.iter().map(|&v| u8::from(v != 0)).collect();
    for row in 0..shape.rows {
        for col in 0..shape.cols {
            if occupied[shape.index(row, col)] == 0 {
                continue;
            }
            // The occupied cell nearest any free cell has a free side neighbour, so
            // stamping the disc around such boundary cells alone is exact.
            let boundary = NEIGHBOURS_8[..4].iter().any(|&(d_row, d_col, _)| {
                shape
                    .offset(row, col, d_row, d_col)
                    .is_some_and(|(r, c)| occupied[shape.index(r, c)] == 0)
            });
            if !boundary {
                continue;
            }
            for &(d_row, d_col) in &disc {
                if let Some((r, c)) = shape.offset(row, col, d_row, d_col) {
                    out[shape.index(r, c)] = 1;
                }
            }
        }
    }
    Ok(out)
}

/// Label the connected components of the non-zero cells.
///
/// Returns `(labels, count)`: 0 for zero cells, `1..=count` for components numbered in
/// the raster order of their first cell. `connectivity` is 4 or 8.
pub fn connected_components(
    mask: &[u8],
    shape: Shape,
    connectivity: u32,
) -> Result<(Vec<i32>, usize), CoreError> {
    shape.check_len("mask", mask.len())?;
    let neighbours = match connectivity {
        4 => &NEIGHBOURS_8[..4],
        8 => &NEIGHBOURS_8[..],
        other => {
            return Err(CoreError::invalid(
                "connectivity",
                format!("must be 4 or 8, got {other}"),
            ))
        }
    };
    if shape.len() > i32::MAX as usize {
        return Err(CoreError::invalid(
            "mask",
            "has too many cells for int32 labels",
        ));
    }
    let mut labels = vec![0i32; shape.len()];
    let mut count = 0usize;
    let mut queue = VecDeque::new();
    for start in 0..shape.len() {
        if mask[start] == 0 || labels[start] != 0 {
            continue;
        }
        count += 1;
        let label = count as i32;
        labels[start] = label;
        queue.push_back(start);
        while let Some(index) = queue.pop_front() {
            let (row, col) = (index / shape.cols, index % shape.cols);
            for &(d_row, d_col, _) in neighbours {
                let Some((r, c)) = shape.offset(row, col, d_row, d_col) else {
                    continue;
                };
                let next = shape.index(r, c);
                if mask[next] != 0 && labels[next] == 0 {
                    labels[next] = label;
                    queue.push_back(next);
                }
            }
        }
    }
    Ok((labels, count))
}

#[cfg(test)]
mod tests {
    use super::*;

    const EPS: f64 = 1e-12;

    fn grid(text: &str) -> (Vec<u8>, Shape) {
        let lines: Vec<&str> = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect();
        let shape = Shape::new(lines.len(), lines[0].len());
        let cells = lines
            .iter()
            .flat_map(|l| l.bytes().map(|b| u8::from(b == b'.')))
            .collect();
        (cells, shape)
    }

    #[test]
    fn open_grid_distances_are_octile() {
        let shape = Shape::new(5, 7);
        let free = vec![1u8; shape.len()];
        let dist = distance_field(&free, shape, &[(0, 0)]).unwrap();
        for row in 0..5 {
            for col in 0..7 {
                let (lo, hi) = (row.min(col) as f64, row.max(col) as f64);
                let octile = lo * DIAGONAL_COST + (hi - lo);
                assert!((dist[shape.index(row, col)] - octile).abs() < EPS);
            }
        }
    }

    #[test]
    fn wall_forces_detour_and_blocks() {
        // Hand-worked: from (0, 0) to (0, 4) around the wall in column 2 through (3, 2).
        let (cells, shape) = grid(
            "
            ..#..
            ..#..
            ..#..
            .....
            ",
        );
        let dist = distance_field(&cells, shape, &[(0, 0)]).unwrap();
        // Optimum: diagonal to (1, 1), down to (2, 1), diagonals to (3, 2) and (2, 3),
        // up to (1, 3), diagonal to (0, 4): four diagonals and two side steps.
        let expected = 4.0 * DIAGONAL_COST + 2.0;
        assert!((dist[shape.index(0, 4)] - expected).abs() < EPS);
        assert!(dist[shape.index(0, 2)].is_infinite());
    }

    #[test]
    fn unreachable_cells_are_infinite() {
        let (cells, shape) = grid(
            "
            .#.
            ##.
            ...
            ",
        );
        let dist = distance_field(&cells, shape, &[(0, 0)]).unwrap();
        assert_eq!(dist[shape.index(0, 0)], 0.0);
        assert!(dist[shape.index(2, 2)].is_infinite());
        assert!(dist[shape.index(0, 1)].is_infinite());
    }

    #[test]
    fn sources_need_not_be_traversable() {
        let (cells, shape) = grid("#..");
        let dist = distance_field(&cells, shape, &[(0, 0)]).unwrap();
        assert_eq!(dist, vec![0.0, 1.0, 2.0]);
    }

    #[test]
    fn many_sources_take_the_nearest() {
        let shape = Shape::new(1, 6);
        let dist = distance_field(&[1; 6], shape, &[(0, 0), (0, 5)]).unwrap();
        assert_eq!(dist, vec![0.0, 1.0, 2.0, 2.0, 1.0, 0.0]);
    }

    #[test]
    fn workspace_reuse_across_sizes_gives_fresh_results() {
        let mut ws = DistanceWorkspace::new();
        for (rows, cols, seed) in [(9usize, 13usize, 1u64), (3, 4, 2), (20, 7, 3), (9, 13, 4)] {
            let shape = Shape::new(rows, cols);
            // A small linear congruential generator: deterministic walls, no dependencies.
            let mut state = seed;
            let cells: Vec<u8> = (0..shape.len())
                .map(|_| {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    u8::from((state >> 33) % 4 != 0)
                })
                .collect();
            let mut out = vec![-7.0; shape.len()];
            ws.distance_field_into(&cells, shape, &[(0, 0), (rows - 1, cols - 1)], &mut out)
                .unwrap();
            let fresh = distance_field(&cells, shape, &[(0, 0), (rows - 1, cols - 1)]).unwrap();
            assert_eq!(out, fresh);
        }
    }

    #[test]
    fn stopping_at_targets_keeps_their_exact_distances() {
        // Random walls (a quarter of the cells), random sources and targets, some of them
        // walls or walled in: every target equals the full field bit for bit, and the
        // search really stops early (fewer final cells) when the targets are near.
        let mut ws = DistanceWorkspace::new();
        let mut state = 99u64;
        let mut next = |bound: u64| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) % bound
        };
        let mut stopped_early = 0;
        for trial in 0..200 {
            let shape = Shape::new(5 + next(40) as usize, 5 + next(40) as usize);
            let cells: Vec<u8> = (0..shape.len()).map(|_| u8::from(next(4) != 0)).collect();
            let mut cell = || {
                (
                    next(shape.rows as u64) as usize,
                    next(shape.cols as u64) as usize,
                )
            };
            let sources: Vec<_> = (0..1 + trial % 3).map(|_| cell()).collect();
            let targets: Vec<_> = (0..trial % 6).map(|_| cell()).collect();
            let full = distance_field(&cells, shape, &sources).unwrap();
            let mut out = vec![-7.0; shape.len()];
            ws.distances_until_into(&cells, shape, &sources, &targets, &mut out)
                .unwrap();
            for &(row, col) in &targets {
                let k = shape.index(row, col);
                assert_eq!(
                    out[k].to_bits(),
                    full[k].to_bits(),
                    "trial {trial} target {:?}",
                    (row, col)
                );
            }
            // Elsewhere: the full value, or a larger tentative one, or infinity.
            assert!(out.iter().zip(&full).all(|(o, f)| o >= f));
            stopped_early += usize::from(out != full);
        }
        assert!(
            stopped_early > 50,
            "the search stopped early in only {stopped_early} of 200 trials"
        );
        // Large grids with many walled-in pockets, where the pocket test runs.
        let mut dropped = 0;
        for trial in 0..40 {
            let shape = Shape::new(150 + next(100) as usize, 150 + next(100) as usize);
            let walls = 30 + next(15);
            let mut cells: Vec<u8> = (0..shape.len())
                .map(|_| u8::from(next(100) >= walls))
                .collect();
            let mut cell = || {
                (
                    next(shape.rows as u64 - 5) as usize,
                    next(shape.cols as u64 - 5) as usize,
                )
            };
            let sources: Vec<_> = (0..1 + trial % 3).map(|_| cell()).collect();
            let mut targets: Vec<_> = (0..1 + trial % 10).map(|_| cell()).collect();
            // Walled-in 3 x 3 pockets (sources drawn later may land inside one).
            for _ in 0..3 {
                let (row, col) = cell();
                for r in row..row + 5 {
                    for c in col..col + 5 {
                        let ring = r == row || r == row + 4 || c == col || c == col + 4;
                        cells[shape.index(r, c)] = u8::from(!ring);
                    }
                }
                targets.push((row + 2, col + 2));
            }
            let sources: Vec<_> = sources
                .into_iter()
                .chain((trial % 7 == 0).then(&mut cell))
                .collect();
            let full = distance_field(&cells, shape, &sources).unwrap();
            let mut out = vec![-7.0; shape.len()];
            ws.distances_until_into(&cells, shape, &sources, &targets, &mut out)
                .unwrap();
            for &(row, col) in &targets {
                let k = shape.index(row, col);
                assert_eq!(
                    out[k].to_bits(),
                    full[k].to_bits(),
                    "large trial {trial} target {:?}",
                    (row, col)
                );
            }
            // Unreachable traversable targets, yet a search that stopped early.
            let unreachable = targets.iter().any(|&(r, c)| {
                cells[shape.index(r, c)] != 0 && full[shape.index(r, c)].is_infinite()
            });
            let settled = |field: &[f64]| field.iter().filter(|v| v.is_finite()).count();
            dropped += usize::from(unreachable && settled(&out) < settled(&full));
        }
        assert!(
            dropped > 5,
            "pockets were skipped in only {dropped} of 40 trials"
        );
        // Bad targets are errors.
        let shape = Shape::new(2, 2);
        let mut out = vec![0.0; 4];
        assert!(ws
            .distances_until_into(&[1; 4], shape, &[(0, 0)], &[(2, 0)], &mut out)
            .is_err());
    }

    #[test]
    fn a_walled_in_target_does_not_make_the_search_exhaustive() {
        // 400 x 400 open cells; a 3 x 3 pocket walled in at the far corner; the source
        // and a near target at the other corner.
        let shape = Shape::new(400, 400);
        let mut cells = vec![1u8; shape.len()];
        for row in 390..395 {
            for col in 390..395 {
                let ring = row == 390 || row == 394 || col == 390 || col == 394;
                cells[shape.index(row, col)] = u8::from(!ring);
            }
        }
        let mut ws = DistanceWorkspace::new();
        let mut out = vec![0.0; shape.len()];
        let targets = [(3, 4), (392, 392), (394, 394)];
        ws.distances_until_into(&cells, shape, &[(0, 0)], &targets, &mut out)
            .unwrap();
        assert!((out[shape.index(3, 4)] - (3.0 * DIAGONAL_COST + 1.0)).abs() < EPS);
        assert!(
            out[shape.index(392, 392)].is_infinite() && out[shape.index(394, 394)].is_infinite()
        );
        // The search stopped after about POCKET_TRIGGER cells, far from the pocket.
        let searched = out.iter().filter(|v| v.is_finite()).count();
        assert!(searched < 2 * POCKET_TRIGGER, "{searched} cells searched");
        // A pocket with a way in (the source inside it) is searched as usual.
        ws.distances_until_into(&cells, shape, &[(391, 391)], &[(393, 393)], &mut out)
            .unwrap();
        assert!((out[shape.index(393, 393)] - 2.0 * DIAGONAL_COST).abs() < EPS);
    }

    #[test]
    fn path_follows_the_field() {
        let (cells, shape) = grid(
            "
            ..#..
            ..#..
            .....
            ",
        );
        let dist = distance_field(&cells, shape, &[(0, 0)]).unwrap();
        let path = shortest_path(&dist, shape, (0, 4)).unwrap();
        assert_eq!(path.first(), Some(&(0, 0)));
        assert_eq!(path.last(), Some(&(0, 4)));
        let mut length = 0.0;
        for pair in path.windows(2) {
            let (dr, dc) = (pair[0].0.abs_diff(pair[1].0), pair[0].1.abs_diff(pair[1].1));
            assert!(dr <= 1 && dc <= 1 && dr + dc > 0);
            assert_eq!(cells[shape.index(pair[1].0, pair[1].1)], 1);
            length += if dr + dc == 2 { DIAGONAL_COST } else { 1.0 };
        }
        assert!((length - dist[shape.index(0, 4)]).abs() < 1e-9);
    }

    #[test]
    fn bad_inputs_are_errors_not_panics() {
        let shape = Shape::new(2, 2);
        assert!(matches!(
            distance_field(&[1; 3], shape, &[(0, 0)]),
            Err(CoreError::InvalidArgument {
                name: "traversable",
                ..
            })
        ));
        assert!(matches!(
            distance_field(&[1; 4], shape, &[]),
            Err(CoreError::InvalidArgument {
                name: "sources",
                ..
            })
        ));
        assert!(matches!(
            distance_field(&[1; 4], shape, &[(2, 0)]),
            Err(CoreError::OutOfBounds {
                name: "sources",
                ..
            })
        ));
        let dist = vec![0.0, f64::INFINITY, 1.0, 2.0];
        assert!(shortest_path(&dist, shape, (0, 1)).is_err());
        assert!(shortest_path(&dist, shape, (5, 5)).is_err());
        assert!(shortest_path(&[0.0, f64::NAN, 1.0, 1.0], shape, (1, 1)).is_err());
        // A field with a local minimum that is not a source.
        assert!(shortest_path(&[5.0, 5.0, 5.0, 5.0], shape, (1, 1)).is_err());
        assert!(inflate(&[0; 4], shape, -1.0).is_err());
        assert!(inflate(&[0; 4], shape, f64::NAN).is_err());
        assert!(connected_components(&[0; 4], shape, 6).is_err());
        let empty = Shape::new(0, 0);
        assert!(distance_field(&[], empty, &[(0, 0)]).is_err());
    }

    #[test]
    fn inflation_is_a_disc() {
        let shape = Shape::new(7, 7);
        let mut occ = vec![0u8; shape.len()];
        occ[shape.index(3, 3)] = 1;
        let out = inflate(&occ, shape, 2.0).unwrap();
        for row in 0..7 {
            for col in 0..7 {
                let d2 = (row as f64 - 3.0).powi(2) + (col as f64 - 3.0).powi(2);
                assert_eq!(
                    out[shape.index(row, col)] == 1,
                    d2 <= 4.0,
                    "cell ({row}, {col})"
                );
            }
        }
        assert_eq!(inflate(&occ, shape, 0.0).unwrap(), occ);
    }

    #[test]
    fn components_in_raster_order() {
        let (cells, shape) = grid(
            "
            .#.
            #.#
            ...
            ",
        );
        let (labels4, n4) = connected_components(&cells, shape, 4).unwrap();
        assert_eq!(n4, 3);
        assert_eq!(labels4, vec![1, 0, 2, 0, 3, 0, 3, 3, 3]);
        let (labels8, n8) = connected_components(&cells, shape, 8).unwrap();
        assert_eq!(n8, 1);
        assert!(labels8
            .iter()
            .zip(&cells)
            .all(|(l, c)| (*l == 1) == (*c == 1)));
    }
}
