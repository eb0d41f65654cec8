//! Byte-level tests of the RSI frame layer: valid, malformed, truncated and oversized datagrams.

use blindfold_rsi::frame::{MAX_FRAME_LEN, check_robot_frame};
use blindfold_rsi::{Cartesian, FrameError, ReplyWriter, RobotFrame, RobotFrameWriter, SensorReply};

const FULL: &str = "<Rob TYPE=\"KUKA\"><RIst X=\"445.5\" Y=\"0.0\" Z=\"790.0\" A=\"180.0\" B=\"0.0\" C=\"180.0\"/>\
<RSol X=\"445.5\" Y=\"0.0\" Z=\"790.0\" A=\"180.0\" B=\"0.0\" C=\"180.0\"/>\
<AIPos A1=\"0.0\" A2=\"-90.0\" A3=\"90.0\" A4=\"0.0\" A5=\"90.0\" A6=\"0.0\"/>\
<ASPos A1=\"0.0\" A2=\"-90.0\" A3=\"90.0\" A4=\"0.0\" A5=\"90.0\" A6=\"0.0\"/>\
<Delay D=\"3\"/><IPOC>123645634563</IPOC></Rob>";

#[test]
fn ipoc_is_opaque_u64_echoed_verbatim() {
    for ipoc in [0u64, 1, 123_645_634_563, u64::MAX] {
        let d = format!("<Rob TYPE=\"KUKA\"><IPOC>{ipoc}</IPOC></Rob>");
        let f = RobotFrame::parse(d.as_bytes()).unwrap();
        assert_eq!(f.ipoc, ipoc);
        let mut w = ReplyWriter::new();
        let reply = w.write("ImFree", &Cartesian::ZERO, f.ipoc).unwrap();
        let text = std::str::from_utf8(reply).unwrap();
        assert!(text.contains(&format!("<IPOC>{ipoc}</IPOC>")), "{text}");
        assert_eq!(SensorReply::parse(reply, "ImFree").unwrap().ipoc, ipoc);
    }
}

#[test]
fn ipoc_beyond_u64_or_negative_is_rejected() {
    for bad in ["18446744073709551616", "-1", "12.5", "", "0x10"] {
        let d = format!("<Rob><IPOC>{bad}</IPOC></Rob>");
        let e = RobotFrame::parse(d.as_bytes()).unwrap_err();
        assert!(matches!(e, FrameError::BadNumber { element: "IPOC", .. } | FrameError::MissingIpoc), "{bad}: {e:?}");
    }
}

#[test]
fn full_frame_parses_every_element() {
    let f = RobotFrame::parse(FULL.as_bytes()).unwrap();
    assert_eq!(f.delay, Some(3));
    assert_eq!(f.actual.unwrap().z_mm, 790.0);
    assert_eq!(f.axes_setpoint.unwrap()[2], 90.0);
}

#[test]
fn minimal_frame_leaves_absent_elements_none() {
    let f = RobotFrame::parse(b"<Rob TYPE=\"KUKA\"><IPOC>7</IPOC></Rob>").unwrap();
    assert_eq!(f, RobotFrame { ipoc: 7, ..RobotFrame::default() });
}

#[test]
fn extra_elements_attributes_nesting_whitespace_and_declaration_are_tolerated() {
    let d = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\r\n<Rob TYPE=\"KUKA\">\n  <!-- extra -->\n  \
<Tech T21=\"1.0\" T22=\"2.0\"/>\n  <RIst X='1' Y='2' Z='3' A='4' B='5' C='6' Extra='x'/>\n  \
<Digout o1=\"0\"><Nested a=\"1\"/>text</Digout>\n  <IPOC> 42 </IPOC>\n</Rob>\n";
    let f = RobotFrame::parse(d.as_bytes()).unwrap();
    assert_eq!(f.ipoc, 42);
    assert_eq!(f.actual.unwrap(), Cartesian { x_mm: 1.0, y_mm: 2.0, z_mm: 3.0, a_deg: 4.0, b_deg: 5.0, c_deg: 6.0 });
}

#[test]
fn every_truncation_of_a_valid_frame_is_rejected_without_panic() {
    let bytes = FULL.as_bytes();
    for n in 0..bytes.len() {
        assert!(RobotFrame::parse(&bytes[..n]).is_err(), "prefix of {n} bytes accepted");
    }
    assert!(RobotFrame::parse(bytes).is_ok());
}

#[test]
fn truncated_frame_fails_the_cheap_check() {
    let cut = &FULL.as_bytes()[..FULL.len() - 3];
    assert_eq!(check_robot_frame(cut), Err(FrameError::Incomplete { root: "Rob" }));
}

#[test]
fn oversized_frame_is_rejected_before_parsing() {
    let mut d = String::from("<Rob>");
    while d.len() <= MAX_FRAME_LEN {
        d.push_str("<Pad P=\"0\"/>");
    }
    d.push_str("<IPOC>1</IPOC></Rob>");
    assert!(matches!(RobotFrame::parse(d.as_bytes()), Err(FrameError::TooLarge { max: MAX_FRAME_LEN, .. })));
}

#[test]
fn empty_and_whitespace_datagrams_are_rejected() {
    assert_eq!(RobotFrame::parse(b""), Err(FrameError::Empty));
    assert_eq!(RobotFrame::parse(b" \r\n\t"), Err(FrameError::Empty));
}

#[test]
fn wrong_root_is_rejected() {
    assert!(matches!(RobotFrame::parse(b"<Sen><IPOC>1</IPOC></Sen>"), Err(FrameError::Incomplete { .. })));
    assert!(matches!(RobotFrame::parse(b"<Robot><IPOC>1</IPOC></Robot>"), Err(FrameError::Incomplete { .. })));
    assert!(RobotFrame::parse(b"<Rob><IPOC>1</IPOC></Rob><Rob><IPOC>2</IPOC></Rob>").is_err());
}

#[test]
fn missing_ipoc_is_rejected() {
    assert_eq!(RobotFrame::parse(b"<Rob TYPE=\"KUKA\"><Delay D=\"0\"/></Rob>"), Err(FrameError::MissingIpoc));
}

#[test]
fn bad_numbers_and_missing_attributes_are_typed_errors() {
    let nan = b"<Rob><RIst X=\"NaN\" Y=\"0\" Z=\"0\" A=\"0\" B=\"0\" C=\"0\"/><IPOC>1</IPOC></Rob>";
    assert_eq!(RobotFrame::parse(nan), Err(FrameError::BadNumber { element: "RIst", attribute: "X" }));
    let missing = b"<Rob><RSol X=\"0\" Y=\"0\" Z=\"0\" A=\"0\" B=\"0\"/><IPOC>1</IPOC></Rob>";
    assert_eq!(RobotFrame::parse(missing), Err(FrameError::MissingAttribute { element: "RSol", attribute: "C" }));
    let delay = b"<Rob><Delay D=\"-2\"/><IPOC>1</IPOC></Rob>";
    assert_eq!(RobotFrame::parse(delay), Err(FrameError::BadNumber { element: "Delay", attribute: "D" }));
}

#[test]
fn a_delay_count_beyond_u64_is_refused_not_saturated() {
    let huge = b"<Rob><Delay D=\"1e30\"/><IPOC>1</IPOC></Rob>";
    assert_eq!(RobotFrame::parse(huge), Err(FrameError::BadNumber { element: "Delay", attribute: "D" }));
    let big = b"<Rob><Delay D=\"1e15\"/><IPOC>1</IPOC></Rob>";
    assert_eq!(RobotFrame::parse(big).unwrap().delay, Some(1_000_000_000_000_000));
}

#[test]
fn garbage_and_binary_never_panic() {
    let cases: [&[u8]; 7] = [
        b"<Rob",
        b"<Rob></Rob>",
        b"<Rob><IPOC>1</IPOC>",
        b"<Rob><RIst X=\"1/></Rob>",
        b"<Rob><<IPOC>1</IPOC></Rob>",
        &[0xff, 0xfe, 0x00, b'<'],
        b"<Rob><IPOC>\xff</IPOC></Rob>",
    ];
    for c in cases {
        assert!(RobotFrame::parse(c).is_err(), "{:?}", String::from_utf8_lossy(c));
    }
    // A pseudo-random byte soup, deterministic.
    let mut x = 0x2545_f491_4f6c_dd1du64;
    for _ in 0..2000 {
        let mut buf =
            *b"<Rob TYPE=\"KUKA\"><RIst X=\"1\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>9</IPOC></Rob>";
        for _ in 0..3 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let i = (x % buf.len() as u64) as usize;
            buf[i] = (x >> 32) as u8;
        }
        let _ = RobotFrame::parse(&buf);
    }
}

#[test]
fn reply_round_trips_and_checks_sentype() {
    let c = Cartesian { x_mm: 0.1, y_mm: -0.05, z_mm: 0.0, a_deg: 0.0123, b_deg: 0.0, c_deg: -0.1 };
    let mut w = ReplyWriter::new();
    let r = w.write("MyType_2", &c, 99).unwrap().to_vec();
    let parsed = SensorReply::parse(&r, "MyType_2").unwrap();
    assert_eq!(parsed.correction, c);
    assert_eq!(parsed.ipoc, 99);
    assert_eq!(SensorReply::parse(&r, "ImFree"), Err(FrameError::WrongSenType));
}

#[test]
fn robot_frame_writer_round_trips() {
    let f = RobotFrame::parse(FULL.as_bytes()).unwrap();
    let mut w = RobotFrameWriter::new();
    let again = RobotFrame::parse(w.write(&f).unwrap()).unwrap();
    assert_eq!(again, f);
}

/// Differential check against a general XML parser: both read the same IPOC and RIst.
#[test]
fn agrees_with_quick_xml_on_the_documented_frame() {
    use quick_xml::events::Event;
    let mut r = quick_xml::Reader::from_str(FULL);
    let mut in_ipoc = false;
    let (mut ipoc, mut x) = (None, None);
    loop {
        match r.read_event().unwrap() {
            Event::Start(e) if e.name().as_ref() == b"IPOC" => in_ipoc = true,
            Event::Text(t) if in_ipoc => {
                ipoc = Some(t.unescape().unwrap().trim().parse::<u64>().unwrap());
                in_ipoc = false;
            }
            Event::Empty(e) if e.name().as_ref() == b"RIst" => {
                let a = e.try_get_attribute("X").unwrap().unwrap();
                x = Some(std::str::from_utf8(&a.value).unwrap().parse::<f64>().unwrap());
            }
            Event::Eof => break,
            _ => {}
        }
    }
    let f = RobotFrame::parse(FULL.as_bytes()).unwrap();
    assert_eq!(Some(f.ipoc), ipoc);
    assert_eq!(Some(f.actual.unwrap().x_mm), x);
}
