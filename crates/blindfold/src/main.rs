//! `blindfold`: the command-line front end. Thin glue: parse arguments, build validated
//! configuration, call the libraries, map errors to an exit code. Each subcommand lives in its own
//! module under `cmd/`.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod cmd;

/// Force-guided robotic assembly that learns on-line (Lopez-Juarez & Howarth).
#[derive(Debug, Parser)]
#[command(name = "blindfold", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Fuzzy ARTMAP on your own data (CSV): fit, predict, bench.
    #[command(subcommand)]
    Artmap(cmd::artmap::ArtmapCommand),
    /// The peg-in-hole simulator: probe one pose, sweep a grid.
    #[command(subcommand)]
    Sim(cmd::sim::SimCommand),
    /// The primitive knowledge base: teach it.
    #[command(subcommand)]
    Pkb(cmd::pkb::PkbCommand),
    /// The enhanced knowledge base: inspect it.
    #[command(subcommand)]
    Ekb(cmd::ekb::EkbCommand),
    /// Run a campaign of insertions (default: the paper's Table 1 on the simulator).
    Campaign(cmd::campaign::CampaignArgs),
    /// Run a single insertion.
    Insert(cmd::insert::InsertArgs),
    /// Learning curves on held-out trials, with intervals, against baselines, on every core.
    Study(cmd::study::StudyArgs),
    /// Render the figures and the HTML report of a campaign JSON.
    Report(cmd::report::ReportArgs),
    /// Run the hardware emulators (KUKA RSI controller, ATI Net F/T) on loopback.
    Emulate(cmd::emulate::EmulateArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Artmap(c) => cmd::artmap::run(c),
        Command::Sim(c) => cmd::sim::run(c),
        Command::Pkb(c) => cmd::pkb::run(c),
        Command::Ekb(c) => cmd::ekb::run(c),
        Command::Campaign(a) => cmd::campaign::run(a),
        Command::Insert(a) => cmd::insert::run(a),
        Command::Study(a) => cmd::study::run(a),
        Command::Report(a) => cmd::report::run(a),
        Command::Emulate(a) => cmd::emulate::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
