//! A `sensor_msgs/msg/LaserScan` of any layout (angular range, beam count,
//! direction of sweep, rate) brought onto row-core's scan buffer: the
//! UST-10LX's 1081 beams, 0.25° apart, ±135°, in the robot frame (x forward,
//! y left, the LiDAR's centre as origin).
//!
//! Each source beam is turned by the LiDAR's mounting ([`Mount`]: its yaw
//! on the robot, mirrored if it is mounted upside down, and its lateral
//! offset from the robot's centre line, removed so that the follower centres
//! the robot and not the sensor) and put into the buffer beam nearest its
//! direction; where two source beams fall into one buffer beam the nearer
//! return is kept (a finer LiDAR), and buffer beams no source beam reaches
//! have no return (a coarser one). Ranges are never interpolated.
//!
//! REP 117: +inf is no return, NaN an invalid measurement (both "no
//! return" for the row finder), −inf too close: something stands nearer
//! than `range_min`, kept as a return at `range_min`. A finite range outside the
//! message's own `range_min`..`range_max` breaks the convention and refuses
//! the scan, as do geometry that does not describe beams, more than
//! [`MAX_BEAMS`] beams, beams more than [`MAX_STEP_DEG`] apart, and a scan
//! that does not cover −90°..90° around the robot's nose (the row finder
//! looks beside the robot as well as ahead).

use row_core::{BeamGeometry, Scan, UST10LX_BEAMS};

use crate::msg::LaserScan;

/// Most beams a scan may have.
pub const MAX_BEAMS: usize = 100_000;

/// The range a "too close" beam (−inf) is given where the message's
/// `range_min` is 0, m.
pub const MIN_RANGE_M: f32 = 0.001;

/// Widest beam step accepted, degrees.
pub const MAX_STEP_DEG: f64 = 2.0;

/// Where the LiDAR sits on the robot.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Mount {
    /// Its forward offset from the robot's origin, m (the robot frame's
    /// origin is the LiDAR's centre: recorded for the diagnostics only).
    pub x: f64,
    /// Its lateral offset, m (left positive).
    pub y: f64,
    /// The angle of its x axis from the robot's, rad (left positive).
    pub yaw: f64,
    /// Mounted upside down: its angles run clockwise seen from above.
    pub flipped: bool,
}

impl Mount {
    /// The mount a transform from the robot's frame to the LiDAR's gives
    /// (translation in m, rotation as a unit quaternion x, y, z, w).
    pub fn from_transform(t: [f64; 3], q: [f64; 4]) -> Option<Mount> {
        let [x, y, z, w] = q;
        let n = (x * x + y * y + z * z + w * w).sqrt();
        if !(n.is_finite() && n > 1e-9 && t.iter().all(|v| v.is_finite())) {
            return None;
        }
        let (x, y, z, w) = (x / n, y / n, z / n, w / n);
        // Rotation matrix columns: the LiDAR's x axis in the robot frame
        // (r00, r10) and the z component of its z axis (r22).
        let r00 = 1.0 - 2.0 * (y * y + z * z);
        let r10 = 2.0 * (x * y + z * w);
        let r22 = 1.0 - 2.0 * (x * x + y * y);
        Some(Mount {
            x: t[0],
            y: t[1],
            yaw: r10.atan2(r00),
            flipped: r22 < 0.0,
        })
    }
}

/// Why a scan was refused, one phrase.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Refused(pub String);

impl core::fmt::Display for Refused {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Fills `out`'s ranges and geometry from `msg` as seen from `mount`
/// (stamps are left to the caller). Returns how many buffer beams got a
/// return.
pub fn map_scan(
    msg: &LaserScan,
    mount: &Mount,
    out: &mut Scan<UST10LX_BEAMS>,
) -> Result<usize, Refused> {
    let n = msg.ranges.len();
    if n == 0 {
        return Err(Refused("the scan has no beams".into()));
    }
    if n > MAX_BEAMS {
        return Err(Refused(format!(
            "the scan has {n} beams (at most {MAX_BEAMS})"
        )));
    }
    let (min, inc) = (f64::from(msg.angle_min), f64::from(msg.angle_increment));
    if !(min.is_finite() && inc.is_finite() && inc != 0.0) {
        return Err(Refused(format!(
            "angle_min {} and angle_increment {} do not describe beams",
            msg.angle_min, msg.angle_increment
        )));
    }
    if inc.abs() > MAX_STEP_DEG.to_radians() {
        return Err(Refused(format!(
            "its beams are {:.2}° apart (at most {MAX_STEP_DEG:.0}°)",
            inc.abs().to_degrees()
        )));
    }
    let (range_min, range_max) = (msg.range_min, msg.range_max);
    if !(range_min.is_finite()
        && range_max.is_finite()
        && range_min >= 0.0
        && range_min < range_max)
    {
        return Err(Refused(format!(
            "range_min {range_min} and range_max {range_max} are not finite, ordered limits"
        )));
    }
    if let Some((j, r)) = msg
        .ranges
        .iter()
        .enumerate()
        .find(|(_, r)| r.is_finite() && !(**r >= range_min && **r <= range_max))
    {
        return Err(Refused(format!(
            "beam {j} has range {r} m, outside range_min {range_min} m to range_max {range_max} m (REP 117: +inf for no return, -inf for too close)"
        )));
    }
    let target = BeamGeometry::UST10LX;
    let (t_min, t_inc) = (
        f64::from(target.angle_min),
        f64::from(target.angle_increment),
    );
    let wrap = |a: f64| {
        let w = (a + core::f64::consts::PI).rem_euclid(core::f64::consts::TAU);
        w - core::f64::consts::PI
    };
    let sign = if mount.flipped { -1.0 } else { 1.0 };
    let index = |a: f64| -> Option<usize> {
        let k = ((wrap(a) - t_min) / t_inc).round();
        (k >= 0.0 && k < UST10LX_BEAMS as f64).then_some(k as usize)
    };
    // Coverage: every buffer beam within ±90° must be within half a source
    // step of some source beam's direction.
    let mut covered = [false; UST10LX_BEAMS];
    let half = (0.5 * inc.abs() / t_inc).ceil() as usize + 1;
    let lateral = mount.y.abs() > 1e-4;
    let ranges = out.raw_mut();
    ranges.fill(f32::NAN);
    let mut used = 0usize;
    for (j, &r) in msg.ranges.iter().enumerate() {
        let a = mount.yaw + sign * (min + inc * j as f64);
        if let Some(k) = index(a) {
            for c in covered
                .iter_mut()
                .take((k + half + 1).min(UST10LX_BEAMS))
                .skip(k.saturating_sub(half))
            {
                *c = true;
            }
        }
        // REP 117: -inf is a return nearer than the sensor can measure,
        // kept as one at the nearest distance it reports (something is
        // there); +inf and NaN are no return.
        let r = if r == f32::NEG_INFINITY {
            range_min.max(MIN_RANGE_M)
        } else {
            r
        };
        if !r.is_finite() {
            continue;
        }
        let (range, angle) = if lateral {
            let px = f64::from(r) * a.cos();
            let py = f64::from(r) * a.sin() + mount.y;
            ((px * px + py * py).sqrt() as f32, py.atan2(px))
        } else {
            (r, a)
        };
        let Some(k) = index(angle) else { continue };
        if let Some(slot) = ranges.get_mut(k) {
            if slot.is_nan() {
                used += 1;
                *slot = range;
            } else if range < *slot {
                *slot = range;
            }
        }
    }
    let half_pi = core::f64::consts::FRAC_PI_2 + 1e-9;
    let gap = covered
        .iter()
        .enumerate()
        .find(|(i, c)| !**c && (t_min + t_inc * *i as f64).abs() <= half_pi);
    if let Some((i, _)) = gap {
        let last = min + inc * (n - 1) as f64;
        return Err(Refused(format!(
            "its beams cover {:.1}° to {:.1}° on the robot (nothing at {:.1}°) and the row finder needs at least -90° to 90°",
            (mount.yaw + sign * min.min(last)).to_degrees(),
            (mount.yaw + sign * min.max(last)).to_degrees(),
            (t_min + t_inc * i as f64).to_degrees()
        )));
    }
    out.geometry = BeamGeometry {
        range_min,
        // A lateral shift can move a return beyond the sensor's own limit.
        range_max: if lateral {
            range_max + mount.y.abs() as f32
        } else {
            range_max
        },
        ..target
    };
    Ok(used)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn scan(min_deg: f64, inc_deg: f64, n: usize, r: f32) -> LaserScan {
        LaserScan {
            angle_min: min_deg.to_radians() as f32,
            angle_max: (min_deg + inc_deg * n.saturating_sub(1) as f64).to_radians() as f32,
            angle_increment: inc_deg.to_radians() as f32,
            range_min: 0.02,
            range_max: 30.0,
            ranges: vec![r; n],
            ..LaserScan::default()
        }
    }

    fn buffer() -> Box<Scan<UST10LX_BEAMS>> {
        Box::new(Scan::empty(BeamGeometry::UST10LX))
    }

    #[test]
    fn a_ust10lx_scan_is_copied_beam_for_beam() {
        let mut msg = scan(-135.0, 0.25, 1081, 1.0);
        for (i, r) in msg.ranges.iter_mut().enumerate() {
            *r = 0.5 + i as f32 * 0.001;
        }
        let mut out = buffer();
        assert_eq!(map_scan(&msg, &Mount::default(), &mut out), Ok(1081));
        assert_eq!(out.raw().as_slice(), msg.ranges.as_slice());
        assert_eq!(out.geometry.range_max, 30.0);
    }

    #[test]
    fn rep_117_infinities_nan_and_out_of_limit_ranges() {
        let mut msg = scan(-135.0, 0.25, 1081, 1.0);
        msg.ranges[10] = f32::INFINITY;
        msg.ranges[11] = f32::NEG_INFINITY;
        msg.ranges[12] = f32::NAN;
        let mut out = buffer();
        assert_eq!(map_scan(&msg, &Mount::default(), &mut out), Ok(1079));
        assert!(out.raw()[10].is_nan() && out.raw()[12].is_nan());
        // Too close: a return at range_min, which the row finder believes.
        assert_eq!(out.raw()[11], msg.range_min);
        assert_eq!(out.range(11), Some(msg.range_min));
        msg.range_min = 0.0;
        map_scan(&msg, &Mount::default(), &mut out).unwrap();
        assert_eq!(out.range(11), Some(MIN_RANGE_M));
        msg.ranges[20] = 40.0;
        let e = map_scan(&msg, &Mount::default(), &mut out).unwrap_err();
        assert!(e.0.starts_with("beam 20 has range 40 m"), "{e}");
    }

    #[test]
    fn a_coarse_full_circle_lidar_and_a_reversed_sweep_map() {
        // RPLIDAR-like: 360 beams, 1°, sweeping clockwise from +180°.
        let msg = scan(180.0, -1.0, 360, 2.0);
        let mut out = buffer();
        let used = map_scan(&msg, &Mount::default(), &mut out).unwrap();
        assert_eq!(used, 271, "1° beams inside ±135°");
        // Beam straight ahead (index 540) has a return.
        assert_eq!(out.raw()[540], 2.0);
    }

    #[test]
    fn a_narrow_or_sparse_scan_is_refused_with_its_coverage() {
        let mut out = buffer();
        let e = map_scan(&scan(-35.0, 0.333, 211, 1.0), &Mount::default(), &mut out).unwrap_err();
        assert!(e.0.contains("needs at least -90° to 90°"), "{e}");
        let e = map_scan(&scan(-180.0, 5.0, 72, 1.0), &Mount::default(), &mut out).unwrap_err();
        assert!(e.0.contains("5.00° apart"), "{e}");
        let e = map_scan(&scan(0.0, 0.25, 0, 1.0), &Mount::default(), &mut out).unwrap_err();
        assert_eq!(e.0, "the scan has no beams");
    }

    #[test]
    fn the_mount_turns_mirrors_and_centres() {
        // Turned 90° left: its beam at -90° points straight ahead.
        let mount = Mount::from_transform(
            [0.3, 0.0, 0.2],
            [
                0.0,
                0.0,
                (0.25f64 * core::f64::consts::PI).sin(),
                (0.25f64 * core::f64::consts::PI).cos(),
            ],
        )
        .unwrap();
        assert!((mount.yaw - core::f64::consts::FRAC_PI_2).abs() < 1e-9 && !mount.flipped);
        let mut msg = scan(-180.0, 0.25, 1440, f32::INFINITY);
        msg.ranges[360] = 1.5; // -90°
        let mut out = buffer();
        assert_eq!(map_scan(&msg, &mount, &mut out), Ok(1));
        assert_eq!(out.raw()[540], 1.5);
        // Upside down (rolled 180°): its +10° is the robot's -10°.
        let flipped = Mount::from_transform([0.0; 3], [1.0, 0.0, 0.0, 0.0]).unwrap();
        assert!(flipped.flipped);
        let mut msg = scan(-135.0, 0.25, 1081, f32::INFINITY);
        msg.ranges[580] = 1.0;
        assert_eq!(map_scan(&msg, &flipped, &mut out), Ok(1));
        assert_eq!(out.raw()[500], 1.0);
        // 0.1 m left of the centre line: a point 0.4 m to the sensor's right
        // is 0.3 m right of the robot's centre line.
        let shifted = Mount {
            y: 0.1,
            ..Mount::default()
        };
        let mut msg = scan(-135.0, 0.25, 1081, f32::INFINITY);
        msg.ranges[180] = 0.4; // -90°
        assert_eq!(map_scan(&msg, &shifted, &mut out), Ok(1));
        assert!((out.raw()[180] - 0.3).abs() < 1e-6);
    }

    proptest! {
        #[test]
        fn any_scan_maps_or_is_refused_without_panicking(
            min in -7.0f32..7.0, inc in -0.1f32..0.1, n in 0usize..3000,
            r in prop::collection::vec(prop::num::f32::ANY, 0..64),
            rmin in -1.0f32..1.0, rmax in -1.0f32..40.0, yaw in -4.0f64..4.0, y in -0.5f64..0.5,
        ) {
            let msg = LaserScan {
                angle_min: min, angle_increment: inc, range_min: rmin, range_max: rmax,
                ranges: (0..n).map(|i| r.get(i % r.len().max(1)).copied().unwrap_or(1.0)).collect(),
                ..LaserScan::default()
            };
            let mut out = buffer();
            if let Ok(used) = map_scan(&msg, &Mount { y, yaw, ..Mount::default() }, &mut out) {
                prop_assert!(used <= UST10LX_BEAMS);
                prop_assert_eq!(out.raw().iter().filter(|r| !r.is_nan()).count(), used);
            }
        }
    }
}
