//! Frame layer: RDT requests, records and the calibration exchange, bytes <-> typed values.
//!
//! Everything is big-endian. Decoders check the length first (the cheap completeness check) and
//! return a typed [`FrameError`] for anything else; they never panic and never allocate.

/// The RDT request header.
pub const RDT_HEADER: u16 = 0x1234;
/// Size of an RDT request, bytes.
pub const REQUEST_LEN: usize = 8;
/// Size of one RDT record, bytes.
pub const RECORD_LEN: usize = 36;
/// Most records accepted in one datagram (buffered mode): 40 records = 1440 bytes, one Ethernet
/// frame, which is what the Net F/T sends.
pub const MAX_RECORDS_PER_DATAGRAM: usize = 40;
/// Size of the READCALINFO request, bytes.
pub const CALIB_REQUEST_LEN: usize = 20;
/// Size of the READCALINFO reply, bytes.
pub const CALIB_REPLY_LEN: usize = 24;
/// The READCALINFO command byte.
pub const READCALINFO: u8 = 1;
/// The header of a READCALINFO reply.
pub const CALIB_HEADER: u16 = 0x1234;

/// Errors of the frame layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum FrameError {
    /// The datagram has the wrong length.
    #[error("datagram of {len} bytes: expected {expected}")]
    WrongLength {
        /// Its length.
        len: usize,
        /// What was expected.
        expected: &'static str,
    },
    /// The header is not 0x1234.
    #[error("bad header {0:#06x}, expected 0x1234")]
    BadHeader(u16),
    /// Unknown request command.
    #[error("unknown RDT command {0:#06x}")]
    UnknownCommand(u16),
    /// Unknown calibration request command byte.
    #[error("unknown calibration command {0}")]
    UnknownCalibCommand(u8),
}

/// RDT commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// 0x0000: stop streaming.
    Stop,
    /// 0x0002: start real-time streaming (one record per datagram).
    StartRealtime,
    /// 0x0003: start buffered streaming (several records per datagram).
    StartBuffered,
    /// 0x0042: set the software bias to the current reading.
    SetBias,
}

impl Command {
    /// The wire code.
    pub fn code(self) -> u16 {
        match self {
            Command::Stop => 0x0000,
            Command::StartRealtime => 0x0002,
            Command::StartBuffered => 0x0003,
            Command::SetBias => 0x0042,
        }
    }

    /// From the wire code.
    pub fn from_code(c: u16) -> Option<Self> {
        Some(match c {
            0x0000 => Command::Stop,
            0x0002 => Command::StartRealtime,
            0x0003 => Command::StartBuffered,
            0x0042 => Command::SetBias,
            _ => return None,
        })
    }
}

/// An RDT request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Request {
    /// The command.
    pub command: Command,
    /// Samples to send, 0 = until stopped.
    pub sample_count: u32,
}

impl Request {
    /// The 8 bytes on the wire.
    pub fn encode(&self) -> [u8; REQUEST_LEN] {
        let mut b = [0; REQUEST_LEN];
        b[0..2].copy_from_slice(&RDT_HEADER.to_be_bytes());
        b[2..4].copy_from_slice(&self.command.code().to_be_bytes());
        b[4..8].copy_from_slice(&self.sample_count.to_be_bytes());
        b
    }

    /// Decodes a request (the emulator's side).
    ///
    /// # Errors
    /// [`FrameError`] for a wrong length, header or command.
    pub fn decode(d: &[u8]) -> Result<Request, FrameError> {
        let b: &[u8; REQUEST_LEN] =
            d.try_into().map_err(|_| FrameError::WrongLength { len: d.len(), expected: "8" })?;
        let header = u16::from_be_bytes([b[0], b[1]]);
        if header != RDT_HEADER {
            return Err(FrameError::BadHeader(header));
        }
        let code = u16::from_be_bytes([b[2], b[3]]);
        let command = Command::from_code(code).ok_or(FrameError::UnknownCommand(code))?;
        Ok(Request { command, sample_count: u32::from_be_bytes([b[4], b[5], b[6], b[7]]) })
    }
}

/// One RDT record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Record {
    /// Sequence number of the datagram stream (detects loss and reordering); wraps.
    pub rdt_sequence: u32,
    /// The sensor's internal sample counter (shows it is alive); wraps.
    pub ft_sequence: u32,
    /// Status word: 0 is healthy.
    pub status: u32,
    /// Fx, Fy, Fz, Tx, Ty, Tz in counts.
    pub counts: [i32; 6],
}

impl Record {
    /// The 36 bytes on the wire.
    pub fn encode(&self) -> [u8; RECORD_LEN] {
        let mut b = [0; RECORD_LEN];
        b[0..4].copy_from_slice(&self.rdt_sequence.to_be_bytes());
        b[4..8].copy_from_slice(&self.ft_sequence.to_be_bytes());
        b[8..12].copy_from_slice(&self.status.to_be_bytes());
        for (i, c) in self.counts.iter().enumerate() {
            b[12 + 4 * i..16 + 4 * i].copy_from_slice(&c.to_be_bytes());
        }
        b
    }

    /// Decodes exactly one record.
    ///
    /// # Errors
    /// [`FrameError::WrongLength`] unless `d` is 36 bytes.
    pub fn decode(d: &[u8]) -> Result<Record, FrameError> {
        let b: &[u8; RECORD_LEN] =
            d.try_into().map_err(|_| FrameError::WrongLength { len: d.len(), expected: "36" })?;
        let u = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
        Ok(Record {
            rdt_sequence: u(0),
            ft_sequence: u(4),
            status: u(8),
            counts: std::array::from_fn(|k| u(12 + 4 * k) as i32),
        })
    }
}

/// The records of one datagram: a non-zero multiple of 36 bytes, at most
/// [`MAX_RECORDS_PER_DATAGRAM`] records.
///
/// # Errors
/// [`FrameError::WrongLength`] otherwise.
pub fn records(d: &[u8]) -> Result<impl Iterator<Item = Record> + '_, FrameError> {
    if d.is_empty() || !d.len().is_multiple_of(RECORD_LEN) || d.len() > RECORD_LEN * MAX_RECORDS_PER_DATAGRAM {
        return Err(FrameError::WrongLength { len: d.len(), expected: "a multiple of 36, 36 to 1440" });
    }
    Ok(d.chunks_exact(RECORD_LEN).map(|c| Record::decode(c).unwrap_or_default()))
}

/// The READCALINFO request: command byte 1, then 19 reserved zero bytes.
pub fn encode_calib_request() -> [u8; CALIB_REQUEST_LEN] {
    let mut b = [0; CALIB_REQUEST_LEN];
    b[0] = READCALINFO;
    b
}

/// Checks a READCALINFO request (the emulator's side).
///
/// # Errors
/// [`FrameError`] for a wrong length or command byte.
pub fn decode_calib_request(d: &[u8]) -> Result<(), FrameError> {
    if d.len() != CALIB_REQUEST_LEN {
        return Err(FrameError::WrongLength { len: d.len(), expected: "20" });
    }
    if d[0] != READCALINFO {
        return Err(FrameError::UnknownCalibCommand(d[0]));
    }
    Ok(())
}

/// The READCALINFO reply, raw (unit codes not yet interpreted).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CalibReply {
    /// Force unit code (1 lbf, 2 N, 3 klbf, 4 kN, 5 kgf, 6 gf).
    pub force_units: u8,
    /// Torque unit code (1 lbf in, 2 lbf ft, 3 N m, 4 N mm, 5 kgf cm, 6 kN m).
    pub torque_units: u8,
    /// Counts per force unit.
    pub counts_per_force: u32,
    /// Counts per torque unit.
    pub counts_per_torque: u32,
    /// Per-axis scale factors (kept for completeness; RDT counts do not use them).
    pub scale_factors: [u16; 6],
}

impl CalibReply {
    /// The 24 bytes on the wire.
    pub fn encode(&self) -> [u8; CALIB_REPLY_LEN] {
        let mut b = [0; CALIB_REPLY_LEN];
        b[0..2].copy_from_slice(&CALIB_HEADER.to_be_bytes());
        b[2] = self.force_units;
        b[3] = self.torque_units;
        b[4..8].copy_from_slice(&self.counts_per_force.to_be_bytes());
        b[8..12].copy_from_slice(&self.counts_per_torque.to_be_bytes());
        for (i, s) in self.scale_factors.iter().enumerate() {
            b[12 + 2 * i..14 + 2 * i].copy_from_slice(&s.to_be_bytes());
        }
        b
    }

    /// Decodes a reply.
    ///
    /// # Errors
    /// [`FrameError`] for a wrong length or header.
    pub fn decode(d: &[u8]) -> Result<CalibReply, FrameError> {
        let b: &[u8; CALIB_REPLY_LEN] =
            d.try_into().map_err(|_| FrameError::WrongLength { len: d.len(), expected: "24" })?;
        let header = u16::from_be_bytes([b[0], b[1]]);
        if header != CALIB_HEADER {
            return Err(FrameError::BadHeader(header));
        }
        let u = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
        Ok(CalibReply {
            force_units: b[2],
            torque_units: b[3],
            counts_per_force: u(4),
            counts_per_torque: u(8),
            scale_factors: std::array::from_fn(|k| u16::from_be_bytes([b[12 + 2 * k], b[13 + 2 * k]])),
        })
    }
}
