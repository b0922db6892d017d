//! A write cursor over a caller's `&mut [u8]`, and the one error of writing.
//!
//! [`Writer`] is what every emitter ([`crate::emit`]) and command line
//! ([`crate::command`]) writes through: all-or-nothing writes that never
//! panic, so an emitter that does not fit writes nothing.

use crate::encoding::EncodeOverflow;
use crate::error::ParameterOutOfRange;

/// Why bytes could not be written. Whatever the cause, nothing was written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EmitError {
    /// The buffer has too little room left.
    BufferFull {
        /// Bytes the emitter needed, at least.
        needed: usize,
        /// Bytes left in the buffer.
        available: usize,
    },
    /// A value does not fit its encoding width.
    Overflow(EncodeOverflow),
    /// A command parameter or string tag cannot be written.
    Parameter(ParameterOutOfRange),
}

impl core::fmt::Display for EmitError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EmitError::BufferFull { needed, available } => write!(
                f,
                "buffer full: {needed} bytes needed, {available} bytes left"
            ),
            EmitError::Overflow(e) => e.fmt(f),
            EmitError::Parameter(e) => e.fmt(f),
        }
    }
}

impl core::error::Error for EmitError {}

impl From<EncodeOverflow> for EmitError {
    fn from(e: EncodeOverflow) -> Self {
        EmitError::Overflow(e)
    }
}

impl From<ParameterOutOfRange> for EmitError {
    fn from(e: ParameterOutOfRange) -> Self {
        EmitError::Parameter(e)
    }
}

/// A write cursor over a byte buffer: the bytes before [`Writer::len`] are
/// written, the rest is free.
#[derive(Debug)]
pub struct Writer<'a> {
    buf: &'a mut [u8],
    len: usize,
}

impl<'a> Writer<'a> {
    /// A writer at the start of `buf`.
    pub fn new(buf: &'a mut [u8]) -> Self {
        Writer { buf, len: 0 }
    }

    /// Bytes written so far.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True if nothing has been written.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Size of the whole buffer, bytes.
    pub fn capacity(&self) -> usize {
        self.buf.len()
    }

    /// Bytes still free.
    pub fn remaining(&self) -> usize {
        self.buf.len().saturating_sub(self.len)
    }

    /// The bytes written so far.
    pub fn written(&self) -> &[u8] {
        self.buf.get(..self.len).unwrap_or(&[])
    }

    /// Ends the writer, giving back the bytes written.
    pub fn into_written(self) -> &'a [u8] {
        let len = self.len;
        let buf: &'a [u8] = self.buf;
        buf.get(..len).unwrap_or(&[])
    }

    /// Forgets everything written, to start the next reply.
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Writes `bytes`, all or none.
    pub fn put(&mut self, bytes: &[u8]) -> Result<(), EmitError> {
        let available = self.remaining();
        let end = self.len.saturating_add(bytes.len());
        match self.buf.get_mut(self.len..end) {
            Some(slot) => {
                slot.copy_from_slice(bytes);
                self.len = end;
                Ok(())
            }
            None => Err(EmitError::BufferFull {
                needed: bytes.len(),
                available,
            }),
        }
    }

    /// Writes one byte.
    pub fn put_byte(&mut self, byte: u8) -> Result<(), EmitError> {
        self.put(&[byte])
    }

    /// Runs `f`; if it fails, drops whatever it wrote, so the writer is as it
    /// was before.
    pub(crate) fn atomic<T>(
        &mut self,
        f: impl FnOnce(&mut Self) -> Result<T, EmitError>,
    ) -> Result<T, EmitError> {
        let mark = self.len;
        let result = f(self);
        if result.is_err() {
            self.len = mark;
        }
        result
    }

    /// The bytes written since `mark` (an earlier [`Writer::len`]).
    pub(crate) fn since(&self, mark: usize) -> &[u8] {
        self.written().get(mark..).unwrap_or(&[])
    }
}

/// Appends to `out` what `f` writes through a [`Writer`] over `len` new
/// bytes (at most `len` of them are kept); if `f` fails, appends nothing.
#[cfg(feature = "alloc")]
pub(crate) fn append<T>(
    out: &mut alloc::vec::Vec<u8>,
    len: usize,
    f: impl FnOnce(&mut Writer<'_>) -> Result<T, EmitError>,
) -> Result<T, EmitError> {
    let start = out.len();
    out.resize(start.saturating_add(len), 0);
    let (result, written) = match out.get_mut(start..) {
        Some(tail) => {
            let mut w = Writer::new(tail);
            let result = f(&mut w);
            (result, w.len())
        }
        None => (
            Err(EmitError::BufferFull {
                needed: len,
                available: 0,
            }),
            0,
        ),
    };
    out.truncate(if result.is_ok() {
        start.saturating_add(written)
    } else {
        start
    });
    result
}
