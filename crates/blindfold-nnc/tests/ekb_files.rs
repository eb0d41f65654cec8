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
    Ekb::new(1, k, &cfg)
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
    corrupt_and_check(
        |b| b.truncate(b.len() - 10),
        |e| {
            assert!(matches!(e, EkbError::NotAnEkb { .. }), "{e}");
            assert!(e.to_string().contains("truncated"), "{e}");
        },
    );
}

#[test]
fn flipped_byte_is_a_checksum_error() {
    corrupt_and_check(
        |b| {
            // A digit of a number inside the payload: the document still parses, only the checksum can tell.
            let i = (0..b.len() - 20).rev().find(|&i| b[i].is_ascii_digit()).unwrap();
            b[i] = if b[i] == b'1' { b'2' } else { b'1' };
        },
        |e| assert!(matches!(e, EkbError::Checksum { .. }), "{e}"),
    );
}

#[test]
fn wrong_schema_version_is_reported() {
    corrupt_and_check(
        |b| {
            let s =
                String::from_utf8(b.clone()).unwrap().replacen("\"schema_version\": 2", "\"schema_version\": 99", 1);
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

/// Regression: the EKB named `.json` was a header line plus a payload line, which `json.load` and
/// `serde_json` reject ("trailing characters at line 2"). It is one document now.
#[test]
fn an_ekb_is_one_json_document_with_its_schema_checksum_and_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ekb.json");
    ekb(2).save(&path).unwrap();
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).expect("one JSON document");
    assert_eq!(v["format"], "blindfold-ekb");
    assert_eq!(v["schema_version"], 2);
    assert!(v["crc32"].as_str().is_some_and(|c| c.len() == 8), "{}", v["crc32"]);
    let p = &v["payload"];
    assert_eq!(p["insertions_completed"], 1);
    assert_eq!(p["parameters"]["network"]["rho_a_bar"], 0.999);
    assert_eq!(p["parameters"]["network"]["rho_b"], 0.9);
    let force = p["parameters"]["scaling"]["force_range_n"].as_f64().unwrap();
    assert!((force - 66.723).abs() < 1e-3, "{force}");
    assert_eq!(p["knowledge"]["learned"].as_array().unwrap().len(), 2);
}

fn cfg(toml: &str) -> NncConfig {
    NncConfig::from_toml_str(toml).unwrap()
}

/// Regression: `insert --ekb ekb.json --config rho.toml` kept the EKB's network parameters without
/// a word (rho_a_bar stayed 0.2). A configuration that disagrees with a loaded EKB is refused, with
/// the way on.
#[test]
fn a_configuration_with_other_network_parameters_is_refused_with_the_way_on() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ekb.json");
    ekb(2).save(&path).unwrap();
    let other = cfg("[network]\nrho_a_bar = 0.2\n");
    let err = Ekb::load_for(&path, &other).unwrap_err();
    match &err {
        EkbError::ParameterMismatch { differences, .. } => {
            assert_eq!(differences.len(), 1, "{differences:?}");
            assert_eq!(differences[0].key, "network.rho_a_bar");
            assert_eq!((differences[0].ekb, differences[0].config), (0.999, 0.2));
        }
        e => panic!("expected a parameter mismatch, got {e}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("ekb retrain"), "{msg}");
    assert!(msg.contains("network.rho_a_bar = 0.999"), "the EKB's own value: {msg}");
    // The same parameters load.
    assert!(Ekb::load_for(&path, &NncConfig::default()).unwrap().is_some());
    // Another scaling is refused too.
    let err = Ekb::load_for(&path, &cfg("[sensor]\nforce_range_n = 100.0\n")).unwrap_err();
    assert!(err.to_string().contains("sensor.force_range_n"), "{err}");
    // A parameter that changes nothing the knowledge was built with is not a reason to refuse.
    assert!(Ekb::load_for(&path, &cfg("[insertion]\nstep_budget = 400\n")).unwrap().is_some());
}

#[test]
fn retraining_carries_the_pairs_over_to_the_new_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ekb.json");
    let old = ekb(3);
    let other = cfg("[network]\nrho_a_bar = 0.2\n[sensor]\nforce_range_n = 100.0\n");
    let new = old.retrained(&other, &path).unwrap();
    assert!(new.differences(&other).is_empty(), "{:?}", new.differences(&other));
    assert_eq!(new.parameters().network.rho_a_bar, 0.2);
    assert_eq!(new.knowledge.learned().len(), 3);
    // Patterns are re-scaled to the new force range: 0.5 + (p - 0.5) * 66.72 / 100.
    let (p_old, p_new) = (old.knowledge.learned()[1].pattern, new.knowledge.learned()[1].pattern);
    let ratio = NncConfig::default().sensor().force_range_n() / 100.0;
    assert!((p_new[0] - (0.5 + (p_old[0] - 0.5) * ratio)).abs() < 1e-12);
    assert_eq!(p_new[3], p_old[3], "moments keep their (unchanged) range");
    // Every pair, the PKB's with their moments included: forces re-scaled, moments as they were.
    let mut moments_seen = 0;
    for (o, n) in old
        .knowledge
        .pkb()
        .iter()
        .chain(old.knowledge.learned())
        .zip(new.knowledge.pkb().iter().chain(new.knowledge.learned()))
    {
        for i in 0..3 {
            assert!((n.pattern[i] - (0.5 + (o.pattern[i] - 0.5) * ratio)).abs() < 1e-12, "{:?} -> {:?}", o, n);
        }
        assert_eq!(n.pattern[3..], o.pattern[3..], "{o:?} -> {n:?}");
        moments_seen += o.pattern[3..].iter().filter(|&&m| m != 0.5).count();
    }
    assert!(moments_seen > 0, "some pair carries a moment");
    new.save(&path).unwrap();
    assert!(Ekb::load_for(&path, &other).unwrap().is_some());
    // A tool point elsewhere cannot be carried over from patterns alone.
    let err = old.retrained(&cfg("[sensor]\ntool_length_m = 0.2\n"), &path).unwrap_err();
    assert!(matches!(err, EkbError::Retrain { .. }), "{err}");
}

/// The schema-1 layout (a header line, then the payload) as the previous version wrote it.
fn v1_bytes(e: &Ekb) -> Vec<u8> {
    #[derive(serde::Serialize)]
    struct V1<'a> {
        insertions_completed: usize,
        knowledge: &'a Knowledge,
    }
    let payload =
        serde_json::to_vec(&V1 { insertions_completed: e.insertions_completed, knowledge: &e.knowledge }).unwrap();
    let mut out = format!(
        "{{\"format\":\"blindfold-ekb\",\"schema_version\":1,\"payload_bytes\":{},\"crc32\":\"{:08x}\"}}\n",
        payload.len(),
        crc32fast::hash(&payload)
    )
    .into_bytes();
    out.extend_from_slice(&payload);
    out
}

#[test]
fn a_schema_1_file_is_migrated_on_read_and_its_network_still_checked() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("old.json");
    let e = ekb(2);
    std::fs::write(&path, v1_bytes(&e)).unwrap();
    let back = Ekb::load(&path).unwrap();
    assert_eq!(back.knowledge.learned(), e.knowledge.learned());
    assert_eq!(back.scaling, None, "schema 1 did not record its scaling");
    assert_eq!(back.parameters().network, e.parameters().network, "read from the stored network");
    assert!(back.check_config(&NncConfig::default(), &path).is_ok());
    assert!(back.check_config(&cfg("[network]\nrho_b = 0.8\n"), &path).is_err());
    // A truncated schema-1 file is still reported as such.
    let mut bytes = v1_bytes(&e);
    bytes.truncate(bytes.len() - 5);
    std::fs::write(&path, &bytes).unwrap();
    assert!(matches!(Ekb::load(&path), Err(EkbError::Truncated { .. })));
}

/// The EKB and the configuration agree to a relative 1e-9 (the same decimal read twice), and no further: the
/// tolerance scales with the value.
#[test]
fn parameters_agree_to_a_relative_tolerance_of_1e_9() {
    let base = cfg("[network]\nrho_b = 0.5\n");
    let e = Ekb::new(0, Knowledge::from_pkb(&Pkb::shipped().unwrap(), base.network()).unwrap(), &base);
    assert!(e.differences(&base).is_empty());
    // 0.5 * (1 + 2e-10): the same number.
    assert!(e.differences(&cfg("[network]\nrho_b = 0.5000000001\n")).is_empty());
    // 0.5 * (1 + 2e-9): another.
    let d = e.differences(&cfg("[network]\nrho_b = 0.500000001\n"));
    assert_eq!(d.len(), 1, "{d:?}");
    assert_eq!((d[0].key, d[0].ekb, d[0].config), ("network.rho_b", 0.5, 0.500000001));
}

/// Only a missing file means "no EKB yet": a path that cannot be looked at is an error, not a fresh start from
/// the PKB that would later overwrite it.
#[test]
fn a_path_that_cannot_be_read_is_an_error_not_a_missing_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("plain-file");
    std::fs::write(&file, b"not a directory").unwrap();
    let under_a_file = file.join("ekb.json");
    match Ekb::load_if_exists(&under_a_file) {
        Err(EkbError::Io { path, .. }) => assert_eq!(path, under_a_file),
        other => panic!("expected an I/O error, got {other:?}"),
    }
    assert!(Ekb::load_if_exists(&dir.path().join("absent.json")).unwrap().is_none());
}
