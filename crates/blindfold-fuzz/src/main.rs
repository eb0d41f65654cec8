//! `blindfold-fuzz`: fuzzing of every parser of untrusted input, on the stable toolchain.
//!
//! cargo-fuzz needs a nightly compiler; this harness needs none. For each target (see `targets`) it makes
//! `--count` seeded inputs: random bytes, byte-level mutations of valid seeds, and token-level mutations that
//! keep the syntax so that the checks behind the parser are reached (an EKB's payload is mutated and sealed
//! again with a valid checksum). Each input is parsed and what the parser accepts is used the way the product
//! uses it (a loaded EKB predicts and saves, a campaign record is drawn). It fails on a panic, on an input that
//! takes longer than `--max-ms`, on a property violation (an accepted file that yields NaN or does not reload),
//! and on a hang (a watchdog ends the run with the input after `--hang-s` seconds without progress). Failing
//! inputs are written to `--failures DIR` when given.
//!
//! ```text
//! cargo run --release -p blindfold-fuzz                      # 10^6 inputs per target
//! cargo run --release -p blindfold-fuzz -- --count 2000      # the short run of CI
//! cargo run --release -p blindfold-fuzz -- --target ekb --seed 7
//! ```

mod mutate;
mod targets;

use clap::Parser;
use std::io::Write as _;
use std::panic::AssertUnwindSafe;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Fuzz every parser of untrusted input with seeded structured and random inputs.
#[derive(Debug, Parser)]
#[command(name = "blindfold-fuzz")]
struct Args {
    /// Inputs per target.
    #[arg(long, default_value_t = 1_000_000)]
    count: u64,
    /// Seed of the inputs (the same seed makes the same inputs).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Only these targets (comma-separated); all when absent.
    #[arg(long, value_delimiter = ',')]
    target: Vec<String>,
    /// An input slower than this fails, ms (its fastest of three runs: one preemption is not the input's cost).
    #[arg(long, default_value_t = 100)]
    max_ms: u64,
    /// No progress for this long is a hang: the run ends with the input, s.
    #[arg(long, default_value_t = 10)]
    hang_s: u64,
    /// Write failing inputs here.
    #[arg(long, value_name = "DIR")]
    failures: Option<PathBuf>,
    /// List the targets and exit.
    #[arg(long)]
    list: bool,
}

/// What the watchdog sees: the input in progress and a counter that moves with every input.
struct Current {
    target: Mutex<(&'static str, Vec<u8>)>,
    done: AtomicU64,
}

fn shown(input: &[u8]) -> String {
    let s = String::from_utf8_lossy(&input[..input.len().min(300)]);
    let e: String = s.chars().flat_map(char::escape_debug).collect();
    if input.len() > 300 { format!("{e}... ({} bytes)", input.len()) } else { e }
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    let all = targets::all();
    if args.list {
        for t in &all {
            println!("{:<12} {}", t.name, t.what);
        }
        return std::process::ExitCode::SUCCESS;
    }
    if let Some(unknown) = args.target.iter().find(|n| !all.iter().any(|t| t.name == n.as_str())) {
        eprintln!("error: no target `{unknown}` (--list shows them)");
        return std::process::ExitCode::FAILURE;
    }
    // A panic is a finding, reported by the loop; the default hook would print every one of them.
    let panic_message = Arc::new(Mutex::new(String::new()));
    {
        let slot = Arc::clone(&panic_message);
        std::panic::set_hook(Box::new(move |info| {
            if let Ok(mut m) = slot.lock() {
                *m = info.to_string();
            }
        }));
    }
    let current = Arc::new(Current { target: Mutex::new(("", Vec::new())), done: AtomicU64::new(0) });
    {
        let current = Arc::clone(&current);
        let hang = Duration::from_secs(args.hang_s);
        let failures = args.failures.clone();
        std::thread::spawn(move || {
            let mut last = (u64::MAX, Instant::now());
            loop {
                std::thread::sleep(Duration::from_millis(200));
                let done = current.done.load(Ordering::Relaxed);
                if done != last.0 {
                    last = (done, Instant::now());
                } else if last.1.elapsed() > hang {
                    let (name, input) = current.target.lock().map(|g| g.clone()).unwrap_or_default();
                    eprintln!("HANG in target {name} (no progress for {hang:?}) on input: {}", shown(&input));
                    if let Some(dir) = &failures {
                        let _ = std::fs::create_dir_all(dir);
                        let _ = std::fs::write(dir.join(format!("{name}-hang.bin")), &input);
                    }
                    std::process::exit(3);
                }
            }
        });
    }
    let limit = Duration::from_millis(args.max_ms);
    let mut failed = 0usize;
    let started = Instant::now();
    println!(
        "{:<12} {:>9} {:>8} {:>6} {:>6} {:>6} {:>9} {:>8} {:>8}",
        "target", "inputs", "accepted", "panics", "slow", "props", "max ms", "time s", "retimed"
    );
    for t in all.iter().filter(|t| args.target.is_empty() || args.target.iter().any(|n| n == t.name)) {
        let mut rng = mutate::Rng::new(args.seed ^ crc32fast::hash(t.name.as_bytes()) as u64);
        let (mut panics, mut slow, mut props, mut accepted, mut retimed) = (0u64, 0u64, 0u64, 0u64, 0u64);
        let mut max = Duration::ZERO;
        let t0 = Instant::now();
        for i in 0..args.count {
            // Every tenth input of the first thousand is a seed as it is (the accepted path is exercised).
            let input = if i < 1000 && i % 10 == 0 {
                t.seeds[(i / 10) as usize % t.seeds.len()].clone()
            } else {
                (t.generate)(&mut rng, &t.seeds)
            };
            if let Ok(mut g) = current.target.lock() {
                g.0 = t.name;
                g.1.clone_from(&input);
            }
            let s = Instant::now();
            let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| (t.run)(&input)));
            let mut took = s.elapsed();
            // An input's cost is what it takes when the process runs: one preemption on a busy machine
            // is not the parser's. A slow input is timed twice more and keeps its fastest time.
            if took > limit && matches!(outcome, Ok(Ok(_))) {
                for _ in 0..2 {
                    let s = Instant::now();
                    let _ = std::panic::catch_unwind(AssertUnwindSafe(|| (t.run)(&input)));
                    took = took.min(s.elapsed());
                }
                retimed += u64::from(took <= limit);
            }
            current.done.fetch_add(1, Ordering::Relaxed);
            max = max.max(took);
            let finding = match outcome {
                Err(_) => {
                    panics += 1;
                    Some(format!("PANIC: {}", panic_message.lock().map(|m| m.clone()).unwrap_or_default()))
                }
                Ok(Err(violation)) => {
                    props += 1;
                    Some(format!("PROPERTY: {violation}"))
                }
                Ok(Ok(_)) if took > limit => {
                    slow += 1;
                    Some(format!("SLOW: {took:?}"))
                }
                Ok(Ok(ok)) => {
                    accepted += u64::from(ok);
                    None
                }
            };
            if let Some(f) = finding {
                failed += 1;
                if panics + slow + props <= 5 {
                    eprintln!("{}: input {i}: {f}\n  input: {}", t.name, shown(&input));
                }
                if let Some(dir) = &args.failures {
                    let _ = std::fs::create_dir_all(dir);
                    let _ = std::fs::write(dir.join(format!("{}-{i}.bin", t.name)), &input);
                }
            }
        }
        println!(
            "{:<12} {:>9} {:>8} {:>6} {:>6} {:>6} {:>9.2} {:>8.1} {:>8}",
            t.name,
            args.count,
            accepted,
            panics,
            slow,
            props,
            max.as_secs_f64() * 1e3,
            t0.elapsed().as_secs_f64(),
            retimed
        );
        let _ = std::io::stdout().flush();
    }
    println!("total {:.1} s; {failed} failing input(s)", started.elapsed().as_secs_f64());
    if failed == 0 { std::process::ExitCode::SUCCESS } else { std::process::ExitCode::FAILURE }
}
