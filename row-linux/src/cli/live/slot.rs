//! One frame as the publisher thread gets it, shared by the control loop's
//! side ([`super::server`]), the publisher ([`super::connections`]) and the
//! encoders ([`super::messages`]).

use row_core::{BeamGeometry, DriveCommand, Scan, Step, UST10LX_BEAMS};
use row_hal::StopReason;

/// One frame as the publisher gets it: an owned copy of a [`LiveFrame`],
/// written in place (the scan inline, no allocation).
#[derive(Clone, Debug)]
pub(super) struct Slot {
    /// Whether `scan` holds this frame's scan.
    pub has_scan: bool,
    pub scan: Scan<UST10LX_BEAMS>,
    pub step: Option<Step>,
    pub command: DriveCommand,
    pub stopped: Option<StopReason>,
    pub motors_on: bool,
    /// Wall time the frame was handed over, ns since the Unix epoch.
    pub stamp_ns: u64,
}

impl Slot {
    pub(super) fn empty() -> Self {
        Slot {
            has_scan: false,
            scan: Scan::empty(BeamGeometry::UST10LX),
            step: None,
            command: DriveCommand::STOP,
            stopped: None,
            motors_on: false,
            stamp_ns: 0,
        }
    }
}
