//! Trials split into shards: processes given exactly the environment a Slurm
//! array task or a Kubernetes Indexed Job pod gets, each streaming its runs
//! into a results file, merged, print the table one process running the
//! whole trial prints, byte for byte; a shard killed half-way and resumed
//! gives the same results; `trial merge` refuses parts of another build or
//! trial, overlapping parts and missing runs; the cluster files in
//! deploy/cluster/ run as the schedulers would run them.

mod support;
use support::{assert_success, row_follow, write_file};

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Two short lanes (one with a gap), two pipelines, three seeds: 12 runs of
/// a few simulated seconds each.
fn fields(dir: &Path) -> Vec<String> {
    let a = write_file(
        dir,
        "short-a.toml",
        "name = \"short-a\"\nlength = 8.0\nleaves_per_plant = 0.05\n",
    );
    let b = write_file(
        dir,
        "short-b.toml",
        "name = \"short-b\"\nlength = 5.0\nleaves_per_plant = 0.2\n\
         [[gap]]\nat = 2.5\nlength = 0.6\nside = \"left\"\n",
    );
    vec![
        "--field".into(),
        a.display().to_string(),
        "--field".into(),
        b.display().to_string(),
        "--pipelines".into(),
        "pl,pl-ekf".into(),
        "--seeds".into(),
        "3".into(),
    ]
}

/// Every variable a scheduler sets that `--shard auto` might read, removed,
/// so that the test sees only what it sets itself.
fn clean(cmd: &mut Command) -> &mut Command {
    for v in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_MAX",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_STEP",
        "SLURM_ARRAY_JOB_ID",
        "SLURM_JOB_ID",
        "JOB_COMPLETION_INDEX",
    ] {
        cmd.env_remove(v);
    }
    cmd
}

fn trial(args: &[String]) -> Command {
    let mut cmd = row_follow();
    clean(&mut cmd).arg("trial").args(args);
    cmd
}

/// `trial ARGS --shard auto FLAGS --out OUT`, for a scheduler's environment
/// to be added.
fn auto_shard(args: &[String], flags: &[&str], out: &Path) -> Command {
    let mut cmd = trial(args);
    cmd.args(["--shard", "auto"])
        .args(flags)
        .arg("--out")
        .arg(out);
    cmd
}

/// `DIR/PREFIX-0.jsonl` to `DIR/PREFIX-(N-1).jsonl`: one results file a shard.
fn part_files(dir: &Path, prefix: &str, n: usize) -> Vec<PathBuf> {
    (0..n)
        .map(|k| dir.join(format!("{prefix}-{k}.jsonl")))
        .collect()
}

fn stdout(out: &Output) -> String {
    String::from_utf8(out.stdout.clone()).unwrap()
}

fn stderr(out: &Output) -> String {
    String::from_utf8(out.stderr.clone()).unwrap()
}

/// The table a trial printed: every line but the last (runs and speed).
fn table(printed: &str) -> String {
    let lines: Vec<&str> = printed.lines().collect();
    assert!(lines.len() >= 2, "{printed}");
    assert!(
        lines[lines.len() - 1].contains("real time per core"),
        "{printed}"
    );
    let mut t = lines[..lines.len() - 1].join("\n");
    t.push('\n');
    t
}

/// One process running the whole trial: its table and its --json.
fn unsharded(dir: &Path, args: &[String]) -> (String, Vec<u8>) {
    let json = dir.join("whole.json");
    let mut a = args.to_vec();
    a.extend(["--json".into(), json.display().to_string()]);
    let out = trial(&a).output().unwrap();
    assert_success(&out);
    (table(&stdout(&out)), std::fs::read(json).unwrap())
}

/// `trial merge PARTS --json FILE`: stdout, and the JSON document.
fn merge(dir: &Path, parts: &[PathBuf]) -> (Output, Vec<u8>) {
    let json = dir.join("merged.json");
    let _ = std::fs::remove_file(&json);
    let out = row_follow()
        .args(["trial", "merge", "--json"])
        .arg(&json)
        .args(parts)
        .output()
        .unwrap();
    let doc = std::fs::read(&json).unwrap_or_default();
    (out, doc)
}

/// Runs the commands at once, as a scheduler starts its tasks, and waits.
fn all_at_once(commands: Vec<Command>) {
    let children: Vec<_> = commands
        .into_iter()
        .map(|mut c| {
            c.stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for child in children {
        assert_success(&child.wait_with_output().unwrap());
    }
}

fn bad_input(out: &Output, wanted: &[&str]) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one sentence: {err}");
    for w in wanted {
        assert!(err.contains(w), "{w:?} not in {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn slurm_and_kubernetes_shards_merge_to_the_unsharded_table_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let args = fields(dir.path());
    let (whole_table, whole_json) = unsharded(dir.path(), &args);
    assert_eq!(whole_table.lines().count(), 5, "{whole_table}");

    // A Slurm array job `--array=10-12`: every task has the array's job id,
    // its own task id and the array's bounds.
    let slurm = part_files(dir.path(), "slurm", 3);
    let tasks = (0..3)
        .map(|k| {
            let mut cmd = auto_shard(&args, &[], &slurm[k]);
            cmd.env("SLURM_ARRAY_JOB_ID", "4242")
                .env("SLURM_JOB_ID", (4242 + k).to_string())
                .env("SLURM_ARRAY_TASK_ID", (10 + k).to_string())
                .env("SLURM_ARRAY_TASK_MIN", "10")
                .env("SLURM_ARRAY_TASK_MAX", "12")
                .env("SLURM_ARRAY_TASK_STEP", "1")
                .env("SLURM_ARRAY_TASK_COUNT", "3");
            cmd
        })
        .collect();
    all_at_once(tasks);
    let (out, json) = merge(dir.path(), &slurm);
    assert_success(&out);
    assert_eq!(stdout(&out), whole_table);
    assert_eq!(json, whole_json, "the merged --json is the whole trial's");
    assert!(stderr(&out).contains("merged 12 runs"), "{}", stderr(&out));

    // A Kubernetes Indexed Job of 4 completions: each pod has its index.
    let pods = part_files(dir.path(), "pod", 4);
    let jobs = (0..4)
        .map(|k| {
            let mut cmd = auto_shard(&args, &["--shards", "4"], &pods[k]);
            cmd.env("JOB_COMPLETION_INDEX", k.to_string());
            cmd
        })
        .collect();
    all_at_once(jobs);
    // Parts in any order, one of them gzip'd.
    let gz = dir.path().join("pod-2.jsonl.gz");
    let mut enc = flate2::write::GzEncoder::new(
        std::fs::File::create(&gz).unwrap(),
        flate2::Compression::default(),
    );
    enc.write_all(&std::fs::read(&pods[2]).unwrap()).unwrap();
    enc.finish().unwrap();
    let parts = [pods[3].clone(), gz, pods[0].clone(), pods[1].clone()];
    let (out, json) = merge(dir.path(), &parts);
    assert_success(&out);
    assert_eq!(stdout(&out), whole_table);
    assert_eq!(json, whole_json);

    // The shards hold every run once, and every line is a run's results.
    let mut lines = 0;
    for part in &pods {
        let text = std::fs::read_to_string(part).unwrap();
        let mut it = text.lines();
        let header: serde_json::Value = serde_json::from_str(it.next().unwrap()).unwrap();
        assert_eq!(header["shard"]["count"], 4);
        assert_eq!(header["runs"], 12);
        assert_eq!(header["pipelines"], serde_json::json!(["pl", "pl-ekf"]));
        assert!(header["revision"].as_str().unwrap().len() >= 7, "{header}");
        for l in it {
            let run: serde_json::Value = serde_json::from_str(l).unwrap();
            assert!(run["run"].as_u64().unwrap() < 12);
            assert!(run["interventions"]["total"].is_u64());
            lines += 1;
        }
    }
    assert_eq!(lines, 12);

    // `merge --out`: one file of the whole trial, which merges alone.
    let merged = dir.path().join("merged.jsonl");
    let out = row_follow()
        .args(["trial", "merge", "--out"])
        .arg(&merged)
        .args(&slurm)
        .output()
        .unwrap();
    assert_success(&out);
    let (out, _) = merge(dir.path(), &[merged]);
    assert_success(&out);
    assert_eq!(stdout(&out), whole_table);
}

/// Waits until `path` holds at least `lines` lines (a header and runs).
fn wait_for_lines(path: &Path, lines: usize, deadline: Instant) {
    while Instant::now() < deadline {
        if let Ok(text) = std::fs::read_to_string(path) {
            if text.matches('\n').count() >= lines {
                return;
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!("{} did not reach {lines} lines in time", path.display());
}

fn sorted_runs(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut runs: Vec<String> = text.lines().skip(1).map(String::from).collect();
    runs.sort();
    runs
}

#[test]
fn a_killed_shard_resumes_to_the_same_results() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = fields(dir.path());
    // More seeds, so that the kill comes while runs are left.
    let seeds = args.iter().position(|a| a == "--seeds").unwrap() + 1;
    args[seeds] = "12".into();
    args.extend(["--threads".into(), "1".into()]);
    let shard = |k: usize, out: &Path| {
        let mut a = args.clone();
        a.extend(["--shard".into(), format!("{k}/2"), "--out".into()]);
        a.push(out.display().to_string());
        a
    };

    // Shard 1 of 2 without interruption.
    let straight = dir.path().join("straight.jsonl");
    let out = trial(&shard(1, &straight)).output().unwrap();
    assert_success(&out);
    let straight_table = table(&stdout(&out));

    // The same shard, killed once it has finished three runs.
    let killed = dir.path().join("killed.jsonl");
    let mut child = trial(&shard(1, &killed))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for_lines(&killed, 4, Instant::now() + Duration::from_secs(120));
    child.kill().unwrap();
    child.wait().unwrap();
    let kept = std::fs::read_to_string(&killed).unwrap();
    let kept_runs = kept.lines().count() - 1;
    assert!((3..24).contains(&kept_runs), "{kept_runs} runs kept");
    // As if the kill had come in the middle of writing a line.
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(&killed)
        .unwrap();
    f.write_all(br#"{"run":3,"scenario":"sho"#).unwrap();
    drop(f);

    let mut resume = shard(1, &killed);
    resume.push("--resume".into());
    let out = trial(&resume).output().unwrap();
    assert_success(&out);
    let printed = stdout(&out);
    assert_eq!(table(&printed), straight_table);
    assert!(
        printed.contains(&format!("(and {kept_runs} earlier runs from")),
        "{printed}"
    );
    assert_eq!(sorted_runs(&killed), sorted_runs(&straight));
    let text = std::fs::read_to_string(&killed).unwrap();
    assert!(text.ends_with('\n') && !text.contains(r#""scenario":"sho""#));

    // Resuming a finished shard runs nothing and prints the same table.
    let out = trial(&resume).output().unwrap();
    assert_success(&out);
    assert_eq!(table(&stdout(&out)), straight_table);
    assert!(stdout(&out).contains("\n0 runs, "), "{}", stdout(&out));

    // With the other shard, the whole trial.
    let other = dir.path().join("other.jsonl");
    assert_success(&trial(&shard(0, &other)).output().unwrap());
    let (whole_table, _) = unsharded(dir.path(), &args);
    let (out, _) = merge(dir.path(), &[killed.clone(), other]);
    assert_success(&out);
    assert_eq!(stdout(&out), whole_table);

    // A file of another trial is not resumed.
    let mut wrong = shard(0, &killed);
    wrong.push("--resume".into());
    bad_input(
        &trial(&wrong).output().unwrap(),
        &["cannot resume", "is shard 1/2, not 0/2"],
    );
}

#[test]
fn merge_refuses_other_builds_other_trials_overlaps_and_missing_runs() {
    let dir = tempfile::tempdir().unwrap();
    let args = fields(dir.path());
    let parts: Vec<PathBuf> = (0..3)
        .map(|k| dir.path().join(format!("p{k}.jsonl")))
        .collect();
    for (k, p) in parts.iter().enumerate() {
        let mut a = args.clone();
        a.extend(["--shard".into(), format!("{k}/3"), "--out".into()]);
        a.push(p.display().to_string());
        assert_success(&trial(&a).output().unwrap());
    }
    let edit = |name: &str, from: &Path, change: &dyn Fn(&str) -> String| -> PathBuf {
        let text = std::fs::read_to_string(from).unwrap();
        write_file(dir.path(), name, change(&text))
    };

    // A shard left out, and one killed before its first run.
    let (out, _) = merge(dir.path(), &parts[..2]);
    bad_input(
        &out,
        &[
            "miss",
            "of the trial's 12 runs",
            "of shard 2/3 (no part given)",
        ],
    );
    let n2 = std::fs::read_to_string(&parts[2]).unwrap().lines().count() - 1;
    assert!(
        stderr(&out).contains(&format!("miss {n2} of")),
        "{}",
        stderr(&out)
    );
    let header_only = edit("header-only.jsonl", &parts[2], &|t| {
        t.lines().next().unwrap().to_string() + "\n"
    });
    let (out, _) = merge(
        dir.path(),
        &[parts[0].clone(), parts[1].clone(), header_only],
    );
    bad_input(&out, &["header-only.jsonl)"]);

    // The same shard twice, and a run twice in one part.
    let (out, _) = merge(
        dir.path(),
        &[parts[0].clone(), parts[1].clone(), parts[1].clone()],
    );
    bad_input(&out, &["are both shard 1/3"]);
    let doubled = edit("doubled.jsonl", &parts[0], &|t| {
        let last = t.lines().last().unwrap();
        format!("{t}{last}\n")
    });
    let (out, _) = merge(dir.path(), &[doubled, parts[1].clone(), parts[2].clone()]);
    bad_input(&out, &["the parts overlap", "doubled.jsonl"]);

    // Another build, other seeds, another split.
    let other_build = edit("other-build.jsonl", &parts[1], &|t| {
        let rev = serde_json::from_str::<serde_json::Value>(t.lines().next().unwrap()).unwrap()
            ["revision"]
            .as_str()
            .unwrap()
            .to_string();
        t.replacen(&rev, "0123456789abcdef", 1)
    });
    let (out, _) = merge(
        dir.path(),
        &[parts[0].clone(), other_build, parts[2].clone()],
    );
    bad_input(
        &out,
        &[
            "was written by rowfollow",
            "0123456789abcdef",
            "one trial and build",
        ],
    );
    let mut more_seeds = args.clone();
    let s = more_seeds.iter().position(|a| a == "--seeds").unwrap() + 1;
    more_seeds[s] = "4".into();
    more_seeds.extend(["--shard", "1/3", "--out"].map(String::from));
    let other_seeds = dir.path().join("seeds.jsonl");
    more_seeds.push(other_seeds.display().to_string());
    assert_success(&trial(&more_seeds).output().unwrap());
    let (out, _) = merge(
        dir.path(),
        &[parts[0].clone(), other_seeds, parts[2].clone()],
    );
    bad_input(&out, &["is of 4 seeds from 0, not 3 from 0"]);
    let mut halves = args.clone();
    halves.extend(["--shard", "1/2", "--out"].map(String::from));
    let half = dir.path().join("half.jsonl");
    halves.push(half.display().to_string());
    assert_success(&trial(&halves).output().unwrap());
    let (out, _) = merge(dir.path(), &[parts[0].clone(), half]);
    bad_input(&out, &["is a shard of 2, not of 3"]);

    // Not a results file; a damaged line in the middle; a run moved to
    // another shard's file.
    let toml = dir.path().join("short-a.toml");
    let (out, _) = merge(dir.path(), &[toml]);
    bad_input(&out, &["short-a.toml is not a trial results file"]);
    let damaged = edit("damaged.jsonl", &parts[0], &|t| {
        let mut lines: Vec<String> = t.lines().map(String::from).collect();
        lines[1] = lines[1].replace("\"distance_m\":", "\"distance_m\":x");
        lines.join("\n") + "\n"
    });
    let (out, _) = merge(dir.path(), &[damaged, parts[1].clone(), parts[2].clone()]);
    bad_input(&out, &["damaged.jsonl line 2 is not a run's results"]);
    let moved = edit("moved.jsonl", &parts[0], &|t| {
        let other = std::fs::read_to_string(&parts[1]).unwrap();
        format!("{t}{}\n", other.lines().nth(1).unwrap())
    });
    let (out, _) = merge(dir.path(), &[moved, parts[1].clone(), parts[2].clone()]);
    bad_input(
        &out,
        &[
            "moved.jsonl line",
            "which is in shard 1/3, not in this part's shard 0/3",
        ],
    );

    // A failed merge leaves no merged file behind.
    let merged = dir.path().join("merged.jsonl");
    let out = row_follow()
        .args(["trial", "merge", "--out"])
        .arg(&merged)
        .args(&parts[..2])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!merged.exists());

    // --out naming one of the parts is refused before anything is written,
    // and the part keeps its runs.
    let before = std::fs::read(&parts[1]).unwrap();
    let out = row_follow()
        .args(["trial", "merge", "--out"])
        .arg(&parts[1])
        .args(&parts)
        .output()
        .unwrap();
    bad_input(&out, &["is the part", "p1.jsonl"]);
    assert_eq!(
        std::fs::read(&parts[1]).unwrap(),
        before,
        "the part is untouched"
    );

    // --resume of a gzip'd part is refused, and the file is left as it was.
    let packed = dir.path().join("p0.jsonl.gz");
    let mut enc = flate2::write::GzEncoder::new(
        std::fs::File::create(&packed).unwrap(),
        flate2::Compression::default(),
    );
    std::io::Write::write_all(&mut enc, &std::fs::read(&parts[0]).unwrap()).unwrap();
    enc.finish().unwrap();
    let packed_bytes = std::fs::read(&packed).unwrap();
    let mut again = args.clone();
    again.extend(["--shard", "0/3", "--resume", "--out"].map(String::from));
    again.push(packed.display().to_string());
    let out = trial(&again).output().unwrap();
    bad_input(&out, &["gzip-compressed", "p0.jsonl.gz"]);
    assert_eq!(
        std::fs::read(&packed).unwrap(),
        packed_bytes,
        "the gzip'd part is untouched"
    );
}

#[test]
fn shards_that_do_not_exist_are_refused_in_one_sentence() {
    let dir = tempfile::tempdir().unwrap();
    let args = fields(dir.path());
    let run = |extra: &[&str], env: &[(&str, &str)]| {
        let mut a = args.clone();
        a.extend(extra.iter().map(|s| s.to_string()));
        let mut cmd = trial(&a);
        for (k, v) in env {
            cmd.env(k, v);
        }
        cmd.output().unwrap()
    };
    bad_input(
        &run(&["--shard", "3/3"], &[]),
        &["shard 3/3 does not exist", "0 to 2"],
    );
    bad_input(&run(&["--shard", "0/0"], &[]), &["0 shards"]);
    bad_input(
        &run(&["--shard", "two/3"], &[]),
        &["\"two/3\" is not a shard"],
    );
    bad_input(
        &run(&["--shard", "auto"], &[]),
        &["neither a Slurm array job"],
    );
    bad_input(
        &run(
            &["--shard", "auto"],
            &[("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_MIN", "0")],
        ),
        &["SLURM_ARRAY_TASK_COUNT is not"],
    );
    bad_input(
        &run(
            &["--shard", "auto"],
            &[
                ("SLURM_ARRAY_TASK_ID", "3x"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ],
        ),
        &["SLURM_ARRAY_TASK_ID is \"3x\""],
    );
    bad_input(
        &run(
            &["--shard", "auto"],
            &[
                ("SLURM_ARRAY_TASK_ID", "4"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ],
        ),
        &["shard 4/4 does not exist"],
    );
    bad_input(
        &run(&["--shard", "auto"], &[("JOB_COMPLETION_INDEX", "1")]),
        &["needs --shards N"],
    );
    bad_input(
        &run(
            &["--shard", "auto", "--shards", "0"],
            &[("JOB_COMPLETION_INDEX", "0")],
        ),
        &["0 shards"],
    );
    // --resume needs --out (clap's usage error, also exit 2).
    assert_eq!(run(&["--resume"], &[]).status.code(), Some(2));
}

fn cluster() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy/cluster")
}

#[test]
fn the_slurm_scripts_run_as_an_array_job_and_its_merge() {
    for script in [
        "slurm/trial.sbatch",
        "slurm/merge.sbatch",
        "slurm/submit.sh",
    ] {
        let out = Command::new("bash")
            .arg("-n")
            .arg(cluster().join(script))
            .output()
            .unwrap();
        assert_success(&out);
    }
    let dir = tempfile::tempdir().unwrap();
    let args = fields(dir.path());
    let (whole_table, whole_json) = unsharded(dir.path(), &args);
    let trial_dir = dir.path().join("trial");
    // Each task as sbatch --array=0-2 starts it: the script under bash with
    // the task's variables, the trial's settings exported by the submitter.
    let tasks = (0..3)
        .map(|k| {
            let mut cmd = Command::new("bash");
            clean(&mut cmd)
                .arg(cluster().join("slurm/trial.sbatch"))
                .env("ROW_FOLLOW", env!("CARGO_BIN_EXE_row-follow"))
                .env("TRIAL_ARGS", args.join(" "))
                .env("TRIAL_DIR", &trial_dir)
                .env("SLURM_SUBMIT_DIR", dir.path())
                .env("SLURM_ARRAY_JOB_ID", "77")
                .env("SLURM_JOB_ID", (78 + k).to_string())
                .env("SLURM_ARRAY_TASK_ID", k.to_string())
                .env("SLURM_ARRAY_TASK_MIN", "0")
                .env("SLURM_ARRAY_TASK_MAX", "2")
                .env("SLURM_ARRAY_TASK_STEP", "1")
                .env("SLURM_ARRAY_TASK_COUNT", "3")
                .env("SLURM_CPUS_PER_TASK", "1");
            cmd
        })
        .collect();
    all_at_once(tasks);
    let out = Command::new("bash")
        .arg(cluster().join("slurm/merge.sbatch"))
        .env("ROW_FOLLOW", env!("CARGO_BIN_EXE_row-follow"))
        .env("TRIAL_DIR", &trial_dir)
        .env("SLURM_JOB_ID", "81")
        .output()
        .unwrap();
    assert_success(&out);
    assert_eq!(
        std::fs::read_to_string(trial_dir.join("table.txt")).unwrap(),
        whole_table
    );
    assert_eq!(
        std::fs::read(trial_dir.join("results.json")).unwrap(),
        whole_json
    );
}

/// The `args: [...]` of a manifest (written as a JSON list, which YAML
/// reads the same).
fn manifest_args(manifest: &str) -> Vec<String> {
    let line = manifest
        .lines()
        .find_map(|l| l.trim().strip_prefix("args: "))
        .expect("an args line");
    serde_json::from_str(line).unwrap()
}

fn manifest_number(manifest: &str, key: &str) -> u64 {
    manifest
        .lines()
        .find_map(|l| l.trim().strip_prefix(key)?.strip_prefix(": "))
        .unwrap_or_else(|| panic!("no {key}"))
        .parse()
        .unwrap()
}

#[test]
fn the_kubernetes_jobs_shard_and_merge_as_their_pods_would() {
    let job = std::fs::read_to_string(cluster().join("kubernetes/trial-job.yaml")).unwrap();
    let merge_job = std::fs::read_to_string(cluster().join("kubernetes/merge-job.yaml")).unwrap();
    assert!(job.contains("completionMode: Indexed"));
    let completions = manifest_number(&job, "completions");
    assert_eq!(manifest_number(&job, "parallelism"), completions);
    let pod_args = manifest_args(&job);
    assert_eq!(pod_args[0], "trial");
    // The shard's part of the pod's arguments: from --shard on.
    let from = pod_args.iter().position(|a| a == "--shard").unwrap();
    let shard_args = &pod_args[from..];
    assert_eq!(
        shard_args[..4],
        ["--shard", "auto", "--shards", &completions.to_string()]
    );
    assert!(shard_args.contains(&"--resume".to_string()));
    // The merge Job names every part the pods write, and nothing else.
    let merge_args = manifest_args(&merge_job);
    assert_eq!(merge_args[..2], ["trial", "merge"]);
    let out_of = |k: u64| {
        shard_args
            .iter()
            .map(|a| a.replace("$(JOB_COMPLETION_INDEX)", &k.to_string()))
            .collect::<Vec<_>>()
    };
    let written: Vec<String> = (0..completions)
        .map(|k| {
            let a = out_of(k);
            a[a.iter().position(|x| x == "--out").unwrap() + 1].clone()
        })
        .collect();
    let read: Vec<String> = merge_args[2..]
        .iter()
        .filter(|a| a.contains("part-"))
        .cloned()
        .collect();
    assert_eq!(read, written);

    // The pods, run here: the manifest's shard arguments with the results
    // directory moved, on a small trial.
    let dir = tempfile::tempdir().unwrap();
    let args = fields(dir.path());
    let (whole_table, _) = unsharded(dir.path(), &args);
    let results = dir.path().display().to_string();
    let pods = (0..completions)
        .map(|k| {
            let mut a = args.clone();
            a.extend(out_of(k).iter().map(|s| s.replace("/results", &results)));
            let mut cmd = trial(&a);
            cmd.env("JOB_COMPLETION_INDEX", k.to_string());
            cmd
        })
        .collect();
    all_at_once(pods);
    let parts: Vec<String> = read
        .iter()
        .map(|p| p.replace("/results", &results))
        .collect();
    let out = row_follow()
        .args(["trial", "merge"])
        .args(&parts)
        .output()
        .unwrap();
    assert_success(&out);
    assert_eq!(stdout(&out), whole_table);
}
