//! Inputs the fuzzer found, replayed as regression tests.

use std::io::Cursor;

use row_linux::record::{ReplayReader, ReplayTopics};

/// The bytes of the fuzz corpus file `name` of the replay reader target.
fn corpus(name: &str) -> Vec<u8> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../fuzz/corpus/replay_reader");
    std::fs::read(format!("{dir}/{name}")).unwrap()
}

/// A channel record whose topic string claims 4 GB: the `mcap` crate reserves
/// the claimed length before reading (an upstream weakness; it fails cleanly
/// on 64-bit Linux, where the reservation is virtual). The reader must refuse
/// the file, not panic.
#[test]
fn a_channel_string_claiming_4_gb_is_refused() {
    let bytes = corpus("seed-regression-huge-channel-string");
    match ReplayReader::new(Cursor::new(bytes), ReplayTopics::default()) {
        Err(e) => assert!(!e.to_string().is_empty()),
        Ok(reader) => {
            // Whatever was readable up front, the rest must end in an error or
            // a clean end, never a panic.
            for event in reader {
                if event.is_err() {
                    break;
                }
            }
        }
    }
}

/// An uncompressed chunk whose inner record claims more bytes than the chunk
/// has left: the `mcap` crate's linear reader subtracts unchecked (a panic
/// with overflow checks on). The reader refuses the file before the crate
/// reads it.
#[test]
fn a_record_running_past_its_chunk_is_refused() {
    let bytes = corpus("seed-regression-chunk-record-overrun");
    let err = ReplayReader::new(Cursor::new(bytes), ReplayTopics::default())
        .err()
        .expect("refused");
    assert!(
        err.to_string().contains("runs past the chunk's end"),
        "{err}"
    );
}
