//! Reading what a cut-short recording holds: the power failed, the disk
//! filled or the process was killed before the recorder wrote its summary
//! and footer.
//!
//! An MCAP file is a run of records, each an opcode and a length before its
//! body. [`salvage_point`] walks those lengths from the start magic (a few
//! reads per record, bodies skipped) to the end of the last record that lies
//! whole inside the file; [`Prefix`] then shows the reader only those bytes,
//! so the cut record (a chunk half written, say) is never parsed. Whatever
//! the cut, the walk ends: every step moves forward by at least a record
//! header, and a length that points past the end stops it.

use std::io::{Read, Seek, SeekFrom};

use super::ReplayError;

/// The MCAP magic at both ends of a file.
pub(crate) const MAGIC: [u8; 8] = *b"\x89MCAP0\r\n";
const OPCODE_FOOTER: u8 = 0x02;
const OPCODE_MESSAGE: u8 = 0x05;
const OPCODE_CHUNK: u8 = 0x06;
const OPCODE_DATA_END: u8 = 0x0F;
/// Opcode and length of a record, bytes.
const HEADER_LEN: u64 = 9;

/// Where a recording's whole records end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SalvagePoint {
    /// Size of the file, bytes.
    pub file_size: u64,
    /// End of the last whole record, bytes from the start: what is read.
    pub whole_end: u64,
    /// Whole data records before it: chunks, and messages written outside
    /// any chunk.
    pub data_records: u64,
    /// The data section ended whole (the cut, if any, is in the summary).
    pub data_complete: bool,
}

/// Walks `source`'s records from its start; leaves its position anywhere.
/// An error only if it is not MCAP, or holds no whole chunk or message.
pub fn salvage_point<R: Read + Seek>(source: &mut R) -> Result<SalvagePoint, ReplayError> {
    let io = |e: std::io::Error| ReplayError::Io(e.to_string());
    let file_size = source.seek(SeekFrom::End(0)).map_err(io)?;
    source.seek(SeekFrom::Start(0)).map_err(io)?;
    let mut magic = [0u8; 8];
    let got = read_up_to(source, &mut magic).map_err(io)?;
    if got < MAGIC.len() {
        return Err(ReplayError::Corrupt(format!(
            "it is cut short at byte {file_size}, inside the MCAP magic: nothing to salvage"
        )));
    }
    if magic != MAGIC {
        return Err(ReplayError::Corrupt(
            "it does not start with the MCAP magic: not MCAP".into(),
        ));
    }
    let mut point = SalvagePoint {
        file_size,
        whole_end: MAGIC.len() as u64,
        data_records: 0,
        data_complete: false,
    };
    let mut at = point.whole_end;
    loop {
        if at.saturating_add(HEADER_LEN) > file_size {
            break;
        }
        source.seek(SeekFrom::Start(at)).map_err(io)?;
        let mut header = [0u8; HEADER_LEN as usize];
        source.read_exact(&mut header).map_err(io)?;
        let [opcode, len @ ..] = header;
        let Some(end) = (at + HEADER_LEN).checked_add(u64::from_le_bytes(len)) else {
            break;
        };
        if end > file_size {
            break;
        }
        if opcode == OPCODE_DATA_END || opcode == OPCODE_FOOTER {
            point.data_complete = true;
            break;
        }
        if opcode == OPCODE_CHUNK || opcode == OPCODE_MESSAGE {
            point.data_records += 1;
        }
        point.whole_end = end;
        at = end;
    }
    if point.data_records == 0 {
        return Err(ReplayError::Corrupt(format!(
            "it is cut short at byte {file_size}, before its first whole chunk: nothing to salvage"
        )));
    }
    Ok(point)
}

/// Reads into `buf` until it is full or the data ends; the bytes read.
fn read_up_to<R: Read>(source: &mut R, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match source.read(buf.get_mut(n..).unwrap_or_default()) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// The first `len` bytes of a source, as if the file ended there.
pub struct Prefix<R> {
    inner: R,
    len: u64,
    pos: u64,
}

impl<R: Seek> Prefix<R> {
    /// The first `len` bytes of `inner`, read from its start.
    pub fn new(mut inner: R, len: u64) -> std::io::Result<Self> {
        inner.seek(SeekFrom::Start(0))?;
        Ok(Prefix { inner, len, pos: 0 })
    }
}

impl<R: Read> Read for Prefix<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let left = self.len.saturating_sub(self.pos);
        let n = usize::try_from(left).unwrap_or(usize::MAX).min(buf.len());
        if n == 0 {
            return Ok(0);
        }
        let read = self.inner.read(buf.get_mut(..n).unwrap_or_default())?;
        self.pos += read as u64;
        Ok(read)
    }
}

impl<R: Seek> Seek for Prefix<R> {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        let target = match to {
            SeekFrom::Start(p) => Some(p),
            SeekFrom::End(d) => self.len.checked_add_signed(d),
            SeekFrom::Current(d) => self.pos.checked_add_signed(d),
        };
        let Some(target) = target else {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "seek before the start",
            ));
        };
        // Past the end reads nothing, as for a file.
        self.inner.seek(SeekFrom::Start(target.min(self.len)))?;
        self.pos = target;
        Ok(target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    fn record(opcode: u8, body: &[u8]) -> Vec<u8> {
        let mut v = vec![opcode];
        v.extend_from_slice(&(body.len() as u64).to_le_bytes());
        v.extend_from_slice(body);
        v
    }

    #[test]
    fn the_walk_stops_at_the_last_whole_record() {
        let mut file = MAGIC.to_vec();
        file.extend(record(0x01, b"header"));
        file.extend(record(OPCODE_CHUNK, &[7u8; 40]));
        let after_first = file.len() as u64;
        file.extend(record(OPCODE_CHUNK, &[8u8; 40]));
        let whole = file.len() as u64;
        for cut in [after_first + 1, after_first + 9, whole - 1] {
            let p = salvage_point(&mut Cursor::new(&file[..cut as usize])).unwrap();
            assert_eq!(
                (p.whole_end, p.data_records),
                (after_first, 1),
                "cut at {cut}"
            );
            assert!(!p.data_complete);
        }
        let p = salvage_point(&mut Cursor::new(&file)).unwrap();
        assert_eq!(
            (p.whole_end, p.data_records, p.file_size),
            (whole, 2, whole)
        );
        // Cut in the header or the magic: nothing to salvage, said so.
        for cut in [0, 3, 8, 12, 20] {
            let e = salvage_point(&mut Cursor::new(&file[..cut])).unwrap_err();
            assert!(e.to_string().contains("nothing to salvage"), "{cut}: {e}");
        }
        let e = salvage_point(&mut Cursor::new(b"not an mcap file".to_vec())).unwrap_err();
        assert!(e.to_string().contains("not MCAP"), "{e}");
    }

    #[test]
    fn a_huge_length_ends_the_walk() {
        let mut file = MAGIC.to_vec();
        file.extend(record(OPCODE_CHUNK, &[1u8; 4]));
        let whole = file.len() as u64;
        file.push(OPCODE_CHUNK);
        file.extend_from_slice(&u64::MAX.to_le_bytes());
        file.extend_from_slice(&[0u8; 32]);
        let p = salvage_point(&mut Cursor::new(&file)).unwrap();
        assert_eq!(p.whole_end, whole);
    }

    #[test]
    fn a_prefix_ends_where_it_is_told() {
        let mut p = Prefix::new(Cursor::new((0u8..100).collect::<Vec<_>>()), 10).unwrap();
        let mut all = Vec::new();
        p.read_to_end(&mut all).unwrap();
        assert_eq!(all, (0u8..10).collect::<Vec<_>>());
        assert_eq!(p.seek(SeekFrom::End(0)).unwrap(), 10);
        assert_eq!(p.seek(SeekFrom::Start(4)).unwrap(), 4);
        let mut two = [0u8; 2];
        p.read_exact(&mut two).unwrap();
        assert_eq!(two, [4, 5]);
        assert_eq!(p.seek(SeekFrom::Start(50)).unwrap(), 50);
        assert_eq!(p.read(&mut two).unwrap(), 0);
        assert!(p.seek(SeekFrom::Current(-100)).is_err());
    }
}
