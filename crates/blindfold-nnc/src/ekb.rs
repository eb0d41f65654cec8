//! The enhanced knowledge base on disk: saved as a campaign's insertions finish, atomically, with a schema
//! version and a checksum; loaded at start; never overwritten when corrupt; refused when the
//! configuration would use it with other parameters than it was built with.
//!
//! # Format (schema 2)
//! One JSON document, so that any JSON reader (`serde_json`, Python's `json.load`, `jq`) opens it:
//! ```text
//! {
//!   "format": "blindfold-ekb",
//!   "schema_version": 2,
//!   "crc32": "89abcdef",
//!   "payload": {"insertions_completed":3,"parameters":{...},"written_by":{...},"knowledge":{...}}
//! }
//! ```
//! `crc32` (IEEE) is of the payload's bytes exactly as they stand in the file (the payload is
//! written compact on one line and read back verbatim), so corruption is detected before the
//! payload is trusted. The payload holds the parameters the knowledge was built with (the sensor
//! scaling its patterns were made with and the Fuzzy ARTMAP parameters of its network), what
//! wrote it last (tool, version, command line, configurations), and the knowledge: the
//! pattern-motion pairs with their provenance *and* the trained network (see [`Knowledge`]).
//!
//! # Why the parameters are checked
//! The network in the file was trained with its own vigilances; a pattern is only meaningful under
//! the scaling it was made with. Running it under a `--config` with other values would silently
//! mix the two (the network keeps its `rho_a_bar` whatever the file says), so
//! [`Ekb::check_config`] refuses, naming each difference and the two ways on: re-learn the pairs
//! under the new parameters (`blindfold ekb retrain`, [`Ekb::retrained`]) or run with the EKB's
//! own.
//!
//! # Schema 1
//! Files of schema 1 (a header line, then the payload line) still load: they are migrated on read
//! (their network parameters are read from the stored network; their scaling was not recorded and
//! is not checked) and written as schema 2 on the next save.
//!
//! # Atomic save
//! Write a temporary file in the same directory, `fsync` it, `rename` it over the target, `fsync`
//! the directory. A crash at any point leaves either the old file or the new one, never a mix;
//! killing a campaign loses at most the insertion in progress.

use crate::config::{NetworkConfig, NncConfig};
use crate::knowledge::{Knowledge, KnowledgeError};
use blindfold_core::record::{PatternRecord, RunInfo};
use serde::{Deserialize, Serialize};
use serde_json::value::RawValue;
use std::path::{Path, PathBuf};

/// Schema version of EKB files written now.
pub const EKB_SCHEMA_VERSION: u32 = 2;
/// The `format` field of EKB files.
pub const EKB_FORMAT: &str = "blindfold-ekb";

/// A rejected or unreadable EKB file. The file is left untouched.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EkbError {
    /// I/O error.
    #[error("EKB {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// Not an EKB file (not JSON, no `format`, wrong format, a cut-off document).
    #[error("EKB {path} is not a Blindfold EKB file: {reason}")]
    NotAnEkb {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// Written by an incompatible version.
    #[error("EKB {path} has schema version {found}; this program reads versions 1 and {supported}")]
    UnsupportedSchema {
        /// The file.
        path: PathBuf,
        /// Its version.
        found: u32,
        /// Ours.
        supported: u32,
    },
    /// A schema-1 payload is shorter (or longer) than its header says.
    #[error("EKB {path} is truncated or padded: payload has {found} bytes, header says {expected}")]
    Truncated {
        /// The file.
        path: PathBuf,
        /// From the header.
        expected: usize,
        /// Found.
        found: usize,
    },
    /// The payload's checksum does not match.
    #[error("EKB {path} is corrupt: payload crc32 is {found:08x}, the file says {expected:08x}")]
    Checksum {
        /// The file.
        path: PathBuf,
        /// From the file.
        expected: u32,
        /// Computed.
        found: u32,
    },
    /// The payload passed the checksum but does not parse (written by a buggy program).
    #[error("EKB {path}: payload does not parse: {reason}")]
    Payload {
        /// The file.
        path: PathBuf,
        /// Parser message.
        reason: String,
    },
    /// The configuration's network or scaling parameters differ from the EKB's.
    #[error("{}", mismatch_message(path, differences))]
    ParameterMismatch {
        /// The file.
        path: PathBuf,
        /// Every parameter that differs.
        differences: Vec<ParameterDifference>,
    },
    /// The pairs cannot be re-learned under the new parameters.
    #[error("EKB {path}: cannot re-learn its pairs under the new parameters: {reason}")]
    Retrain {
        /// The file.
        path: PathBuf,
        /// Why not.
        reason: String,
    },
    /// Rebuilding the network failed.
    #[error("EKB {path}: rebuilding the network")]
    Knowledge {
        /// The file.
        path: PathBuf,
        /// The network's error.
        source: KnowledgeError,
    },
}

/// One parameter an EKB and a configuration disagree on.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterDifference {
    /// The configuration key, e.g. `network.rho_a_bar` or `sensor.force_range_n`.
    pub key: &'static str,
    /// The EKB's value.
    pub ekb: f64,
    /// The configuration's value.
    pub config: f64,
}

fn mismatch_message(path: &Path, differences: &[ParameterDifference]) -> String {
    let list: Vec<String> = differences
        .iter()
        .map(|d| format!("{} is {} in the EKB, {} in the configuration", d.key, d.ekb, d.config))
        .collect();
    let own: Vec<String> = differences.iter().map(|d| format!("{} = {}", d.key, d.ekb)).collect();
    format!(
        "EKB {p} was built with other parameters than the configuration's ({}). Its network and patterns only mean \
         what they did under its own parameters, so it is not used. To carry on: re-learn its pairs under the \
         configuration's parameters with `blindfold ekb retrain {p} --config FILE -o NEW.json` and use NEW.json; or \
         run with the EKB's own parameters (set {} in the --config file, or leave --config out if those are the \
         defaults)",
        list.join("; "),
        own.join(", "),
        p = path.display(),
    )
}

/// The sensor scaling an EKB's patterns were made with (see [`crate::pattern`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EkbScaling {
    /// Force range ±R, N.
    pub force_range_n: f64,
    /// Torque range ±R, N m.
    pub torque_range_nm: f64,
    /// Sensor-to-TCP distance the moments were re-expressed with, m.
    pub tool_length_m: f64,
}

impl EkbScaling {
    /// The scaling `cfg` uses.
    pub fn of(cfg: &NncConfig) -> Self {
        let s = cfg.sensor();
        EkbScaling {
            force_range_n: s.force_range_n(),
            torque_range_nm: s.torque_range_nm(),
            tool_length_m: s.tool_length_m(),
        }
    }
}

/// The network parameters as stored in an EKB (the `[network]` keys).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EkbNetwork {
    /// Baseline ARTa vigilance.
    pub rho_a_bar: f64,
    /// Map-field vigilance.
    pub rho_map: f64,
    /// ARTb vigilance.
    pub rho_b: f64,
    /// Learning rate.
    pub beta: f64,
    /// Choice parameter.
    pub alpha: f64,
    /// MT+ epsilon.
    pub match_tracking_epsilon: f64,
}

impl From<NetworkConfig> for EkbNetwork {
    fn from(n: NetworkConfig) -> Self {
        EkbNetwork {
            rho_a_bar: n.rho_a_bar,
            rho_map: n.rho_map,
            rho_b: n.rho_b,
            beta: n.beta,
            alpha: n.alpha,
            match_tracking_epsilon: n.match_tracking_epsilon,
        }
    }
}

/// What an EKB was built with.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EkbParameters {
    /// The scaling of its patterns; `None` for a migrated schema-1 file, which did not record it.
    pub scaling: Option<EkbScaling>,
    /// Its network's parameters.
    pub network: EkbNetwork,
}

/// The enhanced knowledge base.
#[derive(Debug, Clone)]
pub struct Ekb {
    /// Insertions completed with this knowledge base (across campaigns).
    pub insertions_completed: usize,
    /// The knowledge.
    pub knowledge: Knowledge,
    /// The scaling its patterns were made with (`None`: not known, a migrated schema-1 file).
    pub scaling: Option<EkbScaling>,
    /// What wrote it last: tool, version, command line, configurations.
    pub written_by: Option<RunInfo>,
}

/// The payload as written: the parameters are taken from the network and the scaling at save time.
#[derive(Serialize)]
struct PayloadOut<'a> {
    insertions_completed: usize,
    parameters: EkbParameters,
    #[serde(skip_serializing_if = "Option::is_none")]
    written_by: Option<&'a RunInfo>,
    knowledge: &'a Knowledge,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PayloadIn {
    insertions_completed: usize,
    parameters: EkbParameters,
    #[serde(default)]
    written_by: Option<RunInfo>,
    knowledge: Knowledge,
}

#[derive(Serialize)]
struct DocumentOut<'a> {
    format: &'static str,
    schema_version: u32,
    crc32: String,
    payload: &'a RawValue,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DocumentIn {
    // Checked by the probe; here only so that the strict parse accepts them.
    #[serde(rename = "format")]
    _format: serde::de::IgnoredAny,
    #[serde(rename = "schema_version")]
    _schema_version: serde::de::IgnoredAny,
    crc32: String,
    payload: Box<RawValue>,
}

/// Just enough of a document to tell what it is before the strict parse.
#[derive(Deserialize)]
struct Probe {
    format: Option<String>,
    schema_version: Option<u32>,
}

/// The schema-1 header line.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HeaderV1 {
    format: String,
    schema_version: u32,
    payload_bytes: usize,
    crc32: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PayloadV1 {
    insertions_completed: usize,
    knowledge: Knowledge,
}

impl Ekb {
    /// An EKB of `knowledge` built under `cfg`'s scaling, after `insertions_completed` insertions.
    pub fn new(insertions_completed: usize, knowledge: Knowledge, cfg: &NncConfig) -> Self {
        Ekb { insertions_completed, knowledge, scaling: Some(EkbScaling::of(cfg)), written_by: None }
    }

    /// The same, recording what wrote it.
    pub fn with_run(mut self, run: Option<RunInfo>) -> Self {
        self.written_by = run;
        self
    }

    /// The parameters it was built with: its scaling and its network's own parameters.
    pub fn parameters(&self) -> EkbParameters {
        EkbParameters { scaling: self.scaling, network: self.knowledge.net().parameters().into() }
    }

    /// Encodes the document (see the module docs).
    pub fn to_bytes(&self) -> Vec<u8> {
        let payload = PayloadOut {
            insertions_completed: self.insertions_completed,
            parameters: self.parameters(),
            written_by: self.written_by.as_ref(),
            knowledge: &self.knowledge,
        };
        let payload = serde_json::to_string(&payload).expect("an EKB serialises");
        let crc32 = format!("{:08x}", crc32fast::hash(payload.as_bytes()));
        let payload = RawValue::from_string(payload).expect("serde_json wrote valid JSON");
        let doc = DocumentOut { format: EKB_FORMAT, schema_version: EKB_SCHEMA_VERSION, crc32, payload: &payload };
        let mut out = serde_json::to_vec_pretty(&doc).expect("a document serialises");
        out.push(b'\n');
        out
    }

    /// Decodes and verifies a document, or migrates a schema-1 file (`path` is only used in errors).
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self, EkbError> {
        let p = || path.to_path_buf();
        // Schema 1: a JSON header line with `payload_bytes`, then the payload.
        if let Some(nl) = bytes.iter().position(|&b| b == b'\n')
            && let Ok(header) = serde_json::from_slice::<HeaderV1>(&bytes[..nl])
        {
            return Self::from_v1(&header, &bytes[nl + 1..], path);
        }
        let probe: Probe = serde_json::from_slice(bytes).map_err(|e| EkbError::NotAnEkb {
            path: p(),
            reason: if e.is_eof() {
                "the file ends early (truncated or empty)".into()
            } else {
                format!("not a JSON document: {e}")
            },
        })?;
        match probe.format.as_deref() {
            Some(EKB_FORMAT) => {}
            Some(other) => {
                return Err(EkbError::NotAnEkb {
                    path: p(),
                    reason: format!("format `{other}`, expected `{EKB_FORMAT}`"),
                });
            }
            None => return Err(EkbError::NotAnEkb { path: p(), reason: "no `format` field".into() }),
        }
        match probe.schema_version {
            Some(EKB_SCHEMA_VERSION) => {}
            Some(found) => return Err(EkbError::UnsupportedSchema { path: p(), found, supported: EKB_SCHEMA_VERSION }),
            None => return Err(EkbError::NotAnEkb { path: p(), reason: "no `schema_version` field".into() }),
        }
        let doc: DocumentIn = serde_json::from_slice(bytes)
            .map_err(|e| EkbError::NotAnEkb { path: p(), reason: format!("bad document: {e}") })?;
        let expected = u32::from_str_radix(&doc.crc32, 16)
            .map_err(|_| EkbError::NotAnEkb { path: p(), reason: format!("bad crc32 field `{}`", doc.crc32) })?;
        let found = crc32fast::hash(doc.payload.get().as_bytes());
        if found != expected {
            return Err(EkbError::Checksum { path: p(), expected, found });
        }
        let payload: PayloadIn = serde_json::from_str(doc.payload.get())
            .map_err(|e| EkbError::Payload { path: p(), reason: e.to_string() })?;
        let ekb = Ekb {
            insertions_completed: payload.insertions_completed,
            knowledge: payload.knowledge,
            scaling: payload.parameters.scaling,
            written_by: payload.written_by,
        };
        if ekb.parameters().network != payload.parameters.network {
            return Err(EkbError::Payload {
                path: p(),
                reason: "the recorded network parameters are not those of the stored network".into(),
            });
        }
        Ok(ekb)
    }

    fn from_v1(header: &HeaderV1, payload: &[u8], path: &Path) -> Result<Self, EkbError> {
        let p = || path.to_path_buf();
        if header.format != EKB_FORMAT {
            return Err(EkbError::NotAnEkb { path: p(), reason: format!("format `{}`", header.format) });
        }
        if header.schema_version != 1 {
            return Err(EkbError::UnsupportedSchema {
                path: p(),
                found: header.schema_version,
                supported: EKB_SCHEMA_VERSION,
            });
        }
        if payload.len() != header.payload_bytes {
            return Err(EkbError::Truncated { path: p(), expected: header.payload_bytes, found: payload.len() });
        }
        let expected = u32::from_str_radix(&header.crc32, 16)
            .map_err(|_| EkbError::NotAnEkb { path: p(), reason: format!("bad crc32 field `{}`", header.crc32) })?;
        let found = crc32fast::hash(payload);
        if found != expected {
            return Err(EkbError::Checksum { path: p(), expected, found });
        }
        let v1: PayloadV1 =
            serde_json::from_slice(payload).map_err(|e| EkbError::Payload { path: p(), reason: e.to_string() })?;
        Ok(Ekb {
            insertions_completed: v1.insertions_completed,
            knowledge: v1.knowledge,
            scaling: None,
            written_by: None,
        })
    }

    /// Refuses an EKB built with other network or scaling parameters than `cfg`'s (see the module
    /// docs); `path` names it in the error. A schema-1 EKB's scaling is unknown and not checked.
    pub fn check_config(&self, cfg: &NncConfig, path: &Path) -> Result<(), EkbError> {
        let differences = self.differences(cfg);
        if differences.is_empty() {
            Ok(())
        } else {
            Err(EkbError::ParameterMismatch { path: path.to_path_buf(), differences })
        }
    }

    /// Every parameter this EKB and `cfg` disagree on (relative tolerance 1e-9: the values are the
    /// same decimal numbers parsed twice).
    pub fn differences(&self, cfg: &NncConfig) -> Vec<ParameterDifference> {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-12);
        let mine = self.parameters();
        let theirs = EkbNetwork::from(*cfg.network());
        let mut d = Vec::new();
        let mut cmp = |key: &'static str, ekb: f64, config: f64| {
            if !close(ekb, config) {
                d.push(ParameterDifference { key, ekb, config });
            }
        };
        let (n, c) = (mine.network, theirs);
        cmp("network.rho_a_bar", n.rho_a_bar, c.rho_a_bar);
        cmp("network.rho_map", n.rho_map, c.rho_map);
        cmp("network.rho_b", n.rho_b, c.rho_b);
        cmp("network.beta", n.beta, c.beta);
        cmp("network.alpha", n.alpha, c.alpha);
        cmp("network.match_tracking_epsilon", n.match_tracking_epsilon, c.match_tracking_epsilon);
        // The ARTa input, as a number: 0 for the scaled pattern, the floor for the direction input.
        let input = |e: crate::config::InputEncoding| match e {
            crate::config::InputEncoding::Scaled => 0.0,
            crate::config::InputEncoding::Direction { floor } => floor,
        };
        cmp(
            "network.input (0 = scaled, else direction_floor)",
            input(self.knowledge.input()),
            input(cfg.network().input),
        );
        if let Some(s) = mine.scaling {
            let t = EkbScaling::of(cfg);
            cmp("sensor.force_range_n", s.force_range_n, t.force_range_n);
            cmp("sensor.torque_range_nm", s.torque_range_nm, t.torque_range_nm);
            cmp("sensor.tool_length_m", s.tool_length_m, t.tool_length_m);
        }
        d
    }

    /// The same pairs re-learned under `cfg`: patterns re-scaled to its force and torque ranges,
    /// a network trained on them in their order with its parameters. The recall statistics start
    /// over (they described the old network's categories). `path` names the file in errors.
    ///
    /// # Errors
    /// [`EkbError::Retrain`] when a pair cannot be carried over: the tool length differs (the
    /// moments were taken about another point, which a pattern alone cannot undo), the scaling is
    /// unknown (schema 1) and the ranges may differ, or a pattern falls outside the new ranges.
    pub fn retrained(&self, cfg: &NncConfig, path: &Path) -> Result<Ekb, EkbError> {
        let to = EkbScaling::of(cfg);
        let err = |reason: String| EkbError::Retrain { path: path.to_path_buf(), reason };
        let rescale = |r: &PatternRecord| -> Result<PatternRecord, EkbError> {
            let Some(from) = self.scaling else { return Ok(r.clone()) };
            if (from.tool_length_m - to.tool_length_m).abs() > 1e-12 {
                return Err(err(format!(
                    "its moments are about a tool point {} mm from the sensor, the configuration's {} mm; start from \
                     the PKB instead",
                    from.tool_length_m * 1e3,
                    to.tool_length_m * 1e3
                )));
            }
            let ratio = |i: usize| {
                if i < 3 { from.force_range_n / to.force_range_n } else { from.torque_range_nm / to.torque_range_nm }
            };
            let mut out = r.clone();
            for (i, v) in out.pattern.iter_mut().enumerate() {
                *v = 0.5 + (*v - 0.5) * ratio(i);
                if !(0.0..=1.0).contains(v) {
                    return Err(err(format!(
                        "a {} pair's pattern component {i} is beyond the configuration's sensor range",
                        r.motion
                    )));
                }
            }
            Ok(out)
        };
        let pkb = self.knowledge.pkb().iter().map(rescale).collect::<Result<Vec<_>, _>>()?;
        let learned = self.knowledge.learned().iter().map(rescale).collect::<Result<Vec<_>, _>>()?;
        let knowledge = Knowledge::from_pairs(pkb, learned, cfg.network())
            .map_err(|source| EkbError::Knowledge { path: path.to_path_buf(), source })?;
        Ok(Ekb::new(self.insertions_completed, knowledge, cfg))
    }

    /// Loads and verifies a file.
    pub fn load(path: &Path) -> Result<Self, EkbError> {
        let bytes = std::fs::read(path).map_err(|source| EkbError::Io { path: path.to_path_buf(), source })?;
        Self::from_bytes(&bytes, path)
    }

    /// Loads `path` if it exists; `Ok(None)` if it does not. A file that exists but does not
    /// verify is an error (and is not touched).
    pub fn load_if_exists(path: &Path) -> Result<Option<Self>, EkbError> {
        match std::fs::metadata(path) {
            Ok(_) => Self::load(path).map(Some),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(source) => Err(EkbError::Io { path: path.to_path_buf(), source }),
        }
    }

    /// Loads `path` if it exists and checks it against `cfg` ([`Ekb::check_config`]).
    pub fn load_for(path: &Path, cfg: &NncConfig) -> Result<Option<Self>, EkbError> {
        let ekb = Self::load_if_exists(path)?;
        if let Some(e) = &ekb {
            e.check_config(cfg, path)?;
        }
        Ok(ekb)
    }

    /// Saves atomically (see the module docs).
    pub fn save(&self, path: &Path) -> Result<(), EkbError> {
        write_atomic(path, &self.to_bytes(), SaveFault::None)
    }
}

/// Where a save may be made to fail, for crash tests.
#[doc(hidden)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SaveFault {
    /// Normal save.
    None,
    /// Stop after writing and syncing the temporary file, before the rename (a crash there).
    BeforeRename,
}

/// Writes `bytes` to `path` atomically and durably with the project's one helper
/// ([`blindfold_durable::write_atomic`]: temporary file, fsync, rename, directory fsync), first removing the
/// temporary files a killed earlier save left beside it.
#[doc(hidden)]
pub fn write_atomic(path: &Path, bytes: &[u8], fault: SaveFault) -> Result<(), EkbError> {
    let io = |source| EkbError::Io { path: path.to_path_buf(), source };
    blindfold_durable::remove_stale_temporaries(path).map_err(io)?;
    let fault = match fault {
        SaveFault::None => blindfold_durable::Fault::None,
        SaveFault::BeforeRename => blindfold_durable::Fault::BeforeRename,
    };
    blindfold_durable::write_atomic_with(path, bytes, fault).map_err(io)
}
