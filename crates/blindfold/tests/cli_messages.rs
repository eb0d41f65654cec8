//! What the binary tells people: errors with each cause once, outcomes in words, quiet ends when
//! the reader of a pipe goes away.

use std::process::{Command, Output};

fn blindfold() -> Command {
    Command::new(env!("CARGO_BIN_EXE_blindfold"))
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("the binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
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
