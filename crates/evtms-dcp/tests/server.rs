//! The UDP server under hostile traffic on loopback: garbage, wrong lengths, a wrong UUID, a
//! second sender after registration; it answers what the standard says, drops the rest,
//! counts everything and keeps serving its master.

mod common;

use common::*;
use evtms_dcp::ServeOptions;
use evtms_dcp::codes::{ErrorCode, OpMode, PduType, State};
use evtms_dcp::pdu::{Pdu, decode, encode};
use std::net::UdpSocket;
use std::time::Duration;

fn nothing_back(s: &UdpSocket) -> bool {
    s.set_read_timeout(Some(Duration::from_millis(150))).unwrap();
    let mut b = [0u8; 1024];
    let quiet = s.recv_from(&mut b).is_err();
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    quiet
}

#[test]
fn hostile_datagrams_are_dropped_or_refused_and_counted() {
    let slave = spawn_slave(ServeOptions { once: true, ..ServeOptions::default() });
    let mut m = Master::new(slave.addr);
    // not DCP at all, or a data PDU of no configured data id: dropped without an answer
    for junk in [&[][..], &[0x55], &[0x01, 0x02], &[0xE0, 1, 0x0B], &vec![0xF0; 60_000][..]] {
        m.raw(junk);
    }
    assert!(nothing_back(&m.sock));
    // a register for another slave
    let r = m.request(|seq| Pdu::Register {
        seq,
        receiver: ID,
        state: State::ALIVE,
        uuid: [0x22; 16],
        op_mode: OpMode::NRT,
        major: 1,
        minor: 0,
    });
    assert!(matches!(r, Pdu::Response { kind: PduType::RSP_nack, error: ErrorCode::INVALID_UUID, .. }), "{r:?}");
    m.ok(|seq| Pdu::Register {
        seq,
        receiver: ID,
        state: State::ALIVE,
        uuid: UUID,
        op_mode: OpMode::NRT,
        major: 1,
        minor: 0,
    });
    m.wait_state(State::CONFIGURATION);
    // another sender, even with the right sequence id, is not the master
    let intruder = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut b = Vec::new();
    encode(
        &Pdu::Stc { kind: PduType::STC_deregister, seq: m.seq + 1, receiver: ID, state: State::CONFIGURATION },
        &mut b,
    );
    intruder.send_to(&b, slave.addr).unwrap();
    assert!(nothing_back(&intruder));
    // a request of the wrong length: refused with INVALID_LENGTH, its sequence id used
    m.seq += 1;
    let mut short = Vec::new();
    encode(&Pdu::TimeRes { seq: m.seq, receiver: ID, numerator: 1, denominator: 1000 }, &mut short);
    short.pop();
    m.raw(&short);
    let mut buf = [0u8; 64];
    let (n, _) = m.sock.recv_from(&mut buf).unwrap();
    match decode(&buf[..n]).unwrap() {
        Pdu::Response { kind: PduType::RSP_nack, error, resp_seq, .. } => {
            assert_eq!((error, resp_seq), (ErrorCode::INVALID_LENGTH, m.seq))
        }
        p => panic!("{p:?}"),
    }
    // a data PDU before any configuration: dropped
    m.send_inputs(&[1.0, 2.0]);
    // the master is still served: the intruder's deregister did nothing
    let r = m.request(|seq| Pdu::Basic { kind: PduType::INF_state, seq, receiver: ID });
    assert!(
        matches!(r, Pdu::Response { kind: PduType::RSP_state_ack, state: Some(State::CONFIGURATION), .. }),
        "{r:?}"
    );
    m.stc(PduType::STC_deregister, State::CONFIGURATION);
    m.wait_state(State::ALIVE);
    let s = slave.handle.join().unwrap();
    let p = s.protocol;
    assert_eq!(p.malformed, 4, "{p:?}");
    assert_eq!(p.wrong_sender, 1);
    assert_eq!(p.nacks, 2);
    assert_eq!(p.data_refused, 2, "the 60 000-byte data PDU and the one before configuration");
    assert_eq!(s.final_state, "ALIVE");
}
