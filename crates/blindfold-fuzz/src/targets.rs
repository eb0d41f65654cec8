//! The fuzz targets: one per parser of untrusted input, each with its seeds (valid inputs to mutate) and a check
//! of what the product does with what the parser accepts.
//!
//! A target returns `Err` for a property violation (an accepted input that later yields NaN, a file that does
//! not survive its own save and reload); a panic or an input slower than the limit is caught by the runner.

use crate::mutate::{self, Rng};
use blindfold_nnc::{Ekb, Knowledge, NncConfig, Pkb};
use fuzzy_artmap::{FuzzyArt, FuzzyArtmap, SimplifiedArtmap};

/// One fuzz target.
pub struct Target {
    /// Name on the command line.
    pub name: &'static str,
    /// What it parses.
    pub what: &'static str,
    /// Valid inputs to mutate.
    pub seeds: Vec<Vec<u8>>,
    /// Makes input `i` from the seeds.
    pub generate: fn(&mut Rng, &[Vec<u8>]) -> Vec<u8>,
    /// Parses the input and uses what it accepts.
    pub run: fn(&[u8]) -> Result<bool, String>,
}

/// The usual mix for text formats: 10 % random bytes, 30 % byte mutations, 60 % token mutations of a seed.
fn text_mix(rng: &mut Rng, seeds: &[Vec<u8>]) -> Vec<u8> {
    let seed = rng.pick(seeds).clone();
    match rng.below(10) {
        0 => {
            let n = rng.below(2 * seed.len().max(16));
            mutate::random_bytes(rng, n)
        }
        1..=3 => {
            let other = rng.pick(seeds).clone();
            mutate::mutate_bytes(rng, &seed, &other)
        }
        _ => mutate::mutate_tokens(rng, &seed),
    }
}

/// For binary records: random bytes of a seed's length (or near it), byte mutations, and seeds with a field set
/// to an extreme value.
fn binary_mix(rng: &mut Rng, seeds: &[Vec<u8>]) -> Vec<u8> {
    let seed = rng.pick(seeds).clone();
    match rng.below(4) {
        0 => {
            let n = (seed.len() + rng.below(9)).saturating_sub(4);
            mutate::random_bytes(rng, n)
        }
        1 => {
            let other = rng.pick(seeds).clone();
            mutate::mutate_bytes(rng, &seed, &other)
        }
        _ => {
            let mut v = seed;
            for _ in 0..1 + rng.below(3) {
                if v.len() < 4 {
                    break;
                }
                let at = rng.below(v.len() - 3);
                let word: [u8; 4] =
                    *rng.pick(&[[0xff; 4], [0; 4], [0x7f, 0xff, 0xff, 0xff], [0x80, 0, 0, 0], [0, 0, 0, 1]]);
                v[at..at + 4].copy_from_slice(&word);
            }
            v
        }
    }
}

fn check_finite(what: &str, v: f64) -> Result<(), String> {
    if v.is_finite() { Ok(()) } else { Err(format!("{what} is {v} for an accepted input")) }
}

/// Seeded probe patterns in [0, 1]^dim (the same for every input).
fn probes(dim: usize, n: usize) -> Vec<Vec<f64>> {
    let mut rng = Rng::new(0xB10D);
    (0..n).map(|_| (0..dim).map(|_| (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64).collect()).collect()
}

// --- RSI ---

fn rsi_seeds() -> Vec<Vec<u8>> {
    use blindfold_rsi::{Cartesian, ReplyWriter, RobotFrame, RobotFrameWriter};
    let mut seeds = Vec::new();
    let c = Cartesian::from_array([512.5, -20.25, 830.0, 179.9, -0.5, 90.0]);
    for frame in [
        RobotFrame { ipoc: 4_208_123, actual: Some(c), delay: Some(0), ..Default::default() },
        RobotFrame {
            ipoc: u64::MAX,
            actual: Some(c),
            setpoint: Some(c),
            axes_actual: Some([0.0, -90.0, 90.0, 0.0, 45.0, 0.0]),
            axes_setpoint: Some([0.0, -90.0, 90.0, 0.0, 45.0, 0.0]),
            delay: Some(7),
        },
    ] {
        seeds.push(RobotFrameWriter::new().write(&frame).expect("a frame writes").to_vec());
    }
    let korr = Cartesian::from_array([0.01, -0.02, 0.1, 0.0, 0.05, -0.1]);
    seeds.push(ReplyWriter::new().write("ImFree", &korr, 4_208_123).expect("a reply writes").to_vec());
    seeds
}

fn rsi_run(d: &[u8]) -> Result<bool, String> {
    let mut accepted = false;
    if blindfold_rsi::frame::check_robot_frame(d).is_ok() {
        if let Ok(f) = blindfold_rsi::RobotFrame::parse(d) {
            accepted = true;
            for c in [f.actual, f.setpoint].into_iter().flatten() {
                for v in c.to_array() {
                    check_finite("a robot frame's pose", v)?;
                }
            }
            for v in [f.axes_actual, f.axes_setpoint].into_iter().flatten().flatten() {
                check_finite("a robot frame's axis angle", v)?;
            }
        }
    } else {
        let _ = blindfold_rsi::RobotFrame::parse(d);
    }
    if let Ok(r) = blindfold_rsi::SensorReply::parse(d, "ImFree") {
        accepted = true;
        for v in r.correction.to_array() {
            check_finite("a reply's correction", v)?;
        }
    }
    Ok(accepted)
}

// --- Net F/T ---

fn rdt_seeds() -> Vec<Vec<u8>> {
    use blindfold_netft::{Command, Record, Request};
    let r = Record { rdt_sequence: 1, ft_sequence: 2, status: 0, counts: [1000, -2000, 300_000, -4, 5, 6] };
    let mut two = r.encode().to_vec();
    two.extend_from_slice(&Record { rdt_sequence: 2, ..r }.encode());
    vec![
        r.encode().to_vec(),
        two,
        Request { command: Command::StartRealtime, sample_count: 0 }.encode().to_vec(),
        Request { command: Command::Stop, sample_count: 1 }.encode().to_vec(),
    ]
}

fn rdt_run(d: &[u8]) -> Result<bool, String> {
    let cal = blindfold_netft::Calibration::from_reply(&blindfold_netft::frame::CalibReply {
        force_units: 2,
        torque_units: 3,
        counts_per_force: 1_000_000,
        counts_per_torque: 1_000_000,
        scale_factors: [1; 6],
    })
    .map_err(|e| format!("the reference calibration: {e}"))?;
    let accepted = blindfold_netft::Record::decode(d).is_ok() || blindfold_netft::Request::decode(d).is_ok();
    if let Ok(r) = blindfold_netft::Record::decode(d) {
        let w = cal.to_wrench(&r.counts);
        if let Some((c, v)) = w.first_non_finite() {
            return Err(format!("record counts {:?} give {c} = {v}", r.counts));
        }
    }
    if let Ok(records) = blindfold_netft::frame::records(d) {
        for r in records {
            let _ = cal.to_wrench(&r.counts);
        }
    }
    let _ = blindfold_netft::Request::decode(d);
    let _ = blindfold_netft::frame::decode_calib_request(d);
    Ok(accepted)
}

fn calibration_seeds() -> Vec<Vec<u8>> {
    use blindfold_netft::frame::CalibReply;
    vec![
        CalibReply {
            force_units: 2,
            torque_units: 3,
            counts_per_force: 1_000_000,
            counts_per_torque: 1_000_000,
            scale_factors: [1; 6],
        }
        .encode()
        .to_vec(),
        CalibReply {
            force_units: 1,
            torque_units: 1,
            counts_per_force: 1,
            counts_per_torque: u32::MAX,
            scale_factors: [u16::MAX; 6],
        }
        .encode()
        .to_vec(),
    ]
}

fn calibration_run(d: &[u8]) -> Result<bool, String> {
    let Ok(reply) = blindfold_netft::frame::CalibReply::decode(d) else { return Ok(false) };
    let Ok(cal) = blindfold_netft::Calibration::from_reply(&reply) else { return Ok(false) };
    check_finite("newtons per count", cal.n_per_count())?;
    check_finite("newton metres per count", cal.nm_per_count())?;
    for counts in [[i32::MAX; 6], [i32::MIN; 6], [0; 6]] {
        if let Some((c, v)) = cal.to_wrench(&counts).first_non_finite() {
            return Err(format!("calibration {reply:?} turns counts {counts:?} into {c} = {v}"));
        }
    }
    Ok(true)
}

// --- Knowledge: EKB, PKB ---

fn sample_knowledge() -> Knowledge {
    let pkb = Pkb::shipped().expect("the shipped PKB loads");
    let mut k = Knowledge::from_pkb(&pkb, NncConfig::default().network()).expect("PKB knowledge");
    for (i, p) in probes(6, 6).into_iter().enumerate() {
        let pattern: [f64; 6] = p.try_into().expect("6 values");
        let motion = blindfold_core::PrimitiveMotion::ALL[i];
        let prov = blindfold_core::record::Provenance::Learned {
            insertion: 1,
            geometry: blindfold_core::Geometry::Circular,
            step: i,
        };
        k.learn_sized(pattern, motion, 0.5, Some(i as i64), prov).expect("a pattern learns");
        k.record_recall(12, i % 2 == 0);
    }
    k
}

/// A schema-2 document, laid out as the EKB writes it (pretty JSON around the compact payload, the crc32 of the
/// payload's bytes as they stand), for a payload mutated after the checksum was taken. The payload is pasted in
/// verbatim, valid JSON or not, so that both the document parser and the payload's checks are reached.
fn seal_ekb(payload: &[u8]) -> Vec<u8> {
    let head = format!(
        "{{\n  \"format\": \"{}\",\n  \"schema_version\": {},\n  \"crc32\": \"{:08x}\",\n  \"payload\": ",
        blindfold_nnc::ekb::EKB_FORMAT,
        blindfold_nnc::ekb::EKB_SCHEMA_VERSION,
        crc32fast::hash(payload)
    );
    let mut out = head.into_bytes();
    out.extend_from_slice(payload);
    out.extend_from_slice(b"\n}\n");
    out
}

/// A schema-1 file (header line, then the payload), which is still read and migrated.
fn seal_ekb_v1(payload: &[u8]) -> Vec<u8> {
    let header = format!(
        "{{\"format\":\"{}\",\"schema_version\":1,\"payload_bytes\":{},\"crc32\":\"{:08x}\"}}\n",
        blindfold_nnc::ekb::EKB_FORMAT,
        payload.len(),
        crc32fast::hash(payload)
    );
    let mut out = header.into_bytes();
    out.extend_from_slice(payload);
    out
}

/// The payload of an EKB as written, and whether it is of schema 1; `None` for a file laid out otherwise.
fn ekb_payload(bytes: &[u8]) -> Option<(Vec<u8>, bool)> {
    let nl = bytes.iter().position(|&b| b == b'\n')?;
    if serde_json::from_slice::<serde_json::Value>(&bytes[..nl]).is_ok_and(|h| h.get("payload_bytes").is_some()) {
        return Some((bytes[nl + 1..].to_vec(), true));
    }
    // Schema 2: the payload is the document's last member, on one line, between `"payload": ` and `\n}\n`.
    let key = b"\"payload\": ";
    let at = bytes.windows(key.len()).position(|w| w == key)? + key.len();
    let payload = bytes[at..].strip_suffix(b"\n}\n")?;
    Some((payload.to_vec(), false))
}

fn ekb_seeds() -> Vec<Vec<u8>> {
    let cfg = NncConfig::default();
    let k = sample_knowledge();
    let empty = Knowledge::from_pkb(&Pkb::shipped().expect("PKB"), cfg.network()).expect("PKB");
    let run = blindfold_core::record::RunInfo {
        tool: "blindfold".into(),
        tool_version: "0.1.0".into(),
        command_line: vec!["blindfold".into(), "campaign".into(), "--ekb".into(), "e.json".into()],
        started_unix_s: Some(1.7e9),
        deterministic: false,
        pkb: Some("<embedded data/pkb.json>".into()),
        controller: serde_json::to_value(cfg.to_raw()).expect("a configuration serialises"),
        cell: serde_json::json!({ "kind": "sim", "sim_config_file": null }),
    };
    let v1 = serde_json::to_vec(&serde_json::json!({ "insertions_completed": 2, "knowledge": &k }))
        .expect("knowledge serialises");
    vec![Ekb::new(3, k, &cfg).with_run(Some(run)).to_bytes(), Ekb::new(0, empty, &cfg).to_bytes(), seal_ekb_v1(&v1)]
}

fn ekb_generate(rng: &mut Rng, seeds: &[Vec<u8>]) -> Vec<u8> {
    let seed = rng.pick(seeds);
    if rng.chance(25) {
        return text_mix(rng, seeds);
    }
    // Mutate the payload and seal it again: the checksum passes, the payload's checks are what is tested.
    let Some((payload, v1)) = ekb_payload(seed) else { return text_mix(rng, seeds) };
    let mutated = if rng.chance(80) {
        mutate::mutate_tokens(rng, &payload)
    } else {
        mutate::mutate_bytes(rng, &payload, &payload)
    };
    if v1 { seal_ekb_v1(&mutated) } else { seal_ekb(&mutated) }
}

fn use_knowledge(k: &mut Knowledge) -> Result<(), String> {
    for p in probes(6, 8) {
        let pattern: [f64; 6] = p.try_into().expect("6 values");
        let _ = k.predict(&pattern);
        for (motion, best) in k.rank(&pattern, |_, _| true).iter().enumerate() {
            if let Some((t, _)) = best {
                check_finite(&format!("the choice value of motion {motion}"), *t)?;
            }
        }
        for c in 0..k.categories().min(64) {
            check_finite("a category's step fraction", k.step_fraction(c))?;
        }
    }
    let prov = blindfold_core::record::Provenance::Learned {
        insertion: 1,
        geometry: blindfold_core::Geometry::Square,
        step: 0,
    };
    let _ = k.learn([0.5, 0.4, 0.7, 0.5, 0.5, 0.5], blindfold_core::PrimitiveMotion::XPlus, prov);
    Ok(())
}

fn ekb_run(d: &[u8]) -> Result<bool, String> {
    let path = std::path::Path::new("fuzz.ekb");
    let Ok(ekb) = Ekb::from_bytes(d, path) else { return Ok(false) };
    let bytes = ekb.to_bytes();
    let again = Ekb::from_bytes(&bytes, path).map_err(|e| format!("a loaded EKB does not load after its save: {e}"))?;
    if again.to_bytes() != bytes {
        return Err("a loaded EKB changes on a second save".into());
    }
    // What a campaign does first with a loaded EKB: compare its parameters with the configuration's.
    let cfg = NncConfig::default();
    for d in ekb.differences(&cfg) {
        check_finite(d.key, d.ekb)?;
    }
    let _ = ekb.check_config(&cfg, path);
    let mut k = ekb.knowledge;
    use_knowledge(&mut k)?;
    Ok(true)
}

fn pkb_seeds() -> Vec<Vec<u8>> {
    vec![blindfold_nnc::knowledge::SHIPPED_PKB_JSON.as_bytes().to_vec()]
}

fn pkb_run(d: &[u8]) -> Result<bool, String> {
    let Ok(text) = std::str::from_utf8(d) else { return Ok(false) };
    let Ok(pkb) = Pkb::from_json(text, "fuzz") else { return Ok(false) };
    let cfg = NncConfig::default();
    let _ = pkb.check_scaling(cfg.sensor(), "fuzz");
    let Ok(mut k) = Knowledge::from_pkb(&pkb, cfg.network()) else { return Ok(false) };
    Pkb::from_json(&pkb.to_json(), "again").map_err(|e| format!("an accepted PKB does not reload: {e}"))?;
    use_knowledge(&mut k)?;
    Ok(true)
}

// --- Models ---

fn model_seeds() -> Vec<Vec<u8>> {
    use fuzzy_artmap::{Epochs, FuzzyArtParams, FuzzyArtmapParams, SimplifiedArtmapParams, datasets};
    let d = datasets::circle_in_square(40, 3);
    let mut s = SimplifiedArtmap::new(SimplifiedArtmapParams::default().check().expect("defaults"), 2).expect("net");
    s.train_batch(&d.inputs, &d.labels, Epochs::Fixed(1)).expect("trains");
    let art = |rho| FuzzyArtParams { rho, ..Default::default() };
    let fp = FuzzyArtmapParams {
        art_a: art(0.2),
        art_b: art(0.9),
        rho_ab: 0.7,
        match_tracking: fuzzy_artmap::MatchTracking::default(),
        overflow: fuzzy_artmap::OverflowPolicy::default(),
    };
    let mut f = FuzzyArtmap::new(fp.check().expect("valid"), 2, 1).expect("net");
    for (x, &y) in d.inputs.iter().zip(&d.labels) {
        f.train_one(x, &[y as f64]).expect("trains");
    }
    let mut a =
        FuzzyArt::new(FuzzyArtParams { rho: 0.7, ..Default::default() }.check().expect("valid"), 2).expect("art");
    for x in &d.inputs {
        a.train_one(x).expect("trains");
    }
    vec![s.to_json_string().into_bytes(), f.to_json_string().into_bytes(), a.to_json_string().into_bytes()]
}

fn model_run(d: &[u8]) -> Result<bool, String> {
    let Ok(text) = std::str::from_utf8(d) else { return Ok(false) };
    let mut accepted = false;
    if let Ok(net) = SimplifiedArtmap::from_json_str(text) {
        accepted = true;
        if net.dim() <= 64 {
            for p in probes(net.dim(), 4) {
                if let Ok(l) = net.predict(&p) {
                    check_finite("a simplified ARTMAP's choice value", l.choice)?;
                }
            }
        }
        SimplifiedArtmap::from_json_str(&net.to_json_string()).map_err(|e| format!("a model does not reload: {e}"))?;
    }
    if let Ok(net) = FuzzyArtmap::from_json_str(text) {
        accepted = true;
        if net.art_a().dim() <= 64 {
            for p in probes(net.art_a().dim(), 4) {
                if let Ok(c) = net.predict_category(&p) {
                    check_finite("a Fuzzy ARTMAP's choice value", c.choice)?;
                }
            }
        }
        FuzzyArtmap::from_json_str(&net.to_json_string()).map_err(|e| format!("a model does not reload: {e}"))?;
    }
    if let Ok(art) = FuzzyArt::from_json_str(text) {
        accepted = true;
        if art.dim() <= 64 {
            for p in probes(art.dim(), 4) {
                if let Ok(c) = art.choose(&p) {
                    check_finite("a Fuzzy ART choice value", c.choice)?;
                }
            }
        }
    }
    Ok(accepted)
}

// --- Configurations ---

fn nnc_toml_seeds() -> Vec<Vec<u8>> {
    vec![
        include_str!("../../../configs/default.toml").as_bytes().to_vec(),
        include_str!("../../../configs/paper.toml").as_bytes().to_vec(),
    ]
}

fn nnc_toml_run(d: &[u8]) -> Result<bool, String> {
    let Ok(text) = std::str::from_utf8(d) else { return Ok(false) };
    let Ok(cfg) = NncConfig::from_toml_str(text) else { return Ok(false) };
    let pkb = Pkb::shipped().map_err(|e| e.to_string())?;
    if pkb.check_scaling(cfg.sensor(), "shipped").is_ok()
        && let Ok(mut k) = Knowledge::from_pkb(&pkb, cfg.network())
    {
        use_knowledge(&mut k)?;
    }
    let _ = blindfold_nnc::Controller::new(cfg);
    Ok(true)
}

fn sim_toml_seeds() -> Vec<Vec<u8>> {
    let c = blindfold_sim::SimConfig::default();
    vec![toml::to_string(&c).expect("the default serialises").into_bytes(), b"[contact]\nfriction = 0.1\n".to_vec()]
}

fn sim_toml_run(d: &[u8]) -> Result<bool, String> {
    let Ok(text) = std::str::from_utf8(d) else { return Ok(false) };
    let Ok(cfg) = toml::from_str::<blindfold_sim::SimConfig>(text) else { return Ok(false) };
    if cfg.check().is_err() {
        return Ok(false);
    }
    // Building the cell from an accepted configuration takes over 100 ms even for the default one (the contact
    // model's tables), so it is not done per input: the sizes `check` bounds are tested in blindfold-sim.
    let _ = cfg.steps_to_target(0.5e-3);
    Ok(true)
}

// --- Records ---

fn campaign_seeds() -> Vec<Vec<u8>> {
    let mut small = blindfold_report::sample::sample_campaign();
    small.insertions.truncate(1);
    for i in &mut small.insertions {
        i.trace.truncate(6);
    }
    vec![serde_json::to_vec_pretty(&small).expect("a record serialises")]
}

fn campaign_run(d: &[u8]) -> Result<bool, String> {
    use blindfold_report::{Figure, ImageFormat, render_figure};
    let Ok(text) = std::str::from_utf8(d) else { return Ok(false) };
    let Ok(record) = blindfold_report::parse_campaign(text, "fuzz") else { return Ok(false) };
    // Through rendering: every figure of a small record (the seeds hold one insertion), as SVG.
    for figure in Figure::all(&record).into_iter().take(6) {
        let _ = render_figure(&record, figure, ImageFormat::Svg);
    }
    Ok(true)
}

/// Study records have no reader in the product (a study writes its record and draws its curves from memory):
/// what is fuzzed is the drawing, from a text form of the curves, `name x y lo hi` a line, mutated like text.
fn study_seeds() -> Vec<Vec<u8>> {
    vec![
        b"pkb s 0 0.9 0.8 0.95\npkb s 10 0.9 0.8 0.95\npkb a 0 5 4 6\ndefault s 0 0.9 0.7 1\ndefault s 5 0.95 0.9 1\ndefault a 5 3.5 3 4\n"
            .to_vec(),
    ]
}

fn study_run(d: &[u8]) -> Result<bool, String> {
    use blindfold_report::{BandPoint, StudyCurve};
    let Ok(text) = std::str::from_utf8(d) else { return Ok(false) };
    let mut curves: Vec<StudyCurve> = Vec::new();
    for line in text.lines().take(200) {
        let f: Vec<&str> = line.split_whitespace().collect();
        let [name, kind, x, y, lo, hi] = f[..] else { return Ok(false) };
        let n = |s: &str| s.parse::<f64>().ok();
        let (Some(x), Some(y), Some(lo), Some(hi)) = (n(x), n(y), n(lo), n(hi)) else { return Ok(false) };
        let p = BandPoint { x, y, lo, hi };
        let i = match curves.iter().position(|c| c.name == name) {
            Some(i) => i,
            None => {
                curves.push(StudyCurve { name: name.to_string(), success: Vec::new(), alignment: Vec::new() });
                curves.len() - 1
            }
        };
        match kind {
            "s" => curves[i].success.push(p),
            "a" => curves[i].alignment.push(p),
            _ => return Ok(false),
        }
    }
    Ok(blindfold_report::study_curves_svg(&curves, "fuzz").is_ok())
}

// --- CSV ---

fn csv_seeds() -> Vec<Vec<u8>> {
    vec![
        b"x,y,label\n0.1,0.2,0\n0.9,0.8,1\n0.15,0.25,0\n".to_vec(),
        b"a,b,c\n0.5,0.5,0.5\n1,0,1\n".to_vec(),
        b"\"x\",\"y\",label\n\"0.1\",0.2,3\n".to_vec(),
    ]
}

fn csv_run(d: &[u8]) -> Result<bool, String> {
    use fuzzy_artmap::table::read_table;
    let _ = read_table(d, "fuzz.csv", Some(2), false);
    let _ = read_table(d, "fuzz.csv", Some(2), true);
    let Ok(t) = read_table(d, "fuzz.csv", None, false) else { return Ok(false) };
    let Some(labels) = t.labels else { return Err("a training table without labels".into()) };
    let Some(dim) = t.inputs.first().map(Vec::len) else { return Ok(false) };
    if t.inputs.len() > 2_000 || dim == 0 {
        return Ok(false);
    }
    let params = fuzzy_artmap::SimplifiedArtmapParams::default().check().map_err(|e| e.to_string())?;
    let mut net = SimplifiedArtmap::new(params, dim).map_err(|e| e.to_string())?;
    if net.train_batch(&t.inputs, &labels, fuzzy_artmap::Epochs::Fixed(1)).is_ok() {
        for x in &t.inputs {
            if let Ok(p) = net.predict(x) {
                check_finite("a prediction's choice value", p.choice)?;
            }
        }
    }
    Ok(true)
}

/// Every target, in the order they run.
pub fn all() -> Vec<Target> {
    vec![
        Target {
            name: "rsi",
            what: "KUKA RSI robot frames and sensor replies (XML)",
            seeds: rsi_seeds(),
            generate: text_mix,
            run: rsi_run,
        },
        Target {
            name: "rdt",
            what: "Net F/T RDT records and requests",
            seeds: rdt_seeds(),
            generate: binary_mix,
            run: rdt_run,
        },
        Target {
            name: "calibration",
            what: "the Net F/T calibration response",
            seeds: calibration_seeds(),
            generate: binary_mix,
            run: calibration_run,
        },
        Target {
            name: "ekb",
            what: "EKB files (schema 2 documents and schema 1 files: checksum, payload, parameters)",
            seeds: ekb_seeds(),
            generate: ekb_generate,
            run: ekb_run,
        },
        Target { name: "pkb", what: "PKB files", seeds: pkb_seeds(), generate: text_mix, run: pkb_run },
        Target {
            name: "model",
            what: "Fuzzy ART / ARTMAP model JSON",
            seeds: model_seeds(),
            generate: text_mix,
            run: model_run,
        },
        Target {
            name: "nnc-toml",
            what: "the controller configuration (TOML)",
            seeds: nnc_toml_seeds(),
            generate: text_mix,
            run: nnc_toml_run,
        },
        Target {
            name: "sim-toml",
            what: "the simulator configuration (TOML)",
            seeds: sim_toml_seeds(),
            generate: text_mix,
            run: sim_toml_run,
        },
        Target {
            name: "campaign",
            what: "campaign records, through the report's figures",
            seeds: campaign_seeds(),
            generate: text_mix,
            run: campaign_run,
        },
        Target {
            name: "study",
            what: "study records, through the table and CSV",
            seeds: study_seeds(),
            generate: text_mix,
            run: study_run,
        },
        Target {
            name: "csv",
            what: "CSV data of `artmap fit` and `predict`",
            seeds: csv_seeds(),
            generate: text_mix,
            run: csv_run,
        },
    ]
}
