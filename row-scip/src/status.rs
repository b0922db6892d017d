//! SCIP 2.0 status codes.
//!
//! Every reply's second line is a 2-character status plus checksum. `00` and
//! `99` are success; everything else is a [`StatusError`]. Codes `01`–`07`
//! mean different things per command (for `MD`/`GD` they name the faulty
//! parameter; for `BM` `02` is "laser already on"; for `TM` `02`/`03`/`04`
//! are mode conflicts), so they are kept as a number.
//!
//! Interpreting and writing codes are total functions; none of them panics.

/// A reply's status.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Status {
    /// `00`: command accepted.
    Ok,
    /// `99`: a streamed scan (`MD`/`ME`) follows.
    Data,
    /// Any other code.
    Error(StatusError),
}

/// A status other than `00` and `99`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum StatusError {
    /// `01`–`07` (the number): command-specific parameter fault or condition.
    Parameter(u8),
    /// `0A`–`0I`: the command itself was refused.
    Command(CommandFault),
    /// `10`: the laser is off (send `BM` before `GD`/`GE`).
    LaserOff,
    /// `21`–`49` (the number): processing stopped to check an error.
    Stopped(u8),
    /// `50`–`97` (the number): hardware trouble (laser, motor, …).
    HardwareFault(u8),
    /// `98`: measurement resumed after the laser was found working again.
    Resumed,
    /// `0L` (UST series): the sensor is in an abnormal state.
    Abnormal,
    /// `0M` (UST series): the measurement is unstable; skip this scan.
    Unstable,
    /// Any other pair of characters.
    Unknown([u8; 2]),
}

/// The command errors `0A`–`0I` of the SCIP 2.0 specification.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CommandFault {
    /// `0A`: the sensor could not build the reply.
    Internal,
    /// `0B`: buffer shortage, or the same command was repeated.
    Busy,
    /// `0C`: insufficient parameters (first kind).
    MissingParameters,
    /// `0D`: undefined command (first kind).
    UndefinedCommand1,
    /// `0E`: undefined command (second kind).
    UndefinedCommand,
    /// `0F`: insufficient parameters (second kind).
    MissingParameters2,
    /// `0G`: the string tag exceeds 16 characters.
    TagTooLong,
    /// `0H`: the string tag has invalid characters.
    TagInvalid,
    /// `0I`: the sensor is in firmware update mode.
    FirmwareUpdate,
}

impl CommandFault {
    const ALL: [(u8, CommandFault); 9] = [
        (b'A', CommandFault::Internal),
        (b'B', CommandFault::Busy),
        (b'C', CommandFault::MissingParameters),
        (b'D', CommandFault::UndefinedCommand1),
        (b'E', CommandFault::UndefinedCommand),
        (b'F', CommandFault::MissingParameters2),
        (b'G', CommandFault::TagTooLong),
        (b'H', CommandFault::TagInvalid),
        (b'I', CommandFault::FirmwareUpdate),
    ];

    fn from_letter(c: u8) -> Option<Self> {
        Self::ALL.iter().find(|(l, _)| *l == c).map(|(_, f)| *f)
    }

    fn letter(self) -> u8 {
        Self::ALL
            .iter()
            .find(|(_, f)| *f == self)
            .map_or(b'A', |(l, _)| *l)
    }
}

fn two_digits(code: [u8; 2]) -> Option<u8> {
    let [a, b] = code;
    (a.is_ascii_digit() && b.is_ascii_digit()).then(|| (a - b'0') * 10 + (b - b'0'))
}

impl Status {
    /// Interprets two status characters. Never fails: unknown codes are kept.
    pub fn from_code(code: [u8; 2]) -> Status {
        use StatusError as E;
        let err = match (code, two_digits(code)) {
            (_, Some(0)) => return Status::Ok,
            (_, Some(99)) => return Status::Data,
            (_, Some(n @ 1..=7)) => E::Parameter(n),
            (_, Some(10)) => E::LaserOff,
            (_, Some(n @ 21..=49)) => E::Stopped(n),
            (_, Some(n @ 50..=97)) => E::HardwareFault(n),
            (_, Some(98)) => E::Resumed,
            ([b'0', b'L'], None) => E::Abnormal,
            ([b'0', b'M'], None) => E::Unstable,
            ([b'0', c], None) => CommandFault::from_letter(c).map_or(E::Unknown(code), E::Command),
            _ => E::Unknown(code),
        };
        Status::Error(err)
    }

    /// The two characters of this status.
    pub fn code(self) -> [u8; 2] {
        match self {
            Status::Ok => *b"00",
            Status::Data => *b"99",
            Status::Error(e) => e.code(),
        }
    }

    /// `Ok(self)` for `00`/`99`, else the error.
    pub fn into_result(self) -> Result<Status, StatusError> {
        match self {
            Status::Error(e) => Err(e),
            ok => Ok(ok),
        }
    }
}

impl StatusError {
    /// The two characters of this status. Numbers outside their variant's range
    /// (which [`Status::from_code`] never makes) are written as they are, with
    /// two digits.
    pub fn code(self) -> [u8; 2] {
        let digits = |n: u8| [b'0' + (n / 10) % 10, b'0' + n % 10];
        match self {
            StatusError::Parameter(n) | StatusError::Stopped(n) | StatusError::HardwareFault(n) => {
                digits(n)
            }
            StatusError::Command(f) => [b'0', f.letter()],
            StatusError::LaserOff => *b"10",
            StatusError::Resumed => *b"98",
            StatusError::Abnormal => *b"0L",
            StatusError::Unstable => *b"0M",
            StatusError::Unknown(c) => c,
        }
    }
}

impl core::fmt::Display for StatusError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let [a, b] = self.code();
        let (a, b) = (char::from(a), char::from(b));
        let what = match self {
            StatusError::Parameter(_) => "parameter error",
            StatusError::Command(c) => return write!(f, "{a}{b} (command refused: {c:?})"),
            StatusError::LaserOff => "laser off",
            StatusError::Stopped(_) => "stopped to check an error",
            StatusError::HardwareFault(_) => "hardware fault",
            StatusError::Resumed => "resumed after laser check",
            StatusError::Abnormal => "sensor abnormal",
            StatusError::Unstable => "measurement unstable",
            StatusError::Unknown(_) => {
                return write!(f, "unknown({}{})", a.escape_debug(), b.escape_debug())
            }
        };
        write!(f, "{a}{b} ({what})")
    }
}

impl core::error::Error for StatusError {}

#[cfg(test)]
mod tests {
    use super::*;
    use std::string::ToString;

    #[test]
    fn known_codes() {
        assert_eq!(Status::from_code(*b"00"), Status::Ok);
        assert_eq!(Status::from_code(*b"99"), Status::Data);
        let e = |c: &[u8; 2]| match Status::from_code(*c) {
            Status::Error(e) => e,
            s => panic!("{s:?} is not an error"),
        };
        assert_eq!(e(b"04"), StatusError::Parameter(4));
        assert_eq!(
            e(b"0E"),
            StatusError::Command(CommandFault::UndefinedCommand)
        );
        assert_eq!(e(b"0I"), StatusError::Command(CommandFault::FirmwareUpdate));
        assert_eq!(e(b"10"), StatusError::LaserOff);
        assert_eq!(e(b"21"), StatusError::Stopped(21));
        assert_eq!(e(b"49"), StatusError::Stopped(49));
        assert_eq!(e(b"50"), StatusError::HardwareFault(50));
        assert_eq!(e(b"97"), StatusError::HardwareFault(97));
        assert_eq!(e(b"98"), StatusError::Resumed);
        assert_eq!(e(b"0L"), StatusError::Abnormal);
        assert_eq!(e(b"0M"), StatusError::Unstable);
        assert_eq!(e(b"11"), StatusError::Unknown(*b"11"));
        assert_eq!(e(b"0J"), StatusError::Unknown(*b"0J"));
        assert_eq!(e(b"08"), StatusError::Unknown(*b"08"));
        assert_eq!(e(b"\xff\x00"), StatusError::Unknown(*b"\xff\x00"));
        assert_eq!(e(b"zz").to_string(), "unknown(zz)");
    }

    #[test]
    fn code_round_trips() {
        for a in 0u8..=255 {
            for b in [b'0', b'5', b'9', b'A', b'E', b'I', b'L', b'M', b'Z', 0] {
                let s = Status::from_code([a, b]);
                assert_eq!(s.code(), [a, b]);
            }
        }
    }
}
