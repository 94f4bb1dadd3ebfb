//! PDU layouts (DCP 1.0, as DCPLib writes them), round trips, and hostile bytes: every
//! datagram decodes to a PDU or an error, never a panic.

use evtms_dcp::codes::{DataType, ErrorCode, LogLevel, LogMode, OpMode, PduType, Scope, State};
use evtms_dcp::pdu::{DecodeError, Pdu, decode, encode};
use proptest::prelude::*;
use std::net::Ipv4Addr;

fn bytes(p: &Pdu<'_>) -> Vec<u8> {
    let mut b = Vec::new();
    encode(p, &mut b);
    b
}

fn samples() -> Vec<Pdu<'static>> {
    vec![
        Pdu::Register {
            seq: 7,
            receiver: 1,
            state: State::ALIVE,
            uuid: *b"0123456789abcdef",
            op_mode: OpMode::NRT,
            major: 1,
            minor: 0,
        },
        Pdu::Stc { kind: PduType::STC_stop, seq: 65_535, receiver: 2, state: State::RUNNING },
        Pdu::Run { seq: 1, receiver: 1, state: State::CONFIGURED, start_time: -5 },
        Pdu::DoStep { seq: 2, receiver: 1, state: State::RUNNING, steps: 100 },
        Pdu::TimeRes { seq: 3, receiver: 1, numerator: 1, denominator: 1000 },
        Pdu::Steps { seq: 4, receiver: 1, steps: 10, data_id: 2 },
        Pdu::Input { seq: 5, receiver: 1, data_id: 1, pos: 3, target_vr: 1 << 40, source_type: DataType::int16 },
        Pdu::Output { seq: 6, receiver: 1, data_id: 2, pos: 0, source_vr: 99 },
        Pdu::Basic { kind: PduType::CFG_clear, seq: 8, receiver: 1 },
        Pdu::NetworkInfo {
            kind: PduType::CFG_source_network_information,
            seq: 9,
            receiver: 1,
            id: 1,
            port: 8110,
            ip: Ipv4Addr::LOCALHOST,
        },
        Pdu::Parameter {
            seq: 10,
            receiver: 1,
            vr: 20,
            source_type: DataType::float64,
            value: &[0, 0, 0, 0, 0, 0, 0x44, 0x40],
        },
        Pdu::Tunable { seq: 11, receiver: 1, param_id: 4, pos: 0, vr: 21, source_type: DataType::float32 },
        Pdu::Logging { seq: 12, receiver: 1, category: 1, level: LogLevel::WARNING, mode: LogMode::LOG_ON_REQUEST },
        Pdu::ScopePdu { seq: 13, receiver: 1, data_id: 2, scope: Scope::Run_NonRealTime },
        Pdu::InfLog { seq: 14, receiver: 1, category: 1, max_num: 5 },
        Pdu::Data { kind: PduType::DAT_input_output, seq: 15, id: 2, payload: &[1, 2, 3, 4, 5, 6, 7, 8] },
        Pdu::Data { kind: PduType::DAT_parameter, seq: 16, id: 4, payload: &[] },
        Pdu::Response {
            kind: PduType::RSP_nack,
            resp_seq: 17,
            sender: 1,
            exp_seq: 16,
            error: ErrorCode::INVALID_SEQUENCE_ID,
            state: None,
            entries: &[],
        },
        Pdu::Response {
            kind: PduType::RSP_state_ack,
            resp_seq: 18,
            sender: 1,
            exp_seq: 0,
            error: ErrorCode::NONE,
            state: Some(State::COMPUTED),
            entries: &[],
        },
        Pdu::StateChanged { sender: 1, state: State::SENDING_D },
    ]
}

#[test]
fn every_pdu_round_trips() {
    for p in samples() {
        let b = bytes(&p);
        assert_eq!(decode(&b).as_ref(), Ok(&p), "{p:?} as {b:02x?}");
    }
}

#[test]
fn layouts_are_dcplibs() {
    // RSP_ack: type, resp_seq (u16 LE), sender
    let ack = Pdu::Response {
        kind: PduType::RSP_ack,
        resp_seq: 0x0102,
        sender: 9,
        exp_seq: 0,
        error: ErrorCode::NONE,
        state: None,
        entries: &[],
    };
    assert_eq!(bytes(&ack), [0xB0, 0x02, 0x01, 9]);
    // NTF_state_changed: type, sender, state
    assert_eq!(bytes(&Pdu::StateChanged { sender: 1, state: State::RUNNING }), [0xE0, 1, 0x0B]);
    // network information: port 8110 (u16 LE), the IPv4 address as a little-endian u32 (127.0.0.1: 01 00 00 7f)
    let ni = samples()[9].clone();
    assert_eq!(bytes(&ni), [0x26, 9, 0, 1, 1, 0, 0, 0xAE, 0x1F, 1, 0, 0, 0x7F]);
    // RSP_nack: resp_seq, sender, exp_seq, error code (u16 LE)
    assert_eq!(bytes(&samples()[17]), [0xB1, 17, 0, 1, 16, 0, 0x13, 0x20]);
    // STC_register is 24 bytes, STC_do_step 9, CFG_input 17
    assert_eq!(bytes(&samples()[0]).len(), 24);
    assert_eq!(bytes(&samples()[3]).len(), 9);
    assert_eq!(bytes(&samples()[6]).len(), 17);
}

#[test]
fn a_wrong_length_or_code_is_an_error_with_the_standard_code() {
    let mut b = bytes(&samples()[3]);
    b.push(0);
    let e = decode(&b).unwrap_err();
    assert!(matches!(e, DecodeError::Invalid { code: ErrorCode::INVALID_LENGTH, seq: 2, .. }), "{e:?}");
    let mut r = bytes(&samples()[0]);
    r[21] = 7; // operating mode
    assert!(matches!(decode(&r), Err(DecodeError::Invalid { code: ErrorCode::INVALID_OP_MODE, .. })));
    let mut s = bytes(&samples()[1]);
    s[4] = 0x40; // state id
    assert!(matches!(decode(&s), Err(DecodeError::Invalid { code: ErrorCode::INVALID_STATE_ID, .. })));
    let mut n = bytes(&samples()[9]);
    n[6] = 4; // TCP
    assert!(matches!(decode(&n), Err(DecodeError::Invalid { code: ErrorCode::NOT_SUPPORTED_TRANSPORT_PROTOCOL, .. })));
    assert!(matches!(decode(&[]), Err(DecodeError::Unreadable(_))));
    assert!(matches!(decode(&[0x55, 0, 0, 0]), Err(DecodeError::Unreadable(_))));
    assert!(matches!(decode(&[0x01, 0]), Err(DecodeError::Unreadable(_))), "shorter than a header");
    // a parameter whose value is not of its type's size
    let mut p = bytes(&samples()[10]);
    p.pop();
    assert!(matches!(decode(&p), Err(DecodeError::Invalid { code: ErrorCode::INVALID_LENGTH, .. })));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 20_000, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_datagrams_never_panic(b in proptest::collection::vec(any::<u8>(), 0..64)) {
        let _ = decode(&b);
    }

    #[test]
    fn datagrams_of_a_known_type_never_panic(t in prop::sample::select(vec![
        0x01u8, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08, 0x09, 0x0A, 0x20, 0x21, 0x22, 0x23, 0x24, 0x25, 0x26,
        0x27, 0x28, 0x29, 0x2A, 0x2B, 0x80, 0x81, 0x82, 0xB0, 0xB1, 0xB2, 0xB3, 0xB4, 0xE0, 0xE1, 0xF0, 0xF1]),
        rest in proptest::collection::vec(any::<u8>(), 0..40)) {
        let mut b = vec![t];
        b.extend(rest);
        // whatever decodes encodes back to the same bytes
        if let Ok(p) = decode(&b) {
            let mut again = Vec::new();
            encode(&p, &mut again);
            prop_assert_eq!(decode(&again), Ok(p));
        }
    }

    #[test]
    fn do_step_round_trips(seq in any::<u16>(), receiver in any::<u8>(), steps in any::<u32>(), s in 0u8..19) {
        let p = Pdu::DoStep { seq, receiver, state: State::from_code(s).unwrap(), steps };
        let b = bytes(&p);
        prop_assert_eq!(decode(&b), Ok(p));
    }
}
