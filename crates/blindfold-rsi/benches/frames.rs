//! The per-cycle CPU work of the RSI streamer: parse the robot's datagram, plan the cycle's part,
//! format the reply. (Socket latency is measured by `blindfold emulate --bench-latency`.)

use blindfold_rsi::plan::{Plan, units_to_cartesian};
use blindfold_rsi::{ReplyWriter, RobotFrame};
use criterion::{Criterion, black_box, criterion_group, criterion_main};

const FRAME: &[u8] = b"<Rob TYPE=\"KUKA\"><RIst X=\"445.5\" Y=\"0.0\" Z=\"790.0\" A=\"180.0\" B=\"0.0\" C=\"180.0\"/>\
<RSol X=\"445.5\" Y=\"0.0\" Z=\"790.0\" A=\"180.0\" B=\"0.0\" C=\"180.0\"/>\
<AIPos A1=\"0.0\" A2=\"-90.0\" A3=\"90.0\" A4=\"0.0\" A5=\"90.0\" A6=\"0.0\"/>\
<ASPos A1=\"0.0\" A2=\"-90.0\" A3=\"90.0\" A4=\"0.0\" A5=\"90.0\" A6=\"0.0\"/>\
<Delay D=\"0\"/><IPOC>123645634563</IPOC></Rob>";

fn cycle(c: &mut Criterion) {
    let mut w = ReplyWriter::new();
    c.bench_function("rsi parse full frame", |b| b.iter(|| RobotFrame::parse(black_box(FRAME)).unwrap()));
    c.bench_function("rsi cycle: parse + plan + reply", |b| {
        b.iter(|| {
            let f = RobotFrame::parse(black_box(FRAME)).unwrap();
            let step = Plan::new(black_box([2345, -999, 0, 7, -1501, 0]), [1000; 6]).step(0);
            w.write("ImFree", &units_to_cartesian(step), f.ipoc).unwrap().len()
        })
    });
}

criterion_group!(benches, cycle);
criterion_main!(benches);
