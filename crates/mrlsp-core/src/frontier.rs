//! Frontiers (subgoals) of a partially known map and the distances the planners need.
//!
//! A known map holds one `i8` per cell: -1 unknown, 0 free, 1 occupied. A frontier
//! cell is an unknown cell with a free 8-neighbour; frontiers are the 8-connected
//! components of the frontier cells (DESIGN.md section 5, after Stein et al., CoRL 2018,
//! and Khanal and Stein, ICRA 2023).

use crate::error::CoreError;
use crate::grid::{connected_components, DistanceWorkspace, Shape, ShrinkingField, Update};

/// Cell value of the known map: not yet observed.
pub const UNKNOWN: i8 = -1;
/// Cell value of the known map: observed free.
pub const FREE: i8 = 0;
/// Cell value of the known map: observed occupied.
pub const OCCUPIED: i8 = 1;

/// One frontier: a connected set of frontier cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Frontier {
    /// Its cells `(row, col)` in raster order.
    pub cells: Vec<(usize, usize)>,
    /// Mean of its cells `(row, col)` [cells].
    pub centroid: (f64, f64),
    /// Its cell nearest the centroid (Euclidean; ties go to the first in raster order).
    pub point: (usize, usize),
}

/// Check that `known` has one cell per grid cell, each -1, 0 or 1.
pub fn check_known(known: &[i8], shape: Shape) -> Result<(), CoreError> {
    if known.len() != shape.len() {
        return Err(CoreError::invalid(
            "known",
            format!(
                "has {} cells but the grid is {} x {} = {}",
                known.len(),
                shape.rows,
                shape.cols,
                shape.len()
            ),
        ));
    }
    // One pass without early exit (it vectorises: about 10x faster on an office map);
    // the offending cell is looked for only when there is one.
    let bad = known
        .iter()
        .fold(0u8, |acc, &v| acc | u8::from((v as u8).wrapping_add(1) > 2));
    if bad == 0 {
        return Ok(());
    }
    if let Some(index) = known.iter().position(|v| !(UNKNOWN..=OCCUPIED).contains(v)) {
        let (row, col) = (index / shape.cols, index % shape.cols);
        return Err(CoreError::invalid(
            "known",
            format!(
                "cell ({row}, {col}) holds {}; cells must be -1 (unknown), 0 (free) or 1 (occupied)",
                known[index]
            ),
        ));
    }
    Ok(())
}

fn check_cells(
    name: &'static str,
    cells: &[(usize, usize)],
    shape: Shape,
) -> Result<(), CoreError> {
    for &(row, col) in cells {
        if row >= shape.rows || col >= shape.cols {
            return Err(CoreError::out_of_bounds(
                name,
                format!(
                    "cell ({row}, {col}) is outside the {} x {} grid",
                    shape.rows, shape.cols
                ),
            ));
        }
    }
    Ok(())
}

/// One byte per cell: 1 for a frontier cell (unknown with a free 8-neighbour), else 0.
pub fn frontier_mask(known: &[i8], shape: Shape) -> Result<Vec<u8>, CoreError> {
    check_known(known, shape)?;
    let (rows, cols) = (shape.rows, shape.cols);
    // "Has a free cell in its 3 x 3 block", as a separable dilation: along each row,
    // then across the rows, in whole-row slice operations.
    let mut across = vec![0u8; shape.len()];
    let mut free = vec![0u8; cols];
    for (line, out) in known
        .chunks_exact(cols.max(1))
        .zip(across.chunks_exact_mut(cols.max(1)))
    {
        for (f, &v) in free.iter_mut().zip(line) {
            *f = u8::from(v == FREE);
        }
        out.copy_from_slice(&free);
        for (o, &f) in out[1..].iter_mut().zip(&free) {
            *o |= f;
        }
        for (o, &f) in out.iter_mut().zip(&free[1..]) {
            *o |= f;
        }
    }
    let mut mask: Vec<u8> = known.iter().map(|&v| u8::from(v == UNKNOWN)).collect();
    for row in 0..rows {
        let near = |r: usize| &across[r * cols..(r + 1) * cols];
        let (above, here) = (near(row.saturating_sub(1)), near(row));
        let below = near((row + 1).min(rows - 1));
        for (((m, &a), &h), &b) in mask[row * cols..(row + 1) * cols]
            .iter_mut()
            .zip(above)
            .zip(here)
            .zip(below)
        {
            *m &= a | h | b;
        }
    }
    Ok(mask)
}

/// The frontiers of `known`, ordered by the raster position of their first cell.
pub fn extract_frontiers(known: &[i8], shape: Shape) -> Result<Vec<Frontier>, CoreError> {
    let mask = frontier_mask(known, shape)?;
    let (labels, count) = connected_components(&mask, shape, 8)?;
    let mut cells: Vec<Vec<(usize, usize)>> = vec![Vec::new(); count];
    for (index, &label) in labels.iter().enumerate() {
        if label > 0 {
            cells[label as usize - 1].push((index / shape.cols, index % shape.cols));
        }
    }
    Ok(cells
        .into_iter()
        .map(|cells| {
            // Integer sums are exact in f64 for any grid that fits in memory.
            let k = cells.len() as f64;
            let (sum_row, sum_col) = cells
                .iter()
                .fold((0.0, 0.0), |(a, b), &(r, c)| (a + r as f64, b + c as f64));
            let centroid = (sum_row / k, sum_col / k);
            let mut point = cells[0];
            let mut best = f64::INFINITY;
            for &(row, col) in &cells {
                let (dr, dc) = (row as f64 - centroid.0, col as f64 - centroid.1);
                let d2 = dr * dr + dc * dc;
                if d2 < best {
                    best = d2;
                    point = (row, col);
                }
            }
            Frontier {
                cells,
                centroid,
                point,
            }
        })
        .collect())
}

/// What [`subgoal_distances`] is asked: robots, frontiers and the goal, all `(row, col)`.
#[derive(Debug, Clone, Copy)]
pub struct SubgoalQuery<'a> {
    /// Robot cells.
    pub robots: &'a [(usize, usize)],
    /// One point per frontier, where its distances are measured.
    pub frontier_points: &'a [(usize, usize)],
    /// The cells of every frontier (the union matters): traversable for the robots.
    pub frontier_cells: &'a [(usize, usize)],
    /// The goal cell.
    pub goal: (usize, usize),
    /// Whether to compute the frontier-to-frontier matrix (one field per frontier).
    pub between_frontiers: bool,
    /// Whether to compute the robot-to-goal distances (one more field).
    pub robots_to_goal: bool,
    /// Whether to compute the goal-to-frontier distances (one field, through unknown
    /// space: often the call's largest search).
    pub frontiers_to_goal: bool,
}

/// Distances [cells] between robots, frontiers and the goal; `inf` where unreachable.
#[derive(Debug, Clone, PartialEq)]
pub struct SubgoalDistances {
    /// `[n, m]` row-major: robot -> frontier point through known free and frontier cells.
    pub robot_to_frontier: Vec<f64>,
    /// `[m]`: goal -> frontier point through unknown cells only; `None` unless asked
    /// for.
    pub frontier_to_goal: Option<Vec<f64>>,
    /// `[m, m]` row-major, symmetric with a zero diagonal: between frontier points
    /// through known free and frontier cells; `None` unless asked for.
    pub frontier_to_frontier: Option<Vec<f64>>,
    /// `[n]`: robot -> goal through every cell not known occupied; `None` unless asked
    /// for.
    pub robot_to_goal: Option<Vec<f64>>,
}

/// The scratch memory of the searches.
#[derive(Debug, Default)]
struct Worker {
    workspace: DistanceWorkspace,
    field: Vec<f64>,
}

/// Reusable memory for [`subgoal_distances`].
#[derive(Debug, Default)]
pub struct SubgoalWorkspace {
    worker: Worker,
}

impl SubgoalWorkspace {
    /// An empty workspace; it grows to the largest grid it is used on.
    pub fn new() -> Self {
        Self::default()
    }
}

/// How a job reads its answers off the distance field from its source.
#[derive(Debug, Clone, Copy)]
enum Readout<'a> {
    /// The field at each cell.
    At(&'a [(usize, usize)]),
    /// The field at each cell, for cells after position `skip` only.
    After(&'a [(usize, usize)], usize),
    /// The distance *from* each cell *to* the source, which is not the field where
    /// the cell is not traversable: a path from there leaves into a traversable neighbour.
    From(&'a [(usize, usize)]),
}

/// One distance field and what to read off it.
#[derive(Debug, Clone, Copy)]
struct Job<'a> {
    mask: &'a [u8],
    source: (usize, usize),
    readout: Readout<'a>,
}

impl Job<'_> {
    fn run(&self, shape: Shape, worker: &mut Worker) -> Result<Vec<f64>, CoreError> {
        worker.field.resize(shape.len(), 0.0);
        let targets = self.targets(shape);
        worker.workspace.distances_until_into(
            self.mask,
            shape,
            &[self.source],
            &targets,
            &mut worker.field,
        )?;
        let field = &worker.field;
        let at = |(row, col): (usize, usize)| field[shape.index(row, col)];
        Ok(match self.readout {
            Readout::At(cells) => cells.iter().map(|&cell| at(cell)).collect(),
            Readout::After(cells, skip) => cells[skip + 1..].iter().map(|&cell| at(cell)).collect(),
            Readout::From(cells) => cells
                .iter()
                .map(|&cell| self.distance_from(shape, field, cell))
                .collect(),
        })
    }

    /// The cells of the field that the readout reads: the search may stop once they are final.
    fn targets(&self, shape: Shape) -> Vec<(usize, usize)> {
        match self.readout {
            Readout::At(cells) => cells.to_vec(),
            Readout::After(cells, skip) => cells[skip + 1..].to_vec(),
            Readout::From(cells) => {
                let traversable =
                    |(row, col): (usize, usize)| self.mask[shape.index(row, col)] != 0;
                if !traversable(self.source) {
                    return Vec::new();
                }
                let mut out = Vec::new();
                for &cell in cells.iter().filter(|&&cell| cell != self.source) {
                    if traversable(cell) {
                        out.push(cell);
                        continue;
                    }
                    out.extend(
                        shape
                            .neighbours(cell.0, cell.1)
                            .map(|(r, c, _)| (r, c))
                            .filter(|&n| traversable(n)),
                    );
                }
                out
            }
        }
    }

    /// Distance from `cell` to the source, given the field from the source.
    fn distance_from(&self, shape: Shape, field: &[f64], cell: (usize, usize)) -> f64 {
        let traversable = |(row, col): (usize, usize)| self.mask[shape.index(row, col)] != 0;
        if cell == self.source {
            return 0.0;
        }
        // Paths end in a traversable cell (or at their source).
        if !traversable(self.source) {
            return f64::INFINITY;
        }
        if traversable(cell) {
            return field[shape.index(cell.0, cell.1)];
        }
        let mut best = f64::INFINITY;
        for (row, col, step) in shape.neighbours(cell.0, cell.1) {
            if traversable((row, col)) {
                best = best.min(step + field[shape.index(row, col)]);
            }
        }
        best
    }
}

/// Run `jobs` one after the other on one thread. (Two threads were no faster once
/// each search stops at its targets, and the leaderboard runs a process per core.)
fn run_jobs(
    jobs: &[Job<'_>],
    shape: Shape,
    workspace: &mut SubgoalWorkspace,
) -> Result<Vec<Vec<f64>>, CoreError> {
    jobs.iter()
        .map(|job| job.run(shape, &mut workspace.worker))
        .collect()
}

/// Every distance the subgoal planners need, in one call (n robots, m frontiers).
///
/// All paths are 8-connected (side step 1, diagonal `sqrt(2)`) and leave their start
/// cell whether or not it is traversable itself:
/// - robot -> frontier point: through known free cells and the frontier cells;
/// - goal -> frontier point: through unknown cells only (the goal is a source even
///   when it is known);
/// - frontier point <-> frontier point: through known free cells and the frontier cells;
/// - robot -> goal: through every cell not known occupied (optimistic), when asked.
pub fn subgoal_distances(
    known: &[i8],
    shape: Shape,
    query: &SubgoalQuery<'_>,
    workspace: &mut SubgoalWorkspace,
) -> Result<SubgoalDistances, CoreError> {
    check_known(known, shape)?;
    check_cells("robot_cells", query.robots, shape)?;
    check_cells("frontier_points", query.frontier_points, shape)?;
    check_cells("frontier_cells", query.frontier_cells, shape)?;
    check_cells("goal_cell", &[query.goal], shape)?;
    let mut known_space: Vec<u8> = known.iter().map(|&v| u8::from(v == FREE)).collect();
    for &(row, col) in query.frontier_cells {
        known_space[shape.index(row, col)] = 1;
    }
    let unknown: Vec<u8> = if query.frontiers_to_goal {
        known.iter().map(|&v| u8::from(v == UNKNOWN)).collect()
    } else {
        Vec::new()
    };
    let optimistic: Vec<u8> = if query.robots_to_goal && !query.robots.is_empty() {
        known.iter().map(|&v| u8::from(v != OCCUPIED)).collect()
    } else {
        Vec::new()
    };
    let points = query.frontier_points;
    let (n, m) = (query.robots.len(), points.len());

    let mut jobs = Vec::new();
    let to_goal = m > 0 && query.frontiers_to_goal;
    if to_goal {
        jobs.push(Job {
            mask: &unknown,
            source: query.goal,
            readout: Readout::At(points),
        });
    }
    if m > 0 {
        for &robot in query.robots {
            jobs.push(Job {
                mask: &known_space,
                source: robot,
                readout: Readout::At(points),
            });
        }
    }
    if n > 0 && query.robots_to_goal {
        jobs.push(Job {
            mask: &optimistic,
            source: query.goal,
            readout: Readout::From(query.robots),
        });
    }
    if query.between_frontiers {
        // The graph is undirected and frontier points are traversable, so the upper
        // triangle suffices and the mirror makes the matrix exactly symmetric.
        for (i, &point) in points.iter().enumerate().take(m.saturating_sub(1)) {
            jobs.push(Job {
                mask: &known_space,
                source: point,
                readout: Readout::After(points, i),
            });
        }
    }
    let mut results = run_jobs(&jobs, shape, workspace)?.into_iter();
    let mut next = || results.next().unwrap_or_default();
    let frontier_to_goal = query
        .frontiers_to_goal
        .then(|| if to_goal { next() } else { Vec::new() });
    let robot_to_frontier = if m > 0 {
        (0..n).flat_map(|_| next()).collect()
    } else {
        Vec::new()
    };
    let robot_to_goal = query
        .robots_to_goal
        .then(|| if n > 0 { next() } else { Vec::new() });
    let frontier_to_frontier = query.between_frontiers.then(|| {
        let mut matrix = vec![0.0; m * m];
        for i in 0..m.saturating_sub(1) {
            for (j, d) in (i + 1..m).zip(next()) {
                matrix[i * m + j] = d;
                matrix[j * m + i] = d;
            }
        }
        matrix
    });
    Ok(SubgoalDistances {
        robot_to_frontier,
        frontier_to_goal,
        frontier_to_frontier,
        robot_to_goal,
    })
}

/// The goal -> frontier point distances of [`subgoal_distances`] (through unknown cells
/// only, the goal a source even when known), from a field kept between calls.
///
/// Unknown space only shrinks as the robots look around, so `field` keeps its search
/// between calls: it forgets only the cells whose path from the goal ran through a cell
/// that became known, and searches on only until the points are settled (see
/// [`ShrinkingField`]); the distances are bit for bit those of [`subgoal_distances`].
/// A new goal or grid, a cell that became unknown again, or a forgetting of most of the
/// field starts the search over.
///
/// # Errors
/// `known` is not a valid known map of `shape`, or the goal or a point is outside it;
/// `field` is then left as it was.
pub fn goal_distances(
    known: &[i8],
    shape: Shape,
    goal: (usize, usize),
    points: &[(usize, usize)],
    field: &mut ShrinkingField,
) -> Result<(Vec<f64>, Update), CoreError> {
    check_known(known, shape)?;
    check_cells("goal_cell", &[goal], shape)?;
    check_cells("frontier_points", points, shape)?;
    let unknown: Vec<u8> = known.iter().map(|&v| u8::from(v == UNKNOWN)).collect();
    let update = field.update(&unknown, shape, &[goal])?;
    let distances = field.distances_at(points)?;
    Ok((distances, update))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{distance_field, DIAGONAL_COST};

    /// `?` unknown, `.` free, `#` occupied.
    fn map(text: &str) -> (Vec<i8>, Shape) {
        let lines: Vec<&str> = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect();
        let shape = Shape::new(lines.len(), lines[0].len());
        let cells = lines
            .iter()
            .flat_map(|l| {
                l.bytes().map(|b| match b {
                    b'?' => UNKNOWN,
                    b'.' => FREE,
                    _ => OCCUPIED,
                })
            })
            .collect();
        (cells, shape)
    }

    #[test]
    fn corridor_with_two_frontiers() {
        let (known, shape) = map("
            ???????
            #.....#
            ???????
            ");
        let frontiers = extract_frontiers(&known, shape).unwrap();
        assert_eq!(frontiers.len(), 2);
        assert_eq!(
            frontiers[0].cells,
            (0..7).map(|c| (0, c)).collect::<Vec<_>>()
        );
        assert_eq!(frontiers[0].centroid, (0.0, 3.0));
        assert_eq!(frontiers[0].point, (0, 3));
        assert_eq!(frontiers[1].point, (2, 3));
        let points: Vec<_> = frontiers.iter().map(|f| f.point).collect();
        let cells: Vec<_> = frontiers.iter().flat_map(|f| f.cells.clone()).collect();
        let query = SubgoalQuery {
            robots: &[(1, 1)],
            frontier_points: &points,
            frontier_cells: &cells,
            goal: (1, 5),
            between_frontiers: true,
            robots_to_goal: true,
            frontiers_to_goal: true,
        };
        let d = subgoal_distances(&known, shape, &query, &mut SubgoalWorkspace::new()).unwrap();
        let diag_then_side = DIAGONAL_COST + 1.0;
        assert_eq!(d.robot_to_frontier, vec![diag_then_side, diag_then_side]);
        assert_eq!(d.robot_to_goal, Some(vec![4.0]));
        // Not asked for, the robot-to-goal field is not searched; the rest is unchanged.
        let without = SubgoalQuery {
            robots_to_goal: false,
            ..query
        };
        let w = subgoal_distances(&known, shape, &without, &mut SubgoalWorkspace::new()).unwrap();
        assert_eq!(w.robot_to_goal, None);
        assert_eq!(
            SubgoalDistances {
                robot_to_goal: d.robot_to_goal.clone(),
                ..w
            },
            d
        );
        // From the goal (known free) into unknown space: one diagonal step plus one side.
        assert_eq!(
            d.frontier_to_goal,
            Some(vec![diag_then_side, diag_then_side])
        );
        assert_eq!(d.frontier_to_frontier, Some(vec![0.0, 2.0, 2.0, 0.0]));
        // Without the goal-to-frontier field, the other distances are unchanged.
        let no_goal = SubgoalQuery {
            frontiers_to_goal: false,
            ..query
        };
        let g = subgoal_distances(&known, shape, &no_goal, &mut SubgoalWorkspace::new()).unwrap();
        assert_eq!(g.frontier_to_goal, None);
        assert_eq!(
            SubgoalDistances {
                frontier_to_goal: d.frontier_to_goal.clone(),
                ..g
            },
            d
        );
    }

    #[test]
    fn goal_distances_kept_between_calls_equal_the_one_off_search() {
        // A map revealed step by step around a wandering point, as the robots reveal it:
        // each step the kept field gives subgoal_distances' frontier_to_goal bit for bit.
        let shape = Shape::new(60, 80);
        let mut state = 11u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as usize
        };
        let truth: Vec<i8> = (0..shape.len())
            .map(|_| if next() % 100 < 22 { OCCUPIED } else { FREE })
            .collect();
        let mut known = vec![UNKNOWN; shape.len()];
        let goal = (55, 75);
        let mut field = ShrinkingField::new();
        let (mut row, mut col) = (5usize, 5usize);
        let mut partial = 0;
        for step in 0..40 {
            for r in row.saturating_sub(4)..(row + 5).min(shape.rows) {
                for c in col.saturating_sub(4)..(col + 5).min(shape.cols) {
                    known[shape.index(r, c)] = truth[shape.index(r, c)];
                }
            }
            row = (row + next() % 3).min(shape.rows - 1);
            col = (col + next() % 4).min(shape.cols - 1);
            let frontiers = extract_frontiers(&known, shape).unwrap();
            let points: Vec<_> = frontiers.iter().map(|f| f.point).collect();
            let query = SubgoalQuery {
                robots: &[],
                frontier_points: &points,
                frontier_cells: &[],
                goal,
                between_frontiers: false,
                robots_to_goal: false,
                frontiers_to_goal: true,
            };
            let once = subgoal_distances(&known, shape, &query, &mut SubgoalWorkspace::new())
                .unwrap()
                .frontier_to_goal
                .unwrap();
            let (kept, update) = goal_distances(&known, shape, goal, &points, &mut field).unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&kept), bits(&once), "step {step}");
            assert_eq!(update == Update::Full, step == 0, "step {step}: {update:?}");
            partial += usize::from(matches!(update, Update::Partial { .. }));
        }
        assert!(partial > 30, "{partial} partial updates");
        // A cell that becomes unknown again, or another goal, searches everything.
        let cell = known.iter().position(|&v| v == FREE).unwrap();
        known[cell] = UNKNOWN;
        let points = [(0, 79)];
        let (_, update) = goal_distances(&known, shape, goal, &points, &mut field).unwrap();
        assert_eq!(update, Update::Full);
        let (_, update) = goal_distances(&known, shape, (0, 0), &points, &mut field).unwrap();
        assert_eq!(update, Update::Full);
        assert!(goal_distances(&known, shape, (60, 0), &points, &mut field).is_err());
        assert!(goal_distances(&known, shape, goal, &[(0, 80)], &mut field).is_err());
    }

    #[test]
    fn distances_agree_with_plain_fields() {
        let shape = Shape::new(150, 130);
        let mut state = 7u64;
        let known: Vec<i8> = (0..shape.len())
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((state >> 33) % 3) as i8 - 1
            })
            .collect();
        let frontiers = extract_frontiers(&known, shape).unwrap();
        let points: Vec<_> = frontiers.iter().take(6).map(|f| f.point).collect();
        let cells: Vec<_> = frontiers
            .iter()
            .take(6)
            .flat_map(|f| f.cells.clone())
            .collect();
        let robots = [(3, 4), (100, 100), (149, 0)];
        let query = SubgoalQuery {
            robots: &robots,
            frontier_points: &points,
            frontier_cells: &cells,
            goal: (70, 60),
            between_frontiers: true,
            robots_to_goal: true,
            frontiers_to_goal: true,
        };
        let d = subgoal_distances(&known, shape, &query, &mut SubgoalWorkspace::new()).unwrap();
        let mut known_space: Vec<u8> = known.iter().map(|&v| u8::from(v == FREE)).collect();
        for &(r, c) in &cells {
            known_space[shape.index(r, c)] = 1;
        }
        for (i, &robot) in robots.iter().enumerate() {
            let field = distance_field(&known_space, shape, &[robot]).unwrap();
            for (j, &(r, c)) in points.iter().enumerate() {
                assert_eq!(
                    d.robot_to_frontier[i * points.len() + j],
                    field[shape.index(r, c)]
                );
            }
        }
        // A reused workspace gives the same numbers as a fresh one.
        let small = Shape::new(40, 30);
        let small_known = &known[..small.len()];
        let fs = extract_frontiers(small_known, small).unwrap();
        let points: Vec<_> = fs.iter().map(|f| f.point).collect();
        let query = SubgoalQuery {
            robots: &[(0, 0)],
            frontier_points: &points,
            frontier_cells: &[],
            goal: (39, 29),
            between_frontiers: true,
            robots_to_goal: true,
            frontiers_to_goal: true,
        };
        let once =
            subgoal_distances(small_known, small, &query, &mut SubgoalWorkspace::new()).unwrap();
        let twice =
            subgoal_distances(small_known, small, &query, &mut SubgoalWorkspace::new()).unwrap();
        assert_eq!(once, twice);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let (known, shape) = map("?.#");
        assert!(matches!(
            frontier_mask(&known, Shape::new(2, 2)),
            Err(CoreError::InvalidArgument { name: "known", .. })
        ));
        assert!(matches!(
            extract_frontiers(&[0, 2, 0], shape),
            Err(CoreError::InvalidArgument { name: "known", .. })
        ));
        let mut ws = SubgoalWorkspace::new();
        let query = |robots, goal| SubgoalQuery {
            robots,
            frontier_points: &[],
            frontier_cells: &[],
            goal,
            between_frontiers: false,
            robots_to_goal: true,
            frontiers_to_goal: true,
        };
        assert!(matches!(
            subgoal_distances(&known, shape, &query(&[(1, 0)], (0, 0)), &mut ws),
            Err(CoreError::OutOfBounds {
                name: "robot_cells",
                ..
            })
        ));
        assert!(matches!(
            subgoal_distances(&known, shape, &query(&[], (0, 3)), &mut ws),
            Err(CoreError::OutOfBounds {
                name: "goal_cell",
                ..
            })
        ));
        let empty = subgoal_distances(&known, shape, &query(&[], (0, 0)), &mut ws).unwrap();
        assert_eq!(empty.robot_to_goal, Some(Vec::new()));
        assert!(empty.frontier_to_frontier.is_none());
        assert!(extract_frontiers(&[], Shape::new(0, 0)).unwrap().is_empty());
    }
}
