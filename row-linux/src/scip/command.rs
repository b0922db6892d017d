//! SCIP 2.0 commands (see [`row_scip::command`]), with [`CommandVecExt`]
//! appending command lines to a `Vec<u8>`.

pub use row_scip::command::*;

use super::emit::append;
use row_scip::EmitError;

/// Writing a [`Command`] line at the end of a `Vec<u8>`.
pub trait CommandVecExt {
    /// Appends the command line, without tag, ending in LF.
    fn emit(&self, out: &mut Vec<u8>) -> Result<(), ParameterOutOfRange>;

    /// Appends the command line with the string tag `tag` (`;tag`, left out if
    /// empty), ending in LF. Fails, appending nothing, if a parameter does not
    /// fit or the tag is longer than 16 characters or not printable ASCII.
    fn emit_tagged(&self, tag: &[u8], out: &mut Vec<u8>) -> Result<(), ParameterOutOfRange>;
}

impl CommandVecExt for Command {
    fn emit(&self, out: &mut Vec<u8>) -> Result<(), ParameterOutOfRange> {
        self.emit_tagged(b"", out)
    }

    fn emit_tagged(&self, tag: &[u8], out: &mut Vec<u8>) -> Result<(), ParameterOutOfRange> {
        let len = self.line_len(tag)?;
        match append(out, len, |w| self.emit_line(tag, w)) {
            Ok(()) => Ok(()),
            Err(EmitError::Parameter(p)) => Err(p),
            // line_len() checked the parameters and sized the buffer.
            Err(_) => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn appends_lines() {
        let mut out = b"x".to_vec();
        Command::Quit.emit(&mut out).unwrap();
        Command::Version.emit_tagged(b"abc", &mut out).unwrap();
        let md = Command::Stream {
            intensity: false,
            range: StepRange {
                start: 0,
                end: 1080,
                cluster: 0,
            },
            interval: 0,
            count: 0,
        };
        md.emit(&mut out).unwrap();
        assert_eq!(out, b"xQT\nVV;abc\nMD0000108000000\n");
    }

    #[test]
    fn refusals_append_nothing() {
        let mut out = b"x".to_vec();
        let bad = Command::Stream {
            intensity: false,
            range: StepRange {
                start: 0,
                end: 1080,
                cluster: 0,
            },
            interval: 10,
            count: 0,
        };
        assert_eq!(bad.emit(&mut out).unwrap_err().name, "scan interval");
        assert!(Command::Quit.emit_tagged(&[b'a'; 17], &mut out).is_err());
        assert!(Command::Quit.emit_tagged(b"a\nb", &mut out).is_err());
        assert_eq!(out, b"x");
    }
}
