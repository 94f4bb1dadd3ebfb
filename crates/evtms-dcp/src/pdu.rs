//! DCP 1.0 PDUs over UDP: one PDU per datagram, little-endian, the type byte first. Every
//! datagram is decoded with bounds checks: a wrong length, an unknown type or an unknown code
//! is an error value naming what is wrong (and the PDU's sequence id when it could be read, so
//! that the slave can answer with RSP_nack), never a panic.

use crate::codes::{DataType, ErrorCode, LogLevel, LogMode, OpMode, PduType, Scope, State, Transport};
use std::net::Ipv4Addr;

/// Largest UDP payload over IPv4 \[bytes\]: the `maxPduSize` of the slave description.
pub const MAX_PDU: usize = 65_507;

/// A decoded PDU; data payloads borrow from the datagram.
#[derive(Debug, Clone, PartialEq)]
pub enum Pdu<'a> {
    /// STC_register
    Register {
        /// sequence id
        seq: u16,
        /// the slave's DCP id given by the master
        receiver: u8,
        /// the state the master believes the slave in
        state: State,
        /// the slave's UUID (16 bytes, as in the PDU)
        uuid: [u8; 16],
        /// operating mode
        op_mode: OpMode,
        /// DCP major version
        major: u8,
        /// DCP minor version
        minor: u8,
    },
    /// STC_deregister, prepare, configure, initialize, send_outputs, stop, reset
    Stc {
        /// which
        kind: PduType,
        /// sequence id
        seq: u16,
        /// receiver
        receiver: u8,
        /// the state the master believes the slave in
        state: State,
    },
    /// STC_run
    Run {
        /// sequence id
        seq: u16,
        /// receiver
        receiver: u8,
        /// state
        state: State,
        /// start time, Unix time \[s\] (0: now)
        start_time: i64,
    },
    /// STC_do_step
    DoStep {
        /// sequence id
        seq: u16,
        /// receiver
        receiver: u8,
        /// state
        state: State,
        /// steps of the time resolution
        steps: u32,
    },
    /// CFG_time_res
    TimeRes {
        /// sequence id
        seq: u16,
        /// receiver
        receiver: u8,
        /// numerator \[s\]
        numerator: u32,
        /// denominator
        denominator: u32,
    },
    /// CFG_steps
    Steps {
        /// sequence id
        seq: u16,
        /// receiver
        receiver: u8,
        /// steps
        steps: u32,
        /// data id
        data_id: u16,
    },
    /// CFG_input
    Input {
        /// sequence id
        seq: u16,
        /// receiver
        receiver: u8,
        /// data id
        data_id: u16,
        /// position in the payload
        pos: u16,
        /// the slave's input
        target_vr: u64,
        /// data type the master sends
        source_type: DataType,
    },
    /// CFG_output
    Output {
        /// sequence id
        seq: u16,
        /// receiver
        receiver: u8,
        /// data id
        data_id: u16,
        /// position in the payload
        pos: u16,
        /// the slave's output
        source_vr: u64,
    },
    /// CFG_clear, INF_state, INF_error
    Basic {
        /// which
        kind: PduType,
        /// sequence id
        seq: u16,
        /// receiver
        receiver: u8,
    },
    /// CFG_target_network_information, CFG_source_network_information,
    /// CFG_param_network_information (UDP/IPv4)
    NetworkInfo {
        /// which
        kind: PduType,
        /// sequence id
        seq: u16,
        /// receiver
        receiver: u8,
        /// data id (parameter id for CFG_param_network_information)
        id: u16,
        /// port
        port: u16,
        /// IPv4 address
        ip: Ipv4Addr,
    },
    /// CFG_parameter
    Parameter {
        /// sequence id
        seq: u16,
        /// receiver
        receiver: u8,
        /// the parameter
        vr: u64,
        /// data type of the value
        source_type: DataType,
        /// the value's bytes
        value: &'a [u8],
    },
    /// CFG_tunable_parameter
    Tunable {
        /// sequence id
        seq: u16,
        /// receiver
        receiver: u8,
        /// parameter id
        param_id: u16,
        /// position in the payload
        pos: u16,
        /// the parameter
        vr: u64,
        /// data type the master sends
        source_type: DataType,
    },
    /// CFG_logging
    Logging {
        /// sequence id
        seq: u16,
        /// receiver
        receiver: u8,
        /// category
        category: u8,
        /// level (the most detailed one kept)
        level: LogLevel,
        /// mode
        mode: LogMode,
    },
    /// CFG_scope
    ScopePdu {
        /// sequence id
        seq: u16,
        /// receiver
        receiver: u8,
        /// data id
        data_id: u16,
        /// scope
        scope: Scope,
    },
    /// INF_log
    InfLog {
        /// sequence id
        seq: u16,
        /// receiver
        receiver: u8,
        /// category
        category: u8,
        /// most entries wanted
        max_num: u8,
    },
    /// DAT_input_output, DAT_parameter
    Data {
        /// which
        kind: PduType,
        /// sequence id (per data id)
        seq: u16,
        /// data id (parameter id)
        id: u16,
        /// the values
        payload: &'a [u8],
    },
    /// RSP_ack, RSP_nack, RSP_state_ack, RSP_error_ack, RSP_log_ack (what a master receives)
    Response {
        /// which
        kind: PduType,
        /// the sequence id answered
        resp_seq: u16,
        /// the slave
        sender: u8,
        /// RSP_nack: expected sequence id
        exp_seq: u16,
        /// RSP_nack, RSP_error_ack: error
        error: ErrorCode,
        /// RSP_state_ack: state
        state: Option<State>,
        /// RSP_log_ack: entries
        entries: &'a [u8],
    },
    /// NTF_state_changed
    StateChanged {
        /// the slave
        sender: u8,
        /// its new state
        state: State,
    },
    /// NTF_log
    NtfLog {
        /// the slave
        sender: u8,
        /// the entry: time (i64), template id (u8), arguments
        entry: &'a [u8],
    },
}

/// Why a datagram is not a valid PDU.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// too short to hold a type, or a type no PDU has: dropped without an answer
    #[error("not a DCP PDU: {0}")]
    Unreadable(&'static str),
    /// a PDU whose header could be read but whose body is wrong: answered with RSP_nack
    /// `code` (when it is a request)
    #[error("{kind:?}: {why}")]
    Invalid {
        /// its type
        kind: PduType,
        /// its sequence id
        seq: u16,
        /// its receiver
        receiver: u8,
        /// the error code to answer with
        code: ErrorCode,
        /// what is wrong
        why: &'static str,
    },
}

/// Reads little-endian fields at offsets, bounds-checked.
struct Rd<'a>(&'a [u8]);

impl<'a> Rd<'a> {
    fn u8(&self, at: usize) -> Option<u8> {
        self.0.get(at).copied()
    }
    fn u16(&self, at: usize) -> Option<u16> {
        let b = self.0.get(at..at + 2)?;
        Some(u16::from_le_bytes([b[0], b[1]]))
    }
    fn u32(&self, at: usize) -> Option<u32> {
        let b = self.0.get(at..at + 4)?;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn u64(&self, at: usize) -> Option<u64> {
        let b = self.0.get(at..at + 8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Some(u64::from_le_bytes(a))
    }
}

/// Decodes one datagram.
pub fn decode(b: &[u8]) -> Result<Pdu<'_>, DecodeError> {
    use PduType::*;
    let r = Rd(b);
    let Some(t) = r.u8(0) else { return Err(DecodeError::Unreadable("empty datagram")) };
    let Some(kind) = PduType::from_code(t) else { return Err(DecodeError::Unreadable("unknown PDU type")) };
    if b.len() > MAX_PDU {
        return Err(DecodeError::Unreadable("longer than the largest UDP payload"));
    }
    // PDUs a slave receives carry type, seq (u16), receiver (u8) first; data PDUs type, seq, id
    let request = matches!(t, 0x01..=0x0A | 0x20..=0x2B | 0x80..=0x82);
    if request && b.len() < 4 {
        return Err(DecodeError::Unreadable("a request shorter than its header (4 bytes)"));
    }
    let (seq, receiver) = (r.u16(1).unwrap_or(0), r.u8(3).unwrap_or(0));
    let invalid = |code: ErrorCode, why: &'static str| DecodeError::Invalid { kind, seq, receiver, code, why };
    let len = |n: usize| if b.len() == n { Ok(()) } else { Err(invalid(ErrorCode::INVALID_LENGTH, "wrong length")) };
    let state_at = |at: usize| {
        r.u8(at).and_then(State::from_code).ok_or_else(|| invalid(ErrorCode::INVALID_STATE_ID, "unknown state id"))
    };
    let dtype = |at: usize| {
        r.u8(at)
            .and_then(DataType::from_code)
            .ok_or_else(|| invalid(ErrorCode::INVALID_SOURCE_DATA_TYPE, "unknown data type"))
    };
    // every `?` below follows a length check: the reads cannot fail
    let e = || invalid(ErrorCode::INVALID_LENGTH, "wrong length");
    Ok(match kind {
        STC_register => {
            len(24)?;
            let mut uuid = [0u8; 16];
            uuid.copy_from_slice(&b[5..21]);
            let op_mode = OpMode::from_code(b[21])
                .ok_or_else(|| invalid(ErrorCode::INVALID_OP_MODE, "unknown operating mode"))?;
            Pdu::Register { seq, receiver, state: state_at(4)?, uuid, op_mode, major: b[22], minor: b[23] }
        }
        STC_deregister | STC_prepare | STC_configure | STC_initialize | STC_send_outputs | STC_stop | STC_reset => {
            len(5)?;
            Pdu::Stc { kind, seq, receiver, state: state_at(4)? }
        }
        STC_run => {
            len(13)?;
            Pdu::Run { seq, receiver, state: state_at(4)?, start_time: r.u64(5).ok_or_else(e)? as i64 }
        }
        STC_do_step => {
            len(9)?;
            Pdu::DoStep { seq, receiver, state: state_at(4)?, steps: r.u32(5).ok_or_else(e)? }
        }
        CFG_time_res => {
            len(12)?;
            Pdu::TimeRes { seq, receiver, numerator: r.u32(4).ok_or_else(e)?, denominator: r.u32(8).ok_or_else(e)? }
        }
        CFG_steps => {
            len(10)?;
            Pdu::Steps { seq, receiver, steps: r.u32(4).ok_or_else(e)?, data_id: r.u16(8).ok_or_else(e)? }
        }
        CFG_input => {
            len(17)?;
            Pdu::Input {
                seq,
                receiver,
                data_id: r.u16(4).ok_or_else(e)?,
                pos: r.u16(6).ok_or_else(e)?,
                target_vr: r.u64(8).ok_or_else(e)?,
                source_type: dtype(16)?,
            }
        }
        CFG_output => {
            len(16)?;
            Pdu::Output {
                seq,
                receiver,
                data_id: r.u16(4).ok_or_else(e)?,
                pos: r.u16(6).ok_or_else(e)?,
                source_vr: r.u64(8).ok_or_else(e)?,
            }
        }
        CFG_clear | INF_state | INF_error => {
            len(4)?;
            Pdu::Basic { kind, seq, receiver }
        }
        CFG_target_network_information | CFG_source_network_information | CFG_param_network_information => {
            if b.len() < 7 {
                return Err(e());
            }
            let tp = Transport::from_code(b[6])
                .ok_or_else(|| invalid(ErrorCode::INVALID_TRANSPORT_PROTOCOL, "unknown transport protocol"))?;
            if tp != Transport::UDP_IPv4 {
                return Err(invalid(ErrorCode::NOT_SUPPORTED_TRANSPORT_PROTOCOL, "only UDP/IPv4 is supported"));
            }
            len(13)?;
            // the address as a little-endian u32, as DCPLib writes it (127.0.0.1: 01 00 00 7f)
            let ip = Ipv4Addr::from(r.u32(9).ok_or_else(e)?);
            Pdu::NetworkInfo { kind, seq, receiver, id: r.u16(4).ok_or_else(e)?, port: r.u16(7).ok_or_else(e)?, ip }
        }
        CFG_parameter => {
            if b.len() < 13 {
                return Err(e());
            }
            let source_type = dtype(12)?;
            let value = &b[13..];
            match source_type.size() {
                Some(n) if value.len() != n => return Err(e()),
                None => {
                    // string and binary: u32 length, then the bytes
                    let n = r.u32(13).ok_or_else(e)? as usize;
                    if value.len() != 4usize.saturating_add(n) {
                        return Err(e());
                    }
                }
                _ => {}
            }
            Pdu::Parameter { seq, receiver, vr: r.u64(4).ok_or_else(e)?, source_type, value }
        }
        CFG_tunable_parameter => {
            len(17)?;
            Pdu::Tunable {
                seq,
                receiver,
                param_id: r.u16(4).ok_or_else(e)?,
                pos: r.u16(6).ok_or_else(e)?,
                vr: r.u64(8).ok_or_else(e)?,
                source_type: dtype(16)?,
            }
        }
        CFG_logging => {
            len(7)?;
            let level =
                LogLevel::from_code(b[5]).ok_or_else(|| invalid(ErrorCode::INVALID_LOG_LEVEL, "unknown log level"))?;
            let mode =
                LogMode::from_code(b[6]).ok_or_else(|| invalid(ErrorCode::INVALID_LOG_MODE, "unknown log mode"))?;
            Pdu::Logging { seq, receiver, category: b[4], level, mode }
        }
        CFG_scope => {
            len(7)?;
            let scope = Scope::from_code(b[6]).ok_or_else(|| invalid(ErrorCode::INVALID_SCOPE, "unknown scope"))?;
            Pdu::ScopePdu { seq, receiver, data_id: r.u16(4).ok_or_else(e)?, scope }
        }
        INF_log => {
            len(6)?;
            Pdu::InfLog { seq, receiver, category: b[4], max_num: b[5] }
        }
        DAT_input_output | DAT_parameter => {
            if b.len() < 5 {
                return Err(DecodeError::Unreadable("a data PDU shorter than its header (5 bytes)"));
            }
            Pdu::Data { kind, seq, id: r.u16(3).unwrap_or(0), payload: &b[5..] }
        }
        RSP_ack | RSP_nack | RSP_state_ack | RSP_error_ack | RSP_log_ack => {
            let bad = DecodeError::Unreadable("a response of the wrong length");
            let (n_ok, resp_seq, sender) = match (r.u16(1), r.u8(3)) {
                (Some(s), Some(d)) => (true, s, d),
                _ => (false, 0, 0),
            };
            if !n_ok {
                return Err(bad);
            }
            let err =
                |at: usize| r.u16(at).map(|c| ErrorCode::from_code(c).unwrap_or(ErrorCode::PROTOCOL_ERROR_GENERIC));
            let (exp_seq, error, state, entries): (u16, ErrorCode, Option<State>, &[u8]) = match kind {
                RSP_ack if b.len() == 4 => (0, ErrorCode::NONE, None, &[]),
                RSP_nack if b.len() == 8 => (r.u16(4).unwrap_or(0), err(6).unwrap_or(ErrorCode::NONE), None, &[]),
                RSP_state_ack if b.len() == 5 => (
                    0,
                    ErrorCode::NONE,
                    Some(State::from_code(b[4]).ok_or(DecodeError::Unreadable("unknown state"))?),
                    &[],
                ),
                RSP_error_ack if b.len() == 6 => (0, err(4).unwrap_or(ErrorCode::NONE), None, &[]),
                RSP_log_ack => (0, ErrorCode::NONE, None, &b[4..]),
                _ => return Err(bad),
            };
            Pdu::Response { kind, resp_seq, sender, exp_seq, error, state, entries }
        }
        NTF_state_changed => {
            if b.len() != 3 {
                return Err(DecodeError::Unreadable("NTF_state_changed of the wrong length"));
            }
            let state = State::from_code(b[2]).ok_or(DecodeError::Unreadable("unknown state"))?;
            Pdu::StateChanged { sender: b[1], state }
        }
        NTF_log => {
            if b.len() < 11 {
                return Err(DecodeError::Unreadable("NTF_log shorter than its entry header"));
            }
            Pdu::NtfLog { sender: b[1], entry: &b[2..] }
        }
    })
}

/// Appends the encoding of `pdu` to `out` (the inverse of [`decode`]).
pub fn encode(pdu: &Pdu<'_>, out: &mut Vec<u8>) {
    use PduType::*;
    let head = |out: &mut Vec<u8>, t: PduType, seq: u16, receiver: u8| {
        out.push(t.code());
        out.extend_from_slice(&seq.to_le_bytes());
        out.push(receiver);
    };
    match *pdu {
        Pdu::Register { seq, receiver, state, uuid, op_mode, major, minor } => {
            head(out, STC_register, seq, receiver);
            out.push(state.code());
            out.extend_from_slice(&uuid);
            out.extend_from_slice(&[op_mode.code(), major, minor]);
        }
        Pdu::Stc { kind, seq, receiver, state } => {
            head(out, kind, seq, receiver);
            out.push(state.code());
        }
        Pdu::Run { seq, receiver, state, start_time } => {
            head(out, STC_run, seq, receiver);
            out.push(state.code());
            out.extend_from_slice(&start_time.to_le_bytes());
        }
        Pdu::DoStep { seq, receiver, state, steps } => {
            head(out, STC_do_step, seq, receiver);
            out.push(state.code());
            out.extend_from_slice(&steps.to_le_bytes());
        }
        Pdu::TimeRes { seq, receiver, numerator, denominator } => {
            head(out, CFG_time_res, seq, receiver);
            out.extend_from_slice(&numerator.to_le_bytes());
            out.extend_from_slice(&denominator.to_le_bytes());
        }
        Pdu::Steps { seq, receiver, steps, data_id } => {
            head(out, CFG_steps, seq, receiver);
            out.extend_from_slice(&steps.to_le_bytes());
            out.extend_from_slice(&data_id.to_le_bytes());
        }
        Pdu::Input { seq, receiver, data_id, pos, target_vr, source_type } => {
            head(out, CFG_input, seq, receiver);
            out.extend_from_slice(&data_id.to_le_bytes());
            out.extend_from_slice(&pos.to_le_bytes());
            out.extend_from_slice(&target_vr.to_le_bytes());
            out.push(source_type.code());
        }
        Pdu::Output { seq, receiver, data_id, pos, source_vr } => {
            head(out, CFG_output, seq, receiver);
            out.extend_from_slice(&data_id.to_le_bytes());
            out.extend_from_slice(&pos.to_le_bytes());
            out.extend_from_slice(&source_vr.to_le_bytes());
        }
        Pdu::Basic { kind, seq, receiver } => head(out, kind, seq, receiver),
        Pdu::NetworkInfo { kind, seq, receiver, id, port, ip } => {
            head(out, kind, seq, receiver);
            out.extend_from_slice(&id.to_le_bytes());
            out.push(Transport::UDP_IPv4.code());
            out.extend_from_slice(&port.to_le_bytes());
            out.extend_from_slice(&u32::from(ip).to_le_bytes());
        }
        Pdu::Parameter { seq, receiver, vr, source_type, value } => {
            head(out, CFG_parameter, seq, receiver);
            out.extend_from_slice(&vr.to_le_bytes());
            out.push(source_type.code());
            out.extend_from_slice(value);
        }
        Pdu::Tunable { seq, receiver, param_id, pos, vr, source_type } => {
            head(out, CFG_tunable_parameter, seq, receiver);
            out.extend_from_slice(&param_id.to_le_bytes());
            out.extend_from_slice(&pos.to_le_bytes());
            out.extend_from_slice(&vr.to_le_bytes());
            out.push(source_type.code());
        }
        Pdu::Logging { seq, receiver, category, level, mode } => {
            head(out, CFG_logging, seq, receiver);
            out.extend_from_slice(&[category, level.code(), mode.code()]);
        }
        Pdu::ScopePdu { seq, receiver, data_id, scope } => {
            head(out, CFG_scope, seq, receiver);
            out.extend_from_slice(&data_id.to_le_bytes());
            out.push(scope.code());
        }
        Pdu::InfLog { seq, receiver, category, max_num } => {
            head(out, INF_log, seq, receiver);
            out.extend_from_slice(&[category, max_num]);
        }
        Pdu::Data { kind, seq, id, payload } => {
            out.push(kind.code());
            out.extend_from_slice(&seq.to_le_bytes());
            out.extend_from_slice(&id.to_le_bytes());
            out.extend_from_slice(payload);
        }
        Pdu::Response { kind, resp_seq, sender, exp_seq, error, state, entries } => {
            out.push(kind.code());
            out.extend_from_slice(&resp_seq.to_le_bytes());
            out.push(sender);
            match kind {
                RSP_nack => {
                    out.extend_from_slice(&exp_seq.to_le_bytes());
                    out.extend_from_slice(&error.code().to_le_bytes());
                }
                RSP_state_ack => out.push(state.unwrap_or(State::ALIVE).code()),
                RSP_error_ack => out.extend_from_slice(&error.code().to_le_bytes()),
                RSP_log_ack => out.extend_from_slice(entries),
                _ => {}
            }
        }
        Pdu::StateChanged { sender, state } => out.extend_from_slice(&[NTF_state_changed.code(), sender, state.code()]),
        Pdu::NtfLog { sender, entry } => {
            out.extend_from_slice(&[NTF_log.code(), sender]);
            out.extend_from_slice(entry);
        }
    }
}

/// The PDU type of a PDU.
pub fn kind_of(pdu: &Pdu<'_>) -> PduType {
    match *pdu {
        Pdu::Register { .. } => PduType::STC_register,
        Pdu::Stc { kind, .. } | Pdu::Basic { kind, .. } | Pdu::NetworkInfo { kind, .. } => kind,
        Pdu::Data { kind, .. } | Pdu::Response { kind, .. } => kind,
        Pdu::Run { .. } => PduType::STC_run,
        Pdu::DoStep { .. } => PduType::STC_do_step,
        Pdu::TimeRes { .. } => PduType::CFG_time_res,
        Pdu::Steps { .. } => PduType::CFG_steps,
        Pdu::Input { .. } => PduType::CFG_input,
        Pdu::Output { .. } => PduType::CFG_output,
        Pdu::Parameter { .. } => PduType::CFG_parameter,
        Pdu::Tunable { .. } => PduType::CFG_tunable_parameter,
        Pdu::Logging { .. } => PduType::CFG_logging,
        Pdu::ScopePdu { .. } => PduType::CFG_scope,
        Pdu::InfLog { .. } => PduType::INF_log,
        Pdu::StateChanged { .. } => PduType::NTF_state_changed,
        Pdu::NtfLog { .. } => PduType::NTF_log,
    }
}

/// The sequence id and receiver of a request (control, configuration, information PDU).
pub fn request_header(pdu: &Pdu<'_>) -> Option<(u16, u8)> {
    Some(match *pdu {
        Pdu::Register { seq, receiver, .. }
        | Pdu::Stc { seq, receiver, .. }
        | Pdu::Run { seq, receiver, .. }
        | Pdu::DoStep { seq, receiver, .. }
        | Pdu::TimeRes { seq, receiver, .. }
        | Pdu::Steps { seq, receiver, .. }
        | Pdu::Input { seq, receiver, .. }
        | Pdu::Output { seq, receiver, .. }
        | Pdu::Basic { seq, receiver, .. }
        | Pdu::NetworkInfo { seq, receiver, .. }
        | Pdu::Parameter { seq, receiver, .. }
        | Pdu::Tunable { seq, receiver, .. }
        | Pdu::Logging { seq, receiver, .. }
        | Pdu::ScopePdu { seq, receiver, .. }
        | Pdu::InfLog { seq, receiver, .. } => (seq, receiver),
        _ => return None,
    })
}
