//! Regression guard for the simulator's speed work: recorded campaign motions replayed through the
//! cell give the same contact states and the same sensor readings as the simulator of the first
//! landing (`tests/data/replay_golden.txt`: Table 1 insertions of all three geometries, a random
//! insertion that jams in two-point contact and a failed 300-motion one).
//!
//! Tolerance: the equilibrium solver stops at a force residual of 1e-4 N (moments 1e-6 N m), so a
//! change in how it iterates may move a reading by about that much; anything larger is a change
//! of the physics, or of where the solver splits a hard sub-step (friction is path-dependent, so
//! a finer continuation lands elsewhere) or which of several frictional equilibria it reaches.
//! Only a change of the second kind may rewrite the file, with every moved reading and its
//! cause given in the file's header and in docs/EXPERIMENTS.md.

use blindfold_sim::replay::{recorded, recorded_steps, replay};
use blindfold_sim::{SimCell, SimConfig};

const FORCE_TOLERANCE_N: f64 = 1e-4;
const MOMENT_TOLERANCE_NM: f64 = 1e-6;

#[test]
fn replayed_campaigns_match_the_golden_readings() {
    let golden = include_str!("data/replay_golden.txt");
    let lines: Vec<Vec<&str>> = golden
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split(' ').collect())
        .collect();
    let mut labels: Vec<&str> = lines.iter().map(|l| l[0]).collect();
    labels.dedup();
    let mut cell = SimCell::new(SimConfig::default()).unwrap();
    let steps = recorded_steps();
    let (mut checked, mut worst_f, mut worst_m) = (0, 0.0f64, 0.0f64);
    let mut rows = lines.iter();
    for seq in recorded().iter().filter(|s| labels.contains(&s.label.as_str())) {
        replay(&mut cell, seq, &steps, |s| {
            let g = rows.next().expect("a golden row per motion");
            assert_eq!(
                (g[0], g[1].parse::<usize>().unwrap(), g[2]),
                (seq.label.as_str(), s.index, s.motion.to_string().as_str())
            );
            let state = serde_json::to_value(s.state).unwrap();
            assert_eq!(state.as_str().unwrap(), g[3], "{} motion {}", seq.label, s.index);
            match (&s.reading, g[4]) {
                (Ok(w), v) if v != "error" => {
                    for (i, c) in w.components().iter().enumerate() {
                        let want: f64 = g[4 + i].parse().unwrap();
                        let d = (c - want).abs();
                        let tol = if i < 3 { FORCE_TOLERANCE_N } else { MOMENT_TOLERANCE_NM };
                        assert!(d <= tol, "{} motion {} component {i}: {c} vs golden {want}", seq.label, s.index);
                        if i < 3 {
                            worst_f = worst_f.max(d);
                        } else {
                            worst_m = worst_m.max(d);
                        }
                    }
                }
                (Err(_), "error") => {}
                (r, _) => panic!("{} motion {}: {r:?} vs golden {g:?}", seq.label, s.index),
            }
            checked += 1;
        })
        .unwrap();
    }
    assert!(rows.next().is_none(), "every golden row replayed");
    println!("{checked} readings: largest difference {worst_f:.2e} N, {worst_m:.2e} N m");
    assert_eq!(checked, 598);
}
