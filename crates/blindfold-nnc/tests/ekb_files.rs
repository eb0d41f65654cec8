//! EKB files: round trip, atomic save, interrupted save, and clear errors on corrupt files, which
//! are never overwritten.

use blindfold_core::record::Provenance;
use blindfold_core::{Geometry, PrimitiveMotion};
use blindfold_nnc::ekb::{SaveFault, write_atomic};
use blindfold_nnc::{Ekb, EkbError, Knowledge, NncConfig, Pkb};

fn ekb(n_learned: usize) -> Ekb {
    let cfg = NncConfig::default();
    let mut k = Knowledge::from_pkb(&Pkb::shipped().unwrap(), cfg.network()).unwrap();
    for i in 0..n_learned {
        let p = [0.5 + 0.01 * i as f64, 0.5, 0.6, 0.5, 0.45, 0.5];
        k.learn(p, PrimitiveMotion::XPlus, Provenance::Learned { insertion: 1, geometry: Geometry::Circular, step: i })
            .unwrap();
    }
    Ekb { insertions_completed: 1, knowledge: k }
}

#[test]
fn round_trip_predicts_identically_and_keeps_provenance() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ekb.json");
    let e = ekb(3);
    e.save(&path).unwrap();
    let back = Ekb::load(&path).unwrap();
    assert_eq!(back.insertions_completed, 1);
    assert_eq!(back.knowledge.learned(), e.knowledge.learned());
    assert_eq!(back.knowledge.categories(), e.knowledge.categories());
    for p in [[0.5; 6], [0.6, 0.5, 0.55, 0.5, 0.4, 0.5], [0.3, 0.7, 0.5, 0.5, 0.5, 0.2]] {
        assert_eq!(back.knowledge.predict(&p).unwrap(), e.knowledge.predict(&p).unwrap());
    }
    // Retraining from the pairs gives the same predictions (deterministic, same order).
    let re = back.knowledge.retrained(NncConfig::default().network()).unwrap();
    assert_eq!(re.categories(), e.knowledge.categories());
    assert_eq!(
        re.predict(&[0.6, 0.5, 0.55, 0.5, 0.4, 0.5]).unwrap(),
        e.knowledge.predict(&[0.6, 0.5, 0.55, 0.5, 0.4, 0.5]).unwrap()
    );
}

fn corrupt_and_check(mutate: impl FnOnce(&mut Vec<u8>), check: impl FnOnce(&EkbError)) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ekb.json");
    ekb(2).save(&path).unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    mutate(&mut bytes);
    std::fs::write(&path, &bytes).unwrap();
    let err = Ekb::load(&path).unwrap_err();
    check(&err);
    assert!(err.to_string().contains("ekb.json"), "the error names the file: {err}");
    // Loading never touches the file.
    assert_eq!(std::fs::read(&path).unwrap(), bytes);
}

#[test]
fn truncated_file_is_reported() {
    corrupt_and_check(|b| b.truncate(b.len() - 10), |e| assert!(matches!(e, EkbError::Truncated { .. }), "{e}"));
}

#[test]
fn flipped_byte_is_a_checksum_error() {
    corrupt_and_check(
        |b| {
            let i = b.len() - 20;
            b[i] = if b[i] == b'1' { b'2' } else { b'1' };
        },
        |e| assert!(matches!(e, EkbError::Checksum { .. }), "{e}"),
    );
}

#[test]
fn wrong_schema_version_is_reported() {
    corrupt_and_check(
        |b| {
            let s = String::from_utf8(b.clone()).unwrap().replacen("\"schema_version\":1", "\"schema_version\":99", 1);
            *b = s.into_bytes();
        },
        |e| assert!(matches!(e, EkbError::UnsupportedSchema { found: 99, .. }), "{e}"),
    );
}

#[test]
fn a_file_that_is_not_an_ekb_is_reported() {
    corrupt_and_check(
        |b| *b = b"{\"hello\": 1}\n{}".to_vec(),
        |e| assert!(matches!(e, EkbError::NotAnEkb { .. }), "{e}"),
    );
}

#[test]
fn empty_file_is_reported() {
    corrupt_and_check(|b| b.clear(), |e| assert!(matches!(e, EkbError::NotAnEkb { .. }), "{e}"));
}

#[test]
fn interrupted_save_leaves_the_previous_ekb_loadable() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ekb.json");
    let old = ekb(1);
    old.save(&path).unwrap();
    let new = ekb(5);
    let err = write_atomic(&path, &new.to_bytes(), SaveFault::BeforeRename).unwrap_err();
    // The cause is the error's source (its message names the file; the CLI prints the chain once).
    let chain: Vec<String> =
        std::iter::successors(Some(&err as &dyn std::error::Error), |e| e.source()).map(|e| e.to_string()).collect();
    assert!(chain.iter().any(|m| m.contains("simulated crash")), "{chain:?}");
    let back = Ekb::load(&path).unwrap();
    assert_eq!(back.knowledge.learned().len(), 1, "the old EKB, not a half-written new one");
    // The next save replaces it cleanly.
    new.save(&path).unwrap();
    assert_eq!(Ekb::load(&path).unwrap().knowledge.learned().len(), 5);
}

#[test]
fn missing_file_is_none_not_an_error() {
    let dir = tempfile::tempdir().unwrap();
    assert!(Ekb::load_if_exists(&dir.path().join("absent.json")).unwrap().is_none());
}

#[test]
fn a_failed_save_leaves_no_temporary_file_behind() {
    let dir = tempfile::tempdir().unwrap();
    // The target is a non-empty directory: writing the temporary file works, the rename fails.
    let path = dir.path().join("ekb.json");
    std::fs::create_dir(&path).unwrap();
    std::fs::write(path.join("keep"), b"x").unwrap();
    assert!(matches!(ekb(1).save(&path), Err(EkbError::Io { .. })));
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, vec![std::ffi::OsString::from("ekb.json")], "a temporary file was left behind");
}
