//! Table 1: our insertions beside the paper's.

use blindfold_core::paper::{PaperInsertion, TABLE1};
use blindfold_core::record::{CampaignRecord, InsertionRecord};

/// Name of the protocol whose insertions are matched with the paper's Table 1.
pub const TABLE1_PROTOCOL: &str = "table1";

/// The paper's row for `ins`, matched by insertion index, when the campaign replays Table 1.
pub fn paper_row(record: &CampaignRecord, ins: &InsertionRecord) -> Option<&'static PaperInsertion> {
    if record.protocol != TABLE1_PROTOCOL {
        return None;
    }
    TABLE1.iter().find(|r| r.index == ins.index)
}
