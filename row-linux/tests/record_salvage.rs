//! Recordings cut short (a power cut, a full disk, a killed recorder) read
//! back up to their last whole chunk: the messages of every chunk that lies
//! whole in the file, none of the cut one, and never a panic wherever the
//! cut falls.

mod record_support;
mod support;

use std::io::Cursor;
use std::path::Path;

use row_core::PipelineName;
use row_linux::record::{RecorderOptions, ReplayError, ReplayReader, ReplayTopics};

use record_support::record_sim_run;
use support::{replay, write_file};

/// A rowfollow recording of `metres` of lane-a in small chunks, and per
/// chunk its byte range and messages (from the file's own chunk index).
fn recording(metres: f32) -> (Vec<u8>, Vec<(u64, u64, u64)>) {
    let options = RecorderOptions {
        chunk_size: 4096,
        ..RecorderOptions::default()
    };
    let (_, out) = record_sim_run(
        Cursor::new(Vec::new()),
        options,
        PipelineName::PlEkf,
        metres,
        3,
    );
    let bytes = out.into_inner();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let chunks = summary
        .chunk_indexes
        .iter()
        .map(|c| {
            let n = summary.stream_chunk(&bytes, c).unwrap().count() as u64;
            (
                c.chunk_start_offset,
                c.chunk_start_offset + c.chunk_length,
                n,
            )
        })
        .collect();
    (bytes, chunks)
}

/// Messages recovered from the first `cut` bytes, or the error.
fn salvage(bytes: &[u8], cut: usize) -> Result<u64, ReplayError> {
    let (reader, point) =
        ReplayReader::salvage(Cursor::new(&bytes[..cut]), ReplayTopics::default())?;
    assert!(point.whole_end <= cut as u64);
    let mut reader = reader;
    for event in reader.by_ref() {
        event?;
    }
    Ok(reader.counts().messages)
}

/// Messages of the chunks that end at or before `cut`.
fn expected(chunks: &[(u64, u64, u64)], cut: u64) -> u64 {
    chunks
        .iter()
        .filter(|(_, end, _)| *end <= cut)
        .map(|c| c.2)
        .sum()
}

#[test]
fn a_cut_recording_gives_back_every_whole_chunk() {
    let (bytes, chunks) = recording(3.0);
    assert!(chunks.len() >= 4, "{} chunks", chunks.len());
    let total: u64 = chunks.iter().map(|c| c.2).sum();
    // The whole file, and one cut in its summary, give every message.
    assert_eq!(salvage(&bytes, bytes.len()).unwrap(), total);
    let data_end = chunks.last().unwrap().1;
    let in_summary = (data_end as usize + bytes.len()) / 2;
    assert_eq!(salvage(&bytes, in_summary).unwrap(), total);
    // From the first chunk that follows messages (the first may hold only
    // schemas and channels).
    let mut tried = 0;
    for (k, &(start, end, _)) in chunks.iter().enumerate() {
        let before = expected(&chunks, start);
        if before == 0 {
            continue;
        }
        tried += 1;
        // Mid-chunk: the chunks before it.
        let mid = (start + end) / 2;
        assert_eq!(
            salvage(&bytes, mid as usize).unwrap(),
            before,
            "chunk {k} cut in half"
        );
        // Cut one byte short of its end, and right after it.
        assert_eq!(
            salvage(&bytes, end as usize - 1).unwrap(),
            before,
            "chunk {k}"
        );
        let with = expected(&chunks, end);
        assert!(with > before);
        assert_eq!(
            salvage(&bytes, end as usize).unwrap(),
            with,
            "after chunk {k}"
        );
        assert_eq!(
            salvage(&bytes, end as usize + 5).unwrap(),
            with,
            "chunk {k} + 5"
        );
    }
    assert!(tried >= 3, "{tried} chunks cut");
    // Cut in the header, the first chunk or the magic: nothing to give back.
    let first = chunks[0];
    for cut in [0, 5, 8, 20, first.0 as usize + 30, first.1 as usize - 1] {
        let e = salvage(&bytes, cut).unwrap_err();
        assert!(e.to_string().contains("nothing to salvage"), "{cut}: {e}");
    }
}

#[test]
fn no_cut_makes_salvage_panic_and_more_bytes_never_give_fewer_messages() {
    let (bytes, chunks) = recording(1.0);
    let mut cuts: Vec<usize> = (0..bytes.len()).step_by(61).collect();
    for &(start, end, _) in &chunks {
        for d in 0..12 {
            cuts.push((start as usize + d).min(bytes.len()));
            cuts.push((end as usize).saturating_sub(d));
            cuts.push((end as usize + d).min(bytes.len()));
        }
    }
    cuts.sort_unstable();
    cuts.dedup();
    let mut last = 0;
    for cut in cuts {
        let got = match salvage(&bytes, cut) {
            Ok(n) => {
                assert_eq!(n, expected(&chunks, cut as u64), "cut at {cut}");
                n
            }
            Err(ReplayError::Corrupt(m)) if m.contains("nothing to salvage") => 0,
            // A whole chunk with no scan in it yet.
            Err(ReplayError::MissingTopic { .. }) => 0,
            Err(e) => panic!("cut at {cut}: {e}"),
        };
        assert!(got >= last, "cut at {cut}: {got} < {last}");
        last = got;
    }
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> String {
    write_file(dir, name, bytes).to_str().unwrap().to_string()
}

#[test]
fn replay_refuses_a_cut_recording_pointing_at_salvage_which_replays_it() {
    let (bytes, chunks) = recording(3.0);
    let dir = tempfile::tempdir().unwrap();
    let (start, end, _) = chunks[chunks.len() / 2];
    let cut = ((start + end) / 2) as usize;
    let path = write(dir.path(), "cut.mcap", &bytes[..cut]);
    let out = replay(&[&path]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains(&path) && err.contains("cut short"), "{err}");
    assert!(err.contains("--salvage"), "{err}");
    assert!(out.stdout.is_empty());

    let out = replay(&[&path, "--salvage"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let messages = expected(&chunks, cut as u64);
    assert!(
        err.contains(&format!(
            "cut short at byte {cut}: reading up to byte {start}"
        )),
        "{err}"
    );
    assert!(
        err.contains(&format!("salvaged {path}: {messages} messages")),
        "{err}"
    );
    assert!(err.contains("log time"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let text = String::from_utf8(out.stdout).unwrap();
    let summary: serde_json::Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    let scans = summary["summary"]["scans"].as_u64().unwrap();
    assert!(
        scans > 0 && text.lines().count() as u64 == scans + 1,
        "{scans}"
    );
    assert_eq!(summary["summary"]["settings_from_recording"], true);
    // The whole recording replays more scans, the salvaged ones first and
    // the same (the recorded settings were found in the salvaged part).
    let whole = write(dir.path(), "whole.mcap", &bytes);
    let out = replay(&[&whole]);
    assert!(out.status.success());
    let whole_text = String::from_utf8(out.stdout).unwrap();
    let lines = whole_text.lines().count() as u64;
    assert!(lines > scans + 1, "{lines} vs {scans}");
    for (a, b) in text.lines().zip(whole_text.lines()).take(scans as usize) {
        assert_eq!(a, b);
    }

    // Cut inside the header: exit 2, nothing to salvage.
    let head = write(dir.path(), "head.mcap", &bytes[..20]);
    let out = replay(&[&head, "--salvage"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("nothing to salvage"), "{err}");
}
