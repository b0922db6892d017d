//! A pass over an MCAP file's top-level records that checks every
//! uncompressed chunk's inner records end inside it, before the `mcap` crate
//! reads the file: its linear reader (0.26) subtracts an inner record's
//! length from what is left of the chunk unchecked, which a build with
//! overflow checks turns into a panic. Headers are read and bodies skipped,
//! so the pass costs a few reads per record. Anything else malformed is left
//! to the crate, which reports it as an error.

use std::io::{Read, Seek, SeekFrom};

use super::ReplayError;

const MAGIC_LEN: u64 = 8;
const OPCODE_FOOTER: u8 = 0x02;
const OPCODE_CHUNK: u8 = 0x06;
/// Opcode and length of a record, bytes.
const HEADER_LEN: u64 = 9;
/// A chunk's fixed fields before its compression name: start and end
/// times, uncompressed size and CRC, bytes.
const CHUNK_FIXED_LEN: u64 = 8 + 8 + 8 + 4;

/// Checks `source` from its start; leaves its position anywhere.
pub(crate) fn check_chunks<R: Read + Seek>(source: &mut R) -> Result<(), ReplayError> {
    let io = |e: std::io::Error| ReplayError::Io(e.to_string());
    let mut at = source.seek(SeekFrom::Start(MAGIC_LEN)).map_err(io)?;
    while let Some((opcode, len)) = header(source)? {
        let body = at + HEADER_LEN;
        if opcode == OPCODE_FOOTER {
            return Ok(());
        }
        if opcode == OPCODE_CHUNK {
            check_chunk(source, body, len)?;
        }
        let Some(next) = body.checked_add(len) else {
            return Ok(());
        };
        at = source.seek(SeekFrom::Start(next)).map_err(io)?;
    }
    Ok(())
}

/// The opcode and length of the record at the reader's position; `None` at
/// the end of the data.
fn header<R: Read>(source: &mut R) -> Result<Option<(u8, u64)>, ReplayError> {
    let mut buf = [0u8; HEADER_LEN as usize];
    match source.read_exact(&mut buf) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(None),
        Err(e) => return Err(ReplayError::Io(e.to_string())),
    }
    let [opcode, len @ ..] = buf;
    Ok(Some((opcode, u64::from_le_bytes(len))))
}

/// Reads a little-endian integer of `N` bytes; `None` at the end of data.
fn read_le<R: Read, const N: usize>(source: &mut R) -> Option<[u8; N]> {
    let mut buf = [0u8; N];
    source.read_exact(&mut buf).ok().map(|()| buf)
}

/// Checks the chunk whose body of `len` bytes starts at `body`.
fn check_chunk<R: Read + Seek>(source: &mut R, body: u64, len: u64) -> Result<(), ReplayError> {
    let io = |e: std::io::Error| ReplayError::Io(e.to_string());
    source
        .seek(SeekFrom::Start(body + CHUNK_FIXED_LEN))
        .map_err(io)?;
    let Some(name_len) = read_le::<_, 4>(source).map(u32::from_le_bytes) else {
        return Ok(());
    };
    if name_len != 0 {
        // Compressed: the crate decompresses and bounds what it reads.
        return Ok(());
    }
    let Some(records_len) = read_le::<_, 8>(source).map(u64::from_le_bytes) else {
        return Ok(());
    };
    let records_start = body + CHUNK_FIXED_LEN + 4 + 8;
    if records_len > len.saturating_sub(CHUNK_FIXED_LEN + 4 + 8) {
        // Longer than the chunk itself: the crate refuses that.
        return Ok(());
    }
    let mut done = 0u64;
    while done < records_len {
        let overrun = || {
            ReplayError::Corrupt(format!(
                "a record inside the chunk at byte {body} runs past the chunk's end"
            ))
        };
        if records_len - done < HEADER_LEN {
            return Err(overrun());
        }
        source
            .seek(SeekFrom::Start(records_start + done))
            .map_err(io)?;
        let Some((_, inner)) = header(source)? else {
            return Err(overrun());
        };
        if inner > records_len - done - HEADER_LEN {
            return Err(overrun());
        }
        done += HEADER_LEN + inner;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    /// A file of the magic, one uncompressed chunk holding `inner` (opcode,
    /// claimed length, actual body) records, and a footer.
    fn file(inner: &[(u8, u64, &[u8])]) -> Vec<u8> {
        let mut records = Vec::new();
        for (op, len, data) in inner {
            records.push(*op);
            records.extend_from_slice(&len.to_le_bytes());
            records.extend_from_slice(data);
        }
        let mut chunk = vec![0u8; CHUNK_FIXED_LEN as usize];
        chunk.extend_from_slice(&0u32.to_le_bytes());
        chunk.extend_from_slice(&(records.len() as u64).to_le_bytes());
        chunk.extend_from_slice(&records);
        let mut f = b"\x89MCAP0\r\n".to_vec();
        f.push(OPCODE_CHUNK);
        f.extend_from_slice(&(chunk.len() as u64).to_le_bytes());
        f.extend_from_slice(&chunk);
        f.push(OPCODE_FOOTER);
        f.extend_from_slice(&0u64.to_le_bytes());
        f
    }

    #[test]
    fn records_that_fit_their_chunk_pass() {
        let f = file(&[(0x05, 3, b"abc"), (0x05, 0, b"")]);
        assert_eq!(check_chunks(&mut Cursor::new(f)), Ok(()));
    }

    #[test]
    fn a_record_longer_than_its_chunk_is_refused() {
        let f = file(&[(0x05, 3, b"abc"), (0x05, 50, b"de")]);
        let err = check_chunks(&mut Cursor::new(f)).unwrap_err();
        assert!(
            err.to_string().contains("runs past the chunk's end"),
            "{err}"
        );
        // A chunk ending inside a record header, too.
        let f = file(&[(0x05, 1, b"a"), (0x05, 0, b"")]);
        let mut cut = f.clone();
        // Shorten the records by four bytes: the second header is cut.
        let records_len_at = 8 + 9 + CHUNK_FIXED_LEN as usize + 4;
        let n = u64::from_le_bytes(cut[records_len_at..records_len_at + 8].try_into().unwrap());
        cut[records_len_at..records_len_at + 8].copy_from_slice(&(n - 4).to_le_bytes());
        assert!(check_chunks(&mut Cursor::new(cut)).is_err());
    }
}
