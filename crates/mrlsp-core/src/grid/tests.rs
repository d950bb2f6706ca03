//! Tests of the distance fields, shortest paths, inflation and components.

use super::distance::POCKET_TRIGGER;
use super::*;

const EPS: f64 = 1e-12;

/// All cells open but a 5 x 5 ring of walls with its corner at `(corner, corner)`: the ring
/// closes a 3 x 3 pocket of open cells.
pub(super) fn walled_pocket(shape: Shape, corner: usize) -> Vec<u8> {
    let mut cells = vec![1u8; shape.len()];
    for row in corner..corner + 5 {
        for col in corner..corner + 5 {
            let ring = row == corner || row == corner + 4 || col == corner || col == corner + 4;
            cells[shape.index(row, col)] = u8::from(!ring);
        }
    }
    cells
}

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
        let unreachable = targets
            .iter()
            .any(|&(r, c)| cells[shape.index(r, c)] != 0 && full[shape.index(r, c)].is_infinite());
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
    let cells = walled_pocket(shape, 390);
    let mut ws = DistanceWorkspace::new();
    let mut out = vec![0.0; shape.len()];
    let targets = [(3, 4), (392, 392), (394, 394)];
    ws.distances_until_into(&cells, shape, &[(0, 0)], &targets, &mut out)
        .unwrap();
    assert!((out[shape.index(3, 4)] - (3.0 * DIAGONAL_COST + 1.0)).abs() < EPS);
    assert!(out[shape.index(392, 392)].is_infinite() && out[shape.index(394, 394)].is_infinite());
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
