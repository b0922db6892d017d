//! Simulated scans for the virtual UST-10LX: the sensor in a row-sim field,
//! either carried down the lane centre at a steady speed (`row-follow
//! emulate`) or wherever a simulated robot is (closed loop through the
//! network, in tests).

use std::sync::{Arc, Mutex};

use row_core::Instant;
use row_sim::field::stream;
use row_sim::lidar::SensorPose;
use row_sim::{Field, FieldSpec, SimLidar};

use crate::scip::ScanSource;

/// Where the sensor is for each scan.
pub enum Carrier {
    /// Down the lane centre from `start` (m) at `speed` (m/s), aligned with the
    /// rows, starting over at the end of the lane.
    Centreline {
        /// Along-lane distance of the first scan, metres.
        start: f32,
        /// Speed, m/s.
        speed: f32,
    },
    /// At the pose another thread (a simulated robot) keeps up to date.
    Shared(Arc<Mutex<SensorPose>>),
}

/// Scans of a simulated field, served by the emulator.
pub struct FieldScanSource {
    field: Field,
    lidar: SimLidar,
    carrier: Carrier,
    first_stamp_ms: Option<u32>,
}

impl FieldScanSource {
    /// Scans of the field `spec` generates with `seed`, carried by `carrier`.
    pub fn new(spec: &FieldSpec, seed: u64, carrier: Carrier) -> Self {
        let field = Field::generate(spec, seed);
        let rng = stream(seed, &spec.name, 0xe3a1);
        let lidar = SimLidar::new(&spec.lidar, spec.lidar.rate, spec.ground_hits_prob, rng);
        FieldScanSource {
            field,
            lidar,
            carrier,
            first_stamp_ms: None,
        }
    }

    fn pose(&mut self, stamp_ms: u32) -> SensorPose {
        match &self.carrier {
            Carrier::Centreline { start, speed } => {
                let first = *self.first_stamp_ms.get_or_insert(stamp_ms);
                let t = f64::from(stamp_ms.wrapping_sub(first)) * 1e-3;
                let length = self.field.spec.length.max(1.0);
                let s = (start + (*speed as f64 * t) as f32) % length;
                let c = self.field.layout.centre(s);
                SensorPose {
                    x: c.x,
                    y: c.y,
                    yaw: c.theta,
                }
            }
            Carrier::Shared(pose) => pose.lock().map(|p| *p).unwrap_or(SensorPose {
                x: 0.0,
                y: 0.0,
                yaw: 0.0,
            }),
        }
    }
}

impl ScanSource for FieldScanSource {
    fn next_scan(&mut self, ranges_m: &mut [f32], stamp_ms: u32) {
        let pose = self.pose(stamp_ms);
        self.lidar.capture(
            self.field.scan_scene(),
            pose,
            Instant::from_millis(u64::from(stamp_ms)),
        );
        for (out, r) in ranges_m.iter_mut().zip(self.lidar.last_scan().raw()) {
            *out = *r;
        }
        self.lidar.clear();
    }
}
