//! Closed-loop studies on the simulator, kept tiny (each insertion costs tens of motions at a few
//! milliseconds each).

use blindfold_nnc::Pkb;
use blindfold_study::study::{check_held_out, test_trials, training_trials};
use blindfold_study::{ArmKind, StudyError, StudyParams, StudySpec, Trial, run_study};

fn tiny() -> StudyParams {
    StudySpec {
        runs: 2,
        train: 3,
        test: 3,
        checkpoints: Some(vec![0, 3]),
        arms: vec![ArmKind::Pkb, ArmKind::Default],
        seed: 7,
        bootstrap_resamples: 200,
        ..StudySpec::default()
    }
    .check()
    .unwrap()
}

fn json_without_timing(params: &StudyParams, threads: usize) -> serde_json::Value {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let record = pool.install(|| run_study(params, &Pkb::shipped().unwrap(), &|| ())).unwrap();
    assert_eq!(record.timing.threads, threads);
    let mut v = serde_json::to_value(&record).unwrap();
    v.as_object_mut().unwrap().remove("timing");
    v
}

#[test]
fn the_record_is_the_same_on_one_thread_and_on_two() {
    let params = tiny();
    let one = json_without_timing(&params, 1);
    let two = json_without_timing(&params, 2);
    assert_eq!(one, two);
    // And it holds what was asked: 2 arms x 2 checkpoints, one pairing per checkpoint.
    assert_eq!(one["summary"].as_array().unwrap().len(), 4);
    assert_eq!(one["paired"].as_array().unwrap().len(), 2);
    assert_eq!(one["summary"][0]["trials"], 6);
    assert_eq!(one["schema_version"], blindfold_study::STUDY_SCHEMA_VERSION);
    // The PKB alone learns nothing, whatever it trained on.
    assert_eq!(one["summary"][1]["learned_pairs_mean"], 0.0);
}

#[test]
fn a_held_out_trial_never_appears_in_a_training_run() {
    let params = StudySpec { runs: 20, train: 50, test: 50, ..StudySpec::default() }.check().unwrap();
    let test = test_trials(&params);
    let training: Vec<Vec<Trial>> = (0..params.runs()).map(|r| training_trials(&params, r)).collect();
    check_held_out(&test, &training).unwrap();
    for t in &test {
        for u in training.iter().flatten() {
            assert_ne!(t.seed, u.seed);
            assert!(!(t.same_start(u) && t.seed == u.seed));
        }
    }
    // Runs differ from each other too.
    assert_ne!(training[0], training[1]);
}

#[test]
fn a_test_trial_with_a_training_seed_is_rejected() {
    let params = tiny();
    let training = vec![training_trials(&params, 0)];
    let mut test = test_trials(&params);
    test[1].seed = training[0][2].seed;
    assert!(matches!(
        check_held_out(&test, &training),
        Err(StudyError::HeldOutOverlap { test_index: 2, run: 0, train_index: 3 })
    ));
}
