//! Panoramic RGB camera rendered from the true world's semantic grid by ray casting.
//!
//! The image is `height x width` RGB. Column `j` looks along the world bearing
//! `theta_j = 2 pi (j + 0.5) / width` (radians from `+col` towards `+row`: the full circle
//! of world bearings, whatever the robot's heading) and row `i` along the elevation
//! `phi_i = vfov / 2 - (i + 0.5) vfov / height`, row 0 on top.
//!
//! Each column casts one ray from the robot's exact position ([`crate::raycast`]) to the
//! first solid cell, with the corner rule for light (a corner whose two side cells are
//! both solid blocks; the hit cell is then the side cell across the row line). A ray that
//! leaves the grid hits a wall of class [`OUTSIDE_CLASS`] where it leaves. `D` [m] is the
//! horizontal distance to where the ray enters the hit cell. In that column:
//!
//! * rows with `-atan(h_cam / D) <= phi <= atan((h_wall - h_cam) / D)` show the wall, in
//!   the wall colour of the hit cell's class; except that a *facing* class (the office's
//!   hallway and room walls) takes the colour of the wall class that the last free cell
//!   before the hit asks for (`approach_wall`): walls seen from a room look like room
//!   walls and walls seen from a hallway or door like hallway walls, from either side;
//! * rows above the wall show the ceiling (one colour, unshaded);
//! * rows below it show the floor at horizontal distance `d = h_cam / tan(-phi)` along
//!   the ray, in the floor colour of the class of the cell the ray crosses there.
//!
//! Depth shading: wall and floor colours are multiplied by
//! [`depth_shade`]`(distance) = 0.3 + 0.7 exp(-distance / 25 m)` and rounded (halves up).
//!
//! Speed: per-column directions, per-row elevations, floor distances and shaded floor
//! palettes are computed once in [`Camera::new`]; a column fills its ceiling and wall
//! spans with one colour each and looks its floor pixels up without branches, writing
//! straight into the image, left to right, so that the image rows it touches stay in
//! cache from one column to the next.
//!
//! Threads: [`Camera::render_into`] cuts the images into pieces of `CHUNK` (32) columns;
//! the calling thread draws them from the front, helper threads from the back, until
//! they meet. The helpers are started on first use and kept between renders (starting a
//! thread costs about as much as drawing a panorama); between renders each one blocks on
//! its inbox, so an idle camera uses no CPU. Waking a blocked helper takes tens of
//! microseconds on a virtual machine, so a helper may start late; a helper that is late
//! just draws fewer pieces, and the calling thread never waits for one that has not
//! started. Every pixel is computed the same way whichever thread draws it, so the
//! images do not depend on the threads.
//! In a forked child the helpers are gone and the caller draws everything.

mod render;
mod threads;

#[cfg(test)]
mod tests;

use std::sync::{Arc, Condvar, Mutex};

use crate::error::CoreError;
use crate::grid::Shape;
use crate::motion::check_positions;

use render::Tables;
use threads::{Helper, Task, TaskState};

/// Class of the (solid) cells that a ray meets when it leaves the grid.
pub const OUTSIDE_CLASS: u8 = 0;
/// Shading factor far away: [`depth_shade`] tends to this.
pub const SHADE_FAR: f64 = 0.3;
/// Length scale of the depth shading [m].
pub const SHADE_LENGTH_M: f64 = 25.0;
/// Largest image height and width [pixels].
pub const MAX_HEIGHT: usize = 4096;
pub const MAX_WIDTH: usize = 16384;
/// Most threads [`Camera::render_into`] uses.
pub const MAX_THREADS: usize = 64;
/// Columns per piece of work when several threads draw.
const CHUNK: usize = 32;

/// Factor that darkens a colour seen `distance_m` metres away: `0.3 + 0.7 exp(-d / 25)`.
#[inline]
pub fn depth_shade(distance_m: f64) -> f64 {
    SHADE_FAR + (1.0 - SHADE_FAR) * (-distance_m / SHADE_LENGTH_M).exp()
}

/// `rgb` darkened by `shade` (at most 1) and rounded to the nearest integer (halves up),
/// packed as `r | g << 8 | b << 16`.
#[inline]
fn shaded(rgb: [u8; 3], shade: f64) -> u32 {
    // floor(x + 0.5) for x >= 0; `as` saturates, and shades never exceed 1.
    let [r, g, b] = rgb.map(|c| (c as f64 * shade + 0.5) as u32);
    r | (g << 8) | (b << 16)
}

#[inline]
fn packed(rgb: [u8; 3]) -> u32 {
    rgb[0] as u32 | ((rgb[1] as u32) << 8) | ((rgb[2] as u32) << 16)
}

/// Geometry of the camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraConfig {
    /// Image height [pixels].
    pub height: usize,
    /// Image width [pixels]; the columns span 360 degrees.
    pub width: usize,
    /// Vertical field of view [degrees], in (0, 180).
    pub vertical_fov_deg: f64,
    /// Height of the camera above the floor [m].
    pub camera_height_m: f64,
    /// Height of every wall [m]; more than `camera_height_m`.
    pub wall_height_m: f64,
    /// Size of a grid cell [m].
    pub resolution_m: f64,
}

impl Default for CameraConfig {
    fn default() -> Self {
        CameraConfig {
            height: 128,
            width: 512,
            vertical_fov_deg: 90.0,
            camera_height_m: 1.0,
            wall_height_m: 2.5,
            resolution_m: 0.5,
        }
    }
}

/// Colours and solidity of the semantic classes (indexed by class value 0-255).
#[derive(Debug, Clone, PartialEq)]
pub struct Palette {
    /// Whether a class stops rays (a wall or obstacle).
    pub solid: [bool; 256],
    /// Whether a solid class takes its colour from the cell the ray came from.
    pub facing: [bool; 256],
    /// For the class of the last free cell before a facing hit: the wall class whose
    /// colour to show, or `None` to keep the hit class's own colour.
    pub approach_wall: [Option<u8>; 256],
    /// Wall colour of each (solid) class.
    pub wall_rgb: [[u8; 3]; 256],
    /// Floor colour of each (free) class.
    pub floor_rgb: [[u8; 3]; 256],
    /// Colour of the ceiling.
    pub ceiling_rgb: [u8; 3],
}

/// What one column's ray found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColumnHit {
    /// Horizontal distance to where the ray enters the hit cell [cells].
    pub distance_cells: f64,
    /// Class of the hit cell.
    pub hit_class: u8,
    /// Class whose wall colour the column shows (differs from `hit_class` for facing walls).
    pub wall_class: u8,
    /// Whether the ray crossed a free cell before the hit (false when the camera is
    /// inside a solid cell).
    pub free_before: bool,
}

/// A panoramic camera with precomputed per-row and per-column tables.
///
/// Rendering with several threads uses helper threads that the camera starts on first
/// use and keeps, parked, between renders (starting a thread costs about as much as
/// drawing a panorama); they end when the camera is dropped.
pub struct Camera {
    tables: Arc<Tables>,
    helpers: Mutex<Vec<Helper>>,
}

impl Clone for Camera {
    /// The same tables, with helper threads of its own.
    fn clone(&self) -> Self {
        Camera {
            tables: Arc::clone(&self.tables),
            helpers: Mutex::new(Vec::new()),
        }
    }
}

impl std::fmt::Debug for Camera {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Camera")
            .field("config", &self.tables.config)
            .finish_non_exhaustive()
    }
}

impl Camera {
    /// A camera of `config` that draws with `palette`.
    pub fn new(config: CameraConfig, palette: Palette) -> Result<Self, CoreError> {
        let CameraConfig {
            height,
            width,
            vertical_fov_deg,
            camera_height_m,
            wall_height_m,
            resolution_m,
        } = config;
        if height == 0 || height > MAX_HEIGHT {
            return Err(CoreError::invalid(
                "height",
                format!("must be in [1, {MAX_HEIGHT}], got {height}"),
            ));
        }
        if width == 0 || width > MAX_WIDTH {
            return Err(CoreError::invalid(
                "width",
                format!("must be in [1, {MAX_WIDTH}], got {width}"),
            ));
        }
        if !(vertical_fov_deg > 0.0 && vertical_fov_deg < 180.0) {
            return Err(CoreError::invalid(
                "vertical_fov_deg",
                format!("must be in (0, 180) degrees, got {vertical_fov_deg}"),
            ));
        }
        if !(camera_height_m.is_finite() && camera_height_m > 0.0) {
            return Err(CoreError::invalid(
                "camera_height_m",
                format!("must be a positive finite number, got {camera_height_m}"),
            ));
        }
        if !(wall_height_m.is_finite() && wall_height_m > camera_height_m) {
            return Err(CoreError::invalid(
                "wall_height_m",
                format!("must be finite and above camera_height_m = {camera_height_m}, got {wall_height_m}"),
            ));
        }
        if !(resolution_m.is_finite() && resolution_m > 0.0) {
            return Err(CoreError::invalid(
                "resolution_m",
                format!("must be a positive finite number, got {resolution_m}"),
            ));
        }
        let directions = (0..width)
            .map(|j| {
                let bearing = std::f64::consts::TAU * (j as f64 + 0.5) / width as f64;
                (bearing.sin(), bearing.cos())
            })
            .collect();
        let fov = vertical_fov_deg.to_radians();
        let elevation: Vec<f64> = (0..height)
            .map(|i| fov / 2.0 - (i as f64 + 0.5) * fov / height as f64)
            .collect();
        let tan_elevation = elevation.iter().map(|phi| phi.tan()).collect();
        let floor_m: Vec<f64> = elevation
            .iter()
            .map(|&phi| {
                if phi < 0.0 {
                    camera_height_m / (-phi).tan()
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        let floor_cells = floor_m.iter().map(|d| d / resolution_m).collect();
        let mut floor_by_row = Vec::with_capacity(height * 256);
        for &d in &floor_m {
            let shade = if d.is_finite() {
                depth_shade(d)
            } else {
                SHADE_FAR
            };
            // A solid class is drawn as its wall if rounding ever puts a floor point in it.
            floor_by_row.extend((0..256).map(|class| {
                let rgb = if palette.solid[class] {
                    palette.wall_rgb[class]
                } else {
                    palette.floor_rgb[class]
                };
                shaded(rgb, shade)
            }));
        }
        let ceiling = packed(palette.ceiling_rgb);
        let tables = Tables {
            config,
            palette,
            directions,
            tan_elevation,
            floor_cells,
            floor_by_row,
            ceiling,
        };
        Ok(Camera {
            tables: Arc::new(tables),
            helpers: Mutex::new(Vec::new()),
        })
    }

    /// The camera's geometry.
    pub fn config(&self) -> &CameraConfig {
        &self.tables.config
    }

    /// The camera's colours.
    pub fn palette(&self) -> &Palette {
        &self.tables.palette
    }

    /// Number of bytes of one image, `height * width * 3`.
    pub fn image_len(&self) -> usize {
        self.tables.image_len()
    }

    /// What the ray of column `j` hits from `position` `(row, col)` [cells] in `semantic`.
    pub fn column_hit(
        &self,
        semantic: &[u8],
        shape: Shape,
        position: (f64, f64),
        j: usize,
    ) -> Result<ColumnHit, CoreError> {
        check_semantic(semantic, shape)?;
        check_positions(&[position], shape)?;
        if j >= self.tables.config.width {
            return Err(CoreError::out_of_bounds(
                "j",
                format!("column {j} of {} does not exist", self.tables.config.width),
            ));
        }
        Ok(self.tables.cast(semantic, shape, position, j))
    }

    /// Render one panorama per position into `out`, `[positions.len(), height, width, 3]`
    /// row-major RGB, using up to `threads` threads. The result does not depend on
    /// `threads`: every pixel is computed the same way whichever thread draws it.
    pub fn render_into(
        &self,
        semantic: &[u8],
        shape: Shape,
        positions: &[(f64, f64)],
        threads: usize,
        out: &mut [u8],
    ) -> Result<(), CoreError> {
        check_semantic(semantic, shape)?;
        check_positions(positions, shape)?;
        if threads == 0 || threads > MAX_THREADS {
            return Err(CoreError::invalid(
                "threads",
                format!("must be in [1, {MAX_THREADS}], got {threads}"),
            ));
        }
        let image_len = self.image_len();
        if out.len() != positions.len() * image_len {
            return Err(CoreError::invalid(
                "out",
                format!(
                    "has {} bytes, expected {} images of {image_len}",
                    out.len(),
                    positions.len()
                ),
            ));
        }
        let tables = &self.tables;
        let (height, width) = (tables.config.height, tables.config.width);
        let chunk = if threads == 1 {
            width
        } else {
            CHUNK.min(width)
        };
        // Every image cut into pieces of `chunk` columns: (robot, first column, row pieces).
        let mut pieces: Vec<(usize, usize, Vec<&mut [u8]>)> =
            Vec::with_capacity(positions.len() * ((width + chunk - 1) / chunk));
        for (n, image) in out.chunks_exact_mut(image_len).enumerate() {
            let first = pieces.len();
            pieces.extend(
                (0..width)
                    .step_by(chunk)
                    .map(|j0| (n, j0, Vec::with_capacity(height))),
            );
            for row in image.chunks_exact_mut(width * 3) {
                for (piece, part) in pieces[first..].iter_mut().zip(row.chunks_mut(chunk * 3)) {
                    piece.2.push(part);
                }
            }
        }
        let helpers = threads.min(pieces.len()).saturating_sub(1);
        if helpers == 0 {
            for (n, j0, rows) in &mut pieces {
                tables.render_piece(semantic, shape, positions[*n], *j0, rows);
            }
            return Ok(());
        }
        // Helpers draw pieces from the back into their own buffers while this thread
        // draws from the front straight into `out`, until they meet. A helper that wakes
        // late just draws fewer pieces.
        let task = Arc::new(Task {
            tables: Arc::clone(tables),
            semantic: semantic.to_vec(),
            shape,
            positions: positions.to_vec(),
            pieces: pieces
                .iter()
                .map(|(n, j0, rows)| (*n, *j0, rows.first().map_or(0, |r| r.len() / 3)))
                .collect(),
            state: Mutex::new(TaskState {
                front: 0,
                back: pieces.len(),
                active: 0,
                drawn: Vec::new(),
            }),
            finished: Condvar::new(),
        });
        self.hand_out(&task, helpers);
        let mut done = vec![false; pieces.len()];
        while let Some(k) = task.claim_front() {
            let (n, j0, rows) = &mut pieces[k];
            tables.render_piece(semantic, shape, positions[*n], *j0, rows);
            done[k] = true;
        }
        for (k, buffer) in task.wait() {
            let columns = task.pieces[k].2;
            for (dst, src) in pieces[k].2.iter_mut().zip(buffer.chunks_exact(columns * 3)) {
                dst.copy_from_slice(src);
            }
            done[k] = true;
        }
        // Pieces a helper claimed but never delivered (it can only have panicked).
        for (k, (n, j0, rows)) in pieces.iter_mut().enumerate() {
            if !done[k] {
                tables.render_piece(semantic, shape, positions[*n], *j0, rows);
            }
        }
        Ok(())
    }

    /// [`Camera::render_into`] into a fresh buffer.
    pub fn render(
        &self,
        semantic: &[u8],
        shape: Shape,
        positions: &[(f64, f64)],
        threads: usize,
    ) -> Result<Vec<u8>, CoreError> {
        let mut out = vec![0u8; positions.len() * self.image_len()];
        self.render_into(semantic, shape, positions, threads, &mut out)?;
        Ok(out)
    }
}

fn check_semantic(semantic: &[u8], shape: Shape) -> Result<(), CoreError> {
    if semantic.len() != shape.len() {
        return Err(CoreError::invalid(
            "semantic",
            format!(
                "has {} cells but the grid is {} x {} = {}",
                semantic.len(),
                shape.rows,
                shape.cols,
                shape.len()
            ),
        ));
    }
    Ok(())
}
