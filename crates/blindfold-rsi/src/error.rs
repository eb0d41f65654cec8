//! Errors of the RSI crate and their mapping into the cell vocabulary.

use crate::frame::FrameError;
use blindfold_core::CellError;

/// A rejected RSI setting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// A real-time priority outside SCHED_FIFO's 1..=99.
    #[error("invalid real-time priority {0}: SCHED_FIFO priorities are 1 to 99")]
    Priority(u8),
    /// SENTYPE must be 1 to 32 ASCII letters, digits or `_` (it is written into every reply).
    #[error("invalid SENTYPE `{0}`: use 1 to 32 ASCII letters, digits or _")]
    SenType(String),
    /// A per-cycle correction limit is out of range.
    #[error("invalid correction limit {name} = {value}: must be finite, > 0 and <= {max}")]
    Limit {
        /// Which limit.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The largest accepted value.
        max: f64,
    },
    /// A duration is out of range.
    #[error("invalid duration {name} = {value_ms} ms: {reason}")]
    Duration {
        /// Which setting.
        name: &'static str,
        /// Its value, ms.
        value_ms: u128,
        /// What is required.
        reason: &'static str,
    },
}

/// Errors of the RSI connection and streamer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RsiError {
    /// Invalid settings.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The system refused real time (the streamer's priority, or locking memory).
    #[error("real time refused: {0}")]
    RealTime(String),
    /// Socket error.
    #[error("RSI socket")]
    Io(#[from] std::io::Error),
    /// A datagram could not be parsed (counted and ignored by the streamer).
    #[error(transparent)]
    Frame(#[from] FrameError),
    /// The robot never started streaming.
    #[error("robot did not start streaming within {waited_ms} ms")]
    NotStreaming {
        /// How long we waited, ms.
        waited_ms: u64,
    },
    /// The robot stopped sending datagrams (watchdog): it has stopped, and so has the streamer.
    #[error("robot silent for {silent_ms} ms (watchdog {watchdog_ms} ms): streaming stopped")]
    RobotSilent {
        /// Silence observed, ms.
        silent_ms: u64,
        /// The watchdog setting, ms.
        watchdog_ms: u64,
    },
    /// A motion did not complete in time; it was cancelled and the streamer halted.
    #[error("motion not complete after {waited_ms} ms ({cycles_sent} of {cycles} cycles sent)")]
    MoveTimeout {
        /// How long we waited, ms.
        waited_ms: u64,
        /// Cycles of the motion already streamed.
        cycles_sent: u32,
        /// Cycles the motion needed.
        cycles: u32,
    },
    /// The increment is not finite or too large to plan.
    #[error("invalid motion: {0}")]
    InvalidMotion(&'static str),
    /// The streamer was shut down, or halted by an earlier fault.
    #[error("streamer halted: {0}")]
    Halted(String),
}

impl From<RsiError> for CellError {
    fn from(e: RsiError) -> Self {
        match e {
            RsiError::Io(io) => CellError::Io(io),
            RsiError::NotStreaming { waited_ms } => {
                CellError::Timeout { what: "robot to start RSI streaming".into(), waited_ms }
            }
            RsiError::MoveTimeout { waited_ms, .. } => CellError::Timeout { what: "RSI motion".into(), waited_ms },
            RsiError::InvalidMotion(reason) => CellError::InvalidMotion { reason: reason.into() },
            RsiError::Frame(f) => CellError::Protocol(f.to_string()),
            RsiError::Config(c) => CellError::Unsupported(c.to_string()),
            e @ RsiError::RealTime(_) => CellError::Unsupported(e.to_string()),
            RsiError::RobotSilent { silent_ms, watchdog_ms } => CellError::RobotLinkLost { silent_ms, watchdog_ms },
            e @ RsiError::Halted(_) => CellError::RobotFault(e.to_string()),
        }
    }
}
