//! The slave state machine without a socket: every transition of a session, and the
//! refusals with their standard error codes.

use evtms_dcp::codes::{DataType, ErrorCode, LogLevel, LogMode, OpMode, PduType, Scope, State};
use evtms_dcp::machine::{Action, DataVerdict, Done, Machine, Reply, Role, SlaveInfo};
use evtms_dcp::pdu::{Pdu, decode};
use std::collections::BTreeMap;
use std::net::Ipv4Addr;

const UUID: [u8; 16] = [7; 16];
const ID: u8 = 3;

fn machine() -> Machine {
    let mut variables = BTreeMap::new();
    variables.insert(1, Role::Input);
    variables.insert(2, Role::Input);
    variables.insert(10, Role::Output);
    variables.insert(20, Role::Parameter { tunable: false });
    variables.insert(21, Role::Parameter { tunable: true });
    Machine::new(SlaveInfo { uuid: UUID, variables, max_step_s: 200.0, log_categories: vec![1] })
}

/// A session's master side: sequence ids counted.
struct M {
    m: Machine,
    seq: u16,
    out: Vec<Reply>,
}

impl M {
    fn new() -> Self {
        Self { m: machine(), seq: 100, out: Vec::new() }
    }
    fn next(&mut self) -> u16 {
        self.seq = self.seq.wrapping_add(1);
        self.seq
    }
    fn send(&mut self, f: impl Fn(u16) -> Pdu<'static>) -> Action {
        let s = self.next();
        self.out.clear();
        self.m.on_request(&f(s), 0, &mut self.out)
    }
    fn register(&mut self, mode: OpMode) -> Action {
        self.send(|seq| Pdu::Register {
            seq,
            receiver: ID,
            state: State::ALIVE,
            uuid: UUID,
            op_mode: mode,
            major: 1,
            minor: 0,
        })
    }
    fn stc(&mut self, kind: PduType) -> Action {
        let state = self.m.state();
        self.send(|seq| Pdu::Stc { kind, seq, receiver: ID, state })
    }
    fn configure_io(&mut self) {
        let reqs: Vec<Box<dyn Fn(u16) -> Pdu<'static>>> = vec![
            Box::new(|seq| Pdu::TimeRes { seq, receiver: ID, numerator: 1, denominator: 100 }),
            Box::new(|seq| Pdu::Input {
                seq,
                receiver: ID,
                data_id: 1,
                pos: 0,
                target_vr: 1,
                source_type: DataType::float64,
            }),
            Box::new(|seq| Pdu::Input {
                seq,
                receiver: ID,
                data_id: 1,
                pos: 1,
                target_vr: 2,
                source_type: DataType::float32,
            }),
            Box::new(|seq| Pdu::Output { seq, receiver: ID, data_id: 2, pos: 0, source_vr: 10 }),
            Box::new(|seq| Pdu::Steps { seq, receiver: ID, steps: 1, data_id: 2 }),
            Box::new(|seq| Pdu::ScopePdu {
                seq,
                receiver: ID,
                data_id: 1,
                scope: Scope::Initialization_Run_NonRealTime,
            }),
            Box::new(|seq| Pdu::NetworkInfo {
                kind: PduType::CFG_source_network_information,
                seq,
                receiver: ID,
                id: 1,
                port: 9000,
                ip: Ipv4Addr::LOCALHOST,
            }),
            Box::new(|seq| Pdu::NetworkInfo {
                kind: PduType::CFG_target_network_information,
                seq,
                receiver: ID,
                id: 2,
                port: 9001,
                ip: Ipv4Addr::LOCALHOST,
            }),
        ];
        for r in reqs {
            self.send(r);
            assert_eq!(self.out, vec![Reply::Ack(self.seq)], "configuration PDU acknowledged");
        }
    }
    fn states(&self) -> Vec<State> {
        self.out.iter().filter_map(|r| if let Reply::StateChanged(s) = r { Some(*s) } else { None }).collect()
    }
    fn nack(&self) -> Option<(u16, ErrorCode)> {
        self.out.iter().find_map(|r| if let Reply::Nack { exp, code, .. } = r { Some((*exp, *code)) } else { None })
    }
}

#[test]
fn an_nrt_session_goes_through_every_state_and_back_to_alive() {
    let mut m = M::new();
    assert_eq!(m.register(OpMode::NRT), Action::Registered(OpMode::NRT));
    assert_eq!(m.states(), [State::CONFIGURATION]);
    assert_eq!(m.out[0], Reply::Ack(m.seq), "the ack comes before the notification");
    m.configure_io();
    m.stc(PduType::STC_prepare);
    assert_eq!(m.states(), [State::PREPARING, State::PREPARED]);
    let plan = m.m.plan().expect("plan");
    assert_eq!(plan.inputs[0].len, 12, "a float64 and a float32");
    assert_eq!(plan.res_s, 0.01);
    assert_eq!(m.stc(PduType::STC_configure), Action::Configure);
    assert_eq!(m.states(), [State::CONFIGURING]);
    m.out.clear();
    m.m.finish(Done::Configured(true), &mut m.out);
    assert_eq!(m.states(), [State::CONFIGURED]);
    assert_eq!(m.stc(PduType::STC_initialize), Action::Initialize);
    m.out.clear();
    m.m.finish(Done::Initialized(true), &mut m.out);
    assert_eq!(m.states(), [State::INITIALIZED]);
    assert_eq!(m.stc(PduType::STC_send_outputs), Action::SendOutputs { initialization: true });
    assert_eq!(m.states(), [State::SENDING_I]);
    m.out.clear();
    m.m.finish(Done::Sent, &mut m.out);
    assert_eq!(m.states(), [State::CONFIGURED]);
    let a = m.send(|seq| Pdu::Run { seq, receiver: ID, state: State::CONFIGURED, start_time: 0 });
    assert_eq!(a, Action::Run { start_time: 0 });
    m.out.clear();
    m.m.finish(Done::Synchronized, &mut m.out);
    assert_eq!(m.states(), [State::SYNCHRONIZED]);
    assert_eq!(
        m.send(|seq| Pdu::Run { seq, receiver: ID, state: State::SYNCHRONIZED, start_time: 0 }),
        Action::Running
    );
    assert_eq!(m.m.state(), State::RUNNING);
    for _ in 0..3 {
        let a = m.send(|seq| Pdu::DoStep { seq, receiver: ID, state: State::RUNNING, steps: 10 });
        assert_eq!(a, Action::DoStep { steps: 10 });
        m.out.clear();
        m.m.finish(Done::Computed(true), &mut m.out);
        assert_eq!(m.m.state(), State::COMPUTED);
        assert_eq!(m.stc(PduType::STC_send_outputs), Action::SendOutputs { initialization: false });
        m.out.clear();
        m.m.finish(Done::Sent, &mut m.out);
        assert_eq!(m.states(), [State::RUNNING], "back to where the step started");
    }
    assert_eq!(m.stc(PduType::STC_stop), Action::Stop);
    assert_eq!(m.states(), [State::STOPPING, State::STOPPED]);
    assert_eq!(m.stc(PduType::STC_deregister), Action::Deregistered);
    assert_eq!(m.states(), [State::ALIVE]);
}

#[test]
fn a_pdu_in_the_wrong_state_is_refused_with_its_code() {
    let mut m = M::new();
    m.register(OpMode::NRT);
    // no run before configuration
    m.send(|seq| Pdu::Run { seq, receiver: ID, state: State::CONFIGURATION, start_time: 0 });
    assert_eq!(m.nack().map(|n| n.1), Some(ErrorCode::PROTOCOL_ERROR_PDU_NOT_ALLOWED_IN_THIS_STATE));
    assert_eq!(m.m.state(), State::CONFIGURATION, "a refusal changes no state");
    // a state id that is not the slave's
    m.send(|seq| Pdu::Stc { kind: PduType::STC_prepare, seq, receiver: ID, state: State::RUNNING });
    assert_eq!(m.nack().map(|n| n.1), Some(ErrorCode::INVALID_STATE_ID));
    // a sequence id that skips one: refused, the expected one named, and the next right one taken
    m.seq = m.seq.wrapping_add(1);
    m.send(|seq| Pdu::Basic { kind: PduType::INF_state, seq, receiver: ID });
    let expected = m.seq.wrapping_sub(1);
    assert_eq!(m.nack(), Some((expected, ErrorCode::INVALID_SEQUENCE_ID)));
    m.seq = expected.wrapping_sub(1);
    m.send(|seq| Pdu::Basic { kind: PduType::INF_state, seq, receiver: ID });
    assert_eq!(m.out, vec![Reply::StateAck(expected, State::CONFIGURATION)]);
    // another receiver: dropped without an answer
    m.send(|seq| Pdu::Basic { kind: PduType::INF_state, seq, receiver: ID + 1 });
    assert!(m.out.is_empty());
    assert_eq!(m.m.counters.wrong_receiver, 1);
    m.seq = m.seq.wrapping_sub(1);
    // STC_do_step is NRT's only
    let mut s = M::new();
    s.register(OpMode::SRT);
    s.send(|seq| Pdu::DoStep { seq, receiver: ID, state: State::CONFIGURATION, steps: 1 });
    assert_eq!(s.nack().map(|n| n.1), Some(ErrorCode::NOT_SUPPORTED_PDU));
}

#[test]
fn registration_checks_uuid_mode_and_version() {
    for (uuid, mode, major, minor, code) in [
        ([8u8; 16], OpMode::NRT, 1, 0, ErrorCode::INVALID_UUID),
        (UUID, OpMode::HRT, 1, 0, ErrorCode::INVALID_OP_MODE),
        (UUID, OpMode::SRT, 2, 0, ErrorCode::INVALID_MAJOR_VERSION),
        (UUID, OpMode::SRT, 1, 1, ErrorCode::INVALID_MINOR_VERSION),
    ] {
        let mut m = M::new();
        m.send(|seq| Pdu::Register { seq, receiver: ID, state: State::ALIVE, uuid, op_mode: mode, major, minor });
        assert_eq!(m.nack().map(|n| n.1), Some(code));
        assert_eq!(m.m.state(), State::ALIVE);
    }
}

#[test]
fn configuration_is_checked_per_pdu_and_at_prepare() {
    let mut m = M::new();
    m.register(OpMode::NRT);
    for (pdu, code) in [
        (
            Pdu::Input { seq: 0, receiver: ID, data_id: 1, pos: 0, target_vr: 10, source_type: DataType::float64 },
            ErrorCode::INVALID_VALUE_REFERENCE,
        ),
        (
            Pdu::Input { seq: 0, receiver: ID, data_id: 1, pos: 0, target_vr: 1, source_type: DataType::string },
            ErrorCode::INVALID_SOURCE_DATA_TYPE,
        ),
        (Pdu::Output { seq: 0, receiver: ID, data_id: 2, pos: 0, source_vr: 1 }, ErrorCode::INVALID_VALUE_REFERENCE),
        (Pdu::TimeRes { seq: 0, receiver: ID, numerator: 1, denominator: 0 }, ErrorCode::INVALID_TIME_RESOLUTION),
        (Pdu::TimeRes { seq: 0, receiver: ID, numerator: 10, denominator: 1 }, ErrorCode::INVALID_TIME_RESOLUTION),
        (Pdu::Steps { seq: 0, receiver: ID, steps: 0, data_id: 2 }, ErrorCode::INVALID_STEPS),
        (
            Pdu::Logging { seq: 0, receiver: ID, category: 9, level: LogLevel::DEBUG, mode: LogMode::LOG_ON_REQUEST },
            ErrorCode::INVALID_LOG_CATEGORY,
        ),
        (Pdu::InfLog { seq: 0, receiver: ID, category: 9, max_num: 1 }, ErrorCode::INVALID_LOG_CATEGORY),
        (
            Pdu::Tunable { seq: 0, receiver: ID, param_id: 1, pos: 0, vr: 20, source_type: DataType::float64 },
            ErrorCode::INVALID_VALUE_REFERENCE,
        ),
        (
            Pdu::NetworkInfo {
                kind: PduType::CFG_target_network_information,
                seq: 0,
                receiver: ID,
                id: 2,
                port: 9000,
                ip: Ipv4Addr::UNSPECIFIED,
            },
            ErrorCode::INVALID_NETWORK_INFORMATION,
        ),
    ] {
        let seq = m.next();
        let pdu = with_seq(pdu, seq);
        m.out.clear();
        m.m.on_request(&pdu, 0, &mut m.out);
        assert_eq!(m.nack().map(|n| n.1), Some(code), "{pdu:?}");
    }
    // a gap in the input positions, then a data id without network information
    m.send(|seq| Pdu::Input { seq, receiver: ID, data_id: 1, pos: 1, target_vr: 1, source_type: DataType::float64 });
    m.stc(PduType::STC_prepare);
    assert_eq!(m.nack().map(|n| n.1), Some(ErrorCode::INCOMPLETE_CONFIG_GAP_INPUT_POS));
    m.send(|seq| Pdu::Basic { kind: PduType::CFG_clear, seq, receiver: ID });
    m.send(|seq| Pdu::Output { seq, receiver: ID, data_id: 2, pos: 0, source_vr: 10 });
    m.stc(PduType::STC_prepare);
    assert_eq!(m.nack().map(|n| n.1), Some(ErrorCode::INCOMPLETE_CONFIG_NW_INFO_OUTPUT));
    assert_eq!(m.m.state(), State::CONFIGURATION);
}

fn with_seq(p: Pdu<'static>, s: u16) -> Pdu<'static> {
    let mut b = Vec::new();
    evtms_dcp::pdu::encode(&p, &mut b);
    b[1..3].copy_from_slice(&s.to_le_bytes());
    let b: &'static [u8] = Box::leak(b.into_boxed_slice());
    decode(b).expect("valid")
}

fn running(mode: OpMode) -> M {
    let mut m = M::new();
    m.register(mode);
    m.configure_io();
    m.stc(PduType::STC_prepare);
    m.stc(PduType::STC_configure);
    m.m.finish(Done::Configured(true), &mut m.out);
    m.send(|seq| Pdu::Run { seq, receiver: ID, state: State::CONFIGURED, start_time: 0 });
    m.m.finish(Done::Synchronized, &mut m.out);
    m.send(|seq| Pdu::Run { seq, receiver: ID, state: State::SYNCHRONIZED, start_time: 0 });
    assert_eq!(m.m.state(), State::RUNNING);
    m
}

#[test]
fn data_sequence_ids_count_lost_duplicated_and_reordered_pdus() {
    let mut m = running(OpMode::SRT);
    let d = |m: &mut M, seq: u16| m.m.on_data(PduType::DAT_input_output, 1, seq, 12);
    assert_eq!(d(&mut m, 65_530), DataVerdict::Accept, "the first one is taken whatever its id");
    assert_eq!(d(&mut m, 65_531), DataVerdict::Accept);
    assert_eq!(d(&mut m, 65_531), DataVerdict::Duplicate);
    assert_eq!(d(&mut m, 2), DataVerdict::Accept, "across the wrap, 6 lost");
    assert_eq!(d(&mut m, 65_535), DataVerdict::OutOfOrder, "one of the lost arriving late is old");
    assert_eq!(d(&mut m, 3), DataVerdict::Accept);
    let c = m.m.counters;
    assert_eq!((c.data_accepted, c.data_duplicates, c.data_out_of_order, c.data_lost), (4, 1, 1, 6));
    // a data id not configured, or a payload of the wrong length: refused
    assert_eq!(m.m.on_data(PduType::DAT_input_output, 2, 4, 12), DataVerdict::Refused);
    assert_eq!(m.m.on_data(PduType::DAT_input_output, 1, 4, 11), DataVerdict::Refused);
    assert_eq!(m.m.counters.data_refused, 2);
}

#[test]
fn a_failed_step_ends_in_error_resolved_and_reset_returns_to_configuration() {
    let mut m = running(OpMode::NRT);
    m.send(|seq| Pdu::DoStep { seq, receiver: ID, state: State::RUNNING, steps: 1 });
    m.out.clear();
    m.m.finish(Done::Computed(false), &mut m.out);
    m.m.finish(Done::Resolved, &mut m.out);
    assert_eq!(m.states(), [State::ERROR_HANDLING, State::ERROR_RESOLVED]);
    m.send(|seq| Pdu::Basic { kind: PduType::INF_error, seq, receiver: ID });
    assert_eq!(m.out, vec![Reply::ErrorAck(m.seq, ErrorCode::PROTOCOL_ERROR_GENERIC)]);
    assert_eq!(m.stc(PduType::STC_reset), Action::Reset);
    assert_eq!(m.states(), [State::CONFIGURATION]);
    assert!(m.m.plan().is_none(), "the configuration is cleared");
}

#[test]
fn do_step_refuses_zero_and_too_many_steps() {
    let mut m = running(OpMode::NRT);
    for steps in [0, 20_001] {
        m.send(|seq| Pdu::DoStep { seq, receiver: ID, state: State::RUNNING, steps });
        assert_eq!(m.nack().map(|n| n.1), Some(ErrorCode::INVALID_STEPS), "{steps} steps of 10 ms");
    }
    assert_eq!(m.m.state(), State::RUNNING);
}

mod arbitrary {
    use super::*;
    use evtms_dcp::pdu::DecodeError;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 2_000, ..ProptestConfig::default() })]

        /// Any sequence of datagrams, after a registration, leaves the machine in a state and
        /// never panics; every request gets at most one answer.
        #[test]
        fn any_datagrams_never_panic_the_machine(dgrams in proptest::collection::vec(
            (prop::sample::select(vec![0x01u8, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08, 0x09, 0x0A, 0x20, 0x21,
                0x22, 0x23, 0x24, 0x25, 0x26, 0x27, 0x28, 0x29, 0x2A, 0x2B, 0x80, 0x81, 0x82, 0xF0, 0xF1]),
             proptest::collection::vec(any::<u8>(), 0..24)), 1..60)) {
            let mut m = M::new();
            m.register(OpMode::NRT);
            let mut seq = m.seq;
            for (t, rest) in dgrams {
                seq = seq.wrapping_add(1);
                let mut b = vec![t];
                b.extend(rest);
                if b.len() >= 4 && t != 0xF0 && t != 0xF1 {
                    // mostly the right sequence id and receiver, so that the checks behind them run
                    b[1..3].copy_from_slice(&seq.to_le_bytes());
                    b[3] = ID;
                }
                let mut out = Vec::new();
                match decode(&b) {
                    Ok(Pdu::Data { kind, id, seq, payload }) => {
                        let _ = m.m.on_data(kind, id, seq, payload.len());
                    }
                    Ok(p) => {
                        let _ = m.m.on_request(&p, 0, &mut out);
                        // the server would carry the action out; here every one succeeds at once
                        for d in [Done::Configured(true), Done::Initialized(true), Done::Synchronized,
                                  Done::Computed(true), Done::Sent] {
                            m.m.finish(d, &mut out);
                        }
                    }
                    Err(e @ DecodeError::Invalid { .. }) => {
                        let _ = m.m.on_invalid(&e, &mut out);
                    }
                    Err(_) => {}
                }
                let answers = out.iter().filter(|r| !matches!(r, Reply::StateChanged(_))).count();
                prop_assert!(answers <= 1, "{out:?}");
            }
        }
    }
}
