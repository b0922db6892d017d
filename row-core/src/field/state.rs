//! What the field layer reports: where it is ([`FieldState`]), what just
//! happened ([`FieldEvent`]) and the result of one scan ([`FieldStep`]).

use crate::follower::{DriveCommand, Step};

/// Where the field layer is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldState {
    /// Following a row (the follower drives).
    InRow,
    /// Past the row end, driving out into the headland (in the last lane:
    /// on to the end of its rows).
    Out,
    /// The row end was found late, the robot already past where the first
    /// arc starts: backing up along the lane's line (over ground it has just
    /// driven and seen clear) to that start.
    Back,
    /// The first quarter turn.
    FirstTurn,
    /// Driving across the headland toward the target lane.
    Across,
    /// The second quarter turn.
    SecondTurn,
    /// Driving into the target lane until the follower has its rows.
    Enter,
    /// Stopped at the end of the rows: nothing left to drive.
    Done,
    /// Stopped: a headland phase took too long.
    Failed,
}

impl FieldState {
    /// Short name for logs.
    pub fn as_str(self) -> &'static str {
        match self {
            FieldState::InRow => "in_row",
            FieldState::Out => "out",
            FieldState::Back => "back_up",
            FieldState::FirstTurn => "first_turn",
            FieldState::Across => "across",
            FieldState::SecondTurn => "second_turn",
            FieldState::Enter => "enter",
            FieldState::Done => "end_of_row",
            FieldState::Failed => "turn_failed",
        }
    }

    /// True in the headland (between leaving a row and handing a new one to
    /// the follower).
    pub fn in_headland(self) -> bool {
        matches!(
            self,
            FieldState::Out
                | FieldState::Back
                | FieldState::FirstTurn
                | FieldState::Across
                | FieldState::SecondTurn
                | FieldState::Enter
        )
    }
}

/// Something that happened at this input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldEvent {
    /// The rows of the current lane ended; a turn begins.
    RowEnd,
    /// The rows of the last lane ended: on to their end, then stop.
    LastRowEnd,
    /// At the end of the last lane's rows: stopped.
    EndOfField,
    /// The follower took over a new lane.
    LaneEntered,
    /// A headland phase timed out: stopped.
    TurnFailed,
}

/// The result of one scan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldStep {
    /// The command to send to the motors.
    pub command: DriveCommand,
    /// The state after this scan.
    pub state: FieldState,
    /// The follower's step, when it processed this scan.
    pub step: Option<Step>,
    /// What happened, if anything.
    pub event: Option<FieldEvent>,
}
