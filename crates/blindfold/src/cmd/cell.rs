//! Cell construction shared by `blindfold insert` and `blindfold campaign`.
//!
//! Every command that drives a cell takes [`CellArgs`] and calls [`open_cell`], so a new backend
//! (the hardware cells) is added here once and every command gets it.

use anyhow::Context as _;
use blindfold_core::safety::{Guarded, SafetyLimits};
use blindfold_core::{SensorSpec, Workcell};
use blindfold_nnc::NncConfig;
use blindfold_sim::SimConfig;
use std::path::PathBuf;

/// Which cell to drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CellKind {
    /// The embedded quasi-static simulator (`blindfold-sim`).
    Sim,
    /// A real cell: a KUKA robot streamed over RSI (`--robot-listen`) and an ATI Net F/T over
    /// RDT (`--netft`); or their emulators (`blindfold emulate`).
    Rsi,
}

/// Options that choose and configure the cell.
#[derive(Debug, Clone, clap::Args, serde::Serialize)]
#[command(next_help_heading = "Cell")]
pub struct CellArgs {
    /// The cell to drive.
    #[arg(long = "cell", value_enum, default_value_t = CellKind::Sim)]
    pub cell: CellKind,
    /// Simulator configuration (TOML, `blindfold_sim::SimConfig`); the simulator's defaults when
    /// absent.
    #[arg(long = "sim-config", value_name = "FILE.toml")]
    pub sim_config: Option<PathBuf>,
    /// The hardware cell's settings (`--cell rsi`).
    #[command(flatten)]
    pub rsi: RsiCellArgs,
}

/// Reads the simulator configuration `args` names, or the defaults.
pub fn sim_config(args: &CellArgs) -> anyhow::Result<SimConfig> {
    match &args.sim_config {
        None => Ok(SimConfig::default()),
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading the simulator configuration {}", path.display()))?;
            toml::from_str(&text).with_context(|| format!("simulator configuration {}", path.display()))
        }
    }
}

/// The cell as a record states it: its kind and every setting it runs with. For the simulator
/// that is its whole configuration (the file's values with the defaults filled in), since it
/// decides every force in the record; for the hardware cell the addresses, limits and ranges.
pub fn describe_cell(args: &CellArgs) -> anyhow::Result<serde_json::Value> {
    Ok(match args.cell {
        CellKind::Sim => serde_json::json!({
            "kind": "sim",
            "sim_config_file": args.sim_config,
            "sim": sim_config(args)?,
        }),
        CellKind::Rsi => serde_json::json!({ "kind": "rsi", "rsi": args.rsi }),
    })
}

/// Opens the cell `args` describe, inside the safety decorators with the `[safety]` limits of
/// `controller`, after checking that the cell's sensor is the one the controller scales by
/// (`blindfold_cell`).
pub fn open_cell(args: &CellArgs, controller: &NncConfig) -> anyhow::Result<Box<dyn Workcell + Send>> {
    let sensor = controller.sensor_spec();
    match args.cell {
        CellKind::Sim => Ok(Box::new(blindfold_cell::open_sim(sim_config(args)?, &sensor, controller.safety())?)),
        CellKind::Rsi => Ok(Box::new(open_network_cell(&args.rsi, &sensor, controller.safety())?)),
    }
}

// ---- The hardware cell (`--cell rsi`): KUKA RSI + ATI Net F/T. -------------------------------

/// Settings of the hardware cell: the RSI streamer (the robot's side) and the Net F/T client.
///
/// Under their own `--help` heading: they mean nothing to the simulator, which is the default.
#[derive(Debug, Clone, clap::Args, serde::Serialize)]
#[command(next_help_heading = "Hardware cell (--cell rsi)")]
pub struct RsiCellArgs {
    /// Where the PC listens for the robot's RSI datagrams: the `IP_NUMBER` and `PORT` of the
    /// robot's RSI Ethernet configuration (e.g. 192.168.1.100:49152; 127.0.0.1:PORT for the
    /// emulator).
    #[arg(long, value_name = "IP:PORT")]
    pub robot_listen: Option<std::net::SocketAddr>,
    /// The robot controller's IP; datagrams from other addresses are ignored. Defaults to the
    /// `--robot-listen` IP when that is loopback (the emulator).
    #[arg(long, value_name = "IP")]
    pub robot_ip: Option<std::net::IpAddr>,
    /// SENTYPE of the RSI configuration (`<Sen Type=...>`).
    #[arg(long, default_value = "ImFree")]
    pub sentype: String,
    /// The robot's RSI cycle, ms (4 with IPO_FAST, 12 in IPO mode).
    #[arg(long, default_value_t = 4.0)]
    pub rsi_cycle_ms: f64,
    /// Largest translation correction per cycle, mm: keep it below the robot's RSI limits.
    #[arg(long, default_value_t = 0.1)]
    pub rsi_max_mm_per_cycle: f64,
    /// Largest rotation correction per cycle, degrees.
    #[arg(long, default_value_t = 0.1)]
    pub rsi_max_deg_per_cycle: f64,
    /// The robot is stopped (fault) after this long without a datagram, ms.
    #[arg(long, default_value_t = 100)]
    pub rsi_watchdog_ms: u64,
    /// How long to wait for the robot to start streaming, s.
    #[arg(long, default_value_t = 10.0)]
    pub rsi_connect_timeout_s: f64,
    /// The Net F/T's RDT address (its IP, port 49152).
    #[arg(long, value_name = "IP:PORT")]
    pub netft: Option<std::net::SocketAddr>,
    /// Where to read the calibration (READCALINFO, TCP); default the `--netft` IP, port 49151.
    #[arg(long, value_name = "IP:PORT")]
    pub netft_calib: Option<std::net::SocketAddr>,
    /// Give the calibration instead of reading it: force units, torque units, counts per force
    /// unit, counts per torque unit (e.g. `2,3,1000000,1000000` for N, N m), as on the sensor's
    /// web page.
    #[arg(long, value_name = "FU,TU,CPF,CPT")]
    pub netft_calibration: Option<String>,
    /// Use buffered RDT streaming (several records per datagram).
    #[arg(long)]
    pub netft_buffered: bool,
    /// Force range of the sensor, N: a reading at the range is reported as saturated. It must
    /// equal the controller's `[sensor] force_range_n` (checked at start) [default: that value].
    #[arg(long, value_name = "N")]
    pub netft_range_n: Option<f64>,
    /// Torque range of the sensor, N m; must equal `[sensor] torque_range_nm` [default: that
    /// value].
    #[arg(long, value_name = "NM")]
    pub netft_range_nm: Option<f64>,
    /// Run the RSI streamer thread under SCHED_FIFO at this priority (1-99; 80 is usual), so a
    /// loaded PC does not miss the robot's cycles. Needs CAP_SYS_NICE or an rtprio limit; refused
    /// with a message where the system does not allow it.
    #[arg(long, value_name = "N")]
    pub rt_priority: Option<u8>,
    /// Lock the process's memory (mlockall), so a page fault cannot stall the streamer. Needs
    /// CAP_IPC_LOCK or a memlock limit.
    #[arg(long)]
    pub lock_memory: bool,
    /// The sensor is faulted when no sample, or no new `ft_sequence`, arrived for this long, ms.
    #[arg(long, default_value_t = 100)]
    pub netft_stale_ms: u64,
}

fn netft_calibration(s: &str) -> anyhow::Result<blindfold_netft::Calibration> {
    let v: Vec<u32> = s
        .split(',')
        .map(|x| x.trim().parse::<u32>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--netft-calibration `{s}`: expected FU,TU,CPF,CPT integers"))?;
    let [fu, tu, cpf, cpt] = v[..] else {
        anyhow::bail!("--netft-calibration `{s}`: expected four values FU,TU,CPF,CPT");
    };
    // A code beyond u8 must be reported as given, not as a made-up code 0.
    let code =
        |x: u32| u8::try_from(x).with_context(|| format!("--netft-calibration `{s}`: unit code {x} is not 1..=6"));
    Ok(blindfold_netft::Calibration::new(code(fu)?, code(tu)?, cpf, cpt)?)
}

/// Opens the hardware cell: binds the RSI streamer, connects to the Net F/T (calibration, start
/// streaming), then waits for the robot to start streaming; inside the safety decorators.
fn open_network_cell(
    a: &RsiCellArgs,
    sensor: &SensorSpec,
    limits: &SafetyLimits,
) -> anyhow::Result<Guarded<blindfold_cell::NetworkCell>> {
    use blindfold_netft::{CalibrationSource, NetFtSettings, StreamMode};
    use blindfold_rsi::RsiSettings;
    use std::time::Duration;
    let listen = a.robot_listen.context("--cell rsi needs --robot-listen IP:PORT (where the robot sends RSI)")?;
    let netft = a.netft.context("--cell rsi needs --netft IP:PORT (the Net F/T's RDT address, port 49152)")?;
    let robot_ip = match (a.robot_ip, listen.ip().is_loopback()) {
        (Some(ip), _) => ip,
        (None, true) => listen.ip(),
        (None, false) => anyhow::bail!("--cell rsi: give --robot-ip, the robot controller's address"),
    };
    // `Duration::from_secs_f64` panics on values beyond its range (e.g. `1e30`): convert with the
    // fallible form so an absurd value is an error, not a crash.
    let cycle = Duration::try_from_secs_f64(a.rsi_cycle_ms / 1000.0)
        .ok()
        .filter(|d| !d.is_zero())
        .with_context(|| format!("--rsi-cycle-ms {}: must be > 0 (4 with IPO_FAST)", a.rsi_cycle_ms))?;
    let connect_timeout = Duration::try_from_secs_f64(a.rsi_connect_timeout_s)
        .ok()
        .filter(|d| !d.is_zero())
        .with_context(|| format!("--rsi-connect-timeout-s {}: must be a finite number > 0", a.rsi_connect_timeout_s))?;
    let rsi = RsiSettings {
        listen,
        robot_ip,
        robot_port: None,
        sentype: a.sentype.clone(),
        cycle,
        max_mm_per_cycle: a.rsi_max_mm_per_cycle,
        max_deg_per_cycle: a.rsi_max_deg_per_cycle,
        watchdog: Duration::from_millis(a.rsi_watchdog_ms),
        connect_timeout,
        rt_priority: a.rt_priority,
        ..RsiSettings::default()
    };
    if a.lock_memory {
        blindfold_rsi::realtime::lock_memory().map_err(|why| anyhow::anyhow!("--lock-memory: {why}"))?;
    }
    let calibration = match &a.netft_calibration {
        Some(s) => CalibrationSource::Fixed(netft_calibration(s)?),
        None => CalibrationSource::Query(
            a.netft_calib.unwrap_or_else(|| std::net::SocketAddr::new(netft.ip(), blindfold_netft::CALIB_PORT)),
        ),
    };
    // The range given on the command line, if any, must be the controller's sensor.
    let range = match (a.netft_range_n, a.netft_range_nm) {
        (None, None) => None,
        (f, t) => {
            let (f, t) = (f.unwrap_or(sensor.force_range_n), t.unwrap_or(sensor.torque_range_nm));
            Some([f, f, f, t, t, t])
        }
    };
    let settings = NetFtSettings {
        calibration,
        mode: if a.netft_buffered { StreamMode::Buffered } else { StreamMode::Realtime },
        stale_after: Duration::from_millis(a.netft_stale_ms),
        range,
        ..NetFtSettings::new(netft)
    };
    // On stderr, one line a script can wait for (the port, when `--robot-listen` asked for port 0).
    let announce = |at: std::net::SocketAddr| eprintln!("RSI streamer listening on {at}");
    blindfold_cell::open_network(rsi, settings, connect_timeout, sensor, limits, announce)
        .with_context(|| format!("opening the hardware cell (robot on {listen}, Net F/T at {netft})"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn netft_calibration_reports_the_unit_code_as_given() {
        assert!(netft_calibration("2,3,1000000,1000000").is_ok());
        let e = netft_calibration("258,3,1,1").unwrap_err().to_string();
        assert!(e.contains("258"), "{e}");
        assert!(netft_calibration("2,3,1").is_err());
        assert!(netft_calibration("2,3,0,1").is_err());
    }
}
