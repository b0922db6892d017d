//! `row-follow estimate --scans FILE`: the `pl` row finder on recorded scans.
//!
//! FILE holds one scan per line: 1081 comma-separated ranges in metres, where an
//! empty field, `nan` or `0` means no return. The heading measured on one line
//! is the prior of the next, as on the robot. The whole file is checked before
//! anything is printed, so a bad line never leaves half an output.

use std::io::Write;
use std::path::{Path, PathBuf};

use row_core::{
    BeamGeometry, HistogramRowFinder, Instant, RowFinder, RowFinderConfig, Scan, UST10LX_BEAMS,
};
use serde::Serialize;

use super::CliError;

/// Arguments of `estimate`.
#[derive(clap::Args, Debug)]
pub struct EstimateArgs {
    /// Scan file: one scan per line, 1081 comma-separated ranges in metres.
    #[arg(long, value_name = "FILE")]
    pub scans: PathBuf,
}

/// One output line (CONTRACT: DESIGN.md §7).
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct EstimateLine {
    /// Distance to the left row, metres.
    pub d_left: f32,
    /// Distance to the right row, metres.
    pub d_right: f32,
    /// Heading relative to the rows, radians.
    pub heading: f32,
    /// The left distance was measured in this scan.
    pub valid_left: bool,
    /// The right distance was measured in this scan.
    pub valid_right: bool,
}

/// Parses one line of ranges into `out` (metres; no return as NaN). `Err` says
/// what is wrong, for the caller to prefix with file and line.
pub fn parse_ranges(line: &str, out: &mut [f32; UST10LX_BEAMS]) -> Result<(), String> {
    let mut count = 0usize;
    for (i, field) in line.split(',').enumerate() {
        let field = field.trim();
        let value = if field.is_empty() || field.eq_ignore_ascii_case("nan") {
            f32::NAN
        } else {
            field
                .parse::<f32>()
                .map_err(|_| format!("value {} ({field:?}) is not a number", i + 1))?
        };
        if value.is_infinite() || value < 0.0 {
            return Err(format!(
                "value {} ({field}) is not a range in metres",
                i + 1
            ));
        }
        if let Some(slot) = out.get_mut(i) {
            *slot = if value == 0.0 { f32::NAN } else { value };
        }
        count += 1;
    }
    if count != UST10LX_BEAMS {
        return Err(format!("expected {UST10LX_BEAMS} ranges, found {count}"));
    }
    Ok(())
}

/// Reads and checks every scan of `path`.
pub fn read_scans(path: &Path) -> Result<Vec<[f32; UST10LX_BEAMS]>, CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        CliError::BadInput(format!("cannot read scan file {}: {e}", path.display()))
    })?;
    let mut scans = Vec::new();
    for (n, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let mut ranges = [f32::NAN; UST10LX_BEAMS];
        parse_ranges(line, &mut ranges)
            .map_err(|m| CliError::BadInput(format!("{} line {}: {m}", path.display(), n + 1)))?;
        scans.push(ranges);
    }
    if scans.is_empty() {
        return Err(CliError::BadInput(format!(
            "{} holds no scans",
            path.display()
        )));
    }
    Ok(scans)
}

/// The estimates for a sequence of scans, 25 ms apart (40 Hz).
pub fn estimate(scans: &[[f32; UST10LX_BEAMS]]) -> Result<Vec<EstimateLine>, CliError> {
    let mut finder: HistogramRowFinder<UST10LX_BEAMS> =
        HistogramRowFinder::new(RowFinderConfig::default())
            .map_err(|e| CliError::Runtime(e.to_string()))?;
    let mut prior = 0.0;
    let mut out = Vec::with_capacity(scans.len());
    for (k, ranges) in scans.iter().enumerate() {
        let stamp = Instant::from_micros(25_000 * k as u64);
        let scan = Scan::new(*ranges, stamp, BeamGeometry::UST10LX);
        let m = finder.find(&scan, prior);
        prior = m.heading;
        out.push(EstimateLine {
            d_left: m.d_left,
            d_right: m.d_right,
            heading: m.heading,
            valid_left: m.valid_left,
            valid_right: m.valid_right,
        });
    }
    Ok(out)
}

/// Runs `estimate`.
pub fn run(args: &EstimateArgs) -> Result<(), CliError> {
    let scans = read_scans(&args.scans)?;
    let lines = estimate(&scans)?;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    for l in &lines {
        let json = serde_json::to_string(l).map_err(|e| CliError::Runtime(e.to_string()))?;
        if writeln!(out, "{json}").is_err() {
            // The reader went away (e.g. `| head`): stop quietly.
            return Ok(());
        }
    }
    let _ = out.flush();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line_of(values: &[&str]) -> String {
        values.join(",")
    }

    #[test]
    fn no_return_spellings() {
        let mut fields = vec!["1.5"; UST10LX_BEAMS];
        fields[0] = "";
        fields[1] = "nan";
        fields[2] = "0";
        fields[3] = "NaN";
        let mut out = [0.0; UST10LX_BEAMS];
        parse_ranges(&line_of(&fields), &mut out).unwrap();
        assert!(out[..4].iter().all(|v| v.is_nan()));
        assert_eq!(out[4], 1.5);
    }

    #[test]
    fn bad_lines_are_named() {
        let mut out = [0.0; UST10LX_BEAMS];
        let short = line_of(&vec!["1.0"; 1000]);
        assert_eq!(
            parse_ranges(&short, &mut out),
            Err("expected 1081 ranges, found 1000".into())
        );
        let mut fields = vec!["1.0"; UST10LX_BEAMS];
        fields[6] = "abc";
        assert_eq!(
            parse_ranges(&line_of(&fields), &mut out),
            Err("value 7 (\"abc\") is not a number".into())
        );
        fields[6] = "-2";
        assert_eq!(
            parse_ranges(&line_of(&fields), &mut out),
            Err("value 7 (-2) is not a range in metres".into())
        );
        fields[6] = "inf";
        assert!(parse_ranges(&line_of(&fields), &mut out).is_err());
    }
}
