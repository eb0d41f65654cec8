//! What the CLI integration tests share: running the binary and reading its output.

use std::process::{Command, Output};

/// The binary under test.
pub fn blindfold() -> Command {
    Command::new(env!("CARGO_BIN_EXE_blindfold"))
}

/// Runs `cmd` to completion.
pub fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("the binary runs")
}

/// Output bytes as text.
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}
