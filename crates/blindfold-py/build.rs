//! Embeds `configs/paper.toml` when the repository has one: the `"paper"` profile of `blindfold.Nnc`.
//! Without it the profile is the controller's defaults, which are the paper's.

use std::path::Path;

fn main() {
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    // The directory, not the file: its modification time changes when the file appears or goes.
    println!("cargo:rerun-if-changed={}", configs.display());
    let paper = configs.join("paper.toml");
    println!("cargo:rerun-if-changed={}", paper.display());
    let text = std::fs::read_to_string(&paper).unwrap_or_default();
    let out = Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("paper.toml");
    std::fs::write(out, text).expect("writing OUT_DIR/paper.toml");
}
