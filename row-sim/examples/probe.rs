//! Prints the `pl` row finder's measurement against the truth every 0.5 m
//! along a scenario's lane: `probe [SCENARIO]`.

use rand::SeedableRng;
use row_core::{FollowerConfig, HistogramRowFinder, Instant, RowFinder};
use row_sim::{
    lidar::{SensorPose, SimLidar},
    scoring::Truth,
    Field,
};

fn main() {
    let mut spec = row_sim::scenario(&std::env::args().nth(1).unwrap_or("lane-a".into())).unwrap();
    if std::env::var("CLEAN").is_ok() {
        spec.leaves_per_plant = 0.0;
        spec.weeds_per_m2 = 0.0;
    }
    let field = Field::generate(&spec, 0);
    let cfg = FollowerConfig::for_lane_width(spec.lane_width);
    let mut finder: HistogramRowFinder<1081> = HistogramRowFinder::new(cfg.finder).unwrap();
    let mut lidar = SimLidar::new(
        &spec.lidar,
        40.0,
        0.0,
        rand_chacha::ChaCha8Rng::seed_from_u64(1),
    );
    let mut s = 5.0;
    let mut prior = 0.0;
    while s < 30.0 {
        let c = field.layout.centre(s);
        let off = 0.05 * (s * 0.7).sin();
        let (x, y) = field.layout.point(s, off);
        let pose = SensorPose {
            x,
            y,
            yaw: c.theta + 0.05,
        };
        lidar.capture(
            field.scan_scene(),
            pose,
            Instant::from_millis((s * 1000.0) as u64),
        );
        let t = Truth::at(&field.layout, pose, s);
        let m = finder.find(lidar.last_scan(), prior);
        prior = m.heading;
        println!("s={s:.2} truth dl={:.3} dr={:.3} h={:.1} | meas dl={:.3} dr={:.3} h={:.1} vl={} vr={} L:{:?} pts {} R:{:?} pts {}",
            t.d_left, t.d_right, t.heading.to_degrees(), m.d_left, m.d_right, m.heading.to_degrees(), m.valid_left, m.valid_right,
            m.left.verdict, m.left.points, m.right.verdict, m.right.points);
        s += 0.5;
    }
}
