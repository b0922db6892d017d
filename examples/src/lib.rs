//! Shared helpers of the examples.

use row_core::UST10LX_BEAMS;

/// The 40 example scans of `examples/data/straight-lane.csv`.
pub fn lane_scans() -> Vec<[f32; UST10LX_BEAMS]> {
    let text = include_str!("../data/straight-lane.csv");
    text.lines()
        .map(|line| {
            let mut out = [f32::NAN; UST10LX_BEAMS];
            for (slot, v) in out.iter_mut().zip(line.split(',')) {
                *slot = v.parse().unwrap_or(f32::NAN);
            }
            out
        })
        .collect()
}
