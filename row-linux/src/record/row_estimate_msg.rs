//! `rowfollow_msgs/msg/RowEstimate`: rowfollow's own message for a row
//! estimate (and, in the simulator, for the ground truth in the same terms).

use row_core::{Instant, Report, RowState};

use super::cdr::{CdrError, CdrReader, CdrWriter};
use super::ros_msgs::{CdrFields, Header, RosMessage};
use super::schemas;

/// A row estimate on the wire. Units as in row-core: metres and radians.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RowEstimateMsg {
    /// Stamp of the scan it was computed from; frame `base_link`.
    pub header: Header,
    /// Distance from the LiDAR centre to the left row line, metres.
    pub d_left: f32,
    /// Distance from the LiDAR centre to the right row line, metres.
    pub d_right: f32,
    /// Heading relative to the rows, radians (nose toward the left row positive).
    pub heading: f32,
    /// The left row was found in this scan.
    pub valid_left: bool,
    /// The right row was found in this scan.
    pub valid_right: bool,
    /// Row-major 3×3 covariance of `(d_left, d_right, heading)`.
    pub covariance: [f32; 9],
}

impl RowEstimateMsg {
    /// The estimate of a follower's report (validity from its measurement).
    pub fn from_report(report: &Report, frame_id: &str) -> Self {
        let e = &report.estimate;
        let mut covariance = [0f32; 9];
        for (dst, src) in covariance.iter_mut().zip(e.covariance.iter().flatten()) {
            *dst = *src;
        }
        RowEstimateMsg {
            header: Header::new(report.stamp, frame_id),
            d_left: e.state.d_left,
            d_right: e.state.d_right,
            heading: e.state.heading,
            valid_left: report.measurement.valid_left,
            valid_right: report.measurement.valid_right,
            covariance,
        }
    }

    /// An exact state (ground truth): both sides valid, zero covariance.
    pub fn from_truth(stamp: Instant, state: RowState, frame_id: &str) -> Self {
        RowEstimateMsg {
            header: Header::new(stamp, frame_id),
            d_left: state.d_left,
            d_right: state.d_right,
            heading: state.heading,
            valid_left: true,
            valid_right: true,
            covariance: [0.0; 9],
        }
    }
}

impl RosMessage for RowEstimateMsg {
    const NAME: &'static str = "rowfollow_msgs/msg/RowEstimate";
    const DEFINITION: &'static str = schemas::ROW_ESTIMATE;
}

impl CdrFields for RowEstimateMsg {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        self.header.encode_fields(w);
        w.f32(self.d_left);
        w.f32(self.d_right);
        w.f32(self.heading);
        w.bool(self.valid_left);
        w.bool(self.valid_right);
        for c in self.covariance {
            w.f32(c);
        }
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        let header = Header::decode_fields(r)?;
        let (d_left, d_right, heading) = (r.f32()?, r.f32()?, r.f32()?);
        let (valid_left, valid_right) = (r.bool()?, r.bool()?);
        let mut covariance = [0f32; 9];
        for c in &mut covariance {
            *c = r.f32()?;
        }
        Ok(RowEstimateMsg {
            header,
            d_left,
            d_right,
            heading,
            valid_left,
            valid_right,
            covariance,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_bit_for_bit() {
        let m = RowEstimateMsg {
            header: Header::new(Instant::from_millis(25), "base_link"),
            d_left: 0.3712,
            d_right: 0.401,
            heading: -0.0123,
            valid_left: true,
            valid_right: false,
            covariance: [0.01, 0.0, 1e-5, 0.0, 0.02, 0.0, 1e-5, 0.0, 0.3],
        };
        let mut buf = Vec::new();
        m.encode_into(&mut buf);
        assert_eq!(RowEstimateMsg::decode(&buf), Ok(m));
    }
}
