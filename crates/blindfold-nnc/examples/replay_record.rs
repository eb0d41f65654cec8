//! Writes the insertions of campaign records (`campaign --json`) as lines of the simulator's replay
//! format (`blindfold_sim::replay`): label, geometry, offsets, the trial's seed, the outcome and every
//! commanded motion at its fraction of the primitive step. How `benches/data/replay-default.txt` of
//! `blindfold-sim` was made:
//!
//! `cargo run --release -p blindfold-nnc --example replay_record -- LABEL_PREFIX record.json > lines.txt`
//!
//! A motion that is not a primitive at `1 / k` of its step (a free increment of the spiral baseline)
//! is an error: the replay format cannot express it.

use blindfold_core::record::CampaignRecord;
use blindfold_nnc::campaign::trial_seed;
use blindfold_sim::replay::RecordedMotion;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let usage = "usage: replay_record LABEL_PREFIX RECORD.json...";
    let prefix = args.next().ok_or(usage)?;
    let paths: Vec<String> = args.collect();
    if paths.is_empty() {
        return Err(usage.into());
    }
    for path in paths {
        let record: CampaignRecord = serde_json::from_str(&std::fs::read_to_string(&path)?)?;
        for ins in &record.insertions {
            let mut tokens: Vec<(String, usize)> = Vec::new();
            for step in &ins.trace {
                let Some(motion) = step.motion else { continue };
                let divisor = (1.0 / step.step_fraction).round();
                if !(divisor >= 1.0 && 1.0 / divisor == step.step_fraction) {
                    return Err(format!(
                        "{path}: insertion {} step {}: a step fraction of {} is not 1/k",
                        ins.index, step.step, step.step_fraction
                    )
                    .into());
                }
                // The replay format's own token for it (`X+`, `X+/2`).
                let token = RecordedMotion { motion, divisor: divisor as u32 }.to_string();
                match tokens.last_mut() {
                    Some((t, n)) if *t == token => *n += 1,
                    _ => tokens.push((token, 1)),
                }
            }
            let motions: Vec<String> =
                tokens.into_iter().map(|(t, n)| if n == 1 { t } else { format!("{t}*{n}") }).collect();
            let outcome = serde_json::to_value(&ins.outcome)?;
            let kind = outcome.get("kind").and_then(|k| k.as_str()).ok_or("an outcome without a kind")?;
            println!(
                "{prefix}-{} {} {} {} {} {} {kind} {}",
                ins.index,
                ins.geometry,
                ins.offset_mm[0],
                ins.offset_mm[1],
                ins.offset_deg,
                trial_seed(record.seed, ins.index),
                motions.join(" ")
            );
        }
    }
    Ok(())
}
