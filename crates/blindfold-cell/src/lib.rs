//! Opens every Blindfold cell inside the safety decorators of `blindfold-core`.
//!
//! The controller drives whatever [`Workcell`] it is given; this crate decides what it is given:
//! never a bare cell. [`open_sim`] and [`open_network`] build the cell (the simulator, or a KUKA
//! over RSI joined with an ATI Net F/T over RDT: [`NetworkCell`]) and wrap it with
//! [`blindfold_core::safety::guard`]: the hard force and moment limits, the workspace box and
//! largest increment, and the fault latch, with the limits of the `[safety]` section of the
//! controller configuration.
//!
//! Both check, before anything moves, that the sensor the controller scales by is the sensor the
//! cell has ([`SensorSpec::agree`]): a controller that believes the range is 66.7 N while the
//! sensor saturates at 100 N would put its error zone in the wrong place.
//!
//! Re-arming: the simulator rebuilds its world at every trial, so its latch is released by the
//! next trial ([`Rearm::EachTrial`]); a real cell stays halted after a fault or limit stop until
//! `Guarded::rearm_all` (for the command line: until
//! it is started again), because something may be broken or jammed ([`Rearm::Operator`]).

use blindfold_core::safety::{Guarded, Rearm, SafetyLimits, guard};
use blindfold_core::{
    CellError, ForceSensor, LinkStats, PoseIncrement, Robot, SensorSpec, TrialSetup, Workcell, Wrench,
    sensor::SensorMismatch,
};
use blindfold_netft::{NetFtError, NetFtSensor, NetFtSettings};
use blindfold_rsi::{RsiError, RsiRobot, RsiSettings};
use blindfold_sim::{SimCell, SimConfig, SimError};
use std::net::SocketAddr;
use std::time::Duration;

/// Why a cell could not be opened.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OpenError {
    /// The controller's sensor and the cell's disagree.
    #[error(transparent)]
    Sensor(#[from] SensorMismatch),
    /// The safety limits are invalid (or a decorator refused its settings).
    #[error("safety limits: {0}")]
    Safety(CellError),
    /// The simulator refused its configuration.
    #[error("starting the simulator: {0}")]
    Sim(#[from] SimError),
    /// The RSI streamer could not start, or the robot never streamed.
    #[error("the robot (RSI): {0}")]
    Rsi(#[from] RsiError),
    /// The Net F/T could not be reached or calibrated.
    #[error("the Net F/T: {0}")]
    NetFt(#[from] NetFtError),
}

/// The simulator inside every safety decorator, re-armed at each trial.
///
/// # Errors
/// [`OpenError::Sensor`] when `controller_sensor` differs from the simulator's sensor,
/// [`OpenError::Safety`], [`OpenError::Sim`].
pub fn open_sim(
    config: SimConfig,
    controller_sensor: &SensorSpec,
    limits: &SafetyLimits,
) -> Result<Guarded<SimCell>, OpenError> {
    let sim_sensor = config.sensor.spec();
    SensorSpec::agree("the controller's [sensor]", controller_sensor, "the simulator's [sensor]", &sim_sensor)?;
    let cell = SimCell::new(config)?;
    guard(cell, limits, &sim_sensor, Rearm::EachTrial).map_err(OpenError::Safety)
}

/// The hardware cell inside every safety decorator, re-armed only by an operator.
///
/// The Net F/T client's saturation range is the controller's sensor: `netft.range` must be
/// `None` (it is then set from `controller_sensor`) or agree with it.
///
/// # Errors
/// [`OpenError::Sensor`] for a `netft.range` that differs, [`OpenError::Safety`], and the
/// errors of [`NetworkCell::open`] (which calls `on_listening` with the streamer's address).
pub fn open_network(
    rsi: RsiSettings,
    mut netft: NetFtSettings,
    connect_timeout: Duration,
    controller_sensor: &SensorSpec,
    limits: &SafetyLimits,
    on_listening: impl FnOnce(SocketAddr),
) -> Result<Guarded<NetworkCell>, OpenError> {
    if let Some(r) = netft.range {
        let given = SensorSpec { force_range_n: r[0], torque_range_nm: r[3] };
        let uniform = r[..3].iter().all(|v| *v == r[0]) && r[3..].iter().all(|v| *v == r[3]);
        if !uniform {
            return Err(OpenError::Safety(CellError::Unsupported(format!(
                "the Net F/T range {r:?} differs between components; the controller scales all forces by one range"
            ))));
        }
        SensorSpec::agree("the controller's [sensor]", controller_sensor, "the Net F/T range", &given)?;
    }
    netft.range = Some(controller_sensor.ranges());
    // Checked here as well as by `guard`: before anything is bound, connected or streamed.
    limits.validate(controller_sensor).map_err(OpenError::Safety)?;
    guard_network(NetworkCell::open(rsi, netft, connect_timeout, on_listening)?, controller_sensor, limits)
}

/// Puts an already connected hardware cell inside every safety decorator, re-armed only by an
/// operator (what [`open_network`] ends with; for a cell whose clients were built by hand, e.g.
/// against emulators on ports chosen by the system).
///
/// # Errors
/// [`OpenError::Safety`] for invalid limits.
pub fn guard_network(
    cell: NetworkCell,
    sensor: &SensorSpec,
    limits: &SafetyLimits,
) -> Result<Guarded<NetworkCell>, OpenError> {
    guard(cell, limits, sensor, Rearm::Operator).map_err(OpenError::Safety)
}

/// The hardware cell: the robot over RSI and the sensor over Net F/T, joined into a
/// [`Workcell`].
///
/// - `begin_trial` streams the robot back to where streaming started (undoing every correction,
///   out along z first when below the start) and re-biases the sensor in free space. The trial's
///   offset is physical here: it cannot be set by software, so it is ignored (the emulator sets
///   it with its own `--offset`).
/// - It reports every fault as it happens, typed (a stale sensor, a lost robot link, a protocol
///   error); holding the cell after one is the fault latch's job ([`open_network`] puts it
///   there). Both clients latch their own device faults too: a stale sensor stays stale.
#[derive(Debug)]
pub struct NetworkCell {
    /// The robot.
    pub robot: RsiRobot,
    /// The sensor.
    pub sensor: NetFtSensor,
}

impl NetworkCell {
    /// Binds the RSI streamer, connects to the Net F/T (calibration, start streaming), then waits
    /// up to `connect_timeout` for the robot to start streaming. `on_listening` is called with the
    /// streamer's bound address as soon as it is bound, before anything waits: with port 0 asked,
    /// it is the only way to learn the port the robot must send to.
    ///
    /// # Errors
    /// [`OpenError::Rsi`], [`OpenError::NetFt`].
    pub fn open(
        rsi: RsiSettings,
        netft: NetFtSettings,
        connect_timeout: Duration,
        on_listening: impl FnOnce(SocketAddr),
    ) -> Result<Self, OpenError> {
        let robot = RsiRobot::start(rsi.check().map_err(RsiError::Config)?)?;
        on_listening(robot.local_addr());
        let sensor = NetFtSensor::connect(netft)?;
        robot.wait_connected(connect_timeout)?;
        Ok(NetworkCell { robot, sensor })
    }
}

impl Robot for NetworkCell {
    fn move_relative(&mut self, increment: &PoseIncrement) -> Result<(), CellError> {
        self.robot.move_relative(increment)
    }
}

impl ForceSensor for NetworkCell {
    fn read_wrench(&mut self) -> Result<Wrench, CellError> {
        self.sensor.read_wrench()
    }
}

impl Workcell for NetworkCell {
    fn begin_trial(&mut self, _setup: &TrialSetup) -> Result<(), CellError> {
        self.robot.return_to_start()?;
        self.sensor.bias()?;
        Ok(())
    }
    fn link_stats(&self) -> Option<LinkStats> {
        let s = self.robot.stats();
        Some(LinkStats {
            cycles: s.cycles,
            missed_cycles: s.robot_late,
            late_replies: s.own_late,
            resent_corrections: s.resent_corrections,
        })
    }
}
