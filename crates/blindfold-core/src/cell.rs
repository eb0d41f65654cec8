//! The traits the controller drives: a [`Robot`] that executes small relative motions and a
//! [`ForceSensor`] that reports the wrist wrench; and [`Workcell`], which a campaign uses to set up
//! each trial.
//!
//! The controller's insertion loop is generic over `Robot + ForceSensor` only, so it cannot reach
//! [`Workcell::ground_truth`]: evaluation data stays with the experiment harness.

use crate::geometry::Geometry;
use crate::motion::PoseIncrement;
use crate::wrench::Wrench;
use serde::{Deserialize, Serialize};

/// Errors any cell (simulated or real) may report. Variants carry the numbers a user needs.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CellError {
    /// A sensor component was NaN or infinite.
    #[error("invalid sensor reading: {component} = {value}")]
    InvalidReading {
        /// Component name (`fx` ... `mz`).
        component: &'static str,
        /// The value read.
        value: f64,
    },
    /// A sensor component reached its measuring range; the true value is unknown.
    #[error("sensor saturated: |{component}| = {value} reached the range {range} (N or N m)")]
    Saturated {
        /// Component name.
        component: &'static str,
        /// The (clipped) value read.
        value: f64,
        /// The range of that component.
        range: f64,
    },
    /// A safety force limit was exceeded.
    #[error("force limit exceeded: |F| = {magnitude_n:.3} N >= limit {limit_n:.3} N")]
    ForceLimitExceeded {
        /// The measured force magnitude, N.
        magnitude_n: f64,
        /// The limit, N.
        limit_n: f64,
    },
    /// A motion would leave the allowed workspace.
    #[error("workspace limit: {axis} displacement {displacement:.6} would exceed the limit {limit:.6} (m or rad)")]
    WorkspaceLimitExceeded {
        /// Axis name (`x` ... `rz`).
        axis: &'static str,
        /// The displacement from the trial start the motion would reach (m or rad).
        displacement: f64,
        /// The allowed bound (m or rad).
        limit: f64,
    },
    /// A single commanded increment is larger than allowed, or not finite.
    #[error("invalid motion increment: {reason}")]
    InvalidMotion {
        /// What is wrong with it.
        reason: String,
    },
    /// A device did not answer in time.
    #[error("timeout: {what} after {waited_ms} ms")]
    Timeout {
        /// What was awaited.
        what: String,
        /// How long, ms.
        waited_ms: u64,
    },
    /// A force or moment component reached its hard safety limit (below the sensor's range).
    #[error("force limit: |{component}| = {value:.3} reached the hard limit {limit:.3} (N or N m)")]
    ComponentLimitExceeded {
        /// Component name (`fx` ... `mz`).
        component: &'static str,
        /// The value read (N or N m).
        value: f64,
        /// The limit (N or N m).
        limit: f64,
    },
    /// The sensor stopped producing new samples (its sample counter no longer advances, or no
    /// datagram arrives): nothing senses the contact any more.
    #[error("sensor stale: no new sample for {stale_ms} ms ({what})")]
    SensorStale {
        /// What was seen (e.g. `ft_sequence stuck at 1234`, `no datagram`).
        what: String,
        /// How long, ms.
        stale_ms: u64,
    },
    /// The sensor reported a fault of its own (status word, calibration, ...).
    #[error("sensor fault: {0}")]
    SensorFault(String),
    /// The link to the robot is lost: no datagram within the watchdog time.
    #[error("robot link lost: silent for {silent_ms} ms (watchdog {watchdog_ms} ms)")]
    RobotLinkLost {
        /// How long the robot has been silent, ms.
        silent_ms: u64,
        /// The watchdog time, ms.
        watchdog_ms: u64,
    },
    /// The robot reported, or is in, a fault (stopped, a correction it rejected, ...).
    #[error("robot fault: {0}")]
    RobotFault(String),
    /// A protocol violation on a link to a device.
    #[error("protocol error: {0}")]
    Protocol(String),
    /// The trial setup cannot be realised by this cell.
    #[error("unsupported trial setup: {0}")]
    Unsupported(String),
    /// The cell is halted: an earlier fault or limit stop latched it and it refuses motion until
    /// it is re-armed ([`crate::safety::FaultLatch`]).
    #[error("halted after {kind}: {cause}; re-arm the cell to move again")]
    Halted {
        /// What stopped it.
        kind: FaultKind,
        /// The message of the error that stopped it.
        cause: String,
    },
    /// I/O error on a link to a device.
    ///
    /// The message includes the I/O error's, so the I/O error is not also the
    /// [`source`](std::error::Error::source) (an error chain printed it twice when it was both).
    #[error("I/O error: {0}")]
    Io(std::io::Error),
}

impl CellError {
    /// What kind of failure this is, as records and reports classify it.
    pub fn kind(&self) -> FaultKind {
        match self {
            CellError::InvalidReading { .. } => FaultKind::InvalidReading,
            CellError::Saturated { .. } => FaultKind::SensorSaturated,
            CellError::ForceLimitExceeded { .. } | CellError::ComponentLimitExceeded { .. } => FaultKind::ForceLimit,
            CellError::WorkspaceLimitExceeded { .. } => FaultKind::WorkspaceLimit,
            CellError::InvalidMotion { .. } => FaultKind::MotionLimit,
            CellError::Timeout { .. } => FaultKind::Timeout,
            CellError::SensorStale { .. } => FaultKind::SensorStale,
            CellError::SensorFault(_) => FaultKind::SensorFault,
            CellError::RobotLinkLost { .. } => FaultKind::RobotLinkLost,
            CellError::RobotFault(_) => FaultKind::RobotFault,
            CellError::Protocol(_) => FaultKind::Protocol,
            CellError::Unsupported(_) => FaultKind::Unsupported,
            CellError::Halted { kind, .. } => *kind,
            CellError::Io(_) => FaultKind::Io,
        }
    }
}

/// What kind of cell failure ended an insertion: the classification records and reports carry,
/// so a safety stop is told apart from a lost link or a stale sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum FaultKind {
    /// A hard force or moment limit ([`crate::safety::ForceLimit`]).
    ForceLimit,
    /// A motion would leave the workspace box ([`crate::safety::MotionLimit`]).
    WorkspaceLimit,
    /// A single increment too large or not finite ([`crate::safety::MotionLimit`]).
    MotionLimit,
    /// A sensor component reached its measuring range.
    SensorSaturated,
    /// A NaN or infinite sensor component.
    InvalidReading,
    /// The sensor stopped producing new samples.
    SensorStale,
    /// The sensor reported a fault.
    SensorFault,
    /// The robot stopped answering.
    RobotLinkLost,
    /// The robot reported a fault.
    RobotFault,
    /// A protocol violation.
    Protocol,
    /// A device did not answer in time.
    Timeout,
    /// An I/O error on a link.
    Io,
    /// A setup this cell cannot realise.
    Unsupported,
    /// A record written before failures were classified (its message says what happened).
    Unclassified,
}

impl FaultKind {
    /// Every kind, in report order.
    pub const ALL: [FaultKind; 14] = [
        FaultKind::ForceLimit,
        FaultKind::WorkspaceLimit,
        FaultKind::MotionLimit,
        FaultKind::SensorSaturated,
        FaultKind::InvalidReading,
        FaultKind::SensorStale,
        FaultKind::SensorFault,
        FaultKind::RobotLinkLost,
        FaultKind::RobotFault,
        FaultKind::Protocol,
        FaultKind::Timeout,
        FaultKind::Io,
        FaultKind::Unsupported,
        FaultKind::Unclassified,
    ];

    /// The name records use (`force-limit`, `sensor-stale`, ...).
    pub fn name(self) -> &'static str {
        match self {
            FaultKind::ForceLimit => "force-limit",
            FaultKind::WorkspaceLimit => "workspace-limit",
            FaultKind::MotionLimit => "motion-limit",
            FaultKind::SensorSaturated => "sensor-saturated",
            FaultKind::InvalidReading => "invalid-reading",
            FaultKind::SensorStale => "sensor-stale",
            FaultKind::SensorFault => "sensor-fault",
            FaultKind::RobotLinkLost => "robot-link-lost",
            FaultKind::RobotFault => "robot-fault",
            FaultKind::Protocol => "protocol-error",
            FaultKind::Timeout => "timeout",
            FaultKind::Io => "io-error",
            FaultKind::Unsupported => "unsupported",
            FaultKind::Unclassified => "unclassified",
        }
    }
}

/// In words: `force limit`, `sensor stale`.
impl std::fmt::Display for FaultKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name().replace('-', " "))
    }
}

impl From<std::io::Error> for CellError {
    fn from(e: std::io::Error) -> Self {
        CellError::Io(e)
    }
}

/// A robot arm that executes small relative Cartesian motions of its tool.
pub trait Robot {
    /// Executes `increment` (world frame, rotation about the tool centre point) and returns when
    /// the motion is complete. A cell that cannot execute it returns an error and does not move.
    fn move_relative(&mut self, increment: &PoseIncrement) -> Result<(), CellError>;
}

/// A wrist force/torque sensor.
///
/// # Sign convention
/// The wrench is the load the environment (contacts and gravity) applies to the peg, measured at
/// the sensor origin with axes parallel to the world frame. A peg pushed down onto the block reads
/// `fz > 0`; a peg pushed in +x against a wall reads `fx < 0`. So the primitive motion that relieves
/// a single component moves *along* it (fz > 0 -> Z+, fx < 0 -> X-, mx > 0 -> Rx+): the paper's
/// "motion opposite to the direction of the applied force" (section 5.1), the applied force being
/// the robot's push.
pub trait ForceSensor {
    /// Reads the current wrench (N, N m). Implementations return
    /// [`CellError::InvalidReading`] for a non-finite component and [`CellError::Saturated`] when a
    /// component reached the measuring range, never a silently clipped value.
    fn read_wrench(&mut self) -> Result<Wrench, CellError>;
}

impl<T: Robot + ?Sized> Robot for &mut T {
    fn move_relative(&mut self, increment: &PoseIncrement) -> Result<(), CellError> {
        (**self).move_relative(increment)
    }
}

impl<T: ForceSensor + ?Sized> ForceSensor for &mut T {
    fn read_wrench(&mut self) -> Result<Wrench, CellError> {
        (**self).read_wrench()
    }
}

impl<T: Robot + ?Sized> Robot for Box<T> {
    fn move_relative(&mut self, increment: &PoseIncrement) -> Result<(), CellError> {
        (**self).move_relative(increment)
    }
}

impl<T: ForceSensor + ?Sized> ForceSensor for Box<T> {
    fn read_wrench(&mut self) -> Result<Wrench, CellError> {
        (**self).read_wrench()
    }
}

/// Where the fixed part is relative to where the robot believes it is, for one trial (paper
/// Table 1's offset column). Unknown to the controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrialSetup {
    /// Peg/hole cross-section.
    pub geometry: Geometry,
    /// Start offset of the peg from the hole axis along x, m.
    pub dx_m: f64,
    /// Start offset along y, m.
    pub dy_m: f64,
    /// Start orientation error about z, rad.
    pub drz_rad: f64,
    /// Seed for every random element of this trial (noise, positioning error).
    pub seed: u64,
}

impl TrialSetup {
    /// Builds a setup from the user's units, as the paper's Table 1 and the CLI give them: offsets
    /// in millimetres and the orientation offset in degrees.
    pub fn from_mm_deg(geometry: Geometry, offset_mm: [f64; 2], offset_deg: f64, seed: u64) -> Self {
        TrialSetup {
            geometry,
            dx_m: offset_mm[0] * 1e-3,
            dy_m: offset_mm[1] * 1e-3,
            drz_rad: offset_deg.to_radians(),
            seed,
        }
    }
}

/// Contact state of the peg, known only to a simulator (evaluation, never control).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum ContactState {
    /// No contact.
    Free,
    /// Touching the chamfer only.
    Chamfer,
    /// Resting on the block's top face.
    TopFace,
    /// Inside the hole, touching one wall.
    OnePoint,
    /// Inside the hole, touching opposite walls (two-point contact).
    TwoPoint,
    /// Two-point contact that the commanded motion cannot move (jammed or wedged).
    Jammed,
    /// At or past the target depth.
    Inserted,
}

/// In words, for people (`on the top face`, not `TopFace`).
impl std::fmt::Display for ContactState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ContactState::Free => "free (no contact)",
            ContactState::Chamfer => "on the chamfer",
            ContactState::TopFace => "on the top face",
            ContactState::OnePoint => "in the hole, one-point contact",
            ContactState::TwoPoint => "in the hole, two-point contact",
            ContactState::Jammed => "jammed",
            ContactState::Inserted => "inserted",
        })
    }
}

/// What really happened in a trial, for evaluation only.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GroundTruth {
    /// Depth of the peg tip below the top face, m (0 above the face).
    pub depth_m: f64,
    /// Contact state now.
    pub state: ContactState,
    /// Largest total contact force magnitude seen so far in this trial, N.
    pub peak_contact_force_n: f64,
}

/// A workstation that can be set up for a trial: place the parts so that the peg starts above the
/// hole with the trial's offset. A simulator does this itself; a real cell asks the robot to go to
/// its approach pose.
pub trait Workcell: Robot + ForceSensor {
    /// Prepares a new trial.
    fn begin_trial(&mut self, setup: &TrialSetup) -> Result<(), CellError>;

    /// Ground truth of the current trial, if this cell knows it (simulators do; real cells don't).
    fn ground_truth(&self) -> Option<GroundTruth> {
        None
    }

    /// The real-time link's counters since the cell was opened, if it has one (a cell streamed
    /// over RSI does; the simulator does not). A campaign records their change per insertion.
    fn link_stats(&self) -> Option<LinkStats> {
        None
    }
}

/// Counters of a real-time robot link: how well the host kept the robot's cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct LinkStats {
    /// Robot cycles served.
    pub cycles: u64,
    /// Cycles whose reply missed the robot's deadline (the robot's own late count).
    pub missed_cycles: u64,
    /// Replies the host itself took longer than a cycle to send (it was descheduled).
    pub late_replies: u64,
    /// Corrections sent again because the robot did not execute them (a missed cycle).
    pub resent_corrections: u64,
}

impl LinkStats {
    /// The counts from `earlier` to `self` (counters only grow; a reset reads as zero).
    pub fn since(&self, earlier: &LinkStats) -> LinkStats {
        LinkStats {
            cycles: self.cycles.saturating_sub(earlier.cycles),
            missed_cycles: self.missed_cycles.saturating_sub(earlier.missed_cycles),
            late_replies: self.late_replies.saturating_sub(earlier.late_replies),
            resent_corrections: self.resent_corrections.saturating_sub(earlier.resent_corrections),
        }
    }
}

/// Joins a separate robot and sensor into one cell, as on real hardware where they are different
/// devices.
#[derive(Debug)]
pub struct SplitCell<R, S> {
    /// The robot.
    pub robot: R,
    /// The sensor.
    pub sensor: S,
}

impl<R: Robot, S> Robot for SplitCell<R, S> {
    fn move_relative(&mut self, increment: &PoseIncrement) -> Result<(), CellError> {
        self.robot.move_relative(increment)
    }
}

impl<R, S: ForceSensor> ForceSensor for SplitCell<R, S> {
    fn read_wrench(&mut self) -> Result<Wrench, CellError> {
        self.sensor.read_wrench()
    }
}

impl<T: Workcell + ?Sized> Workcell for Box<T> {
    fn begin_trial(&mut self, setup: &TrialSetup) -> Result<(), CellError> {
        (**self).begin_trial(setup)
    }
    fn ground_truth(&self) -> Option<GroundTruth> {
        (**self).ground_truth()
    }
    fn link_stats(&self) -> Option<LinkStats> {
        (**self).link_stats()
    }
}

impl<T: Workcell + ?Sized> Workcell for &mut T {
    fn begin_trial(&mut self, setup: &TrialSetup) -> Result<(), CellError> {
        (**self).begin_trial(setup)
    }
    fn ground_truth(&self) -> Option<GroundTruth> {
        (**self).ground_truth()
    }
    fn link_stats(&self) -> Option<LinkStats> {
        (**self).link_stats()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contact_states_display_in_words_not_debug_form() {
        assert_eq!(ContactState::TopFace.to_string(), "on the top face");
        assert_eq!(ContactState::TwoPoint.to_string(), "in the hole, two-point contact");
        assert_eq!(ContactState::Inserted.to_string(), "inserted");
    }

    #[test]
    fn an_io_cell_error_prints_its_cause_once() {
        use std::error::Error as _;
        let e = CellError::from(std::io::Error::new(std::io::ErrorKind::ConnectionRefused, "refused by peer"));
        assert_eq!(e.to_string(), "I/O error: refused by peer");
        // The message already has it: a source too would print it twice in every error chain.
        assert!(e.source().is_none());
    }

    #[test]
    fn trial_setup_converts_user_units_to_si() {
        let s = TrialSetup::from_mm_deg(Geometry::Square, [-2.5, 0.19], 90.0, 7);
        assert_eq!(s.dx_m, -2.5e-3);
        assert!((s.dy_m - 0.19e-3).abs() < 1e-15);
        assert!((s.drz_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert_eq!((s.geometry, s.seed), (Geometry::Square, 7));
    }
}
