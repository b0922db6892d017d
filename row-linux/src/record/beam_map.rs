//! Mapping a `sensor_msgs/msg/LaserScan` of any beam layout onto the row
//! finder's beams (the UST-10LX: 1081 beams, 0.25° apart, ±135°).
//!
//! A scan already in the finder's layout is copied as it is, geometry
//! included, so a rowfollow recording replays bit for bit. Any other layout
//! is resampled by mutual nearest neighbour: finder beam `i` takes source
//! beam `j` when `j` is the source beam nearest to `i`'s angle *and* `i` is
//! the finder beam nearest to `j`'s. Ranges are never interpolated (a blend
//! of a stalk and the background is neither), no source beam is used twice,
//! and the angle error is at most half a beam step. Finder beams with no
//! partner have no return.
//!
//! Refused, with the reason: no beams, more than 100 000 beams, angles or
//! range limits that are not finite or not ordered, beams more than 2° apart
//! (rows would be too sparse), and scans that do not cover at least -90° to
//! +90° (the finder looks at the rows beside the robot as well as ahead).
//! A LiDAR mounted upside down or turned must be corrected before replay.

use std::f64::consts::{PI, TAU};

use row_core::{BeamGeometry, Scan};

use super::ros_msgs::LaserScan;

/// How a scan was brought onto the finder's beams.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BeamMapping {
    /// Same layout: copied as it is.
    Exact,
    /// Another layout: resampled; `used` finder beams got a source beam.
    Resampled {
        /// Finder beams that received a range.
        used: usize,
    },
}

/// Most beams a scan may have.
pub const MAX_BEAMS: usize = 100_000;

/// Widest beam step accepted, radians (2°).
pub const MAX_STEP: f64 = 2.0 * PI / 180.0;

/// Angular tolerance for "the same layout", radians.
const SAME_ANGLE: f64 = 1e-6;

/// Fills `out` from `msg` (stamp not set). The error is a phrase saying why
/// the scan cannot be used.
pub fn map_laser_scan<const N: usize>(
    msg: &LaserScan,
    target: &BeamGeometry,
    out: &mut Scan<N>,
) -> Result<BeamMapping, String> {
    let n = msg.ranges.len();
    if n == 0 {
        return Err("a scan has no beams".into());
    }
    if n > MAX_BEAMS {
        return Err(format!("a scan has {n} beams (at most {MAX_BEAMS})"));
    }
    let (min, inc) = (f64::from(msg.angle_min), f64::from(msg.angle_increment));
    if !(min.is_finite() && inc.is_finite() && inc != 0.0) {
        return Err(format!(
            "angle_min {} and angle_increment {} do not describe beams",
            msg.angle_min, msg.angle_increment
        ));
    }
    let (range_min, range_max) = (msg.range_min, msg.range_max);
    if !(range_min.is_finite()
        && range_max.is_finite()
        && range_min >= 0.0
        && range_min < range_max)
    {
        return Err(format!(
            "range_min {range_min} and range_max {range_max} are not finite, ordered limits"
        ));
    }
    if n == N
        && (min - f64::from(target.angle_min)).abs() <= SAME_ANGLE
        && (inc - f64::from(target.angle_increment)).abs() <= SAME_ANGLE / N as f64
    {
        out.geometry = BeamGeometry {
            angle_min: msg.angle_min,
            angle_increment: msg.angle_increment,
            range_min,
            range_max,
        };
        out.raw_mut().copy_from_slice(&msg.ranges);
        return Ok(BeamMapping::Exact);
    }
    if inc.abs() > MAX_STEP {
        return Err(format!(
            "its beams are {:.2}° apart (at most {:.0}°)",
            inc.abs().to_degrees(),
            MAX_STEP.to_degrees()
        ));
    }
    // Walk the source beams in ascending angle: beam `k` of the ascending
    // order is message beam `k` (inc > 0) or `n - 1 - k` (inc < 0).
    let (asc_min, step) = if inc > 0.0 {
        (min, inc)
    } else {
        (min + inc * (n - 1) as f64, -inc)
    };
    let source_index = |k: usize| if inc > 0.0 { k } else { n - 1 - k };
    let (t_min, t_inc) = (
        f64::from(target.angle_min),
        f64::from(target.angle_increment),
    );
    if t_inc.is_nan() || t_inc <= 0.0 {
        return Err("the row finder's geometry is not ascending".into());
    }
    // Nearest ascending source beam to angle `a`, if one lies within half a step.
    let nearest_source = |a: f64| -> Option<usize> {
        let d = (a - asc_min).rem_euclid(TAU);
        for d in [d, d - TAU] {
            // Clamped, so an angle half a step past either end still finds it.
            let k = (d / step).round().clamp(0.0, (n - 1) as f64);
            if (d - k * step).abs() <= 0.5 * step + 1e-6 {
                return Some(k as usize);
            }
        }
        None
    };
    let wrap = |a: f64| (a + PI).rem_euclid(TAU) - PI;
    // The finder needs -90°..90°: every target beam there must have a source
    // beam within half a step.
    let half_pi = 0.5 * PI;
    for i in 0..N {
        let a = t_min + t_inc * i as f64;
        if a.abs() <= half_pi && nearest_source(a).is_none() {
            let last = asc_min + step * (n - 1) as f64;
            return Err(format!(
                "they cover {:.1}° to {:.1}° and the row finder needs at least -90° to 90°",
                wrap(asc_min).to_degrees(),
                wrap(last).to_degrees()
            ));
        }
    }
    out.geometry = BeamGeometry {
        angle_min: target.angle_min,
        angle_increment: target.angle_increment,
        range_min,
        range_max,
    };
    let mut used = 0;
    let ranges = out.raw_mut();
    for (i, r) in ranges.iter_mut().enumerate() {
        *r = f32::NAN;
        let a = t_min + t_inc * i as f64;
        let Some(k) = nearest_source(a) else { continue };
        let s = wrap(asc_min + step * k as f64);
        let back = ((s - t_min) / t_inc).round();
        if back == i as f64 {
            if let Some(v) = msg.ranges.get(source_index(k)) {
                *r = *v;
                used += 1;
            }
        }
    }
    Ok(BeamMapping::Resampled { used })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan_msg(min_deg: f64, inc_deg: f64, n: usize) -> LaserScan {
        let last = n.max(1) - 1;
        LaserScan {
            angle_min: min_deg.to_radians() as f32,
            angle_increment: inc_deg.to_radians() as f32,
            angle_max: (min_deg + inc_deg * last as f64).to_radians() as f32,
            range_min: 0.05,
            range_max: 12.0,
            ranges: (0..n).map(|j| 1.0 + j as f32).collect(),
            ..Default::default()
        }
    }

    #[test]
    fn same_layout_is_copied_exactly() {
        let g = BeamGeometry::UST10LX;
        let mut msg = scan_msg(-135.0, 0.25, 1081);
        msg.angle_min = g.angle_min;
        msg.angle_increment = g.angle_increment;
        let mut out: Scan<1081> = Scan::default();
        assert_eq!(map_laser_scan(&msg, &g, &mut out), Ok(BeamMapping::Exact));
        assert_eq!(out.raw()[..], msg.ranges[..]);
        assert_eq!(out.geometry.range_max, 12.0);
    }

    #[test]
    fn coarser_full_circle_fills_one_beam_each() {
        // A 360° LiDAR at 1°, angle_min 0 (angles past 180° are to the right).
        let msg = scan_msg(0.0, 1.0, 360);
        let mut out: Scan<1081> = Scan::default();
        let m = map_laser_scan(&msg, &BeamGeometry::UST10LX, &mut out).unwrap();
        assert_eq!(m, BeamMapping::Resampled { used: 271 });
        // Straight ahead: source beam 0 (0°) lands on finder beam 540.
        assert_eq!(out.raw()[540], 1.0);
        // 10° left: source beam 10 at finder beam 580.
        assert_eq!(out.raw()[580], 11.0);
        // 10° right: source beam 350 at finder beam 500.
        assert_eq!(out.raw()[500], 351.0);
        assert!(out.raw()[541].is_nan());
    }

    #[test]
    fn clockwise_scans_are_reversed() {
        let msg = scan_msg(90.0, -0.5, 361);
        let mut out: Scan<1081> = Scan::default();
        map_laser_scan(&msg, &BeamGeometry::UST10LX, &mut out).unwrap();
        // Source beam 0 at +90° → finder beam 900; beam 360 at -90° → 180.
        assert_eq!(out.raw()[900], 1.0);
        assert_eq!(out.raw()[180], 361.0);
        assert_eq!(out.raw()[540], 181.0);
    }

    #[test]
    fn narrow_sparse_or_broken_scans_are_refused() {
        let g = BeamGeometry::UST10LX;
        let mut out: Scan<1081> = Scan::default();
        let narrow = map_laser_scan(&scan_msg(-60.0, 0.5, 241), &g, &mut out).unwrap_err();
        assert!(narrow.contains("-90° to 90°"), "{narrow}");
        let sparse = map_laser_scan(&scan_msg(-180.0, 5.0, 72), &g, &mut out).unwrap_err();
        assert!(sparse.contains("apart"), "{sparse}");
        let mut bad = scan_msg(-135.0, 0.25, 1081);
        bad.angle_increment = f32::NAN;
        assert!(map_laser_scan(&bad, &g, &mut out).is_err());
        let mut limits = scan_msg(-135.0, 0.25, 1081);
        limits.range_max = 0.0;
        assert!(map_laser_scan(&limits, &g, &mut out).is_err());
        let empty = scan_msg(-135.0, 0.25, 0);
        assert!(map_laser_scan(&empty, &g, &mut out).is_err());
    }
}
