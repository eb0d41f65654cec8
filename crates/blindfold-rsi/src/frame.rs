//! Frame layer: RSI datagrams <-> typed messages, with no allocation.
//!
//! - [`check_robot_frame`] is the cheap completeness check done before any parsing: size limit,
//!   `<Rob` at the start and `</Rob>` at the end (a truncated datagram fails here).
//! - [`RobotFrame::parse`] reads what the robot sent: the elements the controller's configuration
//!   chose to include (`RIst`, `RSol`, `AIPos`, `ASPos`, `Delay`) and the mandatory `IPOC`.
//!   Unknown elements and attributes are skipped, so a richer configuration still parses.
//! - [`ReplyWriter`] formats the `<Sen>` reply into a fixed buffer it owns.
//!
//! The emulator's side of the protocol ([`RobotFrameWriter`], [`SensorReply::parse`]) lives here
//! too, so both directions are tested against the same code.

use crate::xml::{Attributes, Token, Tokenizer, XmlError};
use std::fmt::Write as _;

/// Largest datagram accepted, bytes. A full RSI frame with every standard element is about
/// 600 bytes; 4 KiB leaves room for user-configured extra elements and still bounds the work a
/// hostile datagram can cause.
pub const MAX_FRAME_LEN: usize = 4096;

/// Errors of the frame layer. Each carries what is needed to find the fault in a capture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum FrameError {
    /// The datagram was empty (or whitespace only).
    #[error("empty datagram")]
    Empty,
    /// The datagram exceeds [`MAX_FRAME_LEN`].
    #[error("datagram of {len} bytes exceeds the limit of {max} bytes")]
    TooLarge {
        /// Its length (or at least this many bytes).
        len: usize,
        /// The limit.
        max: usize,
    },
    /// The datagram does not start with the expected root or does not end with its closing tag
    /// (truncated).
    #[error("incomplete datagram: expected <{root}> ... </{root}>")]
    Incomplete {
        /// The root element expected (`Rob` or `Sen`).
        root: &'static str,
    },
    /// The XML is malformed.
    #[error("malformed XML near byte {offset}")]
    Malformed {
        /// Byte offset where the tokenizer stopped.
        offset: usize,
    },
    /// The mandatory `IPOC` element is missing.
    #[error("missing <IPOC>")]
    MissingIpoc,
    /// A required attribute is missing from an element.
    #[error("element <{element}> lacks attribute {attribute}")]
    MissingAttribute {
        /// Element name.
        element: &'static str,
        /// Attribute name.
        attribute: &'static str,
    },
    /// A value is not a number (or not finite).
    #[error("element <{element}>: {attribute} is not a finite number")]
    BadNumber {
        /// Element name.
        element: &'static str,
        /// Attribute name (`text` for element content).
        attribute: &'static str,
    },
    /// The sensor type of a reply differs from the expected one.
    #[error("reply Type does not match the configured SENTYPE")]
    WrongSenType,
    /// The output buffer is too small for the reply (a configuration error: very long SENTYPE).
    #[error("reply does not fit in {capacity} bytes")]
    BufferFull {
        /// Buffer capacity.
        capacity: usize,
    },
}

/// A Cartesian pose or correction as RSI writes it: X, Y, Z in mm; A, B, C in degrees (Euler
/// angles about Z, Y', X'').
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Cartesian {
    /// X, mm.
    pub x_mm: f64,
    /// Y, mm.
    pub y_mm: f64,
    /// Z, mm.
    pub z_mm: f64,
    /// A (about Z), degrees.
    pub a_deg: f64,
    /// B (about Y'), degrees.
    pub b_deg: f64,
    /// C (about X''), degrees.
    pub c_deg: f64,
}

impl Cartesian {
    /// All zeros: the explicit "no correction this cycle".
    pub const ZERO: Cartesian = Cartesian { x_mm: 0.0, y_mm: 0.0, z_mm: 0.0, a_deg: 0.0, b_deg: 0.0, c_deg: 0.0 };

    /// `[x, y, z, a, b, c]`.
    pub fn to_array(&self) -> [f64; 6] {
        [self.x_mm, self.y_mm, self.z_mm, self.a_deg, self.b_deg, self.c_deg]
    }

    /// From `[x, y, z, a, b, c]`.
    pub fn from_array(v: [f64; 6]) -> Self {
        Cartesian { x_mm: v[0], y_mm: v[1], z_mm: v[2], a_deg: v[3], b_deg: v[4], c_deg: v[5] }
    }

    /// Whether all six values are zero.
    pub fn is_zero(&self) -> bool {
        self.to_array().iter().all(|&v| v == 0.0)
    }
}

/// What the robot sent in one cycle. Elements absent from the datagram are `None`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RobotFrame {
    /// The cycle's timestamp, echoed verbatim in the reply. Opaque.
    pub ipoc: u64,
    /// `RIst`: actual Cartesian pose.
    pub actual: Option<Cartesian>,
    /// `RSol`: Cartesian setpoint.
    pub setpoint: Option<Cartesian>,
    /// `AIPos`: actual axis angles A1..A6, degrees.
    pub axes_actual: Option<[f64; 6]>,
    /// `ASPos`: axis setpoints A1..A6, degrees.
    pub axes_setpoint: Option<[f64; 6]>,
    /// `Delay D`: the robot's count of late replies.
    pub delay: Option<u64>,
}

const XYZABC: [&str; 6] = ["X", "Y", "Z", "A", "B", "C"];
const AXES: [&str; 6] = ["A1", "A2", "A3", "A4", "A5", "A6"];

/// The cheap completeness check done before parsing a robot datagram.
///
/// # Errors
/// [`FrameError::Empty`], [`FrameError::TooLarge`] or [`FrameError::Incomplete`].
pub fn check_robot_frame(datagram: &[u8]) -> Result<(), FrameError> {
    check_root(datagram, b"<Rob", b"</Rob>", "Rob")
}

fn check_root(d: &[u8], open: &[u8], close: &[u8], root: &'static str) -> Result<(), FrameError> {
    if d.len() > MAX_FRAME_LEN {
        return Err(FrameError::TooLarge { len: d.len(), max: MAX_FRAME_LEN });
    }
    let t = d.trim_ascii();
    if t.is_empty() {
        return Err(FrameError::Empty);
    }
    // The XML declaration, if present, comes before the root.
    let body = if t.starts_with(b"<?") {
        match t.windows(2).position(|w| w == b"?>") {
            Some(p) => t[p + 2..].trim_ascii_start(),
            None => return Err(FrameError::Incomplete { root }),
        }
    } else {
        t
    };
    let opens = body.starts_with(open) && body.get(open.len()).is_some_and(|&b| b == b'>' || b.is_ascii_whitespace());
    if !opens || !body.ends_with(close) {
        return Err(FrameError::Incomplete { root });
    }
    Ok(())
}

fn number(v: &[u8], element: &'static str, attribute: &'static str) -> Result<f64, FrameError> {
    std::str::from_utf8(v)
        .ok()
        .and_then(|s| s.trim().parse::<f64>().ok())
        .filter(|x| x.is_finite())
        .ok_or(FrameError::BadNumber { element, attribute })
}

fn six(attrs: &[u8], names: &[&'static str; 6], element: &'static str) -> Result<[f64; 6], FrameError> {
    let mut out = [f64::NAN; 6];
    let mut seen = [false; 6];
    let mut it = Attributes::new(attrs);
    while let Some(a) = it.next_attr() {
        let (name, value) = a.map_err(|_| FrameError::Malformed { offset: 0 })?;
        if let Some(i) = names.iter().position(|n| n.as_bytes() == name) {
            out[i] = number(value, element, names[i])?;
            seen[i] = true;
        }
    }
    match seen.iter().position(|s| !s) {
        Some(i) => Err(FrameError::MissingAttribute { element, attribute: names[i] }),
        None => Ok(out),
    }
}

fn attr<'a>(attrs: &'a [u8], wanted: &str) -> Option<&'a [u8]> {
    let mut it = Attributes::new(attrs);
    while let Some(Ok((n, v))) = it.next_attr() {
        if n == wanted.as_bytes() {
            return Some(v);
        }
    }
    None
}

fn parse_ipoc(text: &[u8]) -> Result<u64, FrameError> {
    std::str::from_utf8(text)
        .ok()
        .and_then(|s| s.trim().parse::<u64>().ok())
        .ok_or(FrameError::BadNumber { element: "IPOC", attribute: "text" })
}

/// Walks the children of the root: calls `on_child(name, attrs)` for each direct child start
/// tag, and returns the text of the direct child `IPOC`, skipping deeper nesting.
fn walk<'a>(
    datagram: &'a [u8],
    root: &'static str,
    mut on_child: impl FnMut(&'a [u8], &'a [u8]) -> Result<(), FrameError>,
) -> Result<Option<&'a [u8]>, FrameError> {
    let mut tok = Tokenizer::new(datagram);
    let mut depth = 0usize;
    let mut in_ipoc = false;
    let mut ipoc = None;
    let mut seen_root = false;
    loop {
        let t = match tok.next_token() {
            Ok(Some(t)) => t,
            Ok(None) => break,
            Err(XmlError::Unterminated) => return Err(FrameError::Incomplete { root }),
            Err(XmlError::Malformed) => return Err(FrameError::Malformed { offset: 0 }),
        };
        match t {
            Token::Start { name, attrs, empty } => {
                if depth == 0 {
                    if seen_root || name != root.as_bytes() || empty {
                        return Err(FrameError::Incomplete { root });
                    }
                    seen_root = true;
                } else if depth == 1 {
                    if name == b"IPOC" {
                        in_ipoc = !empty;
                    } else {
                        on_child(name, attrs)?;
                    }
                }
                if !empty {
                    depth += 1;
                }
            }
            Token::End(_) => {
                if depth == 0 {
                    return Err(FrameError::Malformed { offset: 0 });
                }
                depth -= 1;
                in_ipoc = false;
            }
            Token::Text(text) => {
                if in_ipoc && depth == 2 {
                    ipoc = Some(text);
                } else if depth == 0 {
                    return Err(FrameError::Malformed { offset: 0 });
                }
            }
        }
    }
    if depth != 0 || !seen_root {
        return Err(FrameError::Incomplete { root });
    }
    Ok(ipoc)
}

impl RobotFrame {
    /// Checks and parses one robot datagram. Never allocates.
    ///
    /// # Errors
    /// Any [`FrameError`]: the datagram is then ignored by the connection layer and counted.
    pub fn parse(datagram: &[u8]) -> Result<RobotFrame, FrameError> {
        check_robot_frame(datagram)?;
        let mut f = RobotFrame::default();
        let ipoc = walk(datagram, "Rob", |name, attrs| {
            match name {
                b"RIst" => f.actual = Some(Cartesian::from_array(six(attrs, &XYZABC, "RIst")?)),
                b"RSol" => f.setpoint = Some(Cartesian::from_array(six(attrs, &XYZABC, "RSol")?)),
                b"AIPos" => f.axes_actual = Some(six(attrs, &AXES, "AIPos")?),
                b"ASPos" => f.axes_setpoint = Some(six(attrs, &AXES, "ASPos")?),
                b"Delay" => {
                    let d =
                        attr(attrs, "D").ok_or(FrameError::MissingAttribute { element: "Delay", attribute: "D" })?;
                    let d = number(d, "Delay", "D")?;
                    // 2^64 and beyond would saturate in the cast: a made-up count, not the robot's.
                    if d < 0.0 || d.fract() != 0.0 || d >= 18_446_744_073_709_551_616.0 {
                        return Err(FrameError::BadNumber { element: "Delay", attribute: "D" });
                    }
                    f.delay = Some(d as u64);
                }
                _ => {}
            }
            Ok(())
        })?;
        f.ipoc = parse_ipoc(ipoc.ok_or(FrameError::MissingIpoc)?)?;
        Ok(f)
    }
}

/// A fixed-capacity byte buffer implementing `fmt::Write`; overflowing it is an error, never a
/// reallocation.
#[derive(Debug)]
struct FixedBuf<const N: usize> {
    buf: [u8; N],
    len: usize,
}

impl<const N: usize> FixedBuf<N> {
    const fn new() -> Self {
        FixedBuf { buf: [0; N], len: 0 }
    }
}

impl<const N: usize> std::fmt::Write for FixedBuf<N> {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let end = self.len + s.len();
        if end > N {
            return Err(std::fmt::Error);
        }
        self.buf[self.len..end].copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

/// Decimal places written for each correction value: 1e-4 mm and 1e-4 degrees, finer than any
/// robot's repeatability, so the rounding never shows up in a motion. The streamer plans every
/// correction in whole wire units (`crate::plan`), so what it sends is already on this grid and
/// what the robot executes is exactly what it accounted for; [`round_to_wire`] puts any other
/// value on the grid the same way.
pub const DECIMALS: usize = 4;

/// Rounds to the resolution the wire carries (see [`DECIMALS`]).
pub fn round_to_wire(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}

fn write_xyzabc(w: &mut impl std::fmt::Write, tag: &str, c: &Cartesian) -> std::fmt::Result {
    write!(
        w,
        "<{tag} X=\"{:.d$}\" Y=\"{:.d$}\" Z=\"{:.d$}\" A=\"{:.d$}\" B=\"{:.d$}\" C=\"{:.d$}\"/>",
        c.x_mm,
        c.y_mm,
        c.z_mm,
        c.a_deg,
        c.b_deg,
        c.c_deg,
        d = DECIMALS
    )
}

/// Capacity of a reply buffer, bytes. The reply is about 120 bytes plus the SENTYPE; correction
/// values are bounded by the configured limits, so 512 bytes is never reached by a valid
/// configuration.
pub const REPLY_CAPACITY: usize = 512;

/// Writes `<Sen Type="..."><RKorr .../><IPOC>..</IPOC></Sen>` replies into a buffer it owns and
/// reuses, without allocation.
#[derive(Debug)]
pub struct ReplyWriter {
    out: FixedBuf<REPLY_CAPACITY>,
}

impl Default for ReplyWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl ReplyWriter {
    /// An empty writer.
    pub const fn new() -> Self {
        ReplyWriter { out: FixedBuf::new() }
    }

    /// Formats the reply for cycle `ipoc` with correction `korr` and returns its bytes.
    ///
    /// # Errors
    /// [`FrameError::BufferFull`] if it does not fit (only with an absurdly long `sentype`).
    pub fn write(&mut self, sentype: &str, korr: &Cartesian, ipoc: u64) -> Result<&[u8], FrameError> {
        self.out.len = 0;
        let w = &mut self.out;
        let r = write!(w, "<Sen Type=\"{sentype}\">")
            .and_then(|()| write_xyzabc(w, "RKorr", korr))
            .and_then(|()| write!(w, "<IPOC>{ipoc}</IPOC></Sen>"));
        r.map_err(|_| FrameError::BufferFull { capacity: REPLY_CAPACITY })?;
        Ok(&self.out.buf[..self.out.len])
    }
}

/// The PC's reply as the robot (emulator) reads it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorReply {
    /// The echoed IPOC.
    pub ipoc: u64,
    /// `RKorr`: the correction for this cycle (zero if the element is absent).
    pub correction: Cartesian,
}

impl SensorReply {
    /// Parses a reply and checks its `Type` against `sentype`. Never allocates.
    ///
    /// # Errors
    /// Any [`FrameError`].
    pub fn parse(datagram: &[u8], sentype: &str) -> Result<SensorReply, FrameError> {
        check_root(datagram, b"<Sen", b"</Sen>", "Sen")?;
        // The root's own attributes: find the Type of the first tag.
        let mut tok = Tokenizer::new(datagram);
        let root_attrs = match tok.next_token() {
            Ok(Some(Token::Start { attrs, .. })) => attrs,
            _ => return Err(FrameError::Incomplete { root: "Sen" }),
        };
        if attr(root_attrs, "Type") != Some(sentype.as_bytes()) {
            return Err(FrameError::WrongSenType);
        }
        let mut correction = Cartesian::ZERO;
        let ipoc = walk(datagram, "Sen", |name, attrs| {
            if name == b"RKorr" {
                correction = Cartesian::from_array(six(attrs, &XYZABC, "RKorr")?);
            }
            Ok(())
        })?;
        Ok(SensorReply { ipoc: parse_ipoc(ipoc.ok_or(FrameError::MissingIpoc)?)?, correction })
    }
}

/// Capacity of a robot frame written by [`RobotFrameWriter`], bytes.
pub const ROBOT_FRAME_CAPACITY: usize = 1024;

/// Writes robot datagrams (the emulator's side) into a buffer it owns, without allocation.
#[derive(Debug)]
pub struct RobotFrameWriter {
    out: FixedBuf<ROBOT_FRAME_CAPACITY>,
}

impl Default for RobotFrameWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl RobotFrameWriter {
    /// An empty writer.
    pub const fn new() -> Self {
        RobotFrameWriter { out: FixedBuf::new() }
    }

    /// Formats `frame` as `<Rob TYPE="KUKA">...</Rob>`, with the elements that are `Some`.
    ///
    /// # Errors
    /// [`FrameError::BufferFull`] if the values are so large that the frame does not fit.
    pub fn write(&mut self, frame: &RobotFrame) -> Result<&[u8], FrameError> {
        self.out.len = 0;
        let w = &mut self.out;
        let axes = |w: &mut FixedBuf<ROBOT_FRAME_CAPACITY>, tag: &str, a: &[f64; 6]| {
            write!(
                w,
                "<{tag} A1=\"{:.4}\" A2=\"{:.4}\" A3=\"{:.4}\" A4=\"{:.4}\" A5=\"{:.4}\" A6=\"{:.4}\"/>",
                a[0], a[1], a[2], a[3], a[4], a[5]
            )
        };
        let r = (|| {
            w.write_str("<Rob TYPE=\"KUKA\">")?;
            if let Some(c) = &frame.actual {
                write_xyzabc(w, "RIst", c)?;
            }
            if let Some(c) = &frame.setpoint {
                write_xyzabc(w, "RSol", c)?;
            }
            if let Some(a) = &frame.axes_actual {
                axes(w, "AIPos", a)?;
            }
            if let Some(a) = &frame.axes_setpoint {
                axes(w, "ASPos", a)?;
            }
            if let Some(d) = frame.delay {
                write!(w, "<Delay D=\"{d}\"/>")?;
            }
            write!(w, "<IPOC>{}</IPOC></Rob>", frame.ipoc)
        })();
        r.map_err(|_| FrameError::BufferFull { capacity: ROBOT_FRAME_CAPACITY })?;
        Ok(&self.out.buf[..self.out.len])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = "<Rob TYPE=\"KUKA\"><RIst X=\"445.5\" Y=\"-0.25\" Z=\"790.0\" A=\"180.0\" B=\"0.0\" \
        C=\"180.0\"/><RSol X=\"445.5\" Y=\"-0.25\" Z=\"790.0\" A=\"180.0\" B=\"0.0\" C=\"180.0\"/><AIPos \
        A1=\"0.0\" A2=\"-90.0\" A3=\"90.0\" A4=\"0.0\" A5=\"90.0\" A6=\"0.0\"/><ASPos A1=\"0.0\" A2=\"-90.0\" \
        A3=\"90.0\" A4=\"0.0\" A5=\"90.0\" A6=\"0.0\"/><Delay D=\"0\"/><IPOC>123645634563</IPOC></Rob>";

    #[test]
    fn parses_the_documented_frame() {
        let f = RobotFrame::parse(SAMPLE.as_bytes()).unwrap();
        assert_eq!(f.ipoc, 123_645_634_563);
        assert_eq!(f.actual.unwrap().y_mm, -0.25);
        assert_eq!(f.setpoint.unwrap().c_deg, 180.0);
        assert_eq!(f.axes_actual.unwrap()[1], -90.0);
        assert_eq!(f.axes_setpoint.unwrap()[4], 90.0);
        assert_eq!(f.delay, Some(0));
    }

    #[test]
    fn reply_has_the_documented_shape() {
        let mut w = ReplyWriter::new();
        let r = w.write("ImFree", &Cartesian::ZERO, 123_645_634_563).unwrap();
        assert_eq!(
            std::str::from_utf8(r).unwrap(),
            "<Sen Type=\"ImFree\"><RKorr X=\"0.0000\" Y=\"0.0000\" Z=\"0.0000\" A=\"0.0000\" B=\"0.0000\" \
             C=\"0.0000\"/><IPOC>123645634563</IPOC></Sen>"
        );
    }

    #[test]
    fn rounding_to_wire_is_what_the_wire_carries() {
        let v = 0.123_456_789;
        let mut w = ReplyWriter::new();
        let c = Cartesian { x_mm: round_to_wire(v), ..Cartesian::ZERO };
        let r = SensorReply::parse(w.write("S", &c, 1).unwrap(), "S").unwrap();
        assert_eq!(r.correction.x_mm, round_to_wire(v));
    }

    #[test]
    fn round_to_wire_keeps_four_decimals_rounding_half_away_from_zero() {
        assert_eq!(round_to_wire(0.123_456), 0.1235);
        assert_eq!(round_to_wire(1.234_49), 1.2345);
        assert_eq!(round_to_wire(-0.000_05), -0.0001);
        assert_eq!(round_to_wire(-2.5), -2.5);
        assert_eq!(round_to_wire(0.000_04), 0.0);
    }

    #[test]
    fn a_fixed_buffer_takes_exactly_its_size() {
        use std::fmt::Write as _;
        let mut b = FixedBuf::<4>::new();
        assert!(b.write_str("abcd").is_ok());
        assert!(b.write_str("e").is_err());
        assert_eq!(&b.buf[..b.len], b"abcd");
    }

    #[test]
    fn a_frame_of_exactly_the_largest_size_is_accepted() {
        let frame = b"<Rob Type=\"KUKA\"><IPOC>5</IPOC></Rob>";
        let mut d = frame.to_vec();
        d.resize(MAX_FRAME_LEN, b' ');
        assert_eq!(RobotFrame::parse(&d).unwrap().ipoc, 5);
        d.push(b' ');
        assert!(matches!(RobotFrame::parse(&d), Err(FrameError::TooLarge { .. })));
    }

    #[test]
    fn the_root_must_be_named_open_once_and_close() {
        // Another root name that happens to end like ours.
        assert!(check_robot_frame(b"<Rox ><IPOC>5</IPOC></Rob>").is_err());
        // A second root after the first.
        assert!(RobotFrame::parse(b"<Rob><IPOC>5</IPOC></Rob><Rob></Rob>").is_err());
        // An element left open inside the root.
        assert!(
            RobotFrame::parse(b"<Rob><IPOC>5</IPOC><RIst X=\"1\" Y=\"0\" Z=\"0\" A=\"0\" B=\"0\" C=\"0\"></Rob>")
                .is_err()
        );
    }

    #[test]
    fn only_the_text_of_ipoc_is_the_cycle_number() {
        let f = RobotFrame::parse(b"<Rob><IPOC>5</IPOC><Note>7</Note></Rob>").unwrap();
        assert_eq!(f.ipoc, 5);
    }
}
