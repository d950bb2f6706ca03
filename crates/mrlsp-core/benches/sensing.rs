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

/// Mean time per call [s] over enough calls to fill about `budget_s` seconds.
fn time(budget_s: f64, f: &mut dyn FnMut()) -> f64 {
    f();
    let start = Instant::now();
    let mut calls = 0u64;
    while start.elapsed().as_secs_f64() < budget_s {
        f();
        calls += 1;
    }
    start.elapsed().as_secs_f64() / calls as f64
}

fn main() {
    let (semantic, shape) = office();
    let occupancy: Vec<i8> = semantic.iter().map(|&c| i8::from(palette().solid[c as usize])).collect();
    let hallway = (150usize, 250usize);
    let room = (134usize, 253usize);
    let unknown = vec![-1i8; shape.len()];

    for range in [24.0, 40.0] {
        let laser = Laser::new(1024, range).unwrap();
        let mut known = unknown.clone();
        for (name, cell) in [("hallway", hallway), ("room", room)] {
            let t = time(0.5, &mut || {
                laser.scan_into(black_box(&occupancy), &mut known, shape, &[cell]).unwrap();
            });
            println!(
                "laser 1024 beams range {range:>4} ({:>5} nodes), {name:<7} {:8.2} us/scan (incl. checking 2 grids)",
                laser.num_nodes(),
                t * 1e6
            );
        }
        let t = time(0.5, &mut || {
            black_box(laser.scan(&occupancy, &unknown, shape, &[hallway, room, (150, 100)]).unwrap());
        });
        println!("laser range {range:>4}: scan of 3 robots into a fresh map   {:8.2} us", t * 1e6);
    }

    let camera = Camera::new(CameraConfig::default(), palette()).unwrap();
    let positions = [(150.3, 250.7), (134.2, 253.9), (150.0, 100.0)];
    let mut out = vec![0u8; positions.len() * camera.image_len()];
    let t = time(1.0, &mut || {
        camera.render_into(&semantic, shape, &positions[..1], 1, &mut out[..camera.image_len()]).unwrap();
    });
    println!("camera 128 x 512, 1 robot,  1 thread  {:8.3} ms/panorama", t * 1e3);
    for threads in [1, 2] {
        let t = time(1.0, &mut || {
            camera.render_into(&semantic, shape, &positions, threads, &mut out).unwrap();
        });
        println!(
            "camera 128 x 512, 3 robots, {threads} thread{} {:8.3} ms/call = {:.3} ms/panorama",
            if threads == 1 { " " } else { "s" },
            t * 1e3,
            t * 1e3 / 3.0
        );
    }

    let moves = Moves::new(1.8, 16).unwrap();
    let actions = [0i64, 5, 16];
    let t = time(0.5, &mut || {
        black_box(moves.step(&occupancy, shape, &positions, &actions).unwrap());
    });
    println!("move 3 robots                          {:8.2} us", t * 1e6);
    let t = time(0.5, &mut || {
        black_box(moves.masks(&occupancy, shape, &positions).unwrap());
    });
    println!("action masks 3 robots x 17 actions     {:8.2} us", t * 1e6);
}
