//! The `KEY:VALUE;c` replies of `PP` (parameters), `VV` (version) and `II`
//! (state), and the UST's `%ST` state code, read from a checked [`Reply`]
//! without copying: values are borrowed byte slices.
//!
//! Parsing works on a checked [`Reply`], so it cannot panic; a missing key or
//! a non-numeric number is a typed [`DecodeError`].
//!
//! With the feature `alloc`, `SensorParams`, `VersionInfo` and
//! `SensorInfo` hold the replies as owned values with text fields, and
//! append their lines to a `Vec<u8>`.
//!
//! Units: ranges in mm, angles in steps of the sensor (2π/`ARES` radians
//! each) or radians where named, the motor speed in rpm.

use crate::codec::Reply;
use crate::emit::{emit_data_line, emit_key_number, emit_key_value};
use crate::error::DecodeError;
use crate::status::Status;
use crate::writer::{EmitError, Writer};

#[cfg(feature = "alloc")]
mod owned;
#[cfg(feature = "alloc")]
pub use owned::{SensorInfo, SensorParams, VersionInfo};

/// One `KEY:VALUE` pair of a parameter reply, borrowed from the reply.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KeyValue<'a> {
    /// The key, e.g. `DMIN`.
    pub key: &'a [u8],
    /// The value, as sent (not trimmed).
    pub value: &'a [u8],
}

/// The `KEY:VALUE` pairs of a reply, in order; a line without `:` is a
/// [`DecodeError::BadKeyValue`].
pub fn key_values<'a>(
    reply: &Reply<'a>,
) -> impl Iterator<Item = Result<KeyValue<'a>, DecodeError>> + 'a {
    reply.lines().enumerate().map(|(i, line)| {
        let colon = line
            .iter()
            .position(|c| *c == b':')
            .ok_or(DecodeError::BadKeyValue { line: i + 2 })?;
        Ok(KeyValue {
            key: line.get(..colon).unwrap_or(&[]),
            value: line.get(colon + 1..).unwrap_or(&[]),
        })
    })
}

/// Checks that `reply` answers the command `code` (its echo starts with it)
/// with a success status, then hands each `KEY:VALUE` pair to `fill`, in
/// order. Stops at the first line that is not a pair.
pub fn visit_key_values<'a>(
    reply: &Reply<'a>,
    code: &[u8],
    mut fill: impl FnMut(&'a [u8], &'a [u8]),
) -> Result<(), DecodeError> {
    if !reply.echo().starts_with(code) {
        return Err(DecodeError::UnexpectedEcho);
    }
    if let Status::Error(e) = reply.status() {
        return Err(DecodeError::Status(e));
    }
    for kv in key_values(reply) {
        let kv = kv?;
        fill(kv.key, kv.value);
    }
    Ok(())
}

/// The decimal number of the value of `key` (spaces around it allowed, at
/// most 9 digits): [`DecodeError::MissingKey`] if `value` is `None`,
/// [`DecodeError::BadNumber`] if it is not a number.
pub fn parse_number(value: Option<&[u8]>, key: &'static str) -> Result<u32, DecodeError> {
    let v = value.ok_or(DecodeError::MissingKey(key))?.trim_ascii();
    if v.is_empty() || v.len() > 9 || !v.iter().all(u8::is_ascii_digit) {
        return Err(DecodeError::BadNumber(key));
    }
    // At most 9 digits: fits in a u32.
    Ok(v.iter().fold(0u32, |acc, d| acc * 10 + u32::from(d - b'0')))
}

/// The sensor parameters of a `PP` reply, checked. `M` holds the model
/// text: borrowed from the reply in a [`ParamsView`], owned in a
/// `SensorParams` (feature `alloc`); the numbers and what they give are the
/// same for both.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Params<M> {
    /// `MODL`: model text as sent (empty if missing).
    pub model: M,
    /// `DMIN`: shortest range, mm; smaller values are error codes.
    pub dmin_mm: u32,
    /// `DMAX`: longest range, mm.
    pub dmax_mm: u32,
    /// `ARES`: steps in a full turn (angular resolution).
    pub ares: u32,
    /// `AMIN`: first measured step.
    pub amin: u32,
    /// `AMAX`: last measured step.
    pub amax: u32,
    /// `AFRT`: step pointing straight ahead.
    pub afrt: u32,
    /// `SCAN`: motor speed, rpm (one scan a turn).
    pub scan_rpm: u32,
}

/// The sensor parameters of a `PP` reply, with the model text borrowed from
/// the reply.
pub type ParamsView<'a> = Params<&'a [u8]>;

impl<'a> ParamsView<'a> {
    /// A UST-10LX as a real one reports itself.
    pub const UST10LX: ParamsView<'static> = Params {
        model: b"UST-10LX",
        dmin_mm: 20,
        dmax_mm: 30_000,
        ares: 1440,
        amin: 0,
        amax: 1080,
        afrt: 540,
        scan_rpm: 2400,
    };

    /// Parses and checks a `PP` reply: all of `DMIN`, `DMAX`, `ARES`, `AMIN`,
    /// `AMAX`, `AFRT`, `SCAN` present and decimal, with `0 < ARES`, `AMIN <=
    /// AMAX <= 9999`, `DMIN < DMAX` and `SCAN > 0`; `MODL` may be missing.
    pub fn parse(reply: &Reply<'a>) -> Result<Self, DecodeError> {
        let mut v: [Option<&'a [u8]>; 8] = [None; 8];
        const KEYS: [&str; 8] = [
            "MODL", "DMIN", "DMAX", "ARES", "AMIN", "AMAX", "AFRT", "SCAN",
        ];
        visit_key_values(reply, b"PP", |key, value| {
            if let Some(i) = KEYS.iter().position(|k| k.as_bytes() == key) {
                if let Some(slot) = v.get_mut(i) {
                    *slot = Some(value);
                }
            }
        })?;
        let [modl, dmin, dmax, ares, amin, amax, afrt, scan] = v;
        let p = Params {
            model: modl.unwrap_or(&[]),
            dmin_mm: parse_number(dmin, "DMIN")?,
            dmax_mm: parse_number(dmax, "DMAX")?,
            ares: parse_number(ares, "ARES")?,
            amin: parse_number(amin, "AMIN")?,
            amax: parse_number(amax, "AMAX")?,
            afrt: parse_number(afrt, "AFRT")?,
            scan_rpm: parse_number(scan, "SCAN")?,
        };
        let ok = p.ares > 0
            && p.amin <= p.amax
            && p.amax <= 9999
            && p.dmin_mm < p.dmax_mm
            && p.scan_rpm > 0;
        if ok {
            Ok(p)
        } else {
            Err(DecodeError::BadParameters)
        }
    }
}

impl<M> Params<M> {
    /// The same numbers with the model text made by `f` from this one's.
    pub fn map_model<N>(self, f: impl FnOnce(M) -> N) -> Params<N> {
        Params {
            model: f(self.model),
            dmin_mm: self.dmin_mm,
            dmax_mm: self.dmax_mm,
            ares: self.ares,
            amin: self.amin,
            amax: self.amax,
            afrt: self.afrt,
            scan_rpm: self.scan_rpm,
        }
    }

    /// Number of steps from `AMIN` to `AMAX`.
    pub fn steps(&self) -> usize {
        // Checked AMIN <= AMAX <= 9999 in parse; saturates otherwise.
        usize::try_from(self.amax.saturating_sub(self.amin))
            .unwrap_or(0)
            .saturating_add(1)
    }

    /// Angle of step `step`, radians, counter-clockwise positive:
    /// `(step - AFRT) · 2π / ARES`.
    pub fn step_angle(&self, step: u32) -> f32 {
        let d = f64::from(step) - f64::from(self.afrt);
        (d * core::f64::consts::TAU / f64::from(self.ares.max(1))) as f32
    }

    /// Angle between two adjacent steps, radians (2π / `ARES`).
    pub fn step_increment(&self) -> f32 {
        (core::f64::consts::TAU / f64::from(self.ares.max(1))) as f32
    }

    /// Time of one scan, µs (60 s / SCAN rpm).
    pub fn scan_period_us(&self) -> u64 {
        60_000_000 / u64::from(self.scan_rpm.max(1))
    }
}

impl<M: AsRef<[u8]>> Params<M> {
    /// Writes the `PP` data lines (`MODL` first, then the numbers in
    /// decimal), all or none.
    pub fn emit_lines(&self, out: &mut Writer<'_>) -> Result<(), EmitError> {
        out.atomic(|w| {
            emit_key_value(w, b"MODL", self.model.as_ref())?;
            for (k, v) in [
                (&b"DMIN"[..], self.dmin_mm),
                (b"DMAX", self.dmax_mm),
                (b"ARES", self.ares),
                (b"AMIN", self.amin),
                (b"AMAX", self.amax),
                (b"AFRT", self.afrt),
                (b"SCAN", self.scan_rpm),
            ] {
                emit_key_number(w, k, v)?;
            }
            Ok(())
        })
    }
}

/// The state a UST reports for `%ST`: one data line of three digits (with
/// its checksum, no `KEY:VALUE`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum UstState {
    /// `000`: standby, laser off.
    Standby,
    /// `001`: booting.
    Booting,
    /// `002`: time adjustment (between `TM0` and `TM2`).
    TimeAdjust,
    /// `003`: single scan: the laser is on (`BM`), scans on request (`GD`/`GE`).
    SingleScan,
    /// `004`: multi scan: scans are streamed (`MD`/`ME`).
    MultiScan,
    /// `005`: sleep (`%SL`): laser and motor off.
    Sleep,
    /// `006`: waking up from sleep.
    WakingUp,
    /// `1nn`: going from the state `0nn` (the number) to unstable.
    BecomingUnstable(u8),
    /// `900`: an error was detected.
    Error,
    /// Any other three characters.
    Unknown([u8; 3]),
}

impl UstState {
    const NAMED: [(&'static [u8; 3], UstState); 8] = [
        (b"000", UstState::Standby),
        (b"001", UstState::Booting),
        (b"002", UstState::TimeAdjust),
        (b"003", UstState::SingleScan),
        (b"004", UstState::MultiScan),
        (b"005", UstState::Sleep),
        (b"006", UstState::WakingUp),
        (b"900", UstState::Error),
    ];

    /// Interprets three state characters. Never fails: unknown codes are kept.
    pub fn from_code(code: [u8; 3]) -> UstState {
        if let Some((_, s)) = Self::NAMED.iter().find(|(c, _)| **c == code) {
            return *s;
        }
        match code {
            [b'1', a, b] if a.is_ascii_digit() && b.is_ascii_digit() => {
                UstState::BecomingUnstable((a - b'0') * 10 + (b - b'0'))
            }
            _ => UstState::Unknown(code),
        }
    }

    /// The three characters of this state. A `BecomingUnstable` number above
    /// 99 (which [`UstState::from_code`] never makes) keeps its last two
    /// digits.
    pub fn code(self) -> [u8; 3] {
        match self {
            UstState::BecomingUnstable(n) => [b'1', b'0' + (n / 10) % 10, b'0' + n % 10],
            UstState::Unknown(c) => c,
            named => Self::NAMED
                .iter()
                .find(|(_, s)| *s == named)
                .map_or(*b"900", |(c, _)| **c),
        }
    }

    /// Parses a `%ST` reply: its first data line must be three characters.
    pub fn parse(reply: &Reply<'_>) -> Result<Self, DecodeError> {
        if !reply.echo().starts_with(b"%ST") {
            return Err(DecodeError::UnexpectedEcho);
        }
        if let Status::Error(e) = reply.status() {
            return Err(DecodeError::Status(e));
        }
        let line = reply.lines().next().unwrap_or(&[]);
        match line {
            [a, b, c] => Ok(UstState::from_code([*a, *b, *c])),
            _ => Err(DecodeError::BadLength {
                expected: 3,
                got: line.len(),
            }),
        }
    }

    /// Writes the `%ST` data line: the code, its checksum and LF (5 bytes).
    pub fn emit_line(&self, out: &mut Writer<'_>) -> Result<(), EmitError> {
        emit_data_line(out, &self.code())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emit::{emit_echo, emit_end, emit_status};
    use std::vec::Vec;

    fn written(f: impl FnOnce(&mut Writer<'_>)) -> Vec<u8> {
        let mut buf = [0u8; 512];
        let mut w = Writer::new(&mut buf);
        f(&mut w);
        w.written().to_vec()
    }

    /// `q` has the numbers of a UST-10LX: 1081 steps, 25 ms a scan, step 540
    /// straight ahead.
    pub(super) fn assert_ust10lx_numbers<M>(q: &Params<M>) {
        assert_eq!(q.steps(), 1081);
        assert_eq!(q.scan_period_us(), 25_000);
        assert!(q.step_angle(540).abs() < 1e-7);
    }

    /// The URG-04LX `PP` reply of the SCIP 2.0 specification, byte for byte
    /// (checksums as printed there, except `MODL`, computed here).
    #[test]
    fn parses_the_spec_example() {
        let mut bytes = b"PP\n00P\n".to_vec();
        bytes.extend(written(|w| {
            emit_key_value(w, b"MODL", b"URG-04LX(Hokuyo Automatic Co.,Ltd.)").unwrap()
        }));
        bytes.extend_from_slice(
            b"DMIN:20;4\nDMAX:5600;_\nARES:1024;\\\nAMIN:44;7\nAMAX:725;o\nAFRT:384;6\nSCAN:600;e\n\n",
        );
        let reply = Reply::parse(&bytes).unwrap();
        let p = ParamsView::parse(&reply).unwrap();
        assert_eq!(p.dmin_mm, 20);
        assert_eq!(p.dmax_mm, 5600);
        assert_eq!(p.ares, 1024);
        assert_eq!((p.amin, p.amax, p.afrt), (44, 725, 384));
        assert_eq!(p.scan_rpm, 600);
        assert_eq!(p.steps(), 682);
        assert_eq!(p.scan_period_us(), 100_000);
        assert_eq!(p.model, b"URG-04LX(Hokuyo Automatic Co.,Ltd.)");
    }

    #[test]
    fn ust10lx_round_trip() {
        let p = ParamsView::UST10LX;
        let bytes = written(|w| {
            emit_echo(w, b"PP").unwrap();
            emit_status(w, Status::Ok).unwrap();
            p.emit_lines(w).unwrap();
            emit_end(w).unwrap();
        });
        let reply = Reply::parse(&bytes).unwrap();
        let q = ParamsView::parse(&reply).unwrap();
        assert_eq!(p, q);
        assert_ust10lx_numbers(&q);
        assert!((q.step_angle(0) + 135f32.to_radians()).abs() < 1e-6);
        assert!((q.step_increment() - 0.25f32.to_radians()).abs() < 1e-7);
        // Too small a buffer: nothing written.
        let mut small = [0u8; 40];
        let mut w = Writer::new(&mut small);
        assert!(p.emit_lines(&mut w).is_err());
        assert!(w.is_empty());
    }

    #[test]
    fn missing_and_bad_keys() {
        let reply_of = |lines: &[(&[u8], &[u8])]| {
            let mut b = b"PP\n00P\n".to_vec();
            for (k, v) in lines {
                b.extend(written(|w| emit_key_value(w, k, v).unwrap()));
            }
            b.push(b'\n');
            b
        };
        let b = reply_of(&[(b"DMIN", b"20")]);
        assert_eq!(
            ParamsView::parse(&Reply::parse(&b).unwrap()),
            Err(DecodeError::MissingKey("DMAX"))
        );
        let b = reply_of(&[(b"DMIN", b"2x")]);
        assert_eq!(
            ParamsView::parse(&Reply::parse(&b).unwrap()),
            Err(DecodeError::BadNumber("DMIN"))
        );
        assert_eq!(parse_number(Some(b" 42 "), "K"), Ok(42));
        assert_eq!(
            parse_number(Some(b"1234567890"), "K"),
            Err(DecodeError::BadNumber("K"))
        );
        assert_eq!(
            parse_number(Some(b""), "K"),
            Err(DecodeError::BadNumber("K"))
        );
        // Bad checksum on a KEY:VALUE line.
        assert!(matches!(
            Reply::parse(b"PP\n00P\nDMIN:20;5\n\n"),
            Err(DecodeError::BadChecksum { line: 2, .. })
        ));
        // A line without ';'.
        assert_eq!(
            Reply::parse(b"VV\n00P\nabc\n\n"),
            Err(DecodeError::BadKeyValue { line: 2 })
        );
        // The wrong reply.
        let b = reply_of(&[]);
        let r = Reply::parse(&b).unwrap();
        assert_eq!(
            visit_key_values(&r, b"VV", |_, _| {}),
            Err(DecodeError::UnexpectedEcho)
        );
        // Inconsistent parameters.
        let b = reply_of(&[
            (b"DMIN", b"20"),
            (b"DMAX", b"10"),
            (b"ARES", b"1440"),
            (b"AMIN", b"0"),
            (b"AMAX", b"1080"),
            (b"AFRT", b"540"),
            (b"SCAN", b"2400"),
        ]);
        assert_eq!(
            ParamsView::parse(&Reply::parse(&b).unwrap()),
            Err(DecodeError::BadParameters)
        );
    }

    #[test]
    fn key_values_in_order() {
        let mut b = b"VV\n00P\n".to_vec();
        b.extend(written(|w| {
            emit_key_value(w, b"VEND", b"Hokuyo").unwrap();
            emit_key_value(w, b"PROT", b"SCIP 2.0").unwrap();
        }));
        b.push(b'\n');
        let r = Reply::parse(&b).unwrap();
        let mut seen = Vec::new();
        visit_key_values(&r, b"VV", |k, v| seen.push((k, v))).unwrap();
        assert_eq!(
            seen,
            [
                (&b"VEND"[..], &b"Hokuyo"[..]),
                (&b"PROT"[..], &b"SCIP 2.0"[..])
            ]
        );
        let err = Reply::parse(b"VV\n0Ee\n\n").unwrap();
        assert!(matches!(
            visit_key_values(&err, b"VV", |_, _| {}),
            Err(DecodeError::Status(_))
        ));
    }

    #[test]
    fn ust_state_bytes_and_round_trip() {
        // As a UST answers in standby and while streaming: "000" sums to
        // 0x90, checksum 0x10 + 0x30 = '@'; "004" gives 'D'.
        let reply = |st: UstState| {
            let mut b = b"%ST\n00P\n".to_vec();
            b.extend(written(|w| st.emit_line(w).unwrap()));
            b.push(b'\n');
            b
        };
        assert_eq!(reply(UstState::Standby), b"%ST\n00P\n000@\n\n");
        assert_eq!(reply(UstState::MultiScan), b"%ST\n00P\n004D\n\n");
        for code in [*b"000", *b"002", *b"003", *b"104", *b"900", *b"0x7"] {
            let st = UstState::from_code(code);
            assert_eq!(st.code(), code);
            let b = reply(st);
            assert_eq!(UstState::parse(&Reply::parse(&b).unwrap()), Ok(st));
        }
        assert_eq!(UstState::from_code(*b"103"), UstState::BecomingUnstable(3));
        assert_eq!(UstState::from_code(*b"0x7"), UstState::Unknown(*b"0x7"));
        // Any other line is not a state code.
        let mut kv = b"%ST\n00P\n".to_vec();
        kv.extend(written(|w| emit_data_line(w, b"STAT:000").unwrap()));
        kv.push(b'\n');
        let r = Reply::parse(&kv).unwrap();
        assert!(matches!(
            UstState::parse(&r),
            Err(DecodeError::BadLength { expected: 3, .. })
        ));
        let err = Reply::parse(b"%ST\n0Ee\n\n").unwrap();
        assert!(matches!(UstState::parse(&err), Err(DecodeError::Status(_))));
    }
}
