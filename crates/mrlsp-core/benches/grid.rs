//! Timing of the grid toolkit on an office-sized grid (`cargo bench -p mrlsp-core`).
//!
//! The side-by-side comparison against scipy lives in `benchmarks/bench_grid.py`.

use std::hint::black_box;
use std::time::Instant;

use mrlsp_core::grid::{connected_components, distance_field, inflate, Shape};

fn main() {
    let shape = Shape::new(500, 300);
    // Vertical walls every 20 columns with a gap that alternates top and bottom.
    let mut free = vec![1u8; shape.len()];
    for col in (20..300).step_by(20) {
        let gap = if (col / 20) % 2 == 0 { 0..10 } else { 490..500 };
        for row in 0..500 {
            if !gap.contains(&row) {
                free[shape.index(row, col)] = 0;
            }
        }
    }
    let occupied: Vec<u8> = free.iter().map(|&v| 1 - v).collect();
    let repeats = 20;
    let time = |name: &str, f: &mut dyn FnMut()| {
        let start = Instant::now();
        for _ in 0..repeats {
            f();
        }
        println!(
            "{name:<24} {:8.3} ms",
            start.elapsed().as_secs_f64() * 1e3 / repeats as f64
        );
    };
    time("distance_field", &mut || {
        black_box(distance_field(&free, shape, &[(250, 5)]).unwrap());
    });
    let blocked = vec![0u8; shape.len()];
    time("distance_field blocked", &mut || {
        black_box(distance_field(&blocked, shape, &[(250, 5)]).unwrap());
    });
    time("inflate r=3", &mut || {
        black_box(inflate(&occupied, shape, 3.0).unwrap());
    });
    time("connected_components 8", &mut || {
        black_box(connected_components(&free, shape, 8).unwrap());
    });
}
