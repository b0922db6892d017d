//! The seam between a driver and the loop that runs it on devices.
//!
//! A [`Pilot`] takes scans, wheel-speed samples and yaw-rate samples, each
//! with its time stamp, and gives drive commands. It also says what it is
//! doing ([`PilotState`]), so that the loop around it can apply the rules
//! that fit: a row-loss rule only while rows are followed, a time bound on a
//! headland turn, a stop at the end of the field.
//!
//! [`Follower`] is a pilot that always follows a row; the field layer's
//! [`FieldFollower`] is one that also turns in the headland.

use crate::estimator::Estimator;
use crate::field::{FieldEvent, FieldFollower, FieldState, TurnStep};
use crate::follower::{DriveCommand, Follower, InputError, Step};
use crate::guidance::Guidance;
use crate::pid::Controller;
use crate::row_finder::RowFinder;
use crate::scan::Scan;
use crate::time::Instant;

/// What a pilot is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PilotState {
    /// Following the rows of a lane: the `lane`-th of `lanes` (both counted
    /// from 1; 0 when not counted, as for a follower alone).
    InRow {
        /// The lane being driven, counted from 1 (0: not counted).
        lane: u16,
        /// Lanes to drive in all (0: not known).
        lanes: u16,
    },
    /// In the headland, off the rows: driving out past the row end, turning,
    /// or driving into the next lane.
    Headland {
        /// The turn being made (`None`: the last lane, on to its row end).
        turn: Option<TurnStep>,
        /// The field layer's phase.
        phase: FieldState,
    },
    /// Stopped at the end of the rows: nothing left to drive.
    EndOfRow,
    /// Stopped: a headland turn took longer than its own bound.
    TurnFailed,
}

impl PilotState {
    /// True while rows are followed: only then can rows be lost.
    pub fn needs_rows(self) -> bool {
        matches!(self, PilotState::InRow { .. })
    }

    /// True in the headland.
    pub fn in_headland(self) -> bool {
        matches!(self, PilotState::Headland { .. })
    }

    /// This state if it is a field layer's, `None` for a follower alone
    /// (whose only state is an uncounted `in row`): what a display or a
    /// recording shows of whole-field mode.
    pub fn of_field(self) -> Option<PilotState> {
        match self {
            PilotState::InRow { lane: 0, .. } => None,
            s => Some(s),
        }
    }
}

impl core::fmt::Display for PilotState {
    /// `in row`, `in row 3/10`, `turning 2L (across)`, `to the row end`,
    /// `end of row`, `turn failed`.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            PilotState::InRow { lane: 0, .. } => f.write_str("in row"),
            PilotState::InRow { lane, lanes: 0 } => write!(f, "in row {lane}"),
            PilotState::InRow { lane, lanes } => write!(f, "in row {lane}/{lanes}"),
            PilotState::Headland {
                turn: Some(t),
                phase,
            } => {
                let side = match t.side {
                    crate::field::TurnSide::Left => 'L',
                    crate::field::TurnSide::Right => 'R',
                };
                write!(f, "turning {}{side} ({})", t.lanes, phase.as_str())
            }
            PilotState::Headland { turn: None, .. } => f.write_str("to the row end"),
            PilotState::EndOfRow => f.write_str("end of row"),
            PilotState::TurnFailed => f.write_str("turn failed"),
        }
    }
}

/// What a pilot made of one scan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PilotStep {
    /// The command to send to the motors.
    pub command: DriveCommand,
    /// The row follower's step, when it processed this scan.
    pub step: Option<Step>,
    /// Something the field layer noticed at this scan.
    pub event: Option<FieldEvent>,
}

/// Scans and motion samples in, drive commands out (see the module docs).
///
/// Every method takes its time stamp with the input (microseconds of
/// [`Instant`]); none reads a clock, allocates or panics.
pub trait Pilot<const N: usize> {
    /// A wheel-odometry sample: forward speed in m/s at `now`. `Some` is a
    /// new command to send now (a pilot steering on odometry), `None` keeps
    /// the last one.
    fn on_speed(&mut self, now: Instant, speed: f32) -> Result<Option<DriveCommand>, InputError>;

    /// A gyro sample: yaw rate in rad/s (positive left) at `now`. `Some` is a
    /// new command to send now, `None` keeps the last one.
    fn on_yaw_rate(
        &mut self,
        now: Instant,
        yaw_rate: f32,
    ) -> Result<Option<DriveCommand>, InputError>;

    /// One scan. A scan not newer than the previous one is refused.
    fn on_scan(&mut self, scan: &Scan<N>) -> Result<PilotStep, InputError>;

    /// Restarts as after an intervention: the robot is in a row again.
    fn reset(&mut self);

    /// Restarts after an operator put the robot down where it should be and
    /// said so; `turn_lost` says the loop around gave the current headland
    /// turn up. A field layer whose turn failed or was lost goes on at the
    /// start of the lane it was turning into; one in a row restarts there,
    /// as [`reset`](Self::reset) (the default, for any pilot); a turn that
    /// goes on and the end of the field are left as they are. Returns
    /// whether the pilot restarted.
    fn resume(&mut self, turn_lost: bool) -> bool {
        let _ = turn_lost;
        self.reset();
        true
    }

    /// What the pilot is doing now.
    fn state(&self) -> PilotState;
}

impl<const N: usize, F, E, G, C> Pilot<N> for Follower<N, F, E, G, C>
where
    F: RowFinder<N>,
    E: Estimator,
    G: Guidance,
    C: Controller,
{
    fn on_speed(&mut self, now: Instant, speed: f32) -> Result<Option<DriveCommand>, InputError> {
        Follower::on_speed(self, now, speed).map(|()| None)
    }

    fn on_yaw_rate(
        &mut self,
        now: Instant,
        yaw_rate: f32,
    ) -> Result<Option<DriveCommand>, InputError> {
        Follower::on_yaw_rate(self, now, yaw_rate).map(|()| None)
    }

    fn on_scan(&mut self, scan: &Scan<N>) -> Result<PilotStep, InputError> {
        Follower::on_scan(self, scan).map(|s| PilotStep {
            command: s.command,
            step: Some(s),
            event: None,
        })
    }

    fn reset(&mut self) {
        Follower::reset(self);
    }

    fn state(&self) -> PilotState {
        PilotState::InRow { lane: 0, lanes: 0 }
    }
}

impl<const N: usize, F, E, G, C> Pilot<N> for FieldFollower<N, F, E, G, C>
where
    F: RowFinder<N>,
    E: Estimator,
    G: Guidance,
    C: Controller,
{
    fn on_speed(&mut self, now: Instant, speed: f32) -> Result<Option<DriveCommand>, InputError> {
        FieldFollower::on_speed(self, now, speed).map(Some)
    }

    fn on_yaw_rate(
        &mut self,
        now: Instant,
        yaw_rate: f32,
    ) -> Result<Option<DriveCommand>, InputError> {
        FieldFollower::on_yaw_rate(self, now, yaw_rate).map(Some)
    }

    fn on_scan(&mut self, scan: &Scan<N>) -> Result<PilotStep, InputError> {
        FieldFollower::on_scan(self, scan).map(|s| PilotStep {
            command: s.command,
            step: s.step,
            event: s.event,
        })
    }

    fn reset(&mut self) {
        FieldFollower::reset(self);
    }

    fn resume(&mut self, turn_lost: bool) -> bool {
        FieldFollower::resume(self, turn_lost).is_some()
    }

    fn state(&self) -> PilotState {
        let lanes = self.planned_lanes();
        match self.state() {
            FieldState::InRow => PilotState::InRow {
                lane: self.lanes_done().saturating_add(1),
                lanes,
            },
            FieldState::Done => PilotState::EndOfRow,
            FieldState::Failed => PilotState::TurnFailed,
            phase => {
                // The lane just left is counted as done: its turn follows it.
                let done = usize::from(self.lanes_done().saturating_sub(1));
                let all = usize::from(self.config().lanes);
                let turn = self
                    .plan()
                    .and_then(|_| self.config().pattern.turn_after(done, all));
                PilotState::Headland { turn, phase }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{FieldConfig, TurnPattern};
    use crate::follower::FollowerConfig;
    use crate::pipeline::PipelineName;
    use std::string::ToString;

    fn follower() -> Follower {
        Follower::for_pipeline(PipelineName::PlEkf, &FollowerConfig::default()).unwrap()
    }

    #[test]
    fn states_print_for_the_info_line() {
        let turn = TurnStep::parse("2L").unwrap();
        for (state, text) in [
            (PilotState::InRow { lane: 0, lanes: 0 }, "in row"),
            (PilotState::InRow { lane: 3, lanes: 10 }, "in row 3/10"),
            (PilotState::InRow { lane: 3, lanes: 0 }, "in row 3"),
            (
                PilotState::Headland {
                    turn: Some(turn),
                    phase: FieldState::Across,
                },
                "turning 2L (across)",
            ),
            (
                PilotState::Headland {
                    turn: None,
                    phase: FieldState::Out,
                },
                "to the row end",
            ),
            (PilotState::EndOfRow, "end of row"),
            (PilotState::TurnFailed, "turn failed"),
        ] {
            assert_eq!(state.to_string(), text);
        }
        assert!(PilotState::InRow { lane: 1, lanes: 2 }.needs_rows());
        assert!(!PilotState::EndOfRow.needs_rows());
        assert_eq!(PilotState::InRow { lane: 0, lanes: 0 }.of_field(), None);
        assert_eq!(PilotState::EndOfRow.of_field(), Some(PilotState::EndOfRow));
    }

    #[test]
    fn a_follower_always_follows_rows_and_keeps_its_command_on_motion() {
        let mut f = follower();
        assert_eq!(
            Pilot::<1081>::state(&f),
            PilotState::InRow { lane: 0, lanes: 0 }
        );
        let t = Instant::from_millis(5);
        assert_eq!(Pilot::on_speed(&mut f, t, 0.7), Ok(None));
        assert_eq!(Pilot::on_yaw_rate(&mut f, t, 0.1), Ok(None));
        assert_eq!(
            Pilot::on_speed(&mut f, t, f32::NAN),
            Err(InputError::NonFinite)
        );
    }

    #[test]
    fn a_field_layer_counts_its_lanes() {
        let layer = |lanes, steps: &[&str]| {
            let config = FieldConfig {
                lanes,
                pattern: TurnPattern::parse(steps.iter().copied()).unwrap(),
                ..FieldConfig::default()
            };
            FieldFollower::new(follower(), config).unwrap()
        };
        assert_eq!(layer(10, &[]).planned_lanes(), 10);
        assert_eq!(layer(0, &["1L", "2R"]).planned_lanes(), 3);
        assert_eq!(layer(0, &[]).planned_lanes(), 1);
        let l = layer(4, &[]);
        assert_eq!(
            Pilot::<1081>::state(&l),
            PilotState::InRow { lane: 1, lanes: 4 }
        );
        // A lane skipped by the operator: the next one is counted.
        let mut l = layer(0, &["1L", "2R"]);
        assert!(l.skip_lane().is_some());
        assert_eq!(
            Pilot::<1081>::state(&l),
            PilotState::InRow { lane: 2, lanes: 3 }
        );
        assert!(l.skip_lane().is_some());
        assert!(l.skip_lane().is_none());
        assert_eq!(Pilot::<1081>::state(&l), PilotState::EndOfRow);
    }
}
