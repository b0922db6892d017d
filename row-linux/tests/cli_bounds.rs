//! `row-follow` keeps its memory bounded whatever it is asked: an oversized
//! field file, an absurd seed count and a long scan file are refused or
//! streamed, never allocated up front.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

mod support;
use support::temp_file;

fn row_follow() -> Command {
    Command::new(env!("CARGO_BIN_EXE_row-follow"))
}

/// `row-follow args` with its address space limited to `limit_kib` (the
/// shell's `ulimit -v`): an up-front allocation beyond it aborts the process.
fn row_follow_limited(limit_kib: u64, args: &[&str]) -> std::process::Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {limit_kib} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_row-follow"))
        .args(args)
        .output()
        .unwrap()
}

/// Peak resident memory of a running process, kB.
fn peak_kb(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let line = status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .unwrap_or_else(|| panic!("no VmHWM in {status}"));
    line.split_whitespace().nth(1).unwrap().parse().unwrap()
}

fn one_sentence(out: &std::process::Output) -> String {
    let err = String::from_utf8(out.stderr.clone()).unwrap();
    assert_eq!(err.lines().count(), 1, "one sentence: {err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

#[test]
fn an_oversized_field_is_refused_before_it_is_generated() {
    let (_dir, path) = temp_file(
        "huge.toml",
        "length = 1000\nrows = 64\nplant_spacing = 0.01\nleaves_per_plant = 20\n",
    );
    let started = Instant::now();
    // Under 1 GB of address space: generating this field would need ~27 GB.
    let out = row_follow_limited(
        1 << 20,
        &["sim", "--field", path.to_str().unwrap(), "--pipeline", "pl"],
    );
    let took = started.elapsed();
    eprintln!("refused in {took:?}");
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert!(took < Duration::from_secs(5), "took {took:?}");
    let err = one_sentence(&out);
    assert!(err.contains(path.to_str().unwrap()), "{err}");
    for key in [
        "length",
        "rows",
        "plant_spacing",
        "leaves_per_plant",
        "would need about 14.2 GB to build, more than the 1.0 GB a field may use",
    ] {
        assert!(err.contains(key), "{key} not named: {err}");
    }
    // The same refusal for trial.
    let out = row_follow_limited(1 << 20, &["trial", "--field", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert!(one_sentence(&out).contains("too big to simulate"));
}

#[test]
fn a_field_under_the_old_object_count_but_over_the_memory_is_refused() {
    // About 7.7 M objects: under a 20 M object count, but ~1.7 GB to build
    // (measured), and trial builds one field per worker.
    let (_dir, path) = temp_file(
        "dense.toml",
        "length = 2000\nplant_spacing = 0.01\nleaves_per_plant = 20\n",
    );
    let out = row_follow_limited(
        1 << 20,
        &["trial", "--field", path.to_str().unwrap(), "--seeds", "1"],
    );
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = one_sentence(&out);
    assert!(
        err.contains("about 7.7 M objects") && err.contains("would need about 1.8 GB to build"),
        "{err}"
    );
    assert!(
        err.contains("more than the 1.0 GB a field may use (about 4.3 M objects like these)"),
        "{err}"
    );
}

#[test]
fn thousands_of_threads_are_refused_before_any_is_started() {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let limit = (4 * cores).min(256);
    // 100 MB of address space: 3000 thread stacks cannot fit in it.
    let out = row_follow_limited(
        100 * 1024,
        &["trial", "--field", "lane-a", "--threads", "3000"],
    );
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = one_sentence(&out);
    assert!(
        err.contains(&format!(
            "--threads 3000 is more than the {limit} this machine allows (4 per core on its {cores} cores, at most 256)"
        )),
        "{err}"
    );
    let over = (limit + 1).to_string();
    let out = row_follow()
        .args(["trial", "--field", "lane-a", "--threads", &over])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
}

#[test]
fn a_thread_the_system_refuses_is_an_error_never_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tiny.toml");
    std::fs::write(&path, "name = \"tiny\"\nlength = 2\n").unwrap();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = (4 * cores).min(256).to_string();
    // Address space from ample down to tight: each run either finishes or
    // reports the worker it could not start, in one sentence.
    let (mut finished, mut refused) = (0, 0);
    for mib in [400, 200, 170, 160, 150, 140] {
        let out = row_follow_limited(
            mib * 1024,
            &[
                "trial",
                "--field",
                path.to_str().unwrap(),
                "--pipelines",
                "pl",
                "--seeds",
                &threads,
                "--threads",
                &threads,
            ],
        );
        let err = String::from_utf8_lossy(&out.stderr);
        // The standard library itself gives up when the limit leaves no room
        // for a new thread's signal stack: an allocation the limit refused
        // before any of the trial's code ran in that thread, like the abort
        // below.
        let std_out_of_memory = err.contains("failed to allocate an alternative stack");
        assert!(
            !err.contains("panicked") || std_out_of_memory,
            "{mib} MiB: {err}"
        );
        match out.status.code() {
            Some(0) => finished += 1,
            Some(1) => {
                refused += 1;
                let err = one_sentence(&out);
                assert!(
                    err.contains("cannot start worker thread")
                        && err.contains("try fewer --threads"),
                    "{err}"
                );
            }
            // An allocation the limit refuses aborts (not a panic); only
            // thread starts are the trial's to handle.
            Some(134) | None => assert!(err.contains("memory allocation"), "{mib} MiB: {err}"),
            other => panic!("{mib} MiB: exit {other:?}: {err}"),
        }
    }
    eprintln!("{finished} finished, {refused} refused a thread");
    assert!(finished >= 1);
}

#[test]
fn an_absurd_seed_count_is_refused_in_little_memory() {
    // 100 MB of address space: planning 4e9 × 26 runs up front cannot fit.
    let out = row_follow_limited(100 * 1024, &["trial", "--seeds", "4000000000"]);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = one_sentence(&out);
    assert!(
        err.contains("--seeds 4000000000 makes 104000000000 runs (13 scenarios × 2 pipelines × 4000000000 seeds), more than the 1000000 a trial may make"),
        "{err}"
    );
    // Just over the limit with one field and one pipeline.
    let out = row_follow_limited(
        100 * 1024,
        &[
            "trial",
            "--field",
            "lane-a",
            "--pipelines",
            "pl",
            "--seeds",
            "1000001",
        ],
    );
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert!(one_sentence(&out).contains("1000001 runs"));
}

fn scan_line(range: f32) -> String {
    vec![format!("{range:.3}"); 1081].join(",")
}

#[test]
fn estimate_reads_a_long_file_in_constant_memory() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("long.csv");
    let lines = 6000;
    {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        let line = scan_line(1.25);
        for _ in 0..lines {
            writeln!(f, "{line}").unwrap();
        }
    }
    let bytes = std::fs::metadata(&path).unwrap().len();
    let mut child = row_follow()
        .args(["estimate", "--scans", path.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // The first line comes after the whole file was checked; the child then
    // blocks on the full pipe, alive, with its peak memory on record.
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut first = String::new();
    out.read_line(&mut first).unwrap();
    assert!(first.starts_with("{\"d_left\""), "{first}");
    let peak = peak_kb(child.id());
    let _ = child.kill();
    let _ = child.wait();
    eprintln!(
        "estimate peak {peak} kB on a {} kB file of {lines} scans",
        bytes / 1024
    );
    // Reading the file whole would take more than its size.
    assert!(
        peak * 1024 < bytes / 2,
        "peak {peak} kB for a {} kB file",
        bytes / 1024
    );
}

#[test]
fn estimate_on_stdin_prints_each_scan_as_it_arrives() {
    let mut child = row_follow()
        .args(["estimate", "--scans", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            if tx.send(line.unwrap()).is_err() {
                break;
            }
        }
    });
    for k in 0..3 {
        writeln!(stdin, "{}", scan_line(1.0 + k as f32)).unwrap();
        stdin.flush().unwrap();
        // The input stays open: an estimate now means the line was used now.
        let line = rx
            .recv_timeout(Duration::from_secs(20))
            .unwrap_or_else(|_| panic!("no estimate for scan {k} while stdin is open"));
        let v: serde_json::Value = serde_json::from_str(&line).unwrap();
        assert!(v["d_left"].is_number(), "{line}");
    }
    drop(stdin);
    let status = child.wait().unwrap();
    reader.join().unwrap();
    assert!(status.success(), "{status:?}");
    assert!(rx.try_recv().is_err(), "one line per scan");
}
