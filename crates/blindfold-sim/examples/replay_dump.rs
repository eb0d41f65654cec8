//! Replays the recorded campaigns (`blindfold_sim::replay`) and prints, per motion, the contact
//! state and the sensor reading at full precision: the raw material of the golden file of
//! `tests/replay_golden.rs` and of a whole-set comparison of two builds of the simulator.
//!
//! `cargo run --release -p blindfold-sim --example replay_dump [LABEL...] > out.txt`
//! (every sequence when no label is given).

use blindfold_sim::replay::{recorded, recorded_steps, replay};
use blindfold_sim::{SimCell, SimConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let labels: Vec<String> = std::env::args().skip(1).collect();
    let mut cell = SimCell::new(SimConfig::default())?;
    let steps = recorded_steps();
    for seq in recorded().iter().filter(|s| labels.is_empty() || labels.contains(&s.label)) {
        replay(&mut cell, seq, &steps, |s| {
            let state =
                serde_json::to_value(s.state).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default();
            let reading = match &s.reading {
                Ok(w) => w.components().iter().map(|v| format!("{v:.17e}")).collect::<Vec<_>>().join(" "),
                Err(e) => format!("error {e}"),
            };
            println!("{} {} {} {state} {reading}", seq.label, s.index, s.motion);
        })?;
    }
    Ok(())
}
