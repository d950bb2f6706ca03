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

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};

use crate::error::CoreError;
use crate::grid::Shape;
use crate::motion::check_positions;
use crate::raycast::Traversal;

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
struct Tables {
    config: CameraConfig,
    palette: Palette,
    /// Unit direction `(d_row, d_col)` of each column.
    directions: Vec<(f64, f64)>,
    /// `tan(phi_i)` of each row; decreasing down the image.
    tan_elevation: Vec<f64>,
    /// Horizontal distance [cells] to the floor seen by each row (infinite at or above the horizon).
    floor_cells: Vec<f64>,
    /// Shaded floor colour of each `(row, class)`, row-major `[height, 256]`.
    floor_by_row: Vec<u32>,
    ceiling: u32,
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

/// A helper thread's inbox.
#[derive(Debug)]
struct Helper {
    jobs: mpsc::Sender<Arc<Task>>,
}

/// One multi-threaded render: copies of the inputs, and the pieces still to draw.
struct Task {
    tables: Arc<Tables>,
    semantic: Vec<u8>,
    shape: Shape,
    positions: Vec<(f64, f64)>,
    /// `(robot, first column, columns)` of each piece.
    pieces: Vec<(usize, usize, usize)>,
    state: Mutex<TaskState>,
    /// Signalled when the last active helper finishes a piece.
    finished: Condvar,
}

struct TaskState {
    /// Pieces `front..back` are not claimed yet.
    front: usize,
    back: usize,
    /// Helpers drawing a piece of this task right now.
    active: usize,
    /// Pieces drawn by helpers: `(piece, rows of RGB bytes)`.
    drawn: Vec<(usize, Vec<u8>)>,
}

impl Task {
    fn lock(&self) -> MutexGuard<'_, TaskState> {
        // Helpers catch their panics, so the state is consistent even if poisoned.
        self.state
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// The next unclaimed piece from the front (the calling thread's side).
    fn claim_front(&self) -> Option<usize> {
        let mut state = self.lock();
        (state.front < state.back).then(|| {
            state.front += 1;
            state.front - 1
        })
    }

    /// Draw pieces from the back into fresh buffers until none is left (helper side).
    fn help(&self) {
        loop {
            let claimed = {
                let mut state = self.lock();
                (state.front < state.back).then(|| {
                    state.back -= 1;
                    state.active += 1;
                    state.back
                })
            };
            let Some(k) = claimed else { return };
            let (robot, first_col, columns) = self.pieces[k];
            let drawn = catch_unwind(AssertUnwindSafe(|| {
                let mut buffer = vec![0u8; self.tables.config.height * columns * 3];
                let mut rows: Vec<&mut [u8]> = buffer.chunks_exact_mut(columns * 3).collect();
                self.tables.render_piece(
                    &self.semantic,
                    self.shape,
                    self.positions[robot],
                    first_col,
                    &mut rows,
                );
                buffer
            }));
            let mut state = self.lock();
            if let Ok(buffer) = drawn {
                state.drawn.push((k, buffer));
            }
            state.active -= 1;
            if state.active == 0 {
                self.finished.notify_all();
            }
        }
    }

    /// Wait until no helper is drawing, and take what they drew (the calling thread's
    /// side, once no piece is left to claim).
    fn wait(&self) -> Vec<(usize, Vec<u8>)> {
        let mut state = self.lock();
        while state.active > 0 {
            state = self
                .finished
                .wait(state)
                .unwrap_or_else(|poisoned| poisoned.into_inner());
        }
        std::mem::take(&mut state.drawn)
    }
}

/// A helper thread: draw the tasks that arrive, until the camera is dropped.
///
/// It blocks on its inbox between tasks (no spinning, no polling).
fn helper_loop(inbox: mpsc::Receiver<Arc<Task>>) {
    while let Ok(task) = inbox.recv() {
        task.help();
    }
}

impl Tables {
    fn image_len(&self) -> usize {
        self.config.height * self.config.width * 3
    }

    /// Cast the ray of column `j` from the checked `position`.
    #[inline]
    fn cast(&self, semantic: &[u8], shape: Shape, position: (f64, f64), j: usize) -> ColumnHit {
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
    fn render_piece(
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

    /// Send `task` to `count` helper threads, starting any that are missing.
    fn hand_out(&self, task: &Arc<Task>, count: usize) {
        // A poisoned list only means a thread panicked while holding it; the list is fine.
        let mut helpers = self
            .helpers
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        while helpers.len() < count {
            let (jobs, inbox) = mpsc::channel();
            let spawned = std::thread::Builder::new()
                .name("mrlsp-camera".into())
                .spawn(move || helper_loop(inbox));
            if spawned.is_err() {
                break; // no more threads: draw with fewer helpers
            }
            helpers.push(Helper { jobs });
        }
        for helper in helpers.iter().take(count) {
            // A helper that died just leaves its share to the others.
            let _ = helper.jobs.send(Arc::clone(task));
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    const FLOOR: u8 = 1;
    const ROOM: u8 = 2;
    const WALL_A: u8 = 5;
    const WALL_B: u8 = 6;
    const TABLE: u8 = 4;

    fn palette() -> Palette {
        let mut p = Palette {
            solid: [false; 256],
            facing: [false; 256],
            approach_wall: [None; 256],
            wall_rgb: [[0; 3]; 256],
            floor_rgb: [[0; 3]; 256],
            ceiling_rgb: [250, 250, 250],
        };
        for class in [OUTSIDE_CLASS, WALL_A, WALL_B, TABLE] {
            p.solid[class as usize] = true;
        }
        p.facing[WALL_A as usize] = true;
        p.facing[WALL_B as usize] = true;
        p.approach_wall[FLOOR as usize] = Some(WALL_A);
        p.approach_wall[ROOM as usize] = Some(WALL_B);
        p.wall_rgb[OUTSIDE_CLASS as usize] = [10, 10, 10];
        p.wall_rgb[WALL_A as usize] = [100, 100, 100];
        p.wall_rgb[WALL_B as usize] = [200, 150, 100];
        p.wall_rgb[TABLE as usize] = [120, 70, 30];
        p.floor_rgb[FLOOR as usize] = [200, 200, 200];
        p.floor_rgb[ROOM as usize] = [240, 220, 190];
        p
    }

    /// A 21 x 21 box of WALL_A around FLOOR cells.
    fn boxed() -> (Vec<u8>, Shape) {
        let shape = Shape::new(21, 21);
        let semantic = (0..shape.len())
            .map(|i| {
                let (r, c) = (i / 21, i % 21);
                if r == 0 || c == 0 || r == 20 || c == 20 {
                    WALL_A
                } else {
                    FLOOR
                }
            })
            .collect();
        (semantic, shape)
    }

    fn pixel(image: &[u8], config: &CameraConfig, i: usize, j: usize) -> [u8; 3] {
        let o = (i * config.width + j) * 3;
        [image[o], image[o + 1], image[o + 2]]
    }

    #[test]
    fn wall_east_appears_at_bearing_zero_with_the_right_span() {
        let (semantic, shape) = boxed();
        let config = CameraConfig {
            height: 64,
            width: 256,
            resolution_m: 0.5,
            ..CameraConfig::default()
        };
        let camera = Camera::new(config, palette()).unwrap();
        let image = camera.render(&semantic, shape, &[(10.0, 10.0)], 1).unwrap();
        // East wall: cell column 20 entered at col 19.5, D = 9.5 cells = 4.75 m, in column 0.
        let hit = camera
            .column_hit(&semantic, shape, (10.0, 10.0), 0)
            .unwrap();
        assert_eq!(hit.hit_class, WALL_A);
        assert!(
            (hit.distance_cells - 9.5 / (std::f64::consts::TAU * 0.5 / 256.0).cos()).abs() < 1e-9
        );
        let d = hit.distance_cells * 0.5;
        let fov = std::f64::consts::FRAC_PI_2;
        let wall_rows: Vec<usize> = (0..64)
            .filter(|&i| {
                let phi = fov / 2.0 - (i as f64 + 0.5) * fov / 64.0;
                -(1.0 / d).atan() <= phi && phi <= (1.5 / d).atan()
            })
            .collect();
        let wall = shaded([100, 100, 100], depth_shade(d)).to_le_bytes();
        for i in 0..64 {
            let px = pixel(&image, &config, i, 0);
            if wall_rows.contains(&i) {
                assert_eq!(px, wall[..3], "row {i}");
            } else if i < wall_rows[0] {
                assert_eq!(px, [250, 250, 250], "row {i}");
            } else {
                assert_eq!(px[0], px[1], "floor row {i}");
                assert!(px[0] > 0);
            }
        }
    }

    #[test]
    fn facing_walls_take_the_colour_of_the_side_they_are_seen_from() {
        let (mut semantic, shape) = boxed();
        // Right half of the box is a room.
        for r in 1..20 {
            for c in 11..20 {
                semantic[shape.index(r, c)] = ROOM;
            }
        }
        let camera = Camera::new(CameraConfig::default(), palette()).unwrap();
        let east = camera
            .column_hit(&semantic, shape, (10.0, 12.0), 0)
            .unwrap();
        assert_eq!((east.hit_class, east.wall_class), (WALL_A, WALL_B));
        let west = camera
            .column_hit(&semantic, shape, (10.0, 12.0), 256)
            .unwrap();
        assert_eq!((west.hit_class, west.wall_class), (WALL_A, WALL_A));
        // A table is not a facing class.
        semantic[shape.index(10, 15)] = TABLE;
        let table = camera
            .column_hit(&semantic, shape, (10.0, 12.0), 0)
            .unwrap();
        assert_eq!((table.hit_class, table.wall_class), (TABLE, TABLE));
        assert!(
            (table.distance_cells - 2.5 / (std::f64::consts::TAU * 0.5 / 512.0).cos()).abs() < 1e-9
        );
    }

    #[test]
    fn leaving_the_grid_hits_outside() {
        let shape = Shape::new(3, 3);
        let camera = Camera::new(CameraConfig::default(), palette()).unwrap();
        let hit = camera
            .column_hit(&[FLOOR; 9], shape, (1.0, 1.0), 0)
            .unwrap();
        assert_eq!(hit.hit_class, OUTSIDE_CLASS);
        assert!(
            (hit.distance_cells - 1.5 / (std::f64::consts::TAU * 0.5 / 512.0).cos()).abs() < 1e-9
        );
    }

    #[test]
    fn threads_do_not_change_the_image() {
        let (mut semantic, shape) = boxed();
        semantic[shape.index(5, 7)] = TABLE;
        semantic[shape.index(12, 3)] = ROOM;
        let camera = Camera::new(
            CameraConfig {
                height: 32,
                width: 100,
                ..CameraConfig::default()
            },
            palette(),
        )
        .unwrap();
        let positions = [(10.0, 10.0), (3.3, 4.7), (17.2, 15.9)];
        let one = camera.render(&semantic, shape, &positions, 1).unwrap();
        for threads in [2, 3, 7, 64] {
            assert_eq!(
                one,
                camera
                    .render(&semantic, shape, &positions, threads)
                    .unwrap(),
                "{threads} threads"
            );
        }
        let each: Vec<u8> = positions
            .iter()
            .flat_map(|&p| camera.render(&semantic, shape, &[p], 1).unwrap())
            .collect();
        assert_eq!(one, each);
        assert!(camera.render(&semantic, shape, &[], 2).unwrap().is_empty());
    }

    #[test]
    fn inside_a_wall_the_image_is_all_wall() {
        let (semantic, shape) = boxed();
        let config = CameraConfig {
            height: 8,
            width: 8,
            ..CameraConfig::default()
        };
        let camera = Camera::new(config, palette()).unwrap();
        let image = camera.render(&semantic, shape, &[(0.0, 0.0)], 1).unwrap();
        assert!(image.chunks_exact(3).all(|px| px == [100, 100, 100]));
    }

    #[test]
    fn bad_inputs_are_errors_not_panics() {
        let p = palette();
        let bad = |config: CameraConfig| Camera::new(config, p.clone()).is_err();
        let base = CameraConfig::default();
        assert!(bad(CameraConfig { height: 0, ..base }));
        assert!(bad(CameraConfig { width: 0, ..base }));
        assert!(bad(CameraConfig {
            vertical_fov_deg: 180.0,
            ..base
        }));
        assert!(bad(CameraConfig {
            vertical_fov_deg: f64::NAN,
            ..base
        }));
        assert!(bad(CameraConfig {
            camera_height_m: -1.0,
            ..base
        }));
        assert!(bad(CameraConfig {
            wall_height_m: 0.5,
            ..base
        }));
        assert!(bad(CameraConfig {
            resolution_m: 0.0,
            ..base
        }));
        let camera = Camera::new(base, p).unwrap();
        let shape = Shape::new(2, 2);
        assert!(matches!(
            camera.render(&[1; 3], shape, &[(0.0, 0.0)], 1),
            Err(CoreError::InvalidArgument {
                name: "semantic",
                ..
            })
        ));
        assert!(matches!(
            camera.render(&[1; 4], shape, &[(0.0, 2.0)], 1),
            Err(CoreError::OutOfBounds {
                name: "positions",
                ..
            })
        ));
        assert!(matches!(
            camera.render(&[1; 4], shape, &[(f64::NAN, 0.0)], 1),
            Err(CoreError::InvalidArgument {
                name: "positions",
                ..
            })
        ));
        assert!(matches!(
            camera.render(&[1; 4], shape, &[(0.0, 0.0)], 0),
            Err(CoreError::InvalidArgument {
                name: "threads",
                ..
            })
        ));
        assert!(camera.column_hit(&[1; 4], shape, (0.0, 0.0), 512).is_err());
    }
}
