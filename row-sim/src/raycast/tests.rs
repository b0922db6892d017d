//! Ray casts, sweeps and box queries against brute force.

use super::sweep::{atan2_approx, ANGLE_MARGIN, SPAN_CHUNK};
use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Brute force over every object.
fn brute(scene: &Scene, ox: f32, oy: f32, dx: f32, dy: f32, max: f32) -> Option<f32> {
    let c = scene
        .circles
        .iter()
        .filter_map(|c| c.ray_hit(ox, oy, dx, dy));
    let s = scene
        .segments
        .iter()
        .filter_map(|s| s.ray_hit(ox, oy, dx, dy));
    c.chain(s)
        .fold(None, |a: Option<f32>, t| Some(a.map_or(t, |a| a.min(t))))
        .filter(|t| *t <= max)
}

/// A fan of `n` beams over `fov` radians centred on `yaw`, as the LiDAR
/// computes its directions.
/// `n` segments starting uniformly in `x` × `y`, m, pointing any way, of a
/// length drawn from `len`, m (drawn in that order: x, y, angle, length).
fn random_segments(
    rng: &mut ChaCha8Rng,
    n: usize,
    x: std::ops::Range<f32>,
    y: std::ops::Range<f32>,
    len: std::ops::Range<f32>,
) -> Vec<Segment> {
    (0..n)
        .map(|_| {
            let (x, y): (f32, f32) = (rng.random_range(x.clone()), rng.random_range(y.clone()));
            let a: f32 = rng.random_range(0.0..6.3);
            let l: f32 = rng.random_range(len.clone());
            Segment {
                ax: x,
                ay: y,
                bx: x + l * a.cos(),
                by: y + l * a.sin(),
            }
        })
        .collect()
}

fn fan_dirs(n: usize, fov: f32, yaw: f32) -> (f32, f32, Vec<f32>, Vec<f32>) {
    let (angle_min, inc) = (-0.5 * fov, fov / (n - 1) as f32);
    let (cy, sy) = (yaw.cos(), yaw.sin());
    let (dx, dy) = (0..n)
        .map(|i| {
            let a = angle_min + inc * i as f32;
            let (cb, sb) = (a.cos(), a.sin());
            (cb * cy - sb * sy, cb * sy + sb * cy)
        })
        .unzip();
    (angle_min, inc, dx, dy)
}

/// An interval between two beams still yields a beam (the one below
/// it), so that whether it holds one is never a branch; one holding
/// beams yields them and the one below.
#[test]
fn an_interval_yields_the_beam_below_it_too() {
    let (dx, dy) = (vec![1.0; 100], vec![0.0; 100]);
    let fan = Fan {
        ox: 0.0,
        oy: 0.0,
        yaw: 0.0,
        angle_min: -0.5,
        increment: 0.01,
        dx: &dx,
        dy: &dy,
    };
    let ends = (99.0, 100.0);
    let got = |lo: f32, hi: f32| {
        let mut got = Vec::new();
        fan.beams(lo, hi, ends, |i0, i1| got.push((i0, i1)));
        got
    };
    // Between beams 10 (-0.40) and 11 (-0.39).
    assert_eq!(got(-0.398, -0.392), vec![(10, 10)]);
    // Beams 11 to 13, and 10.
    assert_eq!(got(-0.395, -0.365), vec![(10, 13)]);
    // Before the first beam or beyond the last: none.
    assert_eq!(got(-0.7, -0.6), vec![]);
    assert_eq!(got(0.6, 0.7), vec![]);
}

#[test]
fn atan2_approximation_is_within_its_bound() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut worst = 0.0f32;
    for _ in 0..200_000 {
        let (y, x): (f32, f32) = (rng.random_range(-9.0..9.0), rng.random_range(-9.0..9.0));
        let e = (atan2_approx(y, x) - y.atan2(x)).abs();
        worst = worst.max(e.min(core::f32::consts::TAU - e));
    }
    for (y, x) in [(0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0), (1.0, 1.0)] {
        let e = (atan2_approx(y, x) - f32::atan2(y, x)).abs();
        worst = worst.max(e.min(core::f32::consts::TAU - e));
    }
    assert!(worst < 1.2e-5, "{worst}");
    assert!(worst * 10.0 < ANGLE_MARGIN);
}

/// The sweep must give exactly the nearest of all intersections (the
/// brute force over every object), for every beam, bit for bit.
#[test]
fn sweep_is_bit_identical_to_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut circles: Vec<Circle> = (0..600)
        .map(|_| Circle {
            x: rng.random_range(-12.0..12.0),
            y: rng.random_range(-3.0..3.0),
            r: rng.random_range(0.0025..0.02),
        })
        .collect();
    // A few large ones, which the sensor may stand next to or inside.
    circles.extend((0..20).map(|_| Circle {
        x: rng.random_range(-6.0..6.0),
        y: rng.random_range(-2.0..2.0),
        r: rng.random_range(0.1..0.6),
    }));
    let segments = random_segments(&mut rng, 150, -12.0..12.0, -3.0..3.0, 0.02..2.0);
    let scene = Scene::new(circles, segments, 0.2);
    let mut out = vec![0.0; 1081];
    let (mut hits, mut misses) = (0, 0);
    for k in 0..300 {
        let (ox, oy): (f32, f32) = (rng.random_range(-8.0..8.0), rng.random_range(-2.5..2.5));
        // Any heading, including several turns either way.
        let yaw: f32 = rng.random_range(-20.0..20.0);
        let max = if k % 3 == 0 { 3.0 } else { 10.0 };
        let (fov, n) = if k % 5 == 0 {
            (6.0, 700) // nearly all round: no convex blind wedge
        } else if k % 7 == 0 {
            (0.5, 3) // fewer beams than a block of tests
        } else if k % 11 == 0 {
            (0.5, 5) // one block and a clamped overlapping tail
        } else {
            (270f32.to_radians(), 1081)
        };
        let (angle_min, increment, dx, dy) = fan_dirs(n, fov, yaw);
        let fan = Fan {
            ox,
            oy,
            yaw,
            angle_min,
            increment,
            dx: &dx,
            dy: &dy,
        };
        scene.cast_fan(&fan, max, &mut out);
        for i in 0..n {
            let b = brute(&scene, ox, oy, dx[i], dy[i], max);
            let got = (out[i] <= max).then_some(out[i]);
            assert_eq!(
                got.map(f32::to_bits),
                b.map(f32::to_bits),
                "beam {i} from ({ox}, {oy}) yaw {yaw}: {got:?} vs {b:?}"
            );
            if b.is_some() {
                hits += 1;
            } else {
                misses += 1;
                assert_eq!(out[i], f32::INFINITY);
            }
        }
    }
    assert!(hits > 20_000 && misses > 20_000, "{hits} {misses}");
}

/// More circles (and segments) in one cell than a sweep finds the beams
/// of at once: every chunk of them is tested.
#[test]
fn sweep_tests_every_chunk_of_a_crowded_cell() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let circles: Vec<Circle> = (0..5 * SPAN_CHUNK + 7)
        .map(|_| Circle {
            x: rng.random_range(3.05..3.95),
            y: rng.random_range(0.05..0.95),
            r: rng.random_range(0.001..0.004),
        })
        .collect();
    let segments: Vec<Segment> = (0..3 * SPAN_CHUNK + 5)
        .map(|_| {
            let (x, y): (f32, f32) = (rng.random_range(5.2..5.8), rng.random_range(0.2..0.8));
            let a: f32 = rng.random_range(0.0..6.3);
            Segment {
                ax: x,
                ay: y,
                bx: x + 0.1 * a.cos(),
                by: y + 0.1 * a.sin(),
            }
        })
        .collect();
    let scene = Scene::new(circles, segments, 0.2);
    let (angle_min, increment, dx, dy) = fan_dirs(1081, 270f32.to_radians(), 0.1);
    let fan = Fan {
        ox: 0.0,
        oy: 0.5,
        yaw: 0.1,
        angle_min,
        increment,
        dx: &dx,
        dy: &dy,
    };
    let mut out = vec![0.0; 1081];
    scene.cast_fan(&fan, 10.0, &mut out);
    let mut hits = 0;
    for i in 0..1081 {
        let b = brute(&scene, 0.0, 0.5, dx[i], dy[i], 10.0);
        let got = (out[i] <= 10.0).then_some(out[i]);
        assert_eq!(got.map(f32::to_bits), b.map(f32::to_bits), "beam {i}");
        hits += usize::from(b.is_some());
    }
    assert!(hits > 30, "{hits}");
}

#[test]
fn sweep_agrees_with_the_grid_in_a_field() {
    let spec = crate::FieldSpec {
        length: 30.0,
        leaves_per_plant: 1.0,
        weeds_per_m2: 2.0,
        fallen_stalks_per_100m: 20.0,
        ..Default::default()
    };
    let field = crate::Field::generate(&spec, 5);
    let scene = field.scan_scene();
    let g = row_core::BeamGeometry::UST10LX;
    let mut out = vec![0.0; 1081];
    for k in 0..60 {
        let c = field.layout.centre(1.0 + k as f32 * 0.45);
        let yaw = c.theta + 0.3 * ((k as f32) * 0.7).sin();
        let (cy, sy) = (yaw.cos(), yaw.sin());
        let (dx, dy): (Vec<f32>, Vec<f32>) = (0..1081)
            .map(|i| {
                let (cb, sb) = (g.angle(i).cos(), g.angle(i).sin());
                (cb * cy - sb * sy, cb * sy + sb * cy)
            })
            .unzip();
        let fan = Fan {
            ox: c.x,
            oy: c.y,
            yaw,
            angle_min: g.angle_min,
            increment: g.angle_increment,
            dx: &dx,
            dy: &dy,
        };
        scene.cast_fan(&fan, 10.0, &mut out);
        for i in 0..1081 {
            let grid = scene.cast(c.x, c.y, dx[i], dy[i], 10.0);
            let got = (out[i] <= 10.0).then_some(out[i]);
            assert_eq!(got.map(f32::to_bits), grid.map(f32::to_bits), "beam {i}");
        }
    }
}

#[test]
fn circle_distance_is_analytic() {
    // A circle of radius 0.5 at (3, 0): the ray along +x hits at 2.5; a ray
    // at angle a hits at 3 cos a - sqrt(0.25 - 9 sin² a).
    let scene = Scene::new(
        vec![Circle {
            x: 3.0,
            y: 0.0,
            r: 0.5,
        }],
        vec![],
        0.2,
    );
    let t = scene.cast(0.0, 0.0, 1.0, 0.0, 10.0).unwrap();
    assert!((t - 2.5).abs() < 1e-5, "{t}");
    for a in [0.05f32, 0.1, -0.12, 0.16] {
        let expected = 3.0 * a.cos() - (0.25 - 9.0 * a.sin().powi(2)).sqrt();
        let t = scene.cast(0.0, 0.0, a.cos(), a.sin(), 10.0).unwrap();
        assert!((t - expected).abs() < 1e-4, "a={a}: {t} vs {expected}");
    }
    // Tangent-missing ray and out-of-range.
    assert!(scene
        .cast(0.0, 0.0, 0.17f32.cos(), 0.17f32.sin(), 10.0)
        .is_none());
    assert!(scene.cast(0.0, 0.0, 1.0, 0.0, 2.0).is_none());
    // From the far side, backwards.
    let t = scene.cast(6.0, 0.0, -1.0, 0.0, 10.0).unwrap();
    assert!((t - 2.5).abs() < 1e-5);
}

#[test]
fn segment_distance_is_analytic() {
    // A wall x = 2 from y = -1 to y = 1: a ray at angle a hits at 2 / cos a
    // while |2 tan a| <= 1.
    let scene = Scene::new(
        vec![],
        vec![Segment {
            ax: 2.0,
            ay: -1.0,
            bx: 2.0,
            by: 1.0,
        }],
        0.25,
    );
    for a in [0.0f32, 0.2, -0.4, 0.46] {
        let t = scene.cast(0.0, 0.0, a.cos(), a.sin(), 10.0).unwrap();
        assert!((t - 2.0 / a.cos()).abs() < 1e-4, "a={a}: {t}");
    }
    assert!(scene
        .cast(0.0, 0.0, 0.5f32.cos(), 0.5f32.sin(), 10.0)
        .is_none());
    // A diagonal segment y = x - 1 from (1,0) to (3,2); the ray along +y from
    // (2, -5) hits at y = 1, t = 6.
    let scene = Scene::new(
        vec![],
        vec![Segment {
            ax: 1.0,
            ay: 0.0,
            bx: 3.0,
            by: 2.0,
        }],
        0.1,
    );
    let t = scene.cast(2.0, -5.0, 0.0, 1.0, 10.0).unwrap();
    assert!((t - 6.0).abs() < 1e-4);
    // Origin outside the grid, pointing in.
    let t = scene.cast(-10.0, 0.5, 1.0, 0.0, 20.0).unwrap();
    assert!((t - 11.5).abs() < 1e-4, "{t}");
}

#[test]
fn grid_agrees_with_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let circles: Vec<Circle> = (0..400)
        .map(|_| Circle {
            x: rng.random_range(-5.0..5.0),
            y: rng.random_range(-5.0..5.0),
            r: rng.random_range(0.005..0.1),
        })
        .collect();
    let segments = random_segments(&mut rng, 100, -5.0..5.0, -5.0..5.0, 0.05..2.0);
    let scene = Scene::new(circles, segments, 0.3);
    for _ in 0..3000 {
        let (ox, oy): (f32, f32) = (rng.random_range(-6.0..6.0), rng.random_range(-6.0..6.0));
        let a: f32 = rng.random_range(0.0..6.3);
        let (dx, dy) = (a.cos(), a.sin());
        let g = scene.cast(ox, oy, dx, dy, 8.0);
        let b = brute(&scene, ox, oy, dx, dy, 8.0);
        match (g, b) {
            (Some(g), Some(b)) => assert!((g - b).abs() < 1e-4, "{g} {b}"),
            (None, None) => {}
            other => panic!("grid {other:?} at ({ox},{oy}) dir {a}"),
        }
    }
}
