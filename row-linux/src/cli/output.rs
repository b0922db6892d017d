//! Writing to stdout and stderr without ever panicking.
//!
//! Rust ignores SIGPIPE, so a write to a pipe whose reader is gone (`| head`,
//! `| true`) returns `BrokenPipe`, and `println!` turns that into a panic.
//! Every command writes through [`Out`] instead: once the reader has gone
//! the output is dropped quietly (the command goes on with its files, or
//! stops early when stdout was all it was for), while any other write error
//! (a full disk behind a redirection) is a runtime failure naming the
//! stream. Diagnostics go through [`note`], which never fails.

use std::fmt::Display;
use std::io::{self, Write};

use super::CliError;

/// A text sink that survives its reader going away.
pub struct Out<W: Write> {
    inner: W,
    name: &'static str,
    closed: bool,
}

impl Out<io::BufWriter<io::StdoutLock<'static>>> {
    /// Buffered stdout, for many lines.
    pub fn stdout() -> Self {
        Out::new(io::BufWriter::new(io::stdout().lock()), "stdout")
    }
}

impl Out<Box<dyn Write>> {
    /// Unbuffered stdout or stderr as one type, for the human report.
    pub fn boxed(to_stderr: bool) -> Self {
        if to_stderr {
            Out::new(Box::new(io::stderr()), "stderr")
        } else {
            Out::new(Box::new(io::stdout()), "stdout")
        }
    }
}

impl<W: Write> Out<W> {
    /// Wraps `inner`, called `name` in error messages.
    pub fn new(inner: W, name: &'static str) -> Self {
        Out {
            inner,
            name,
            closed: false,
        }
    }

    /// The reader went away: nothing more will be written.
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    fn handle(&mut self, r: io::Result<()>) -> Result<(), CliError> {
        match r {
            Ok(()) => Ok(()),
            Err(e) if e.kind() == io::ErrorKind::BrokenPipe => {
                self.closed = true;
                Ok(())
            }
            Err(e) => Err(CliError::Runtime(format!(
                "cannot write to {}: {e}",
                self.name
            ))),
        }
    }

    /// Writes `text` as it is.
    pub fn text(&mut self, text: &str) -> Result<(), CliError> {
        if self.closed {
            return Ok(());
        }
        let r = self.inner.write_all(text.as_bytes());
        self.handle(r)
    }

    /// Writes `line` and a newline.
    pub fn line(&mut self, line: impl Display) -> Result<(), CliError> {
        if self.closed {
            return Ok(());
        }
        let r = writeln!(self.inner, "{line}");
        self.handle(r)
    }

    /// Flushes what is buffered.
    pub fn flush(&mut self) -> Result<(), CliError> {
        if self.closed {
            return Ok(());
        }
        let r = self.inner.flush();
        self.handle(r)
    }
}

/// `row-follow: {message}` on stderr; a closed or failing stderr is ignored
/// (there is nowhere left to say so).
pub fn note(message: impl Display) {
    let _ = writeln!(io::stderr(), "row-follow: {message}");
}

/// Longest error message printed, characters: every message quotes at most
/// a short excerpt of a bad value, and this is the net under them all.
pub const MAX_MESSAGE_CHARS: usize = 1000;

/// `message` on one line (line breaks as spaces), cut to
/// [`MAX_MESSAGE_CHARS`] with an ellipsis.
pub fn one_line(message: &str) -> String {
    let flat: String = message
        .chars()
        .map(|c| if c == '\n' || c == '\r' { ' ' } else { c })
        .take(MAX_MESSAGE_CHARS + 1)
        .collect();
    row_core::text::excerpt(&flat, MAX_MESSAGE_CHARS).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Accepts `room` bytes, then fails with `kind`.
    struct Pipe {
        room: usize,
        kind: io::ErrorKind,
        got: Vec<u8>,
    }

    impl Pipe {
        fn new(room: usize, kind: io::ErrorKind) -> Self {
            Pipe {
                room,
                kind,
                got: Vec::new(),
            }
        }
    }

    impl Write for Pipe {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            if self.room == 0 {
                return Err(io::Error::from(self.kind));
            }
            let n = buf.len().min(self.room);
            self.room -= n;
            self.got.extend_from_slice(&buf[..n]);
            Ok(n)
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_broken_pipe_closes_quietly() {
        let mut out = Out::new(Pipe::new(4, io::ErrorKind::BrokenPipe), "stdout");
        assert_eq!(out.line("ab"), Ok(()));
        assert!(!out.is_closed());
        assert_eq!(out.line("cdef"), Ok(()));
        assert!(out.is_closed());
        assert_eq!(out.text("more"), Ok(()));
        assert_eq!(out.flush(), Ok(()));
        assert_eq!(out.inner.got, b"ab\nc");
    }

    #[test]
    fn messages_are_one_bounded_line() {
        assert_eq!(one_line("a\nb"), "a b");
        let long = one_line(&"z".repeat(5000));
        assert_eq!(long.chars().count(), MAX_MESSAGE_CHARS + 1);
        assert!(long.ends_with('…'));
    }

    #[test]
    fn other_write_errors_are_runtime_failures() {
        let mut out = Out::new(Pipe::new(0, io::ErrorKind::StorageFull), "stdout");
        let e = out.line("x").unwrap_err();
        assert_eq!(e.exit_code(), 1);
        assert!(e.to_string().starts_with("cannot write to stdout"), "{e}");
        assert!(!out.is_closed());
    }
}
