//! A short soft-real-time run on loopback: the slave paces itself from the start time, sends
//! its outputs every step with consecutive sequence ids, and its time is the count of steps.
//! (Timing itself is reported by `evtms dcp serve --json` and tools/dcp/check.sh, not tested.)

mod common;

use common::*;
use evtms_dcp::codes::{OpMode, PduType, State};
use evtms_dcp::pdu::Pdu;
use evtms_dcp::{ServeOptions, SlaveModel};
use evtms_fmu::variables::Causality;
use std::time::{Duration, Instant};

#[test]
fn srt_steps_at_the_time_resolution_and_sends_every_step() {
    let probe = SlaveModel::new(setup()).expect("model");
    let inputs: Vec<u64> =
        probe.vars.list.iter().filter(|v| v.causality == Causality::Input).map(|v| v.vr as u64).collect();
    let body = probe.vars.list.iter().find(|v| v.name == "motor_body_max_c").unwrap();
    let slave = spawn_slave(ServeOptions { once: true, ..ServeOptions::default() });
    let mut m = Master::new(slave.addr);
    m.configure(OpMode::SRT, &inputs, &[body.vr as u64]);
    // STC_do_step is refused in SRT
    let r = m.request(|seq| Pdu::DoStep { seq, receiver: ID, state: State::CONFIGURED, steps: 1 });
    assert!(matches!(r, Pdu::Response { kind: PduType::RSP_nack, .. }), "{r:?}");
    m.run();
    let values: Vec<f64> =
        probe.vars.inputs.iter().map(|s| if s.name == "speed_kmh" { 42.0 } else { s.start }).collect();
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_millis(200) {
        m.send_inputs(&values);
        std::thread::sleep(Duration::from_millis(5));
    }
    m.end();
    let s = slave.handle.join().expect("slave");
    let srt = s.srt.expect("SRT figures");
    assert!(srt.steps > 0);
    assert_eq!(srt.period_s, 1e-3);
    assert_eq!(s.simulated_s, srt.steps as f64 * 1e-3, "the time is the count of steps");
    assert_eq!(s.data_sent, srt.steps, "one output PDU per step");
    assert_eq!(s.protocol.data_lost, 0, "loopback loses nothing");
    assert!(s.protocol.data_accepted > 0, "the inputs were taken");
    // the outputs came with the temperature the model starts from (the ambient, 45 °C)
    let last = m.inbox.data.last().expect("outputs").1[0];
    assert!((last - 45.0).abs() < 0.5, "{last}");
}
