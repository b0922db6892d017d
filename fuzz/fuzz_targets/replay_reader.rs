//! Arbitrary bytes as an MCAP recording: the replay reader and the follower
//! behind it must return errors, never panic, hang or allocate without bound;
//! so must the salvaging reader of a cut-short recording, on the same bytes.
#![no_main]

use std::io::Cursor;

use libfuzzer_sys::fuzz_target;
use row_core::{FollowerConfig, PipelineName};
use row_linux::record::{ReplayReader, ReplayTopics, Replayer};

fuzz_target!(|data: &[u8]| {
    if let Ok((salvaged, point)) = ReplayReader::salvage(Cursor::new(data), ReplayTopics::default())
    {
        assert!(point.whole_end <= data.len() as u64);
        for event in salvaged {
            if event.is_err() {
                break;
            }
        }
    }
    let Ok(reader) = ReplayReader::new(Cursor::new(data), ReplayTopics::default()) else {
        return;
    };
    let config = reader
        .run_info()
        .map(|i| i.apply(FollowerConfig::default()))
        .filter(|c| c.validate().is_ok())
        .unwrap_or_default();
    let Ok(mut replayer) = Replayer::new(PipelineName::PlEkf, &config) else {
        return;
    };
    for event in reader {
        match event {
            Ok(e) => {
                let _ = replayer.feed(&e.input);
            }
            Err(_) => break,
        }
    }
});
