//! The precomputed tables of a camera, and how they cast one column's ray and draw a
//! piece of an image, column by column (the same on every thread).

use super::{depth_shade, shaded, CameraConfig, ColumnHit, Palette, OUTSIDE_CLASS};
use crate::grid::Shape;
use crate::raycast::Traversal;

/// Write `px` (`r | g << 8 | b << 16`) at byte `offset` of `row`: four bytes if `WIDE`
/// (the fourth belongs to the next column, which is drawn later and overwrites it),
/// else three.
#[inline]
fn put<const WIDE: bool>(row: &mut [u8], offset: usize, px: u32) {
    if WIDE {
        row[offset..offset + 4].copy_from_slice(&px.to_le_bytes());
    } else {
        row[offset..offset + 3].copy_from_slice(&px.to_le_bytes()[..3]);
    }
}

/// The partition point of `values` under `pred` (true on a prefix, false after it),
/// found by walking from `guess`: cheap when the answer is near it.
#[inline]
fn partition_from(values: &[f64], guess: usize, pred: impl Fn(f64) -> bool) -> usize {
    let mut i = guess.min(values.len());
    while i > 0 && !pred(values[i - 1]) {
        i -= 1;
    }
    while i < values.len() && pred(values[i]) {
        i += 1;
    }
    i
}

/// The precomputed tables of a camera, shared with its helper threads.
#[derive(Debug)]
pub(super) struct Tables {
    pub(super) config: CameraConfig,
    pub(super) palette: Palette,
    /// Unit direction `(d_row, d_col)` of each column.
    pub(super) directions: Vec<(f64, f64)>,
    /// `tan(phi_i)` of each row; decreasing down the image.
    pub(super) tan_elevation: Vec<f64>,
    /// Horizontal distance [cells] to the floor seen by each row (infinite at or above the horizon).
    pub(super) floor_cells: Vec<f64>,
    /// Shaded floor colour of each `(row, class)`, row-major `[height, 256]`.
    pub(super) floor_by_row: Vec<u32>,
    pub(super) ceiling: u32,
}

impl Tables {
    pub(super) fn image_len(&self) -> usize {
        self.config.height * self.config.width * 3
    }

    /// Cast the ray of column `j` from the checked `position`.
    #[inline]
    pub(super) fn cast(
        &self,
        semantic: &[u8],
        shape: Shape,
        position: (f64, f64),
        j: usize,
    ) -> ColumnHit {
        let solid = &self.palette.solid;
        let (rows, cols) = (shape.rows, shape.cols);
        let mut ray = Traversal::unchecked(position, self.directions[j], f64::INFINITY);
        let (mut r, mut c) = ray.start_cell();
        let mut index = r as usize * cols + c as usize; // checked by the caller
        let mut class = semantic[index];
        let mut hit = (0.0, class);
        let mut last_free = None;
        // The inner loop of the camera: one cell per turn, bounds checked as unsigned.
        while !solid[class as usize] {
            last_free = Some(class);
            let Some((entry, d_row, d_col)) = ray.step() else {
                break;
            };
            (r, c) = (r + d_row, c + d_col);
            if r as usize >= rows || c as usize >= cols {
                hit = (entry, OUTSIDE_CLASS);
                break;
            }
            index = r as usize * cols + c as usize;
            class = semantic[index];
            hit = (entry, class);
            if d_row != 0 && d_col != 0 {
                // Corner rule for light: blocked if both side cells are solid; the hit is
                // then the side cell across the row line, (r, c - d_col).
                let across_row = semantic[(index as isize - d_col) as usize];
                let across_col = semantic[(index as isize - d_row * cols as isize) as usize];
                if solid[across_row as usize] && solid[across_col as usize] {
                    hit = (entry, across_row);
                    break;
                }
            }
        }
        let (distance_cells, hit_class) = hit;
        let approach = last_free.and_then(|class| self.palette.approach_wall[class as usize]);
        let wall_class = match approach {
            Some(wall) if self.palette.facing[hit_class as usize] => wall,
            _ => hit_class,
        };
        ColumnHit {
            distance_cells,
            hit_class,
            wall_class,
            free_before: last_free.is_some(),
        }
    }

    /// Render column `j` at byte `offset` of every row piece in `rows`, top to bottom,
    /// with four-byte stores if `WIDE` (see [`put`]). `span` is the previous column's
    /// wall rows, where the search for this column's starts.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn render_column<const WIDE: bool>(
        &self,
        semantic: &[u8],
        shape: Shape,
        position: (f64, f64),
        j: usize,
        rows: &mut [&mut [u8]],
        offset: usize,
        span: &mut (usize, usize),
    ) {
        let hit = self.cast(semantic, shape, position, j);
        let distance_m = hit.distance_cells * self.config.resolution_m;
        let above = self.config.wall_height_m - self.config.camera_height_m;
        let below = -self.config.camera_height_m;
        // Wall rows: below <= D tan(phi) <= above (the atan bounds of the module docs,
        // multiplied out); tan(phi) decreases down the image, so both ends are partition
        // points, found by walking from the previous column's (neighbours see similar D).
        let tan = &self.tan_elevation;
        let top = partition_from(tan, span.0, |t| t * distance_m > above);
        let bottom = if hit.free_before {
            partition_from(tan, span.1, |t| t * distance_m >= below)
        } else {
            tan.len()
        };
        let bottom = bottom.max(top);
        *span = (top, bottom);
        let wall = shaded(
            self.palette.wall_rgb[hit.wall_class as usize],
            depth_shade(distance_m),
        );
        for row in &mut rows[..top] {
            put::<WIDE>(row, offset, self.ceiling);
        }
        for row in &mut rows[top..bottom] {
            put::<WIDE>(row, offset, wall);
        }
        // Floor pixels: the cell under the point `d_i` along the ray. Every floor distance
        // is shorter than D, so the point lies in a cell the ray crossed, inside the grid.
        // Adding 1.5 * 2^52 rounds a coordinate to the nearest integer in the low bits of
        // the sum (the cell, except exactly on a cell boundary, where either neighbour
        // holds the point); the `min` keeps rounding strays inside the grid. No branches.
        const ROUND: f64 = 6_755_399_441_055_744.0;
        let (dr, dc) = self.directions[j];
        let (r0, c0) = position;
        let (last_row, last_col) = (shape.rows as u32 - 1, shape.cols as u32 - 1);
        let floor = &self.floor_by_row[bottom * 256..];
        for ((row, &d), colours) in rows[bottom..]
            .iter_mut()
            .zip(&self.floor_cells[bottom..])
            .zip(floor.chunks_exact(256))
        {
            let r = ((r0 + d * dr + ROUND).to_bits() as u32).min(last_row) as usize;
            let c = ((c0 + d * dc + ROUND).to_bits() as u32).min(last_col) as usize;
            put::<WIDE>(row, offset, colours[semantic[r * shape.cols + c] as usize]);
        }
    }

    /// Render columns `first_col..` of one image from `position` into `rows`, the
    /// matching piece of every image row.
    pub(super) fn render_piece(
        &self,
        semantic: &[u8],
        shape: Shape,
        position: (f64, f64),
        first_col: usize,
        rows: &mut [&mut [u8]],
    ) {
        let columns = rows.first().map_or(0, |r| r.len() / 3);
        let mut span = (0, 0);
        for s in 0..columns {
            if s + 1 < columns {
                self.render_column::<true>(
                    semantic,
                    shape,
                    position,
                    first_col + s,
                    rows,
                    s * 3,
                    &mut span,
                );
            } else {
                self.render_column::<false>(
                    semantic,
                    shape,
                    position,
                    first_col + s,
                    rows,
                    s * 3,
                    &mut span,
                );
            }
        }
    }
}
