//! The binary, closed loop on the default simulator: `campaign`, `insert`, `ekb show`, and what
//! happens to the EKB when a campaign is killed or the file is corrupt.

use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

mod common;
use common::{blindfold, run, text};

#[test]
fn campaign_with_no_flags_runs_table1_from_any_directory() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(blindfold().arg("campaign").current_dir(dir.path()));
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "stdout:\n{stdout}\nstderr:\n{}", text(&out.stderr));
    assert!(stdout.contains("22/22 inserted"), "{stdout}");
    // The paper's numbers are printed beside ours (insertion 15: 25 alignment, 85 total).
    assert!(stdout.contains("| 25") && stdout.contains("| 85"), "{stdout}");
    // Progress goes to stderr and is hidden when stderr is not a terminal.
    assert!(!text(&out.stderr).contains("insertions"), "{}", text(&out.stderr));
}

#[test]
fn campaign_json_has_the_documented_keys() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("campaign.json");
    let out = run(blindfold()
        .args(["campaign", "--protocol", "random", "--insertions", "3", "--seed", "5", "--json"])
        .arg(&json));
    // The record is written whatever the outcome; a failed insertion only changes the exit status.
    assert!(json.exists(), "{}", text(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for k in ["schema_version", "protocol", "seed", "pkb", "learned", "insertions"] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    assert_eq!(v["protocol"], "random");
    assert_eq!(v["seed"], 5);
    assert_eq!(v["pkb"].as_array().unwrap().len(), 12);
    let ins = &v["insertions"].as_array().unwrap()[0];
    for k in [
        "index",
        "geometry",
        "offset_mm",
        "offset_deg",
        "learning",
        "new_patterns",
        "learned_motions",
        "alignment_motions",
        "total_motions",
        "processing_time_s",
        "peak_force_n",
        "success",
        "outcome",
        "ground_truth",
        "trace",
    ] {
        assert!(ins.get(k).is_some(), "missing insertions[0].{k}");
    }
    assert_eq!(v["insertions"].as_array().unwrap().len(), 3);
}

fn ekb_show(path: &Path) -> (bool, String) {
    let out = run(blindfold().args(["ekb", "show"]).arg(path));
    (out.status.success(), text(&out.stdout) + &text(&out.stderr))
}

/// `<file>: N insertions, 12 PKB patterns + L learned, ...` -> (N, L).
fn ekb_counts(show: &str) -> (usize, usize) {
    let first = show.lines().next().unwrap();
    let num_before = |word: &str| -> usize {
        let i = first.find(word).unwrap();
        first[..i].trim_end().rsplit(' ').next().unwrap().parse().unwrap()
    };
    (num_before(" insertions"), num_before(" learned"))
}

/// Insertions in the record at `path` (0 while there is none, or it is being replaced).
fn recorded(path: &Path) -> usize {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["insertions"].as_array().map(Vec::len))
        .unwrap_or(0)
}

/// The command line out of a record's `run` (or an EKB payload's `written_by`): the one thing of a resumed
/// campaign's files that differs from the uninterrupted run's (it says `--resume`).
fn without_command_line(mut v: serde_json::Value, run_key: &str) -> serde_json::Value {
    let run = v.get_mut(run_key).and_then(serde_json::Value::as_object_mut).expect("the run is recorded");
    assert!(run.remove("command_line").is_some(), "the run has a command line");
    v
}

/// An EKB's payload, parsed.
fn ekb_payload(path: &Path) -> serde_json::Value {
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    doc["payload"].clone()
}

/// kill -9 at seeded random points of a running campaign, several times, then `--resume` until it ends: the
/// EKB and the record equal those of the uninterrupted run (both `--deterministic`; the command line apart, the
/// resumed one says `--resume`), and after every kill both files load and hold every insertion that finished.
#[cfg(unix)]
#[test]
fn a_campaign_killed_at_random_points_and_resumed_ends_as_the_uninterrupted_run() {
    use std::os::unix::process::ExitStatusExt as _;
    let dir = tempfile::tempdir().unwrap();
    // The same relative file names in two directories, so that the recorded cell and PKB are the same.
    let (ref_dir, run_dir) = (dir.path().join("ref"), dir.path().join("run"));
    std::fs::create_dir(&ref_dir).unwrap();
    std::fs::create_dir(&run_dir).unwrap();
    let campaign = |cwd: &Path| {
        let mut c = blindfold();
        c.args(["campaign", "--protocol", "random", "--insertions", "20", "--seed", "3", "--deterministic"])
            .args(["--ekb", "ekb.json", "--json", "run.json"])
            .current_dir(cwd);
        c
    };
    let (ref_ekb, ref_json) = (ref_dir.join("ekb.json"), ref_dir.join("run.json"));
    let t_ref = Instant::now();
    let out = run(&mut campaign(&ref_dir));
    // How long one insertion takes on this machine, now: the kills below land a random fraction of that after
    // an insertion was recorded, so that they land inside the campaign however fast the machine runs it.
    let per_insertion = t_ref.elapsed() / 20;
    assert!(ref_json.exists(), "{}", text(&out.stderr));
    let n = recorded(&ref_json);
    assert_eq!(n, 20);

    let (ekb, json) = (run_dir.join("ekb.json"), run_dir.join("run.json"));
    // SplitMix64, seeded: where to kill (after how many finished insertions, then how many ms later).
    let mut state = 0x5EED_u64;
    let mut next = |bound: u64| {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (z ^ (z >> 31)) % bound
    };
    let mut kills = 0;
    for attempt in 0..20 {
        let before = recorded(&json);
        let mut child = campaign(&run_dir).arg("--resume").stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
        // The last attempts run to the end. The kill lands within the next insertion or two (up to 1.5 times
        // the reference run's time per insertion after the wait), and never waits for the last ones (which
        // would let the campaign end first).
        if attempt < 6 {
            let wait_for = (before + 1 + next(2) as usize).min(n - 6);
            let t0 = Instant::now();
            while recorded(&json) < wait_for && child.try_wait().unwrap().is_none() {
                assert!(t0.elapsed() < Duration::from_secs(300), "the campaign made no progress");
                std::thread::sleep(Duration::from_millis(1));
            }
            std::thread::sleep(per_insertion.mul_f64(next(150) as f64 / 100.0));
            let _ = child.kill();
        }
        let status = child.wait().unwrap();
        if status.signal() == Some(9) {
            kills += 1;
            // After a kill: the EKB loads, and the record holds every finished insertion.
            let (ok, show) = ekb_show(&ekb);
            assert!(ok || !ekb.exists(), "the EKB left by a kill loads: {show}");
            let done = recorded(&json);
            assert!(done >= before, "a kill lost finished insertions: {done} < {before}");
            continue;
        }
        break;
    }
    assert!(kills >= 3, "only {kills} kills landed while the campaign ran");
    let read = |p: &Path| serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(p).unwrap()).unwrap();
    let (resumed, reference) = (read(&json), read(&ref_json));
    // The resumed record keeps the run of the campaign it continues: its first command line, with `--resume`.
    assert!(resumed["run"]["command_line"].as_array().unwrap().iter().any(|a| a == "--resume"));
    assert_eq!(without_command_line(resumed, "run"), without_command_line(reference, "run"), "the records differ");
    assert_eq!(
        without_command_line(ekb_payload(&ekb), "written_by"),
        without_command_line(ekb_payload(&ref_ekb), "written_by"),
        "the EKBs differ"
    );
    // No temporary file is left behind by the kills (the next save removed them).
    let names: Vec<String> =
        std::fs::read_dir(&run_dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.contains(".tmp-")), "{names:?}");
}

/// Resuming is refused where the files are not of this campaign, with a message that says why.
#[test]
fn resume_refuses_the_files_of_another_campaign() {
    let dir = tempfile::tempdir().unwrap();
    let (ekb, json) = (dir.path().join("ekb.json"), dir.path().join("run.json"));
    let args = |seed: &str| {
        let mut c = blindfold();
        c.args(["campaign", "--protocol", "random", "--insertions", "2", "--seed", seed, "--ekb"])
            .arg(&ekb)
            .arg("--json")
            .arg(&json);
        c
    };
    run(&mut args("3"));
    let out = run(args("4").arg("--resume"));
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("not of this campaign"), "{}", text(&out.stderr));
    let out = run(blindfold().args(["campaign", "--resume"]));
    assert!(!out.status.success(), "--resume needs --json and --ekb");
}

#[test]
fn a_corrupt_ekb_is_reported_and_never_overwritten() {
    let dir = tempfile::tempdir().unwrap();
    let ekb = dir.path().join("ekb.json");
    let garbage =
        b"{\"format\":\"blindfold-ekb\",\"schema_version\":1,\"payload_bytes\":5,\"crc32\":\"00000000\"}\nhello";
    std::fs::write(&ekb, garbage).unwrap();
    let out = run(blindfold().args(["campaign", "--ekb"]).arg(&ekb));
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(err.contains("corrupt") && err.contains("crc32"), "{err}");
    assert_eq!(std::fs::read(&ekb).unwrap(), garbage, "the corrupt file is untouched");
    let out = run(blindfold().args(["insert", "--ekb"]).arg(&ekb));
    assert!(!out.status.success());
    assert_eq!(std::fs::read(&ekb).unwrap(), garbage);
    // Truncated.
    let (ok, show) = ekb_show(&ekb);
    assert!(!ok && show.contains("corrupt"), "{show}");
}

#[test]
fn unknown_configuration_keys_are_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, "[selection]\nlearning_ration = 0.1\n").unwrap();
    let out = run(blindfold().args(["campaign", "--config"]).arg(&cfg));
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("learning_ration"), "{}", text(&out.stderr));
}

#[test]
fn the_shipped_default_config_runs() {
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/default.toml");
    let out = run(blindfold().args(["insert", "--offset", "-0.8,-0.4,0", "--config"]).arg(&cfg));
    assert!(out.status.success(), "{}{}", text(&out.stdout), text(&out.stderr));
}

#[test]
fn insert_with_negative_offsets_writes_one_csv_row_per_step_and_persists_the_ekb() {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("trace.csv");
    let ekb = dir.path().join("ekb.json");
    let out = run(blindfold()
        .args(["insert", "--geometry", "circular", "--offset", "-2.5,-2.5,0", "--learning", "on", "--ekb"])
        .arg(&ekb)
        .arg("--trace")
        .arg(&trace));
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", text(&out.stderr));
    assert!(stdout.contains("outcome            inserted"), "{stdout}");
    let total: usize = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("total motions"))
        .and_then(|l| l.split_whitespace().last())
        .unwrap()
        .parse()
        .unwrap();
    let csv = std::fs::read_to_string(&trace).unwrap();
    let mut lines = csv.lines();
    assert!(lines.next().unwrap().starts_with("step,motion,zone,learned"));
    assert_eq!(lines.count(), total);
    let (ok, show) = ekb_show(&ekb);
    assert!(ok, "{show}");
    assert_eq!(ekb_counts(&show).0, 1);
    // A second insertion continues from the saved EKB.
    let out = run(blindfold().args(["insert", "--offset", "-2.5,-2.5,0", "--ekb"]).arg(&ekb));
    assert!(out.status.success());
    assert_eq!(ekb_counts(&ekb_show(&ekb).1).0, 2);
}

#[test]
fn insertions_count_is_refused_for_table1_instead_of_ignored() {
    let out = run(blindfold().args(["campaign", "--insertions", "3"]));
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("--insertions applies to --protocol random"), "{}", text(&out.stderr));
}

#[test]
fn trace_and_record_outputs_to_a_missing_directory_fail_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no-such-dir");
    let out = run(blindfold()
        .args(["insert", "--geometry", "circular", "--offset", "0,0,0", "--trace"])
        .arg(missing.join("t.csv")));
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("t.csv"), "{}", text(&out.stderr));
    assert!(!missing.exists(), "nothing half-written");
}

#[test]
fn an_unwritable_output_is_refused_before_the_cell_is_driven() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no-such-dir");
    let ekb = dir.path().join("ekb.json");
    for cmd in [&["campaign", "--protocol", "random", "--insertions", "2"][..], &["insert"][..]] {
        // The EKB is written after every insertion: its absence shows that nothing was run
        // (before the check, the insertions ran and their record was then lost).
        let out = run(blindfold().args(cmd).arg("--ekb").arg(&ekb).arg("--json").arg(missing.join("out.json")));
        assert!(!out.status.success(), "{cmd:?}");
        assert!(text(&out.stderr).contains("out.json"), "{cmd:?}: {}", text(&out.stderr));
        assert!(!ekb.exists(), "{cmd:?} drove the cell before failing");
        assert!(text(&out.stdout).is_empty(), "{cmd:?}: {}", text(&out.stdout));
        let out = run(blindfold().args(cmd).arg("--ekb").arg(missing.join("ekb.json")));
        assert!(!out.status.success() && text(&out.stderr).contains("ekb.json"), "{cmd:?}: {}", text(&out.stderr));
        assert!(text(&out.stdout).is_empty(), "{cmd:?}: {}", text(&out.stdout));
    }
    assert!(!missing.exists());
}

/// Regression: a record held no configuration, no version, no command line, and per step no
/// commanded pose and no time. Two runs with `--deterministic` are byte-identical, records and EKB.
#[test]
fn deterministic_runs_write_identical_self_describing_records() {
    let dir = tempfile::tempdir().unwrap();
    // Each run in its own directory with the same relative file names, so that the command lines
    // (recorded in the run info) are the same too.
    let files = |k: usize| (dir.path().join(format!("{k}/run.json")), dir.path().join(format!("{k}/ekb.json")));
    for k in 0..2 {
        let (json, _) = files(k);
        std::fs::create_dir_all(json.parent().unwrap()).unwrap();
        let out = run(blindfold()
            .current_dir(json.parent().unwrap())
            .args(["campaign", "--protocol", "random", "--insertions", "2", "--seed", "3", "--deterministic"])
            .args(["--json", "run.json", "--ekb", "ekb.json"]));
        assert!(json.exists(), "{}", text(&out.stderr));
    }
    let read = |p: &Path| std::fs::read(p).unwrap();
    assert!(read(&files(0).0) == read(&files(1).0), "the campaign records differ");
    // The EKBs hold the same knowledge (and the same command line, which is left out here to keep
    // the check about the knowledge).
    let ekb = |k: usize| {
        let mut v: serde_json::Value = serde_json::from_slice(&read(&files(k).1)).unwrap();
        v["payload"]["written_by"]["command_line"] = serde_json::Value::Null;
        v
    };
    assert_eq!(ekb(0)["payload"]["knowledge"], ekb(1)["payload"]["knowledge"]);
    let v: serde_json::Value = serde_json::from_slice(&read(&files(0).0)).unwrap();
    let run_info = &v["run"];
    assert_eq!(run_info["tool"], "blindfold");
    assert_eq!(run_info["tool_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(run_info["deterministic"], true);
    assert!(run_info.get("started_unix_s").is_none());
    assert!(run_info["command_line"].as_array().unwrap().iter().any(|a| a == "--deterministic"));
    assert_eq!(run_info["controller"]["network"]["rho_a_bar"], 0.999);
    assert_eq!(run_info["controller"]["policy"]["kind"], "exploring");
    assert_eq!(run_info["cell"]["kind"], "sim");
    assert!(run_info["cell"]["sim"]["parts"].is_object());
    let step = &v["insertions"][0]["trace"][3];
    assert_eq!(step["processing_time_s"], 0.0);
    assert!(step.get("time_s").is_none());
    let z = step["commanded"]["position_mm"][2].as_f64().unwrap();
    assert!(z < 0.0, "three steps in, the peg has been commanded down: {step}");
    // Without --deterministic every step has its time.
    let (json, _) = files(2);
    std::fs::create_dir_all(json.parent().unwrap()).unwrap();
    run(blindfold()
        .args(["campaign", "--protocol", "random", "--insertions", "1", "--seed", "3", "--json"])
        .arg(&json));
    let v: serde_json::Value = serde_json::from_slice(&read(&json)).unwrap();
    let times: Vec<f64> =
        v["insertions"][0]["trace"].as_array().unwrap().iter().map(|s| s["time_s"].as_f64().unwrap()).collect();
    assert!(times.windows(2).all(|w| w[1] >= w[0]), "step times never go back");
    assert!(v["run"]["started_unix_s"].as_f64().unwrap() > 1.6e9);
}

/// Regression: `insert --ekb ekb.json --config rho.toml` silently kept the EKB's network
/// parameters. It is refused, the EKB left as it was, and `ekb retrain` carries it over.
#[test]
fn a_config_that_disagrees_with_the_ekb_is_refused_and_retrain_carries_on() {
    let dir = tempfile::tempdir().unwrap();
    let ekb = dir.path().join("ekb.json");
    let out = run(blindfold().args(["insert", "--offset", "-0.8,-0.4,0", "--deterministic", "--ekb"]).arg(&ekb));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let before = std::fs::read(&ekb).unwrap();
    let rho = dir.path().join("rho.toml");
    std::fs::write(&rho, "[network]\nrho_a_bar = 0.2\n").unwrap();
    let out = run(blindfold().args(["insert", "--offset", "-0.8,-0.4,0", "--ekb"]).arg(&ekb).arg("--config").arg(&rho));
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(err.contains("network.rho_a_bar") && err.contains("ekb retrain"), "{err}");
    assert_eq!(std::fs::read(&ekb).unwrap(), before, "the EKB is untouched");
    let new = dir.path().join("ekb-rho.json");
    let out = run(blindfold().args(["ekb", "retrain"]).arg(&ekb).arg("--config").arg(&rho).arg("-o").arg(&new));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let out = run(blindfold().args(["insert", "--offset", "-0.8,-0.4,0", "--ekb"]).arg(&new).arg("--config").arg(&rho));
    assert!(!text(&out.stderr).contains("other parameters"), "accepted now: {}", text(&out.stderr));
    let (ok, show) = ekb_show(&new);
    assert!(ok && show.contains("rho_a_bar 0.2"), "{show}");
    // `blindfold report` on an EKB says what it is.
    let out = run(blindfold().arg("report").arg(&new).arg("-o").arg(dir.path().join("r")));
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("this is an EKB"), "{}", text(&out.stderr));
}

#[test]
fn report_renders_a_study_record_like_study_report_does() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("study.json");
    let direct = dir.path().join("direct");
    let out = run(blindfold()
        .args(["study", "--arms", "pkb,spiral", "--runs", "1", "--train", "0", "--test", "2", "--seed", "3"])
        .arg("--json")
        .arg(&json)
        .arg("--report")
        .arg(&direct));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let later = dir.path().join("later");
    let out = run(blindfold().arg("report").arg(&json).arg("--out").arg(&later));
    assert!(out.status.success(), "{}", text(&out.stderr));
    for name in ["index.html", "study-curves.svg", "study-failures.png"] {
        assert!(later.join(name).is_file(), "{name}");
    }
    // The same page from the record file as from the run itself.
    let page = |d: &std::path::Path| std::fs::read_to_string(d.join("index.html")).unwrap();
    assert_eq!(page(&direct), page(&later));
    assert!(page(&later).contains("<td>spiral</td>"));
}
