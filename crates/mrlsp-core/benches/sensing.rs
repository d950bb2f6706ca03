//! Timing of the sensors and the motion model on an office-sized grid
//! (`cargo bench -p mrlsp-core --bench sensing`).
//!
//! The grid is 300 x 500 cells: one hallway 11 cells wide along the whole length, rooms
//! 20 cells deep on both sides with a door each, and a table in every other room.

use std::hint::black_box;
use std::time::Instant;

use mrlsp_core::camera::{Camera, CameraConfig, Palette};
use mrlsp_core::laser::Laser;
use mrlsp_core::motion::Moves;
use mrlsp_core::Shape;

const OUTSIDE: u8 = 0;
const HALLWAY: u8 = 1;
const ROOM: u8 = 2;
const DOOR: u8 = 3;
const CLUTTER: u8 = 4;
const HALLWAY_WALL: u8 = 5;
const ROOM_WALL: u8 = 6;

fn office() -> (Vec<u8>, Shape) {
    let shape = Shape::new(300, 500);
    let mut semantic = vec![OUTSIDE; shape.len()];
    let mut set = |rows: std::ops::Range<usize>, cols: std::ops::Range<usize>, class: u8| {
        for r in rows {
            for c in cols.clone() {
                semantic[r * 500 + c] = class;
            }
        }
    };
    set(123..178, 9..491, ROOM_WALL);
    set(144..157, 9..491, HALLWAY_WALL);
    set(145..156, 10..490, HALLWAY);
    for (k, c0) in (10..460).step_by(30).enumerate() {
        for (r0, door_row) in [(124, 144), (157, 156)] {
            set(r0..r0 + 20, c0..c0 + 29, ROOM);
            set(door_row..door_row + 1, c0 + 2..c0 + 10, DOOR);
            if k % 2 == 0 {
                set(r0 + 6..r0 + 12, c0 + 12..c0 + 18, CLUTTER);
            }
        }
    }
    (semantic, shape)
}

/// A 144 x 188 maze-sized lattice of corridors 14 cells wide between walls 8 thick
/// (the reference maze at 0.3 m, without its dead ends).
fn maze_lattice() -> (Vec<i8>, Shape) {
    let shape = Shape::new(144, 188);
    let corridor = |x: usize| x >= 8 && (x - 8) % 22 < 14;
    let occupancy = (0..shape.len())
        .map(|i| {
            let (r, c) = (i / shape.cols, i % shape.cols);
            i8::from(
                !(corridor(r) && (8..180).contains(&c) || corridor(c) && (8..136).contains(&r)),
            )
        })
        .collect();
    (occupancy, shape)
}

fn palette() -> Palette {
    let mut p = Palette {
        solid: [false; 256],
        facing: [false; 256],
        approach_wall: [None; 256],
        wall_rgb: [[0; 3]; 256],
        floor_rgb: [[0; 3]; 256],
        ceiling_rgb: [235, 238, 245],
    };
    for class in [OUTSIDE, CLUTTER, HALLWAY_WALL, ROOM_WALL] {
        p.solid[class as usize] = true;
    }
    p.facing[HALLWAY_WALL as usize] = true;
    p.facing[ROOM_WALL as usize] = true;
    p.approach_wall[HALLWAY as usize] = Some(HALLWAY_WALL);
    p.approach_wall[DOOR as usize] = Some(HALLWAY_WALL);
    p.approach_wall[ROOM as usize] = Some(ROOM_WALL);
    p.wall_rgb[OUTSIDE as usize] = [40, 40, 46];
    p.wall_rgb[CLUTTER as usize] = [120, 72, 35];
    p.wall_rgb[HALLWAY_WALL as usize] = [105, 105, 110];
    p.wall_rgb[ROOM_WALL as usize] = [176, 138, 88];
    p.floor_rgb[HALLWAY as usize] = [205, 205, 205];
    p.floor_rgb[ROOM as usize] = [238, 222, 190];
    p.floor_rgb[DOOR as usize] = [150, 110, 200];
    p
}

/// Best and median time per call [us] over `calls` calls, each after `gap_us` of busy
/// work (the rest of an environment step, which lets helper threads go idle).
fn time(calls: usize, gap_us: u128, f: &mut dyn FnMut()) -> (f64, f64) {
    f();
    let mut times: Vec<f64> = (0..calls)
        .map(|_| {
            let gap = Instant::now();
            while gap.elapsed().as_micros() < gap_us {
                std::hint::spin_loop();
            }
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    times.sort_by(f64::total_cmp);
    (times[0], times[calls / 2])
}

fn main() {
    let (semantic, shape) = office();
    let occupancy: Vec<i8> = semantic
        .iter()
        .map(|&c| i8::from(palette().solid[c as usize]))
        .collect();
    let hallway = (150usize, 250usize);
    let room = (134usize, 253usize);
    let unknown = vec![-1i8; shape.len()];
    println!(
        "office-like grid {} x {}; best / median per call",
        shape.rows, shape.cols
    );

    let mut known = unknown.clone();
    let laser = Laser::new(1024, 24.0).unwrap();
    let (best, median) = time(2000, 0, &mut || {
        laser
            .scan_into(black_box(&occupancy), &mut known, shape, &[])
            .unwrap();
    });
    println!("laser: checking the two grids alone                {best:8.1} / {median:8.1} us");
    for range in [24.0, 40.0] {
        let laser = Laser::new(1024, range).unwrap();
        for (name, cell) in [("hallway", hallway), ("room", room)] {
            let (best, median) = time(2000, 0, &mut || {
                laser
                    .scan_into(black_box(&occupancy), &mut known, shape, &[cell])
                    .unwrap();
            });
            println!(
                "laser 1024 beams, range {range:>2} ({:>5} nodes), {name:<7} {best:8.1} / {median:8.1} us",
                laser.num_nodes()
            );
        }
        let (best, median) = time(2000, 0, &mut || {
            black_box(
                laser
                    .scan(&occupancy, &unknown, shape, &[hallway, room, (150, 100)])
                    .unwrap(),
            );
        });
        println!("laser range {range:>2}: 3 robots into a fresh map         {best:8.1} / {median:8.1} us");
    }

    let (maze, maze_shape) = maze_lattice();
    let laser = Laser::new(1024, 40.0).unwrap();
    let mut maze_known = vec![-1i8; maze_shape.len()];
    for (name, cell) in [("junction", (59usize, 59usize)), ("corridor", (59, 70))] {
        let (best, median) = time(2000, 0, &mut || {
            laser
                .scan_into(black_box(&maze), &mut maze_known, maze_shape, &[cell])
                .unwrap();
        });
        println!(
            "laser 1024 beams, range 40, maze 144 x 188, {name:<8} {best:8.1} / {median:8.1} us"
        );
    }

    let camera = Camera::new(CameraConfig::default(), palette()).unwrap();
    let positions = [(150.3, 250.7), (134.2, 253.9), (150.0, 100.0)];
    let mut out = vec![0u8; positions.len() * camera.image_len()];
    let one = camera.image_len();
    let (best, median) = time(1000, 0, &mut || {
        camera
            .render_into(&semantic, shape, &positions[..1], 1, &mut out[..one])
            .unwrap();
    });
    println!("camera 128 x 512, 1 robot, 1 thread                 {best:8.1} / {median:8.1} us");
    for gap in [0, 500] {
        for threads in [1, 2] {
            let (best, median) = time(1000, gap, &mut || {
                camera
                    .render_into(&semantic, shape, &positions, threads, &mut out)
                    .unwrap();
            });
            println!(
                "camera 128 x 512, 3 robots, {threads} thread{}, gap {gap:>3} us {best:8.1} / {median:8.1} us \
                 ({:.1} / {:.1} us per panorama)",
                if threads == 1 { " " } else { "s" },
                best / 3.0,
                median / 3.0
            );
        }
    }

    let moves = Moves::new(1.8, 16).unwrap();
    let actions = [0i64, 5, 16];
    let (best, median) = time(5000, 0, &mut || {
        black_box(moves.step(&occupancy, shape, &positions, &actions).unwrap());
    });
    println!("move 3 robots                                       {best:8.2} / {median:8.2} us");
    let (best, median) = time(5000, 0, &mut || {
        black_box(moves.masks(&occupancy, shape, &positions).unwrap());
    });
    println!("action masks, 3 robots x 17 actions                 {best:8.2} / {median:8.2} us");
}
