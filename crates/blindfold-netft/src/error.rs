//! Errors of the Net F/T client and their mapping into the cell vocabulary.

use crate::calibration::CalibrationError;
use crate::frame::FrameError;
use blindfold_core::CellError;

/// Errors of the Net F/T client.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NetFtError {
    /// Socket error.
    #[error("Net F/T socket")]
    Io(#[from] std::io::Error),
    /// A malformed datagram (counted and dropped by the receiver).
    #[error(transparent)]
    Frame(#[from] FrameError),
    /// The calibration was rejected.
    #[error(transparent)]
    Calibration(#[from] CalibrationError),
    /// An invalid setting.
    #[error("invalid Net F/T setting {name}: {reason}")]
    Config {
        /// Which setting.
        name: &'static str,
        /// What is wrong.
        reason: &'static str,
    },
    /// No sample arrived in time.
    #[error("no Net F/T sample for {waited_ms} ms")]
    NoData {
        /// How long, ms.
        waited_ms: u64,
    },
    /// The sensor reported a non-zero status word (fault or warning, e.g. saturation).
    #[error("Net F/T status {status:#010x} (rdt_sequence {rdt_sequence})")]
    Status {
        /// The status word.
        status: u32,
        /// The record that carried it.
        rdt_sequence: u32,
    },
    /// Datagrams arrive but the sensor's ft_sequence stopped advancing.
    #[error("Net F/T stale: ft_sequence {ft_sequence} not advancing for {stale_ms} ms")]
    Stale {
        /// The frozen value.
        ft_sequence: u32,
        /// For how long, ms.
        stale_ms: u64,
    },
    /// The client was shut down.
    #[error("Net F/T client shut down")]
    Shutdown,
}

impl From<NetFtError> for CellError {
    fn from(e: NetFtError) -> Self {
        match e {
            NetFtError::Io(io) => CellError::Io(io),
            NetFtError::NoData { waited_ms } => {
                CellError::SensorStale { what: "no Net F/T datagram".into(), stale_ms: waited_ms }
            }
            NetFtError::Stale { ft_sequence, stale_ms } => {
                CellError::SensorStale { what: format!("ft_sequence stuck at {ft_sequence}"), stale_ms }
            }
            NetFtError::Frame(f) => CellError::Protocol(f.to_string()),
            NetFtError::Config { .. } | NetFtError::Calibration(_) => CellError::Unsupported(e.to_string()),
            e @ (NetFtError::Status { .. } | NetFtError::Shutdown) => CellError::SensorFault(e.to_string()),
        }
    }
}
