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
    assert!((hit.distance_cells - 9.5 / (std::f64::consts::TAU * 0.5 / 256.0).cos()).abs() < 1e-9);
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
    assert!((hit.distance_cells - 1.5 / (std::f64::consts::TAU * 0.5 / 512.0).cos()).abs() < 1e-9);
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
