//! What a campaign keeps on disk: the record and the EKB as the insertions finish, resuming from them at every
//! point a kill can leave, and counters that cannot overflow.

use blindfold_core::record::{CampaignRecord, RunInfo};
use blindfold_nnc::{
    CampaignError, CampaignOptions, Ekb, Knowledge, NncConfig, Pkb, Protocol, ResumeError, run_campaign,
};
use blindfold_sim::{SimCell, SimConfig};
use std::path::Path;

fn cell() -> SimCell {
    SimCell::new(SimConfig::default()).unwrap()
}

fn options(seed: u64, ekb: &Path, record: &Path, resume: bool) -> CampaignOptions {
    CampaignOptions {
        ekb: Some(ekb.to_path_buf()),
        record: Some(record.to_path_buf()),
        resume,
        ..CampaignOptions::new(seed)
    }
}

fn without_timings(mut r: CampaignRecord) -> CampaignRecord {
    r.strip_timings();
    r
}

fn read_record(path: &Path) -> CampaignRecord {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A kill after insertion `k`'s record and EKB were saved, or between the two saves of a later checkpoint
/// (the record one, two or three insertions ahead of the EKB), resumes to exactly the uninterrupted run, for
/// every `k`.
#[test]
fn resuming_from_every_point_a_kill_can_leave_gives_the_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let (cfg, pkb) = (NncConfig::default(), Pkb::shipped().unwrap());
    let protocol = Protocol::random(5, 11);
    let (ref_ekb, ref_rec) = (dir.path().join("ref-ekb.json"), dir.path().join("ref.json"));
    let reference =
        run_campaign(&mut cell(), &cfg, &pkb, &protocol, &options(11, &ref_ekb, &ref_rec, false), |_| {}).unwrap();
    assert_eq!(without_timings(read_record(&ref_rec)), without_timings(reference.clone()), "the record on disk");
    assert_eq!(reference.ekb_insertions_at_start, Some(0));
    for k in 0..protocol.insertions.len() {
        for record_ahead in (0..=3).filter(|a| k + a <= protocol.insertions.len()) {
            let (ekb, rec) = (dir.path().join(format!("ekb-{k}-{record_ahead}.json")), dir.path().join("rec.json"));
            // Stop after insertion k (record and EKB saved), by running the first k insertions.
            let head = Protocol { name: protocol.name.clone(), insertions: protocol.insertions[..k].to_vec() };
            run_campaign(&mut cell(), &cfg, &pkb, &head, &options(11, &ekb, &rec, false), |_| {}).unwrap();
            if record_ahead > 0 {
                // Killed between the record and the EKB save of the checkpoint after insertion k + record_ahead:
                // the record holds those insertions, the EKB not.
                let mut r = without_timings(reference.clone());
                r.insertions.truncate(k + record_ahead);
                let learned: usize = r.insertions.iter().map(|i| i.new_patterns).sum();
                r.learned.truncate(learned);
                std::fs::write(&rec, serde_json::to_string(&r).unwrap()).unwrap();
            }
            let resumed =
                run_campaign(&mut cell(), &cfg, &pkb, &protocol, &options(11, &ekb, &rec, true), |_| {}).unwrap();
            assert_eq!(without_timings(resumed), without_timings(reference.clone()), "resumed after {k}");
            assert_eq!(std::fs::read(&ekb).unwrap(), std::fs::read(&ref_ekb).unwrap(), "EKB after {k}");
            std::fs::remove_file(&rec).unwrap();
        }
    }
}

#[test]
fn resume_refuses_files_that_do_not_belong_together() {
    let dir = tempfile::tempdir().unwrap();
    let (cfg, pkb) = (NncConfig::default(), Pkb::shipped().unwrap());
    let (ekb, rec) = (dir.path().join("ekb.json"), dir.path().join("rec.json"));
    let protocol = Protocol::random(2, 5);
    run_campaign(&mut cell(), &cfg, &pkb, &protocol, &options(5, &ekb, &rec, false), |_| {}).unwrap();
    let resume = |seed: u64, protocol: &Protocol| {
        run_campaign(&mut cell(), &cfg, &pkb, protocol, &options(seed, &ekb, &rec, true), |_| {}).unwrap_err()
    };
    assert!(matches!(resume(6, &protocol), CampaignError::Resume(ResumeError::OtherCampaign { .. })));
    assert!(matches!(resume(5, &Protocol::random(2, 6)), CampaignError::Resume(ResumeError::OtherCampaign { .. })));
    // An EKB two insertions on from the record (another campaign ran on it): refused, and left as it was.
    let e = Ekb::load(&ekb).unwrap();
    Ekb { insertions_completed: e.insertions_completed + 2, ..e }.save(&ekb).unwrap();
    let before = std::fs::read(&ekb).unwrap();
    assert!(matches!(resume(5, &protocol), CampaignError::Resume(ResumeError::Mismatch { ekb: 4, start: 0, done: 2 })));
    assert_eq!(std::fs::read(&ekb).unwrap(), before);
    let no_files = CampaignOptions { resume: true, ..CampaignOptions::new(5) };
    let err = run_campaign(&mut cell(), &cfg, &pkb, &protocol, &no_files, |_| {}).unwrap_err();
    assert!(matches!(err, CampaignError::Resume(ResumeError::MissingFiles)), "{err}");
}

/// How a campaign is run, as the binary records it (the configuration's every key, the cell).
fn run_info(cfg: &NncConfig, command: &str, deterministic: bool) -> RunInfo {
    RunInfo {
        tool: "blindfold".into(),
        tool_version: "0".into(),
        command_line: vec!["blindfold".into(), command.into()],
        started_unix_s: (!deterministic).then_some(1.0),
        deterministic,
        pkb: None,
        controller: serde_json::to_value(cfg.to_raw()).unwrap(),
        cell: serde_json::json!({ "kind": "sim" }),
    }
}

/// A resumed campaign keeps the run of the one it continues (so it ends as the uninterrupted run would), and is
/// refused under another controller configuration or `--deterministic` setting, and under an EKB whose
/// parameters are not the configuration's.
#[test]
fn resume_keeps_the_recorded_run_and_refuses_another_configuration() {
    let dir = tempfile::tempdir().unwrap();
    let (cfg, pkb) = (NncConfig::default(), Pkb::shipped().unwrap());
    let (ekb, rec) = (dir.path().join("ekb.json"), dir.path().join("rec.json"));
    let protocol = Protocol::random(3, 4);
    let with_run = |resume: bool, run: RunInfo| CampaignOptions { run: Some(run), ..options(4, &ekb, &rec, resume) };
    let whole =
        run_campaign(&mut cell(), &cfg, &pkb, &protocol, &with_run(false, run_info(&cfg, "a", true)), |_| {}).unwrap();
    assert!(whole.insertions.iter().all(|i| i.trace.iter().all(|s| s.time_s.is_none())), "deterministic: no clock");
    let whole_ekb = std::fs::read(&ekb).unwrap();
    // Killed after its second insertion: the files of the first two.
    let mut two = protocol.clone();
    two.insertions.truncate(2);
    std::fs::remove_file(&ekb).unwrap();
    std::fs::remove_file(&rec).unwrap();
    run_campaign(&mut cell(), &cfg, &pkb, &two, &with_run(false, run_info(&cfg, "a", true)), |_| {}).unwrap();
    let paper = NncConfig::paper();
    let refused = |c: &NncConfig, run: RunInfo| {
        run_campaign(&mut cell(), c, &pkb, &protocol, &with_run(true, run), |_| {}).unwrap_err().to_string()
    };
    let e = refused(&cfg, run_info(&paper, "b", true));
    assert!(e.contains("another controller configuration"), "{e}");
    let e = refused(&cfg, run_info(&cfg, "b", false));
    assert!(e.contains("--deterministic"), "{e}");
    let e = refused(&paper, run_info(&cfg, "b", true));
    assert!(e.contains("other parameters"), "{e}");
    // Resumed under the same configuration (another command line): the uninterrupted run's files.
    let resumed =
        run_campaign(&mut cell(), &cfg, &pkb, &protocol, &with_run(true, run_info(&cfg, "b", true)), |_| {}).unwrap();
    assert_eq!(resumed.run.as_ref().unwrap().command_line[1], "a");
    assert_eq!(serde_json::to_string(&resumed).unwrap(), serde_json::to_string(&whole).unwrap());
    assert_eq!(std::fs::read_to_string(&rec).unwrap(), serde_json::to_string_pretty(&whole).unwrap() + "\n");
    assert_eq!(std::fs::read(&ekb).unwrap(), whole_ekb);
}

/// Regression (own notes): an EKB with `insertions_completed = usize::MAX` overflowed the counter.
#[test]
fn an_ekb_counter_at_usize_max_is_an_error_not_an_overflow() {
    let dir = tempfile::tempdir().unwrap();
    let (cfg, pkb) = (NncConfig::default(), Pkb::shipped().unwrap());
    let ekb = dir.path().join("ekb.json");
    let knowledge = Knowledge::from_pkb(&pkb, cfg.network()).unwrap();
    Ekb::new(usize::MAX, knowledge, &cfg).save(&ekb).unwrap();
    let before = std::fs::read(&ekb).unwrap();
    let o = CampaignOptions { ekb: Some(ekb.clone()), ..CampaignOptions::new(1) };
    let err = run_campaign(&mut cell(), &cfg, &pkb, &Protocol::random(1, 1), &o, |_| {}).unwrap_err();
    assert!(matches!(err, CampaignError::CounterOverflow(n) if n == usize::MAX), "{err}");
    assert_eq!(std::fs::read(&ekb).unwrap(), before, "the EKB is not touched");
}

/// A cell that fails mid-campaign keeps the record of every insertion that finished before.
#[test]
fn a_cell_failure_keeps_the_record_of_the_finished_insertions() {
    use blindfold_core::{CellError, ForceSensor, GroundTruth, PoseIncrement, Robot, TrialSetup, Workcell, Wrench};
    /// The simulator, failing at its third trial set-up.
    struct Failing(SimCell, usize);
    impl Robot for Failing {
        fn move_relative(&mut self, d: &PoseIncrement) -> Result<(), CellError> {
            self.0.move_relative(d)
        }
    }
    impl ForceSensor for Failing {
        fn read_wrench(&mut self) -> Result<Wrench, CellError> {
            self.0.read_wrench()
        }
    }
    impl Workcell for Failing {
        fn begin_trial(&mut self, s: &TrialSetup) -> Result<(), CellError> {
            self.1 += 1;
            if self.1 == 3 {
                return Err(CellError::RobotFault("the robot stopped".into()));
            }
            self.0.begin_trial(s)
        }
        fn ground_truth(&self) -> Option<GroundTruth> {
            self.0.ground_truth()
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let (cfg, pkb) = (NncConfig::default(), Pkb::shipped().unwrap());
    let (ekb, rec) = (dir.path().join("ekb.json"), dir.path().join("rec.json"));
    let mut failing = Failing(cell(), 0);
    let err = run_campaign(&mut failing, &cfg, &pkb, &Protocol::random(4, 2), &options(2, &ekb, &rec, false), |_| {})
        .unwrap_err();
    assert!(matches!(err, CampaignError::Setup { index: 3, .. }), "{err}");
    assert_eq!(read_record(&rec).insertions.len(), 2);
    assert_eq!(Ekb::load(&ekb).unwrap().insertions_completed, 2);
}
