//! `firmware-sequence`: the host side of the Cortex-M firmware example
//! (`examples/firmware/`).
//!
//! ```text
//! firmware-sequence record [SEQ]           record the embedded sequence from row-sim
//! firmware-sequence expect [SEQ]           replay it on the host, print the estimates
//! firmware-sequence compare EXPECTED ACTUAL [--tolerance T]
//! ```
//!
//! `record` runs `pl-ekf` closed-loop in `lane-a` (seed 0, the lane shortened
//! to 20 m) and keeps what the follower was given between 4 s and 4.4 s: 16
//! scans at 40 Hz with ranges rounded to millimetres, and every gyro (100 Hz)
//! and wheel-odometry (50 Hz) sample among them. `expect` replays that file
//! through a fresh `pl-ekf` follower with the very code the firmware runs
//! (`examples/firmware/src/sequence.rs`) and prints one `est` line per scan.
//! `compare` checks the `est` lines of two outputs (the host's and the
//! firmware's under QEMU) agree, each value to within the tolerance (1e-5 by
//! default), and prints the largest deviation. SEQ defaults to
//! `examples/firmware/data/lane-a.seq`.

use std::process::ExitCode;

use row_core::{
    BeamGeometry, Follower, FollowerConfig, Instant, PipelineName, Scan, UST10LX_BEAMS,
};
use row_sim::{Field, RunHooks, RunOptions};

#[allow(dead_code)]
#[path = "../../firmware/src/sequence.rs"]
mod sequence;

const DEFAULT_SEQ: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/firmware/data/lane-a.seq");
/// The recorded window: scans stamped in `[FROM_US, FROM_US + SCANS × 25 ms)`.
const FROM_US: u64 = 4_000_000;
const SCANS: usize = 16;
const SCAN_PERIOD_US: u64 = 25_000;
const LANE_LENGTH_M: f32 = 20.0;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("record") => record(args.get(1).map_or(DEFAULT_SEQ, String::as_str)),
        Some("expect") => expect(args.get(1).map_or(DEFAULT_SEQ, String::as_str)),
        Some("compare") => compare_files(&args[1..]),
        _ => Err(
            "usage: firmware-sequence record [SEQ] | expect [SEQ] | compare EXPECTED ACTUAL [--tolerance T]"
                .into(),
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("firmware-sequence: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Collects the follower's inputs inside the window, encoded.
struct Recorder {
    events: Vec<u8>,
    count: usize,
    scans: usize,
}

impl Recorder {
    fn in_window(&self, stamp: Instant) -> bool {
        let t = stamp.as_micros();
        // Motion samples from one scan period before the first scan, so the
        // follower holds a speed and a yaw rate when the first scan comes.
        t + SCAN_PERIOD_US >= FROM_US && self.scans < SCANS
    }

    fn push(&mut self, tag: u8, stamp: Instant, payload: &[u8]) {
        self.events.push(tag);
        let t = u32::try_from(stamp.as_micros()).unwrap_or(u32::MAX);
        self.events.extend_from_slice(&t.to_le_bytes());
        self.events.extend_from_slice(payload);
        self.count += 1;
    }
}

impl RunHooks for Recorder {
    fn on_scan(&mut self, stamp: Instant, scan: &Scan<UST10LX_BEAMS>) {
        if stamp.as_micros() >= FROM_US && self.in_window(stamp) {
            let mut payload = Vec::with_capacity(2 * UST10LX_BEAMS);
            for r in scan.raw() {
                payload.extend_from_slice(&sequence::mm_from_metres(*r).to_le_bytes());
            }
            self.push(sequence::TAG_SCAN, stamp, &payload);
            self.scans += 1;
        }
    }

    fn on_yaw_rate(&mut self, stamp: Instant, rad_s: f32) {
        if self.in_window(stamp) {
            self.push(sequence::TAG_YAW_RATE, stamp, &rad_s.to_le_bytes());
        }
    }

    fn on_speed(&mut self, stamp: Instant, m_s: f32) {
        if self.in_window(stamp) {
            self.push(sequence::TAG_SPEED, stamp, &m_s.to_le_bytes());
        }
    }
}

fn record(path: &str) -> Result<(), String> {
    let mut spec = row_sim::scenario("lane-a").ok_or("no lane-a scenario")?;
    spec.length = LANE_LENGTH_M;
    let field = Field::generate(&spec, 0);
    let mut rec = Recorder {
        events: Vec::new(),
        count: 0,
        scans: 0,
    };
    row_sim::run_with(&field, &RunOptions::new(PipelineName::PlEkf, 0), &mut rec)
        .map_err(|e| e.to_string())?;
    if rec.scans != SCANS {
        return Err(format!("recorded {} scans, wanted {SCANS}", rec.scans));
    }
    let mut bytes = Vec::with_capacity(sequence::HEADER_LEN + rec.events.len());
    bytes.extend_from_slice(&sequence::MAGIC);
    bytes.extend_from_slice(&[sequence::VERSION, 0]);
    for n in [UST10LX_BEAMS, rec.count, rec.scans] {
        let n = u16::try_from(n).map_err(|_| "too many events for the format")?;
        bytes.extend_from_slice(&n.to_le_bytes());
    }
    bytes.extend_from_slice(&rec.events);
    std::fs::write(path, &bytes).map_err(|e| format!("{path}: {e}"))?;
    println!(
        "{path}: {} scans, {} motion samples, {} bytes",
        rec.scans,
        rec.count - rec.scans,
        bytes.len()
    );
    Ok(())
}

/// Replays `bytes` through a fresh `pl-ekf` follower (lane width 0.76 m) as
/// the firmware does; one `est` line per scan.
fn replay(bytes: &[u8]) -> Result<String, String> {
    let (header, events) = sequence::parse(bytes).map_err(|e| e.to_string())?;
    let mut follower: Follower =
        Follower::for_pipeline(PipelineName::PlEkf, &FollowerConfig::for_lane_width(0.76))
            .map_err(|e| e.to_string())?;
    let mut scan: Scan<UST10LX_BEAMS> = Scan::empty(BeamGeometry::UST10LX);
    let mut out = String::new();
    let mut index = 0;
    for event in events {
        let event = event.map_err(|e| e.to_string())?;
        if let Some(step) =
            sequence::feed(&mut follower, &mut scan, &event).map_err(|e| e.to_string())?
        {
            sequence::write_estimate(&mut out, index, &step).map_err(|e| e.to_string())?;
            index += 1;
        }
    }
    if index != header.scans {
        return Err(format!(
            "the header announces {} scans, the sequence has {index}",
            header.scans
        ));
    }
    Ok(out)
}

fn expect(path: &str) -> Result<(), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
    print!("{}", replay(&bytes)?);
    Ok(())
}

/// One `est` line: index, stamp and the four values.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Estimate {
    index: usize,
    stamp: u64,
    values: [f32; 4],
}

fn estimates(text: &str) -> Result<Vec<Estimate>, String> {
    text.lines()
        .filter_map(|l| l.trim_end_matches('\r').strip_prefix("est "))
        .map(|rest| {
            let f: Vec<&str> = rest.split_whitespace().collect();
            let bad = || format!("bad estimate line: est {rest}");
            if f.len() != 6 {
                return Err(bad());
            }
            let mut values = [0.0f32; 4];
            for (v, s) in values.iter_mut().zip(&f[2..]) {
                *v = s.parse().map_err(|_| bad())?;
            }
            Ok(Estimate {
                index: f[0].parse().map_err(|_| bad())?,
                stamp: f[1].parse().map_err(|_| bad())?,
                values,
            })
        })
        .collect()
}

/// How two runs of the sequence differ.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Deviation {
    scans: usize,
    max_abs: f32,
    identical_values: usize,
}

/// Compares the `est` lines of `expected` and `actual`: the same scans (index
/// and stamp) in the same order, every value within `tolerance`.
fn compare(expected: &str, actual: &str, tolerance: f32) -> Result<Deviation, String> {
    let (e, a) = (estimates(expected)?, estimates(actual)?);
    if e.is_empty() {
        return Err("no estimates expected".into());
    }
    if e.len() != a.len() {
        return Err(format!(
            "{} estimates expected, {} printed",
            e.len(),
            a.len()
        ));
    }
    let mut dev = Deviation {
        scans: e.len(),
        max_abs: 0.0,
        identical_values: 0,
    };
    for (x, y) in e.iter().zip(&a) {
        if (x.index, x.stamp) != (y.index, y.stamp) {
            return Err(format!(
                "scan {} at {} µs expected, scan {} at {} µs printed",
                x.index, x.stamp, y.index, y.stamp
            ));
        }
        for (u, v) in x.values.iter().zip(&y.values) {
            let d = (u - v).abs();
            // NaN anywhere fails the comparison below.
            if d.is_nan() || d > tolerance {
                return Err(format!(
                    "scan {}: {u} expected, {v} printed (tolerance {tolerance})",
                    x.index
                ));
            }
            dev.max_abs = dev.max_abs.max(d);
            dev.identical_values += usize::from(u.to_bits() == v.to_bits());
        }
    }
    Ok(dev)
}

fn compare_files(args: &[String]) -> Result<(), String> {
    let mut tolerance = 1e-5f32;
    let mut files = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "--tolerance" {
            tolerance = it
                .next()
                .and_then(|t| t.parse().ok())
                .ok_or("--tolerance needs a number")?;
        } else {
            files.push(a.as_str());
        }
    }
    let [expected, actual] = files[..] else {
        return Err("compare needs EXPECTED and ACTUAL".into());
    };
    let read = |p: &str| std::fs::read_to_string(p).map_err(|e| format!("{p}: {e}"));
    let dev = compare(&read(expected)?, &read(actual)?, tolerance)?;
    println!(
        "{} scans agree: max deviation {:.3e} (tolerance {tolerance:.0e}), {} of {} values bit-identical",
        dev.scans,
        dev.max_abs,
        dev.identical_values,
        4 * dev.scans
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn committed() -> Vec<u8> {
        std::fs::read(DEFAULT_SEQ).expect("the committed sequence")
    }

    #[test]
    fn the_committed_sequence_replays_to_plausible_estimates() {
        let bytes = committed();
        let (header, events) = sequence::parse(&bytes).unwrap();
        assert_eq!(header.beams, UST10LX_BEAMS);
        assert_eq!(header.scans, SCANS);
        let events: Vec<_> = events.collect::<Result<_, _>>().unwrap();
        assert_eq!(events.len(), header.events);
        // Gyro at 100 Hz and odometry at 50 Hz over 16 + 1 scan periods.
        assert!(events.len() > SCANS + 40, "{} events", events.len());
        let out = replay(&bytes).unwrap();
        let est = estimates(&out).unwrap();
        assert_eq!(est.len(), SCANS);
        assert!(est[0].stamp >= FROM_US && est[0].stamp < FROM_US + SCAN_PERIOD_US);
        for (k, e) in est.iter().enumerate() {
            assert_eq!(e.index, k);
            assert_eq!(e.stamp, est[0].stamp + SCAN_PERIOD_US * k as u64);
            let [dl, dr, h, _] = e.values;
            // Near the centre of a 0.76 m lane, nearly aligned.
            assert!((dl + dr - 0.76).abs() < 0.1, "{e:?}");
            assert!(dl > 0.2 && dr > 0.2 && h.abs() < 0.2, "{e:?}");
        }
        // The estimates move: the filter is running, not printing its prior.
        assert_ne!(est[0].values, est[SCANS - 1].values);
    }

    #[test]
    fn millimetre_codes_round_trip() {
        for r in [0.021f32, 0.38, 1.2345, 9.999, 29.5] {
            let back = sequence::metres_from_mm(sequence::mm_from_metres(r));
            assert!((back - r).abs() <= 0.0005 + 1e-6, "{r} -> {back}");
        }
        for r in [f32::NAN, f32::INFINITY, 0.0, -1.0] {
            assert_eq!(sequence::mm_from_metres(r), 0);
        }
        assert_eq!(sequence::mm_from_metres(1e9), u16::MAX);
        assert_eq!(sequence::mm_from_metres(1e-5), 1);
        assert_eq!(sequence::metres_from_mm(0), 0.0);
    }

    #[test]
    fn malformed_sequences_are_errors() {
        let bytes = committed();
        assert_eq!(
            sequence::parse(&bytes[..5]).err(),
            Some(sequence::FormatError::Truncated)
        );
        let mut wrong = bytes.clone();
        wrong[0] = b'X';
        assert_eq!(
            sequence::parse(&wrong).err(),
            Some(sequence::FormatError::NotASequence)
        );
        // Cut inside the last scan: every event before it reads, then an error.
        let cut = &bytes[..bytes.len() - 10];
        let (_, events) = sequence::parse(cut).unwrap();
        let items: Vec<_> = events.collect();
        assert_eq!(items.last(), Some(&Err(sequence::FormatError::Truncated)));
        assert!(replay(cut).is_err());
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(replay(&longer)
            .unwrap_err()
            .contains("after the last event"));
        let mut tag = bytes;
        tag[sequence::HEADER_LEN] = b'?';
        assert!(replay(&tag).unwrap_err().contains("unknown event tag"));
    }

    #[test]
    fn compare_accepts_equal_runs_and_catches_differences() {
        let out = replay(&committed()).unwrap();
        let noisy = format!("booting\n{out}insn 0 1234\ndone\n");
        let dev = compare(&out, &noisy, 1e-5).unwrap();
        assert_eq!(dev.scans, SCANS);
        assert_eq!(dev.max_abs, 0.0);
        assert_eq!(dev.identical_values, 4 * SCANS);

        // One value moved by 2e-5 m: over the tolerance.
        let mut est = estimates(&out).unwrap();
        est[3].values[0] += 2e-5;
        let moved: String = est
            .iter()
            .map(|e| {
                format!(
                    "est {} {} {} {} {} {}\n",
                    e.index, e.stamp, e.values[0], e.values[1], e.values[2], e.values[3]
                )
            })
            .collect();
        assert!(compare(&out, &moved, 1e-5).unwrap_err().contains("scan 3"));
        let dev = compare(&out, &moved, 1e-4).unwrap();
        assert!(dev.max_abs > 1.5e-5 && dev.max_abs < 2.5e-5, "{dev:?}");

        // A missing scan, a silent firmware, a NaN.
        let short: String = out.lines().skip(1).map(|l| format!("{l}\n")).collect();
        assert!(compare(&out, &short, 1e-5).is_err());
        assert!(compare(&out, "", 1e-5).is_err());
        let nan = out.replacen(&format!(" {}", est[0].values[1]), " NaN", 1);
        assert!(compare(&out, &nan, 1e-5).is_err());
    }
}
