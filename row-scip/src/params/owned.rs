//! The `PP`, `VV` and `II` replies as owned values with text fields, and
//! appending their lines (and the `%ST` line) to a `Vec<u8>`, as a virtual
//! sensor sends them (feature `alloc`).

use alloc::string::String;
use alloc::vec::Vec;

use super::{visit_key_values, Params, ParamsView, UstState};
use crate::codec::Reply;
use crate::emit::vec::emit_key_value;
use crate::error::DecodeError;
use crate::writer::append;

fn text(v: &[u8]) -> String {
    String::from_utf8_lossy(v).into_owned()
}

/// Sensor parameters from `PP`, with the model text owned.
pub type SensorParams = Params<String>;

impl Params<String> {
    /// A UST-10LX as a real one reports itself.
    pub fn ust10lx() -> Self {
        ParamsView::UST10LX.map_model(text)
    }

    /// Parses and checks a `PP` reply as [`ParamsView::parse`] does.
    pub fn parse(reply: &Reply<'_>) -> Result<Self, DecodeError> {
        ParamsView::parse(reply).map(|p| p.map_model(text))
    }
}

impl<M: AsRef<[u8]>> Params<M> {
    /// Appends the `PP` data lines (`MODL` first, then the numbers in
    /// decimal).
    pub fn emit(&self, out: &mut Vec<u8>) {
        // `MODL:` text `;` checksum LF, then seven lines of a four-letter
        // key and at most ten digits: room for all of them, so the write
        // cannot fail.
        let len = self.model.as_ref().len().saturating_add(8 + 7 * 18);
        let _ = append(out, len, |w| self.emit_lines(w));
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

impl UstState {
    /// Appends the `%ST` data line: the code and its checksum.
    pub fn emit(&self, out: &mut Vec<u8>) {
        // Sized exactly (three characters, checksum, LF).
        let _ = append(out, 5, |w| self.emit_line(w));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emit::vec::{emit_echo, emit_end, emit_status};
    use crate::status::Status;

    /// The URG-04LX `PP` reply of the SCIP 2.0 specification: the owned
    /// parameters are the borrowed ones with the model text copied.
    #[test]
    fn parses_the_spec_example() {
        let mut bytes = b"PP\n00P\n".to_vec();
        emit_key_value(&mut bytes, b"MODL", b"URG-04LX(Hokuyo Automatic Co.,Ltd.)");
        bytes.extend_from_slice(
            b"DMIN:20;4\nDMAX:5600;_\nARES:1024;\\\nAMIN:44;7\nAMAX:725;o\nAFRT:384;6\nSCAN:600;e\n\n",
        );
        let reply = Reply::parse(&bytes).unwrap();
        let p = SensorParams::parse(&reply).unwrap();
        assert_eq!(p.model, "URG-04LX(Hokuyo Automatic Co.,Ltd.)");
        assert_eq!(p.steps(), 682);
        let view = ParamsView::parse(&reply).unwrap();
        assert_eq!(p, view.map_model(text));
        // A missing key is the same error for both.
        let b = b"PP\n00P\nDMIN:20;4\n\n";
        assert_eq!(
            SensorParams::parse(&Reply::parse(b).unwrap()),
            Err(DecodeError::MissingKey("DMAX"))
        );
    }

    #[test]
    fn ust10lx_round_trip() {
        let p = SensorParams::ust10lx();
        let mut bytes = Vec::new();
        emit_echo(&mut bytes, b"PP");
        emit_status(&mut bytes, Status::Ok);
        p.emit(&mut bytes);
        emit_end(&mut bytes);
        let reply = Reply::parse(&bytes).unwrap();
        let q = SensorParams::parse(&reply).unwrap();
        assert_eq!(p, q);
        crate::params::tests::assert_ust10lx_numbers(&q);
        // The same bytes as the borrowed view writes.
        let mut buf = [0u8; 256];
        let mut w = crate::writer::Writer::new(&mut buf);
        ParamsView::UST10LX.emit_lines(&mut w).unwrap();
        let mut grown = b"x".to_vec();
        p.emit(&mut grown);
        assert_eq!(&grown[1..], w.written());
    }

    #[test]
    fn the_wrong_reply() {
        let r = Reply::parse(b"PP\n00P\n\n").unwrap();
        assert_eq!(VersionInfo::parse(&r), Err(DecodeError::UnexpectedEcho));
        assert_eq!(SensorInfo::parse(&r), Err(DecodeError::UnexpectedEcho));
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
        let mut b = b"II\n00P\n".to_vec();
        emit_key_value(&mut b, b"LASR", b"ON");
        b.push(b'\n');
        assert_eq!(
            SensorInfo::parse(&Reply::parse(&b).unwrap()),
            Err(DecodeError::MissingKey("STAT"))
        );
    }

    #[test]
    fn ust_state_appends_its_line() {
        let mut b = b"%ST\n00P\n".to_vec();
        UstState::MultiScan.emit(&mut b);
        b.push(b'\n');
        assert_eq!(b, b"%ST\n00P\n004D\n\n");
        assert_eq!(
            UstState::parse(&Reply::parse(&b).unwrap()),
            Ok(UstState::MultiScan)
        );
    }
}
