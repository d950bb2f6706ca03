//! Distance fields (Dijkstra's algorithm with FIFO queues) and shortest paths read off them.

use super::{check_sources, Shape, DIAGONAL_COST, NEIGHBOURS_8};
use crate::error::CoreError;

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
pub(super) const POCKET_TRIGGER: usize = 4 * POCKET_LIMIT;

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
        check_sources(shape, sources)?;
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
