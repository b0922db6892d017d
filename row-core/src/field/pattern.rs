//! Turn patterns in Field Robot Event notation: `2L` means "after this lane,
//! go to the second lane on the left of the direction of travel".

/// Which way to turn, relative to the direction of travel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TurnSide {
    /// Toward the left (a counter-clockwise U-turn).
    Left,
    /// Toward the right (a clockwise U-turn).
    Right,
}

impl TurnSide {
    /// The other side.
    pub fn opposite(self) -> TurnSide {
        match self {
            TurnSide::Left => TurnSide::Right,
            TurnSide::Right => TurnSide::Left,
        }
    }

    /// `+1.0` for left, `-1.0` for right (the sign of the yaw rate while
    /// turning).
    pub fn sign(self) -> f32 {
        match self {
            TurnSide::Left => 1.0,
            TurnSide::Right => -1.0,
        }
    }
}

/// One turn: `lanes` lanes over toward `side`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TurnStep {
    /// Lanes to move over, at least 1.
    pub lanes: u8,
    /// Toward which side of the direction of travel.
    pub side: TurnSide,
}

impl TurnStep {
    /// Parses `"1L"`, `"3R"` (case-insensitive, 1 to 99 lanes).
    pub fn parse(text: &str) -> Result<TurnStep, PatternError> {
        let t = text.trim().as_bytes();
        let (digits, last) = match t.split_last() {
            Some((last, digits)) if !digits.is_empty() && digits.len() <= 2 => (digits, *last),
            _ => return Err(PatternError::BadStep),
        };
        let side = match last {
            b'L' | b'l' => TurnSide::Left,
            b'R' | b'r' => TurnSide::Right,
            _ => return Err(PatternError::BadStep),
        };
        let mut lanes: u8 = 0;
        for &d in digits {
            if !d.is_ascii_digit() {
                return Err(PatternError::BadStep);
            }
            lanes = lanes.saturating_mul(10).saturating_add(d - b'0');
        }
        if lanes == 0 {
            return Err(PatternError::BadStep);
        }
        Ok(TurnStep { lanes, side })
    }

    /// Signed lateral move, in lanes, relative to the direction of travel
    /// (positive: left).
    pub fn signed_lanes(&self) -> i32 {
        match self.side {
            TurnSide::Left => i32::from(self.lanes),
            TurnSide::Right => -i32::from(self.lanes),
        }
    }
}

/// Why a pattern was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum PatternError {
    /// A step is not a lane count 1–99 followed by `L` or `R`.
    BadStep,
    /// More than [`MAX_TURNS`] steps.
    TooLong,
}

impl core::fmt::Display for PatternError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            PatternError::BadStep => "a turn must be a lane count 1-99 followed by L or R",
            PatternError::TooLong => "the pattern has too many turns",
        })
    }
}

/// Most turns a pattern holds.
pub const MAX_TURNS: usize = 64;

/// The turns to make, in order. Empty means serpentine: every lane in turn,
/// alternating sides, starting with [`TurnPattern::serpentine_first`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TurnPattern {
    steps: [TurnStep; MAX_TURNS],
    len: usize,
    /// Side of the first turn of a serpentine (ignored with explicit steps).
    pub serpentine_first: TurnSide,
}

impl Default for TurnPattern {
    fn default() -> Self {
        TurnPattern::serpentine(TurnSide::Left)
    }
}

impl TurnPattern {
    /// A serpentine whose first turn goes toward `first`.
    pub const fn serpentine(first: TurnSide) -> Self {
        TurnPattern {
            steps: [TurnStep {
                lanes: 1,
                side: TurnSide::Left,
            }; MAX_TURNS],
            len: 0,
            serpentine_first: first,
        }
    }

    /// A pattern of explicit steps.
    pub fn from_steps(steps: &[TurnStep]) -> Result<Self, PatternError> {
        let mut p = TurnPattern::serpentine(TurnSide::Left);
        for s in steps {
            p.push(*s)?;
        }
        Ok(p)
    }

    /// Parses a pattern from its steps as text (`["2L", "1R"]`).
    pub fn parse<'a>(steps: impl IntoIterator<Item = &'a str>) -> Result<Self, PatternError> {
        let mut p = TurnPattern::serpentine(TurnSide::Left);
        for s in steps {
            p.push(TurnStep::parse(s)?)?;
        }
        Ok(p)
    }

    /// Appends a step.
    pub fn push(&mut self, step: TurnStep) -> Result<(), PatternError> {
        if step.lanes == 0 {
            return Err(PatternError::BadStep);
        }
        let slot = self.steps.get_mut(self.len).ok_or(PatternError::TooLong)?;
        *slot = step;
        self.len += 1;
        Ok(())
    }

    /// True for a serpentine (no explicit steps).
    pub fn is_serpentine(&self) -> bool {
        self.len == 0
    }

    /// The explicit steps.
    pub fn steps(&self) -> &[TurnStep] {
        self.steps.get(..self.len).unwrap_or(&[])
    }

    /// The turn after lane number `done` (0 for the first lane), if any:
    /// `lanes` is the number of lanes to drive in all (0: as many as the
    /// explicit steps allow; a serpentine with `lanes` 0 never turns).
    pub fn turn_after(&self, done: usize, lanes: usize) -> Option<TurnStep> {
        if lanes != 0 && done + 1 >= lanes {
            return None;
        }
        if self.len == 0 {
            if lanes == 0 {
                return None;
            }
            let side = if done % 2 == 0 {
                self.serpentine_first
            } else {
                self.serpentine_first.opposite()
            };
            return Some(TurnStep { lanes: 1, side });
        }
        self.steps().get(done).copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_steps() {
        assert_eq!(
            TurnStep::parse("2L"),
            Ok(TurnStep {
                lanes: 2,
                side: TurnSide::Left
            })
        );
        assert_eq!(TurnStep::parse(" 12r ").map(|s| s.signed_lanes()), Ok(-12));
        for bad in ["", "L", "0L", "2", "2X", "-1L", "123L", "1.5R"] {
            assert_eq!(TurnStep::parse(bad), Err(PatternError::BadStep), "{bad}");
        }
    }

    #[test]
    fn serpentine_alternates_and_stops_at_the_last_lane() {
        let p = TurnPattern::serpentine(TurnSide::Left);
        let sides: std::vec::Vec<_> = (0..5).map(|i| p.turn_after(i, 5)).collect();
        assert_eq!(sides[0].map(|s| s.side), Some(TurnSide::Left));
        assert_eq!(sides[1].map(|s| s.side), Some(TurnSide::Right));
        assert_eq!(sides[2].map(|s| s.side), Some(TurnSide::Left));
        assert!(sides[3].is_some());
        assert_eq!(sides[4], None);
        assert_eq!(p.turn_after(0, 1), None);
        assert_eq!(p.turn_after(0, 0), None);
    }

    #[test]
    fn explicit_steps_end_the_field() {
        let p = TurnPattern::parse(["2L", "1R", "3L"]).unwrap();
        assert_eq!(p.turn_after(0, 0).map(|s| s.signed_lanes()), Some(2));
        assert_eq!(p.turn_after(1, 0).map(|s| s.signed_lanes()), Some(-1));
        assert_eq!(p.turn_after(2, 0).map(|s| s.signed_lanes()), Some(3));
        assert_eq!(p.turn_after(3, 0), None);
        // A lane limit shorter than the pattern wins.
        assert_eq!(p.turn_after(1, 2), None);
    }

    #[test]
    fn pattern_capacity_is_checked() {
        let mut p = TurnPattern::default();
        let s = TurnStep {
            lanes: 1,
            side: TurnSide::Right,
        };
        for _ in 0..MAX_TURNS {
            assert!(p.push(s).is_ok());
        }
        assert_eq!(p.push(s), Err(PatternError::TooLong));
    }

    /// Lane positions in the field, for a pattern: in the lane frame of the
    /// first lane, lane `k` is `k` lanes to the left. Travel reverses at
    /// every turn, so a left turn on an odd lane goes to the right in the
    /// field.
    #[test]
    fn pattern_arithmetic_in_field_coordinates() {
        let p = TurnPattern::parse(["2L", "1R", "3L"]).unwrap();
        let mut lane = 0i32;
        let mut dir = 1i32;
        let mut seen = std::vec![lane];
        for i in 0..3 {
            let t = p.turn_after(i, 0).unwrap();
            lane += dir * t.signed_lanes();
            dir = -dir;
            seen.push(lane);
        }
        assert_eq!(seen, std::vec![0, 2, 3, 6]);
    }
}
