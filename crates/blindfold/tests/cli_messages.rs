//! What the binary tells people: errors with each cause once, outcomes in words, quiet ends when
//! the reader of a pipe goes away.

use std::io::Read as _;
use std::path::Path;
use std::process::{Command, Output, Stdio};

mod common;
use common::{blindfold, run, text};

/// Runs `cmd` with stdout into a pipe whose reader takes the first line and closes it, like
/// `cmd | head -1`; returns the exit status, the line and stderr.
fn run_into_closed_pipe(cmd: &mut Command) -> (std::process::ExitStatus, String, String) {
    let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().expect("the binary runs");
    let mut stdout = child.stdout.take().unwrap();
    let mut first = Vec::new();
    let mut byte = [0u8; 1];
    while stdout.read(&mut byte).unwrap() == 1 && byte[0] != b'\n' {
        first.push(byte[0]);
    }
    drop(stdout);
    let mut stderr = String::new();
    child.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
    (child.wait().unwrap(), text(&first), stderr)
}

/// An EKB with 3,000 learned patterns: `ekb show` writes about 250 KB, far more than a pipe buffer holds, so the
/// reader closes the pipe while the binary is still writing.
fn long_ekb(dir: &Path) -> std::path::PathBuf {
    use blindfold_core::PrimitiveMotion;
    use blindfold_core::record::{PatternRecord, Provenance};
    use blindfold_nnc::{Ekb, Knowledge, NncConfig, Pkb};
    let cfg = NncConfig::default();
    let learned = (0..3000)
        .map(|k| {
            let v = |i: usize| 0.05 + 0.9 * ((k * (i + 7) * 2_654_435_761usize) % 1000) as f64 / 1000.0;
            PatternRecord {
                pattern: std::array::from_fn(v),
                motion: PrimitiveMotion::ALL[k % 12],
                step_fraction: 1.0,
                depth_steps: None,
                provenance: Provenance::Learned {
                    insertion: 1 + k / 10,
                    geometry: blindfold_core::Geometry::Square,
                    step: k % 10,
                },
            }
        })
        .collect();
    let knowledge = Knowledge::from_pairs(Pkb::shipped().unwrap().records(), learned, cfg.network()).unwrap();
    let ekb = dir.join("e.ekb");
    Ekb::new(300, knowledge, &cfg).save(&ekb).unwrap();
    ekb
}

#[test]
fn ekb_show_into_a_closed_pipe_exits_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let ekb = long_ekb(dir.path());
    let mut cmd = blindfold();
    cmd.arg("ekb").arg("show").arg(&ekb);
    let (status, first, stderr) = run_into_closed_pipe(&mut cmd);
    assert!(first.contains("insertions"), "{first}");
    assert!(status.success(), "{status}: {stderr}");
    assert_eq!(stderr, "", "no panic and no error text");
}

#[test]
fn artmap_predict_into_a_closed_pipe_exits_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let train = dir.path().join("train.csv");
    std::fs::write(&train, "x,y,label\n0.1,0.1,0\n0.9,0.9,1\n").unwrap();
    let model = dir.path().join("m.json");
    let out = run(blindfold().args(["artmap", "fit", "--train"]).arg(&train).arg("--model").arg(&model));
    assert!(out.status.success(), "{}", text(&out.stderr));
    // 200,000 rows: megabytes of predictions, far beyond a pipe's buffer.
    let mut body = String::from("x,y\n");
    for i in 0..200_000 {
        let v = (i % 1000) as f64 / 1000.0;
        body.push_str(&format!("{v},{v}\n"));
    }
    let input = dir.path().join("in.csv");
    std::fs::write(&input, body).unwrap();
    let mut cmd = blindfold();
    cmd.args(["artmap", "predict", "--model"]).arg(&model).arg("--input").arg(&input);
    let (status, first, stderr) = run_into_closed_pipe(&mut cmd);
    assert!(!first.is_empty());
    assert!(status.success(), "{status}: {stderr}");
    assert_eq!(stderr, "", "no panic and no error text");
}

/// The `error:` line of a failed run, checked to name `cause` exactly once.
fn assert_cause_once(out: &Output, cause: &str) {
    let stderr = text(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert_eq!(stderr.matches(cause).count(), 1, "the cause is printed once: {stderr}");
}

#[test]
fn a_missing_configuration_prints_its_cause_once() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(blindfold().args(["insert", "--config"]).arg(dir.path().join("missing.toml")));
    assert!(text(&out.stderr).contains("reading configuration"), "{}", text(&out.stderr));
    assert_cause_once(&out, "No such file or directory");
}

#[test]
fn a_missing_pkb_prints_its_cause_once() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(blindfold().args(["insert", "--pkb"]).arg(dir.path().join("missing.json")));
    assert_cause_once(&out, "No such file or directory");
}

#[test]
fn an_unreadable_ekb_prints_its_cause_once() {
    let dir = tempfile::tempdir().unwrap();
    // A directory where the EKB file should be: reading it fails with an I/O error.
    let out = run(blindfold().arg("ekb").arg("show").arg(dir.path()));
    let stderr = text(&out.stderr);
    assert!(stderr.contains("EKB"), "{stderr}");
    let cause = stderr.rsplit(": ").next().unwrap().trim().to_string();
    assert_cause_once(&out, &cause);
}

#[test]
fn a_failed_insertion_says_how_it_ended_in_words() {
    let dir = tempfile::tempdir().unwrap();
    // A step budget of exactly the end condition: any alignment motion makes it run out.
    let text_cfg = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/default.toml"))
        .unwrap()
        .replace("step_budget = 300", "step_budget = 50");
    let cfg = dir.path().join("tight.toml");
    std::fs::write(&cfg, text_cfg).unwrap();
    let out = run(blindfold().args(["insert", "--offset", "-2.5,-2.5,0", "--config"]).arg(&cfg));
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert!(!out.status.success(), "{stdout}");
    assert!(stdout.contains("outcome            step budget of 50 motions exhausted"), "{stdout}");
    assert!(stderr.contains("did not succeed: step budget of 50 motions exhausted"), "{stderr}");
    for debug in ["StepBudgetExhausted", "{ budget", "TopFace", "OnePoint", "TwoPoint", "Chamfer"] {
        assert!(!stdout.contains(debug) && !stderr.contains(debug), "{debug}: {stdout}{stderr}");
    }
    let out = run(blindfold().args(["campaign", "--protocol", "random", "--insertions", "2", "--config"]).arg(&cfg));
    let stderr = text(&out.stderr);
    assert!(stderr.contains("did not succeed (#") && stderr.contains("motions exhausted"), "{stderr}");
    assert!(!stderr.contains("StepBudgetExhausted"), "{stderr}");
}

/// An insertion that learns: the paper's controller trains every pair that meets eq. 1 (the default one learns only
/// corrections, and none at this offset).
const LEARNS: &[&str] = &[
    "insert",
    "--offset",
    "-2.5,-2.5,0",
    "--config",
    concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/paper.toml"),
];

#[test]
fn insert_without_ekb_says_the_learned_pairs_were_discarded() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(blindfold().args(LEARNS).current_dir(dir.path()));
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert!(out.status.success(), "{stdout}{stderr}");
    assert!(!stdout.contains("new patterns       0"), "this offset learns: {stdout}");
    let notes: Vec<&str> = stderr.lines().filter(|l| l.contains("discarded")).collect();
    assert_eq!(notes.len(), 1, "{stderr}");
    assert!(notes[0].contains("--ekb FILE"), "{stderr}");
    // With --ekb they are kept, and nothing is said.
    let out = run(blindfold().args(LEARNS).arg("--ekb").arg(dir.path().join("e.ekb")));
    assert!(out.status.success());
    assert!(!text(&out.stderr).contains("discarded"), "{}", text(&out.stderr));
    // Learning off: nothing learned, nothing to say.
    let out = run(blindfold().args(LEARNS).args(["--learning", "off"]));
    assert!(!text(&out.stderr).contains("discarded"), "{}", text(&out.stderr));
}

#[test]
fn pkb_teach_without_output_is_refused_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("data")).unwrap();
    let out = run(blindfold().args(["pkb", "teach", "--single-component"]).current_dir(dir.path()));
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("--output"), "{}", text(&out.stderr));
    assert!(!dir.path().join("data/pkb.json").exists(), "the shipped PKB's path is not written by default");
    let out = run(blindfold().args(["pkb", "teach", "--single-component", "-o", "mine.json"]).current_dir(dir.path()));
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(dir.path().join("mine.json").is_file());
}

fn help(args: &[&str]) -> String {
    let out = run(blindfold().args(args).arg("--help"));
    assert!(out.status.success(), "{args:?}: {}", text(&out.stderr));
    text(&out.stdout)
}

#[test]
fn hardware_flags_are_under_their_own_help_heading() {
    for cmd in [&["insert"][..], &["campaign"], &["pkb", "teach"]] {
        let h = help(cmd);
        let heading = h.find("Hardware cell (--cell rsi):").unwrap_or_else(|| panic!("{cmd:?}:\n{h}"));
        for flag in ["--robot-listen", "--netft", "--rsi-cycle-ms", "--netft-range-n"] {
            // The flag's own entry, not a mention of it in another flag's help.
            let at = h.find(&format!("      {flag} <")).unwrap_or_else(|| panic!("{cmd:?} {flag}:\n{h}"));
            assert!(at > heading, "{cmd:?}: {flag} is not under the hardware heading:\n{h}");
        }
        // The command's own flags come before it.
        assert!(h.find("--seed").unwrap() < heading, "{cmd:?}:\n{h}");
        // The Net F/T's range defaults to the controller's sensor, and is checked against it.
        assert!(h.contains("must\n") || h.contains("must equal the controller's"), "{cmd:?}:\n{h}");
        assert!(!h.contains("66.7233"), "{cmd:?}:\n{h}");
    }
}

#[test]
fn every_main_subcommand_shows_an_example() {
    for cmd in [
        &["insert"][..],
        &["campaign"],
        &["study"],
        &["report"],
        &["emulate"],
        &["pkb", "teach"],
        &["pkb", "show"],
        &["ekb", "show"],
        &["artmap", "fit"],
        &["artmap", "predict"],
        &["artmap", "bench"],
        &["sim", "probe"],
        &["sim", "sweep"],
        &["sim", "bench"],
    ] {
        let h = help(cmd);
        let example = h.find("Example").unwrap_or_else(|| panic!("{cmd:?}:\n{h}"));
        let after = &h[example..];
        assert!(after.contains(&format!("blindfold {}", cmd.join(" "))), "{cmd:?}:\n{h}");
    }
}

#[test]
fn a_study_file_with_an_unknown_key_is_rejected_with_the_key_named() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("study.toml");
    std::fs::write(&file, "[spiral]\npitch = 2.0\n").unwrap();
    let out = run(blindfold()
        .args(["study", "--arms", "spiral", "--runs", "1", "--train", "0", "--test", "1"])
        .arg("--study-config")
        .arg(&file));
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(err.contains("pitch") && err.contains("study configuration"), "{err}");
}

#[test]
fn a_study_flag_out_of_range_names_the_flag() {
    let out = run(blindfold().args(["study", "--runs", "1", "--train", "0", "--test", "1", "--friction", "0.5,0.1"]));
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("friction"), "{}", text(&out.stderr));
}

#[test]
fn study_friction_takes_lo_comma_hi_as_its_help_says() {
    let out = run(blindfold().args([
        "study",
        "--arms",
        "pkb",
        "--runs",
        "1",
        "--train",
        "0",
        "--test",
        "1",
        "--friction",
        "0.2,0.4",
    ]));
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("friction 0.2-0.4"), "{}", text(&out.stdout));
    let out =
        run(blindfold().args(["study", "--runs", "1", "--train", "0", "--test", "1", "--friction", "0.2,0.3,0.4"]));
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(err.contains("--friction takes two values") && err.contains("got 3"), "{err}");
}
