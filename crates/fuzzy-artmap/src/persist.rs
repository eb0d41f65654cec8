//! Persistence: human-readable JSON in a versioned envelope.
//!
//! ```json
//! { "format": "fuzzy-artmap", "schema_version": 1, "kind": "simplified_artmap", "model": { ... } }
//! ```
//!
//! The model holds the parameters and, per category, its complement-coded weight and pattern count (and the map
//! field or labels). Floats are written with the shortest representation that round-trips and parsed with
//! serde_json's `float_roundtrip` feature, and every derived quantity (`|w_j|`, the column-major mirror) is
//! recomputed on load with the same arithmetic as in training: a loaded model is bit-identical and predicts
//! bit-identically. Loading checks the envelope (format, version, kind) before the model, and the model's
//! consistency (parameters valid, lengths, weights in [0, 1], map indices) after parsing.
//!
//! The envelope may also carry a `"metadata"` member, any JSON value, which the loaders accept and ignore: what an
//! application stores beside the network (the Python package keeps its input scaling and class labels there), so
//! that its files still load in every tool that reads a model.

use crate::ArtmapError;
use serde::de::{DeserializeOwned, IgnoredAny};
use serde::{Deserialize, Serialize};

/// The schema version this library writes and reads.
pub const SCHEMA_VERSION: u32 = 1;

/// The `format` tag of every file.
pub const FORMAT: &str = "fuzzy-artmap";

/// Which model a file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    FuzzyArt,
    FuzzyArtmap,
    SimplifiedArtmap,
}

impl Kind {
    fn tag(self) -> &'static str {
        match self {
            Kind::FuzzyArt => "fuzzy_art",
            Kind::FuzzyArtmap => "fuzzy_artmap",
            Kind::SimplifiedArtmap => "simplified_artmap",
        }
    }
}

#[derive(Serialize)]
struct EnvelopeOut<'a, T> {
    format: &'static str,
    schema_version: u32,
    kind: &'static str,
    model: &'a T,
}

#[derive(Deserialize)]
struct Header {
    format: String,
    schema_version: u32,
    kind: String,
    #[allow(dead_code)]
    model: IgnoredAny,
    #[allow(dead_code)]
    #[serde(default)]
    metadata: Option<IgnoredAny>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvelopeIn<T> {
    #[allow(dead_code)]
    format: String,
    #[allow(dead_code)]
    schema_version: u32,
    #[allow(dead_code)]
    kind: String,
    model: T,
    #[allow(dead_code)]
    #[serde(default)]
    metadata: Option<IgnoredAny>,
}

pub(crate) fn to_json<T: Serialize>(kind: Kind, model: &T) -> String {
    let env = EnvelopeOut { format: FORMAT, schema_version: SCHEMA_VERSION, kind: kind.tag(), model };
    serde_json::to_string_pretty(&env).expect("a model always serialises (finite floats, string keys)")
}

fn map_err(e: serde_json::Error) -> ArtmapError {
    let (line, column) = (e.line(), e.column());
    if e.is_eof() {
        ArtmapError::TruncatedModel { line, column }
    } else {
        ArtmapError::CorruptModel { line, column, message: e.to_string() }
    }
}

pub(crate) fn from_json<T: DeserializeOwned>(kind: Kind, s: &str) -> Result<T, ArtmapError> {
    let h: Header = serde_json::from_str(s).map_err(map_err)?;
    if h.format != FORMAT {
        return Err(ArtmapError::CorruptModel {
            line: 0,
            column: 0,
            message: format!("format is `{}`, expected `{FORMAT}`", h.format),
        });
    }
    if h.schema_version != SCHEMA_VERSION {
        return Err(ArtmapError::UnsupportedSchemaVersion { found: h.schema_version, supported: SCHEMA_VERSION });
    }
    if h.kind != kind.tag() {
        return Err(ArtmapError::WrongModelKind { found: h.kind, expected: kind.tag() });
    }
    let env: EnvelopeIn<T> = serde_json::from_str(s).map_err(map_err)?;
    Ok(env.model)
}
