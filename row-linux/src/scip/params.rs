//! The `KEY:VALUE;c` replies of `PP` (parameters), `VV` (version) and `II`
//! (state) as owned values with text fields, and writing them back (the
//! emulator's side). The borrowed, allocation-free parsing they build on, and
//! the UST's `%ST` state code, are in [`row_scip::params`].
//!
//! Parsing works on a checked [`Reply`], so it cannot panic; a missing key or
//! a non-numeric number is a typed [`DecodeError`].

pub use row_scip::params::{
    key_values, parse_number, visit_key_values, KeyValue, ParamsView, UstState,
};

use super::emit::{append, emit_key_value};
use row_core::BeamGeometry;
use row_scip::{DecodeError, Reply};

fn text(v: &[u8]) -> String {
    String::from_utf8_lossy(v).into_owned()
}

/// Sensor parameters from `PP`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SensorParams {
    /// `MODL`: model text.
    pub model: String,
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

impl SensorParams {
    /// A UST-10LX as a real one reports itself.
    pub fn ust10lx() -> Self {
        Self::from_view(&ParamsView::UST10LX)
    }

    fn from_view(p: &ParamsView<'_>) -> Self {
        SensorParams {
            model: text(p.model),
            dmin_mm: p.dmin_mm,
            dmax_mm: p.dmax_mm,
            ares: p.ares,
            amin: p.amin,
            amax: p.amax,
            afrt: p.afrt,
            scan_rpm: p.scan_rpm,
        }
    }

    /// The same numbers as row-scip's borrowed view, whose geometry this
    /// delegates to.
    fn view(&self) -> ParamsView<'_> {
        ParamsView {
            model: self.model.as_bytes(),
            dmin_mm: self.dmin_mm,
            dmax_mm: self.dmax_mm,
            ares: self.ares,
            amin: self.amin,
            amax: self.amax,
            afrt: self.afrt,
            scan_rpm: self.scan_rpm,
        }
    }

    /// Parses and checks a `PP` reply: all of `DMIN`, `DMAX`, `ARES`, `AMIN`,
    /// `AMAX`, `AFRT`, `SCAN` present and decimal, with `0 < ARES`, `AMIN <=
    /// AMAX <= 9999`, `DMIN < DMAX` and `SCAN > 0`; `MODL` may be missing.
    pub fn parse(reply: &Reply<'_>) -> Result<Self, DecodeError> {
        ParamsView::parse(reply).map(|p| Self::from_view(&p))
    }

    /// Number of steps from `AMIN` to `AMAX`.
    pub fn steps(&self) -> usize {
        self.view().steps()
    }

    /// Angle of step `step`, radians, counter-clockwise positive:
    /// `(step - AFRT) · 2π / ARES`.
    pub fn step_angle(&self, step: u32) -> f32 {
        self.view().step_angle(step)
    }

    /// Beam geometry of a scan of steps `AMIN..=AMAX`: beam 0 is step `AMIN`,
    /// beams 2π/ARES apart, ranges DMIN..DMAX converted to metres.
    pub fn beam_geometry(&self) -> BeamGeometry {
        BeamGeometry {
            angle_min: self.step_angle(self.amin),
            angle_increment: self.view().step_increment(),
            range_min: self.dmin_mm as f32 * 1e-3,
            range_max: self.dmax_mm as f32 * 1e-3,
        }
    }

    /// Time of one scan, µs (60 s / SCAN rpm).
    pub fn scan_period_us(&self) -> u64 {
        self.view().scan_period_us()
    }

    /// Appends the `PP` data lines.
    pub fn emit(&self, out: &mut Vec<u8>) {
        emit_key_value(out, b"MODL", self.model.as_bytes());
        for (k, v) in [
            (&b"DMIN"[..], self.dmin_mm),
            (b"DMAX", self.dmax_mm),
            (b"ARES", self.ares),
            (b"AMIN", self.amin),
            (b"AMAX", self.amax),
            (b"AFRT", self.afrt),
            (b"SCAN", self.scan_rpm),
        ] {
            emit_key_value(out, k, v.to_string().as_bytes());
        }
    }
}

/// Version information from `VV`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VersionInfo {
    /// `VEND`: vendor.
    pub vendor: String,
    /// `PROD`: product.
    pub product: String,
    /// `FIRM`: firmware version.
    pub firmware: String,
    /// `PROT`: protocol version, e.g. `SCIP 2.0`.
    pub protocol: String,
    /// `SERI`: serial number.
    pub serial: String,
}

impl VersionInfo {
    /// Parses a `VV` reply; every key must be present.
    pub fn parse(reply: &Reply<'_>) -> Result<Self, DecodeError> {
        let mut v: [Option<&[u8]>; 5] = [None; 5];
        const KEYS: [&str; 5] = ["VEND", "PROD", "FIRM", "PROT", "SERI"];
        visit_key_values(reply, b"VV", |key, value| {
            if let Some(i) = KEYS.iter().position(|k| k.as_bytes() == key) {
                if let Some(slot) = v.get_mut(i) {
                    *slot = Some(value);
                }
            }
        })?;
        let get = |i: usize| -> Result<String, DecodeError> {
            let key = KEYS.get(i).copied().unwrap_or("?");
            v.get(i)
                .copied()
                .flatten()
                .map(text)
                .ok_or(DecodeError::MissingKey(key))
        };
        Ok(VersionInfo {
            vendor: get(0)?,
            product: get(1)?,
            firmware: get(2)?,
            protocol: get(3)?,
            serial: get(4)?,
        })
    }

    /// Appends the `VV` data lines.
    pub fn emit(&self, out: &mut Vec<u8>) {
        emit_key_value(out, b"VEND", self.vendor.as_bytes());
        emit_key_value(out, b"PROD", self.product.as_bytes());
        emit_key_value(out, b"FIRM", self.firmware.as_bytes());
        emit_key_value(out, b"PROT", self.protocol.as_bytes());
        emit_key_value(out, b"SERI", self.serial.as_bytes());
    }
}

/// Sensor state from `II`. Only `LASR` and `STAT` are required; the other
/// fields' formats differ between models, so they are kept as text.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SensorInfo {
    /// `MODL`: model.
    pub model: Option<String>,
    /// `LASR`: laser state, `ON` or `OFF`.
    pub laser: String,
    /// `SCSP`: motor speed text.
    pub scan_speed: Option<String>,
    /// `MESM`: measurement mode text.
    pub measure_mode: Option<String>,
    /// `SBPS`: link speed text.
    pub bit_rate: Option<String>,
    /// `TIME`: sensor clock text.
    pub time: Option<String>,
    /// `STAT`: health text.
    pub status: String,
}

impl SensorInfo {
    /// Parses an `II` reply.
    pub fn parse(reply: &Reply<'_>) -> Result<Self, DecodeError> {
        let mut info = SensorInfo::default();
        let (mut laser, mut status) = (None, None);
        visit_key_values(reply, b"II", |key, value| match key {
            b"MODL" => info.model = Some(text(value)),
            b"LASR" => laser = Some(text(value)),
            b"SCSP" => info.scan_speed = Some(text(value)),
            b"MESM" => info.measure_mode = Some(text(value)),
            b"SBPS" => info.bit_rate = Some(text(value)),
            b"TIME" => info.time = Some(text(value)),
            b"STAT" => status = Some(text(value)),
            _ => {}
        })?;
        info.laser = laser.ok_or(DecodeError::MissingKey("LASR"))?;
        info.status = status.ok_or(DecodeError::MissingKey("STAT"))?;
        Ok(info)
    }

    /// True if `LASR` says the laser is on.
    pub fn laser_on(&self) -> bool {
        self.laser.trim().eq_ignore_ascii_case("ON")
    }

    /// Appends the `II` data lines (the optional ones only if present).
    pub fn emit(&self, out: &mut Vec<u8>) {
        let opt = |out: &mut Vec<u8>, k: &[u8], v: &Option<String>| {
            if let Some(v) = v {
                emit_key_value(out, k, v.as_bytes());
            }
        };
        opt(out, b"MODL", &self.model);
        emit_key_value(out, b"LASR", self.laser.as_bytes());
        opt(out, b"SCSP", &self.scan_speed);
        opt(out, b"MESM", &self.measure_mode);
        opt(out, b"SBPS", &self.bit_rate);
        opt(out, b"TIME", &self.time);
        emit_key_value(out, b"STAT", self.status.as_bytes());
    }
}

/// Writing the `%ST` state line at the end of a `Vec<u8>`.
pub trait UstStateVecExt {
    /// Appends the `%ST` data line: the code and its checksum.
    fn emit(&self, out: &mut Vec<u8>);
}

impl UstStateVecExt for UstState {
    fn emit(&self, out: &mut Vec<u8>) {
        // Sized exactly (three characters, checksum, LF).
        let _ = append(out, 5, |w| self.emit_line(w));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scip::emit::{emit_data_line, emit_echo, emit_end, emit_status};
    use row_scip::Status;

    /// The URG-04LX `PP` reply of the SCIP 2.0 specification, byte for byte
    /// (checksums as printed there, except `MODL`, computed here).
    #[test]
    fn parses_the_spec_example() {
        let mut bytes = b"PP\n00P\n".to_vec();
        emit_key_value(&mut bytes, b"MODL", b"URG-04LX(Hokuyo Automatic Co.,Ltd.)");
        bytes.extend_from_slice(
            b"DMIN:20;4\nDMAX:5600;_\nARES:1024;\\\nAMIN:44;7\nAMAX:725;o\nAFRT:384;6\nSCAN:600;e\n\n",
        );
        let reply = Reply::parse(&bytes).unwrap();
        let p = SensorParams::parse(&reply).unwrap();
        assert_eq!(p.dmin_mm, 20);
        assert_eq!(p.dmax_mm, 5600);
        assert_eq!(p.ares, 1024);
        assert_eq!((p.amin, p.amax, p.afrt), (44, 725, 384));
        assert_eq!(p.scan_rpm, 600);
        assert_eq!(p.steps(), 682);
        assert_eq!(p.model, "URG-04LX(Hokuyo Automatic Co.,Ltd.)");
    }

    #[test]
    fn ust10lx_round_trip_and_geometry() {
        let p = SensorParams::ust10lx();
        let mut bytes = Vec::new();
        emit_echo(&mut bytes, b"PP");
        emit_status(&mut bytes, Status::Ok);
        p.emit(&mut bytes);
        emit_end(&mut bytes);
        let reply = Reply::parse(&bytes).unwrap();
        let q = SensorParams::parse(&reply).unwrap();
        assert_eq!(p, q);
        assert_eq!(q.steps(), 1081);
        assert_eq!(q.scan_period_us(), 25_000);
        let g = q.beam_geometry();
        let ust = BeamGeometry::UST10LX;
        assert!((g.angle_min - ust.angle_min).abs() < 1e-6);
        assert!((g.angle_increment - ust.angle_increment).abs() < 1e-7);
        assert!((g.range_min - 0.02).abs() < 1e-7);
        assert!((g.range_max - 30.0).abs() < 1e-4);
        assert!(q.step_angle(540).abs() < 1e-7);
    }

    #[test]
    fn missing_and_bad_keys() {
        let reply_of = |lines: &[(&[u8], &[u8])]| {
            let mut b = b"PP\n00P\n".to_vec();
            for (k, v) in lines {
                emit_key_value(&mut b, k, v);
            }
            b.push(b'\n');
            b
        };
        let b = reply_of(&[(b"DMIN", b"20")]);
        assert_eq!(
            SensorParams::parse(&Reply::parse(&b).unwrap()),
            Err(DecodeError::MissingKey("DMAX"))
        );
        let b = reply_of(&[(b"DMIN", b"2x")]);
        assert_eq!(
            SensorParams::parse(&Reply::parse(&b).unwrap()),
            Err(DecodeError::BadNumber("DMIN"))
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
        assert_eq!(VersionInfo::parse(&r), Err(DecodeError::UnexpectedEcho));
    }

    #[test]
    fn version_info_and_state() {
        let vv = VersionInfo {
            vendor: "Hokuyo Automatic Co., Ltd.".into(),
            product: "SOKUIKI Sensor UST-10LX".into(),
            firmware: "1.0".into(),
            protocol: "SCIP 2.0".into(),
            serial: "H0000001".into(),
        };
        let mut b = b"VV\n00P\n".to_vec();
        vv.emit(&mut b);
        b.push(b'\n');
        assert_eq!(VersionInfo::parse(&Reply::parse(&b).unwrap()), Ok(vv));

        let ii = SensorInfo {
            laser: "ON".into(),
            status: "Stable 000 no error.".into(),
            time: Some("00AB12".into()),
            ..Default::default()
        };
        let mut b = b"II\n00P\n".to_vec();
        ii.emit(&mut b);
        b.push(b'\n');
        let parsed = SensorInfo::parse(&Reply::parse(&b).unwrap()).unwrap();
        assert!(parsed.laser_on());
        assert_eq!(parsed, ii);
    }

    #[test]
    fn ust_state_bytes_and_round_trip() {
        // As a UST answers in standby and while streaming: "000" sums to
        // 0x90, checksum 0x10 + 0x30 = '@'; "004" gives 'D'.
        let reply = |st: UstState| {
            let mut b = b"%ST\n00P\n".to_vec();
            st.emit(&mut b);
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
        emit_data_line(&mut kv, b"STAT:000");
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
