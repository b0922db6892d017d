use row_core::field::{count_ahead, RowEndConfig};
use row_core::{BeamTable, Instant, RowState};
use row_sim::{field::stream, suite::field_serpentine, Field, SensorPose, SimLidar};
fn main() {
    let spec = field_serpentine();
    let f = Field::generate(&spec, 100);
    let mut lidar = SimLidar::new(&spec.lidar, 40.0, 0.0, stream(1, "x", 3));
    for s in [10.0f32, 30.0, 48.0, 48.86, 49.5] {
        let (x, y) = f.layout.point(s, 1.52);
        let yaw = f.layout.centre(s).theta;
        lidar.capture(
            f.scan_scene(),
            SensorPose { x, y, yaw },
            Instant::from_micros(1000),
        );
        let scan = lidar.last_scan().clone();
        let table = BeamTable::new(scan.geometry);
        let c = count_ahead(
            &scan,
            &table,
            &RowState::centred(0.76),
            &RowEndConfig::default(),
        );
        let mut pts = 0;
        for (i, r) in scan.raw().iter().enumerate() {
            if scan.is_believable(*r) {
                let a = scan.geometry.angle(i);
                let (px, py) = (r * a.cos(), r * a.sin());
                if px > 1.0 && px < 4.5 && py.abs() < 0.8 {
                    pts += 1;
                }
            }
        }
        println!("s {s}: {c:?} pts in box {pts} geom {:?}", scan.geometry);
    }
}
