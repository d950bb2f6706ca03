//! Operations on cell masks: obstacle inflation and connected components.

use std::collections::VecDeque;

use super::{Shape, NEIGHBOURS_8};
use crate::error::CoreError;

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
