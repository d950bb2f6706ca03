//! The helper threads of a multi-threaded render: their inboxes, the shared task they
//! draw pieces of, and how a render hands a task out to them.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};

use super::render::Tables;
use super::Camera;
use crate::grid::Shape;

/// A helper thread's inbox.
#[derive(Debug)]
pub(super) struct Helper {
    jobs: mpsc::Sender<Arc<Task>>,
}

/// One multi-threaded render: copies of the inputs, and the pieces still to draw.
pub(super) struct Task {
    pub(super) tables: Arc<Tables>,
    pub(super) semantic: Vec<u8>,
    pub(super) shape: Shape,
    pub(super) positions: Vec<(f64, f64)>,
    /// `(robot, first column, columns)` of each piece.
    pub(super) pieces: Vec<(usize, usize, usize)>,
    pub(super) state: Mutex<TaskState>,
    /// Signalled when the last active helper finishes a piece.
    pub(super) finished: Condvar,
}

pub(super) struct TaskState {
    /// Pieces `front..back` are not claimed yet.
    pub(super) front: usize,
    pub(super) back: usize,
    /// Helpers drawing a piece of this task right now.
    pub(super) active: usize,
    /// Pieces drawn by helpers: `(piece, rows of RGB bytes)`.
    pub(super) drawn: Vec<(usize, Vec<u8>)>,
}

impl Task {
    fn lock(&self) -> MutexGuard<'_, TaskState> {
        // Helpers catch their panics, so the state is consistent even if poisoned.
        self.state
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// The next unclaimed piece from the front (the calling thread's side).
    pub(super) fn claim_front(&self) -> Option<usize> {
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
    pub(super) fn wait(&self) -> Vec<(usize, Vec<u8>)> {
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

impl Camera {
    /// Send `task` to `count` helper threads, starting any that are missing.
    pub(super) fn hand_out(&self, task: &Arc<Task>, count: usize) {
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
}
