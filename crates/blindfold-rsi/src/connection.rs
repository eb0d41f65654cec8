//! Connection layer: the UDP socket the robot talks to.
//!
//! The robot is the client: it sends one datagram per cycle and expects the reply, within the
//! cycle, at the datagram's source address. Only datagrams from the configured robot address are
//! obeyed; the rest are counted by the caller and ignored. The receive buffer and the reply writer
//! are owned here and reused: receiving and replying never allocate.

use crate::clock::{Clock, SystemClock};
use crate::frame::{Cartesian, FrameError, MAX_FRAME_LEN, ReplyWriter, RobotFrame};
use std::io;
use std::net::{IpAddr, SocketAddr, UdpSocket};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What one receive produced.
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(clippy::large_enum_variant)] // returned by value once per cycle; boxing would allocate
pub enum Received {
    /// A valid frame from the robot, its source address and when it was received.
    Frame(RobotFrame, SocketAddr, Instant),
    /// A datagram from an address other than the robot's.
    Foreign(SocketAddr),
    /// A datagram from the robot that failed the check or the parse.
    Malformed(FrameError),
    /// Nothing arrived within the socket's read timeout.
    TimedOut,
}

/// The PC's end of an RSI link.
#[derive(Debug)]
pub struct RsiConnection {
    socket: UdpSocket,
    robot_ip: IpAddr,
    robot_port: Option<u16>,
    // One byte more than the limit, so that an oversized datagram is seen as such rather than
    // silently truncated to a valid-looking length.
    buf: Box<[u8; MAX_FRAME_LEN + 1]>,
    writer: ReplyWriter,
    clock: Arc<dyn Clock>,
}

impl RsiConnection {
    /// Binds `listen` and accepts frames only from `robot_ip` (and `robot_port` if given).
    /// `read_timeout` bounds each [`RsiConnection::recv`].
    ///
    /// # Errors
    /// Socket errors.
    pub fn bind(
        listen: SocketAddr,
        robot_ip: IpAddr,
        robot_port: Option<u16>,
        read_timeout: Duration,
    ) -> io::Result<Self> {
        let socket = UdpSocket::bind(listen)?;
        socket.set_read_timeout(Some(read_timeout.max(Duration::from_micros(100))))?;
        Ok(RsiConnection {
            socket,
            robot_ip,
            robot_port,
            buf: Box::new([0; MAX_FRAME_LEN + 1]),
            writer: ReplyWriter::new(),
            clock: Arc::new(SystemClock),
        })
    }

    /// The same connection reading `clock` for the receive time of each frame.
    pub fn with_clock(mut self, clock: Arc<dyn Clock>) -> Self {
        self.clock = clock;
        self
    }

    /// The bound address (useful with port 0).
    ///
    /// # Errors
    /// Socket errors.
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Receives one datagram (waits at most the read timeout).
    ///
    /// # Errors
    /// Socket errors other than a timeout.
    pub fn recv(&mut self) -> io::Result<Received> {
        let (n, from) = match self.socket.recv_from(&mut self.buf[..]) {
            Ok(x) => x,
            Err(e) if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut) => {
                return Ok(Received::TimedOut);
            }
            // On some platforms an ICMP port-unreachable from an earlier reply surfaces here.
            Err(e) if e.kind() == io::ErrorKind::ConnectionReset => return Ok(Received::TimedOut),
            Err(e) => return Err(e),
        };
        let at = self.clock.now();
        if from.ip() != self.robot_ip || self.robot_port.is_some_and(|p| p != from.port()) {
            return Ok(Received::Foreign(from));
        }
        Ok(match RobotFrame::parse(&self.buf[..n]) {
            Ok(f) => Received::Frame(f, from, at),
            Err(e) => Received::Malformed(e),
        })
    }

    /// Sends the reply for cycle `ipoc` with correction `korr` to `to`.
    ///
    /// # Errors
    /// Socket errors; [`FrameError::BufferFull`] as `InvalidData`.
    pub fn reply(&mut self, to: SocketAddr, sentype: &str, korr: &Cartesian, ipoc: u64) -> io::Result<()> {
        let bytes =
            self.writer.write(sentype, korr, ipoc).map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))?;
        self.socket.send_to(bytes, to)?;
        Ok(())
    }
}
