//! Byte-level tests of the RDT frame layer: requests, records, buffered datagrams, calibration,
//! malformed, truncated and oversized input.

use blindfold_netft::frame::{
    CalibReply, MAX_RECORDS_PER_DATAGRAM, RECORD_LEN, decode_calib_request, encode_calib_request, records,
};
use blindfold_netft::{Command, FrameError, Record, Request};

#[test]
fn requests_have_the_documented_bytes() {
    let cases = [
        (Command::Stop, [0x12, 0x34, 0x00, 0x00]),
        (Command::StartRealtime, [0x12, 0x34, 0x00, 0x02]),
        (Command::StartBuffered, [0x12, 0x34, 0x00, 0x03]),
        (Command::SetBias, [0x12, 0x34, 0x00, 0x42]),
    ];
    for (c, head) in cases {
        let b = Request { command: c, sample_count: 0x0102_0304 }.encode();
        assert_eq!(&b[..4], &head);
        assert_eq!(&b[4..], &[1, 2, 3, 4]);
        assert_eq!(Request::decode(&b).unwrap(), Request { command: c, sample_count: 0x0102_0304 });
    }
}

#[test]
fn malformed_requests_are_typed_errors() {
    assert_eq!(Request::decode(&[0x12, 0x34, 0, 2, 0, 0, 0]), Err(FrameError::WrongLength { len: 7, expected: "8" }));
    assert_eq!(Request::decode(&[0x43, 0x21, 0, 2, 0, 0, 0, 0]), Err(FrameError::BadHeader(0x4321)));
    assert_eq!(Request::decode(&[0x12, 0x34, 0, 9, 0, 0, 0, 0]), Err(FrameError::UnknownCommand(9)));
}

#[test]
fn record_is_big_endian_with_signed_counts() {
    let r = Record { rdt_sequence: 1, ft_sequence: 0xA0B0_C0D0, status: 0, counts: [-1, 2, -3, 4, i32::MIN, i32::MAX] };
    let b = r.encode();
    assert_eq!(b.len(), 36);
    assert_eq!(&b[0..4], &[0, 0, 0, 1]);
    assert_eq!(&b[4..8], &[0xA0, 0xB0, 0xC0, 0xD0]);
    assert_eq!(&b[12..16], &[0xff, 0xff, 0xff, 0xff]);
    assert_eq!(&b[28..32], &[0x80, 0, 0, 0]);
    assert_eq!(Record::decode(&b).unwrap(), r);
}

#[test]
fn buffered_datagram_holds_several_records() {
    let mut d = Vec::new();
    for k in 0..3u32 {
        d.extend_from_slice(&Record { rdt_sequence: k, ft_sequence: 10 * k, ..Record::default() }.encode());
    }
    let seqs: Vec<u32> = records(&d).unwrap().map(|r| r.rdt_sequence).collect();
    assert_eq!(seqs, [0, 1, 2]);
}

#[test]
fn truncated_record_datagrams_are_rejected() {
    let one = Record::default().encode();
    for n in [0, 1, 35, 37, 71] {
        let d: Vec<u8> = one.iter().chain(one.iter()).copied().take(n).collect();
        assert!(matches!(records(&d), Err(FrameError::WrongLength { .. })), "{n} bytes accepted");
    }
}

#[test]
fn oversized_record_datagram_is_rejected() {
    let d = vec![0u8; RECORD_LEN * (MAX_RECORDS_PER_DATAGRAM + 1)];
    assert!(matches!(records(&d), Err(FrameError::WrongLength { .. })));
    assert!(records(&d[..RECORD_LEN * MAX_RECORDS_PER_DATAGRAM]).is_ok());
}

#[test]
fn calibration_exchange_has_the_documented_layout() {
    let req = encode_calib_request();
    assert_eq!(req.len(), 20);
    assert_eq!(req[0], 1);
    assert!(req[1..].iter().all(|&b| b == 0));
    assert!(decode_calib_request(&req).is_ok());
    assert_eq!(decode_calib_request(&req[..19]), Err(FrameError::WrongLength { len: 19, expected: "20" }));
    let mut bad = req;
    bad[0] = 2;
    assert_eq!(decode_calib_request(&bad), Err(FrameError::UnknownCalibCommand(2)));

    let r = CalibReply {
        force_units: 2,
        torque_units: 3,
        counts_per_force: 1_000_000,
        counts_per_torque: 1_000_000,
        scale_factors: [1, 2, 3, 4, 5, 6],
    };
    let b = r.encode();
    assert_eq!(b.len(), 24);
    assert_eq!(&b[..4], &[0x12, 0x34, 2, 3]);
    assert_eq!(&b[4..8], &1_000_000u32.to_be_bytes());
    assert_eq!(&b[22..24], &[0, 6]);
    assert_eq!(CalibReply::decode(&b).unwrap(), r);
    assert_eq!(CalibReply::decode(&b[..23]), Err(FrameError::WrongLength { len: 23, expected: "24" }));
    let mut hb = b;
    hb[0] = 0;
    assert_eq!(CalibReply::decode(&hb), Err(FrameError::BadHeader(0x0034)));
}
