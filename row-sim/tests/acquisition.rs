//! Every pipeline acquires the lane from a standing start at a bad pose:
//! within ±15° of the rows and ±40 % of the half-lane off centre, in a lane
//! up to 20 % narrower or wider than the nominal width it is configured for,
//! with leaves reaching into the lane, its estimate is within 3 cm of both
//! planting lines and 2° of the rows' heading after 20 scans (0.5 s at
//! 40 Hz, the robot standing).

use proptest::prelude::*;
use row_core::PipelineName;
use row_sim::acquisition::{estimates, within, LOCK_DISTANCE, LOCK_HEADING};
use row_sim::leaf_scans::{still_scans, StillPose};

const SCANS: usize = 20;

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn every_pipeline_acquires_within_20_scans(
        nominal in 0.6f32..1.0,
        width_factor in 0.8f32..1.2,
        offset_fraction in -0.4f32..0.4,
        heading_deg in -15.0f32..15.0,
        field_seed in any::<u64>(),
        lidar_seed in any::<u64>(),
    ) {
        let lane_width = nominal * width_factor;
        let pose = StillPose {
            lane_width,
            offset: offset_fraction * 0.5 * lane_width,
            heading: heading_deg.to_radians(),
            leaves: true,
            field_seed,
            lidar_seed,
        };
        let g = still_scans(&pose, SCANS);
        for &p in PipelineName::ALL {
            let e = estimates(p, nominal, &g);
            let last = e.last().copied();
            prop_assert!(
                last.is_some_and(|e| within(&e, &g)),
                "{p} (nominal {nominal:.3} m) after {SCANS} scans: {last:?}, truth {:?} \
                 (tolerance {LOCK_DISTANCE} m, {:.1}°)",
                g.truth,
                LOCK_HEADING.to_degrees()
            );
        }
    }
}
