//! What the controller's integration tests share: an insertion's metadata, fresh knowledge from the shipped
//! PKB, and a configuration with a few keys changed.

#![allow(dead_code)] // Each test file uses its own subset.

use blindfold_core::Geometry;
use blindfold_nnc::config::RawConfig;
use blindfold_nnc::{InsertionMeta, Knowledge, NncConfig, Pkb};

/// Insertion 1 of a circular peg, learning on, seed 1.
pub fn meta() -> InsertionMeta {
    InsertionMeta { index: 1, geometry: Geometry::Circular, learning: true, seed: 1 }
}

/// Knowledge trained on the shipped PKB alone, with `cfg`'s network.
pub fn pkb_knowledge(cfg: &NncConfig) -> Knowledge {
    Knowledge::from_pkb(&Pkb::shipped().unwrap(), cfg.network()).unwrap()
}

/// `base` with `edit` made to its file form (validated again).
pub fn edited(base: NncConfig, edit: impl FnOnce(&mut RawConfig)) -> NncConfig {
    let mut raw = base.to_raw();
    edit(&mut raw);
    NncConfig::from_raw(raw).unwrap()
}
