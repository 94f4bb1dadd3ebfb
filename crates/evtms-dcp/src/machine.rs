//! The DCP slave state machine as a pure function of (state, PDU) → (new state, replies,
//! action): no socket, no clock (the caller passes the time), no model. The server carries
//! out the action (bind ports, initialise, step, send outputs) and reports its end with
//! [`Machine::finish`], which takes the intermediate states (PREPARING, CONFIGURING,
//! INITIALIZING, SYNCHRONIZING, COMPUTING, SENDING_I/D, STOPPING, ERROR_HANDLING) to the next.
//!
//! A request is checked in the order of the specification and DCPLib: receiver, sequence id,
//! support (STC_do_step only in NRT), length (by the decoder), state, state id, semantics; the
//! first failure is answered with RSP_nack and its error code.

use crate::codes::{DataType, ErrorCode, LogLevel, LogMode, OpMode, PduType, Scope, State};
use crate::config::{Config, Plan, TIME_RES_RANGE_S};
use crate::pdu::{DecodeError, Pdu};
use serde::Serialize;
use std::collections::BTreeMap;
use std::net::{Ipv4Addr, SocketAddrV4};

/// What a variable is to the master.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// an input (CFG_input)
    Input,
    /// an output (CFG_output)
    Output,
    /// a parameter (CFG_parameter; tunable ones also CFG_tunable_parameter)
    Parameter {
        /// may change during the run
        tunable: bool,
    },
}

/// What the machine knows of the slave.
#[derive(Debug, Clone, PartialEq)]
pub struct SlaveInfo {
    /// UUID, the 16 bytes in the order of its text
    pub uuid: [u8; 16],
    /// value reference → role
    pub variables: BTreeMap<u64, Role>,
    /// longest communication step one STC_do_step may ask \[s\]
    pub max_step_s: f64,
    /// log categories (id)
    pub log_categories: Vec<u8>,
}

/// An answer or notification to send.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reply {
    /// RSP_ack
    Ack(u16),
    /// RSP_nack
    Nack {
        /// the sequence id answered
        seq: u16,
        /// the sequence id expected next
        exp: u16,
        /// why
        code: ErrorCode,
    },
    /// RSP_state_ack
    StateAck(u16, State),
    /// RSP_error_ack
    ErrorAck(u16, ErrorCode),
    /// RSP_log_ack with up to `max` entries of `category`
    LogAck {
        /// the sequence id answered
        seq: u16,
        /// category
        category: u8,
        /// most entries
        max: u8,
    },
    /// NTF_state_changed
    StateChanged(State),
}

/// What the server has to do after a request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// nothing
    None,
    /// a master registered (its address is the one the request came from)
    Registered(OpMode),
    /// the master deregistered: forget it, close the data ports
    Deregistered,
    /// open the configured ports and build the model, then `finish(Done::Configured(ok))`
    Configure,
    /// initialise (inputs of the initialisation scope applied), then `finish(Done::Initialized(ok))`
    Initialize,
    /// start the run at `start_time` (Unix time \[s\], 0: now); NRT: `finish(Done::Synchronized)` at
    /// once; SRT: pace from the start time, `finish(Done::Synchronized)` after the first step
    Run {
        /// start time
        start_time: i64,
    },
    /// the master confirmed the run (SYNCHRONIZED → RUNNING)
    Running,
    /// compute `steps` steps of the time resolution, then `finish(Done::Computed(ok))`
    DoStep {
        /// steps
        steps: u32,
    },
    /// send the outputs (of the initialisation scope, or the run's), then `finish(Done::Sent)`
    SendOutputs {
        /// initialisation (SENDING_I) or run (SENDING_D)
        initialization: bool,
    },
    /// stop stepping (the machine is in STOPPED already)
    Stop,
    /// back to configuration: close the data ports
    Reset,
    /// a parameter set (CFG_parameter), applied at configure
    Parameter,
    /// logging changed
    Logging,
}

/// The end of an action.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Done {
    /// ports and model ready (or not)
    Configured(bool),
    /// initialised (or not)
    Initialized(bool),
    /// synchronised: the run's time started
    Synchronized,
    /// the step was computed (or failed)
    Computed(bool),
    /// outputs sent
    Sent,
    /// the error was handled (safe state applied)
    Resolved,
}

/// Counters of the protocol layer, in the JSON summary.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Counters {
    /// datagrams received
    pub received: u64,
    /// datagrams that are no DCP PDU (dropped)
    pub malformed: u64,
    /// requests answered with RSP_nack
    pub nacks: u64,
    /// requests with a wrong sequence id (among the nacks)
    pub wrong_sequence: u64,
    /// requests to another DCP id (dropped)
    pub wrong_receiver: u64,
    /// PDUs from an address other than the registered master's (dropped)
    pub wrong_sender: u64,
    /// data PDUs accepted
    pub data_accepted: u64,
    /// data PDUs with the sequence id of the last accepted one (dropped)
    pub data_duplicates: u64,
    /// data PDUs older than the last accepted one: reordered or replayed (dropped)
    pub data_out_of_order: u64,
    /// data PDUs lost: gaps in the sequence ids of accepted ones
    pub data_lost: u64,
    /// data PDUs of a data id not configured, of the wrong length or in a state that takes none (dropped)
    pub data_refused: u64,
    /// data PDUs outside their data id's scope (dropped)
    pub data_out_of_scope: u64,
}

/// What became of a data PDU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataVerdict {
    /// take its values
    Accept,
    /// the same sequence id again
    Duplicate,
    /// older than the last one taken
    OutOfOrder,
    /// not a configured data id, or not now
    Refused,
    /// outside the data id's scope
    OutOfScope,
}

/// The slave state machine.
#[derive(Debug, Clone)]
pub struct Machine {
    /// the slave
    pub info: SlaveInfo,
    state: State,
    dcp_id: u8,
    op_mode: OpMode,
    last_seq: u16,
    error: ErrorCode,
    /// what the master configured
    pub config: Config,
    plan: Option<Plan>,
    /// the state a step started from (SYNCHRONIZING, SYNCHRONIZED, RUNNING)
    run_from: State,
    /// the last sequence id taken per (PDU type, data id)
    data_seq: BTreeMap<(u8, u16), u16>,
    /// counters
    pub counters: Counters,
}

fn allowed(state: State, t: PduType) -> bool {
    use PduType::*;
    use State::*;
    match t {
        INF_state => true,
        INF_error | INF_log => state != ALIVE && (t == INF_error || state != ERROR_RESOLVED),
        STC_register => state == ALIVE,
        STC_deregister => matches!(state, CONFIGURATION | STOPPED | ERROR_RESOLVED),
        STC_prepare => state == CONFIGURATION,
        STC_configure => state == PREPARED,
        STC_initialize => state == CONFIGURED,
        STC_run => matches!(state, CONFIGURED | SYNCHRONIZED),
        STC_do_step => matches!(state, SYNCHRONIZING | SYNCHRONIZED | RUNNING),
        STC_send_outputs => matches!(state, INITIALIZED | COMPUTED),
        STC_stop => matches!(
            state,
            PREPARING
                | PREPARED
                | CONFIGURING
                | CONFIGURED
                | INITIALIZING
                | INITIALIZED
                | SENDING_I
                | SYNCHRONIZING
                | SYNCHRONIZED
                | RUNNING
                | COMPUTING
                | COMPUTED
                | SENDING_D
        ),
        STC_reset => matches!(state, STOPPED | ERROR_RESOLVED),
        CFG_time_res
        | CFG_steps
        | CFG_input
        | CFG_output
        | CFG_clear
        | CFG_target_network_information
        | CFG_source_network_information
        | CFG_parameter
        | CFG_tunable_parameter
        | CFG_param_network_information
        | CFG_logging
        | CFG_scope => state == CONFIGURATION,
        DAT_input_output | DAT_parameter => {
            !matches!(state, ALIVE | CONFIGURATION | PREPARING | PREPARED | CONFIGURING | ERROR_RESOLVED)
        }
        _ => false,
    }
}

impl Machine {
    /// A slave in ALIVE.
    pub fn new(info: SlaveInfo) -> Self {
        Self {
            info,
            state: State::ALIVE,
            dcp_id: 0,
            op_mode: OpMode::NRT,
            last_seq: 0,
            error: ErrorCode::NONE,
            config: Config::default(),
            plan: None,
            run_from: State::RUNNING,
            data_seq: BTreeMap::new(),
            counters: Counters::default(),
        }
    }

    /// The state.
    pub fn state(&self) -> State {
        self.state
    }

    /// The DCP id the master gave.
    pub fn dcp_id(&self) -> u8 {
        self.dcp_id
    }

    /// The operating mode registered.
    pub fn op_mode(&self) -> OpMode {
        self.op_mode
    }

    /// The plan checked at STC_prepare.
    pub fn plan(&self) -> Option<&Plan> {
        self.plan.as_ref()
    }

    /// The last error (INF_error).
    pub fn error(&self) -> ErrorCode {
        self.error
    }

    /// Records the error INF_error reports (before a failed action's `finish`).
    pub fn set_error(&mut self, code: ErrorCode) {
        self.error = code;
    }

    fn go(&mut self, s: State, out: &mut Vec<Reply>) {
        self.state = s;
        out.push(Reply::StateChanged(s));
    }

    fn nack(&mut self, seq: u16, code: ErrorCode, out: &mut Vec<Reply>) -> Action {
        self.counters.nacks += 1;
        out.push(Reply::Nack { seq, exp: self.last_seq.wrapping_add(1), code });
        Action::None
    }

    /// Receiver and sequence id of a request: `Err(None)` drop it, `Err(Some(code))` nack it.
    fn header(&mut self, seq: u16, receiver: u8) -> Result<(), Option<ErrorCode>> {
        if self.state == State::ALIVE {
            return Ok(());
        }
        if receiver != self.dcp_id {
            self.counters.wrong_receiver += 1;
            return Err(None);
        }
        if seq != self.last_seq.wrapping_add(1) {
            self.counters.wrong_sequence += 1;
            return Err(Some(ErrorCode::INVALID_SEQUENCE_ID));
        }
        self.last_seq = seq;
        Ok(())
    }

    /// A request the decoder refused (wrong length, unknown code in it): answered with
    /// RSP_nack and the decoder's error code once receiver and sequence id are right.
    pub fn on_invalid(&mut self, e: &DecodeError, out: &mut Vec<Reply>) -> Action {
        let DecodeError::Invalid { kind, seq, receiver, code, .. } = *e else {
            self.counters.malformed += 1;
            return Action::None;
        };
        let request = matches!(kind.code(), 0x01..=0x0A | 0x20..=0x2B | 0x80..=0x82);
        if !request {
            self.counters.malformed += 1;
            return Action::None;
        }
        match self.header(seq, receiver) {
            Err(None) => Action::None,
            Err(Some(c)) => self.nack(seq, c, out),
            Ok(()) => self.nack(seq, code, out),
        }
    }

    /// A request (control, configuration or information PDU) at Unix time `now_s` \[s\].
    pub fn on_request(&mut self, pdu: &Pdu<'_>, now_s: i64, out: &mut Vec<Reply>) -> Action {
        let Some((seq, receiver)) = crate::pdu::request_header(pdu) else {
            return Action::None;
        };
        let kind = crate::pdu::kind_of(pdu);
        if let Err(e) = self.header(seq, receiver) {
            return match e {
                None => Action::None,
                Some(c) => self.nack(seq, c, out),
            };
        }
        if kind == PduType::STC_do_step && self.op_mode != OpMode::NRT && self.state != State::ALIVE {
            return self.nack(seq, ErrorCode::NOT_SUPPORTED_PDU, out);
        }
        if !allowed(self.state, kind) {
            return self.nack(seq, ErrorCode::PROTOCOL_ERROR_PDU_NOT_ALLOWED_IN_THIS_STATE, out);
        }
        let claimed = match *pdu {
            Pdu::Register { state, .. }
            | Pdu::Stc { state, .. }
            | Pdu::Run { state, .. }
            | Pdu::DoStep { state, .. } => Some(state),
            _ => None,
        };
        if let Some(s) = claimed
            && s != self.state
        {
            return self.nack(seq, ErrorCode::INVALID_STATE_ID, out);
        }
        match *pdu {
            Pdu::Register { seq, receiver, uuid, op_mode, major, minor, .. } => {
                let code = if uuid != self.info.uuid {
                    ErrorCode::INVALID_UUID
                } else if op_mode == OpMode::HRT {
                    ErrorCode::INVALID_OP_MODE
                } else if major != 1 {
                    ErrorCode::INVALID_MAJOR_VERSION
                } else if minor != 0 {
                    ErrorCode::INVALID_MINOR_VERSION
                } else {
                    ErrorCode::NONE
                };
                if code != ErrorCode::NONE {
                    self.counters.nacks += 1;
                    out.push(Reply::Nack { seq, exp: seq.wrapping_add(1), code });
                    return Action::None;
                }
                self.dcp_id = receiver;
                self.op_mode = op_mode;
                self.last_seq = seq;
                self.error = ErrorCode::NONE;
                self.config = Config::default();
                self.plan = None;
                self.data_seq.clear();
                out.push(Reply::Ack(seq));
                self.go(State::CONFIGURATION, out);
                Action::Registered(op_mode)
            }
            Pdu::Stc { kind, seq, .. } => self.on_stc(kind, seq, out),
            Pdu::Run { seq, start_time, .. } => {
                if self.state == State::SYNCHRONIZED {
                    out.push(Reply::Ack(seq));
                    self.go(State::RUNNING, out);
                    return Action::Running;
                }
                // SRT: a start time in the past cannot be kept (0: now)
                if self.op_mode == OpMode::SRT && start_time != 0 && start_time < now_s {
                    return self.nack(seq, ErrorCode::INVALID_START_TIME, out);
                }
                out.push(Reply::Ack(seq));
                self.go(State::SYNCHRONIZING, out);
                Action::Run { start_time }
            }
            Pdu::DoStep { seq, steps, .. } => {
                let res = self.plan.as_ref().map(|p| p.res_s).unwrap_or(1e-3);
                if steps == 0 || steps as f64 * res > self.info.max_step_s * (1.0 + 1e-12) {
                    return self.nack(seq, ErrorCode::INVALID_STEPS, out);
                }
                out.push(Reply::Ack(seq));
                self.run_from = self.state;
                self.go(State::COMPUTING, out);
                Action::DoStep { steps }
            }
            Pdu::Basic { kind: PduType::INF_state, seq, .. } => {
                out.push(Reply::StateAck(seq, self.state));
                Action::None
            }
            Pdu::Basic { kind: PduType::INF_error, seq, .. } => {
                out.push(Reply::ErrorAck(seq, self.error));
                Action::None
            }
            Pdu::Basic { seq, .. } => {
                // CFG_clear
                self.config = Config::default();
                out.push(Reply::Ack(seq));
                Action::None
            }
            Pdu::InfLog { seq, category, max_num, .. } => {
                if !self.info.log_categories.contains(&category) {
                    return self.nack(seq, ErrorCode::INVALID_LOG_CATEGORY, out);
                }
                out.push(Reply::LogAck { seq, category, max: max_num });
                Action::None
            }
            _ => self.on_config(pdu, seq, out),
        }
    }

    fn on_stc(&mut self, kind: PduType, seq: u16, out: &mut Vec<Reply>) -> Action {
        use State::*;
        match kind {
            PduType::STC_deregister => {
                out.push(Reply::Ack(seq));
                self.config = Config::default();
                self.plan = None;
                self.go(ALIVE, out);
                Action::Deregistered
            }
            PduType::STC_prepare => match self.config.plan() {
                Ok(p) => {
                    out.push(Reply::Ack(seq));
                    self.go(PREPARING, out);
                    self.plan = Some(p);
                    self.go(PREPARED, out);
                    Action::None
                }
                Err(code) => self.nack(seq, code, out),
            },
            PduType::STC_configure => {
                out.push(Reply::Ack(seq));
                self.data_seq.clear();
                self.go(CONFIGURING, out);
                Action::Configure
            }
            PduType::STC_initialize => {
                out.push(Reply::Ack(seq));
                self.go(INITIALIZING, out);
                Action::Initialize
            }
            PduType::STC_send_outputs => {
                out.push(Reply::Ack(seq));
                let initialization = self.state == INITIALIZED;
                self.go(if initialization { SENDING_I } else { SENDING_D }, out);
                Action::SendOutputs { initialization }
            }
            PduType::STC_stop => {
                out.push(Reply::Ack(seq));
                self.go(STOPPING, out);
                self.go(STOPPED, out);
                Action::Stop
            }
            PduType::STC_reset => {
                out.push(Reply::Ack(seq));
                self.config = Config::default();
                self.plan = None;
                self.error = ErrorCode::NONE;
                self.go(CONFIGURATION, out);
                Action::Reset
            }
            _ => Action::None,
        }
    }

    fn on_config(&mut self, pdu: &Pdu<'_>, seq: u16, out: &mut Vec<Reply>) -> Action {
        let role = |vr: u64| self.info.variables.get(&vr).copied();
        let numeric = |t: DataType| t.size().is_some();
        let c = &mut self.config;
        let code = match *pdu {
            Pdu::TimeRes { numerator, denominator, .. } => {
                let r = numerator as f64 / denominator as f64;
                if denominator == 0 || numerator == 0 || !(TIME_RES_RANGE_S.0..=TIME_RES_RANGE_S.1).contains(&r) {
                    ErrorCode::INVALID_TIME_RESOLUTION
                } else {
                    c.time_res = Some((numerator, denominator));
                    ErrorCode::NONE
                }
            }
            Pdu::Steps { steps, data_id, .. } => {
                if steps == 0 {
                    ErrorCode::INVALID_STEPS
                } else {
                    c.steps.insert(data_id, steps);
                    ErrorCode::NONE
                }
            }
            Pdu::Input { data_id, pos, target_vr, source_type, .. } => {
                if role(target_vr) != Some(Role::Input) {
                    ErrorCode::INVALID_VALUE_REFERENCE
                } else if !numeric(source_type) {
                    ErrorCode::INVALID_SOURCE_DATA_TYPE
                } else {
                    c.inputs.entry(data_id).or_default().insert(pos, (target_vr, source_type));
                    ErrorCode::NONE
                }
            }
            Pdu::Output { data_id, pos, source_vr, .. } => {
                if role(source_vr) != Some(Role::Output) {
                    ErrorCode::INVALID_VALUE_REFERENCE
                } else {
                    c.outputs.entry(data_id).or_default().insert(pos, source_vr);
                    ErrorCode::NONE
                }
            }
            Pdu::NetworkInfo { kind, id, port, ip, .. } => {
                let a = SocketAddrV4::new(ip, port);
                // a data port must be a real one; an unspecified target cannot be sent to
                let target = kind == PduType::CFG_target_network_information;
                if port == 0 || (target && (ip == Ipv4Addr::UNSPECIFIED || ip.is_broadcast() || ip.is_multicast())) {
                    ErrorCode::INVALID_NETWORK_INFORMATION
                } else {
                    match kind {
                        PduType::CFG_target_network_information => c.target.insert(id, a),
                        PduType::CFG_source_network_information => c.source.insert(id, a),
                        _ => c.param_source.insert(id, a),
                    };
                    ErrorCode::NONE
                }
            }
            Pdu::Parameter { vr, source_type, value, .. } => match (role(vr), source_type.read_f64(value)) {
                (Some(Role::Parameter { .. }), Some(v)) => {
                    c.parameters.retain(|(r, _)| *r != vr);
                    c.parameters.push((vr, v));
                    ErrorCode::NONE
                }
                (Some(Role::Parameter { .. }), None) => ErrorCode::INVALID_SOURCE_DATA_TYPE,
                _ => ErrorCode::INVALID_VALUE_REFERENCE,
            },
            Pdu::Tunable { param_id, pos, vr, source_type, .. } => {
                if role(vr) != Some(Role::Parameter { tunable: true }) {
                    ErrorCode::INVALID_VALUE_REFERENCE
                } else if !numeric(source_type) {
                    ErrorCode::INVALID_SOURCE_DATA_TYPE
                } else {
                    c.tunables.entry(param_id).or_default().insert(pos, (vr, source_type));
                    ErrorCode::NONE
                }
            }
            Pdu::Logging { category, level, mode, .. } => {
                if !self.info.log_categories.contains(&category) {
                    ErrorCode::INVALID_LOG_CATEGORY
                } else {
                    c.logging.insert(category, (level, mode));
                    ErrorCode::NONE
                }
            }
            Pdu::ScopePdu { data_id, scope, .. } => {
                c.scope.insert(data_id, scope);
                ErrorCode::NONE
            }
            _ => ErrorCode::NOT_SUPPORTED_PDU,
        };
        if code != ErrorCode::NONE {
            return self.nack(seq, code, out);
        }
        out.push(Reply::Ack(seq));
        match pdu {
            Pdu::Parameter { .. } => Action::Parameter,
            Pdu::Logging { .. } => Action::Logging,
            _ => Action::None,
        }
    }

    /// A data PDU (DAT_input_output, DAT_parameter) of id `id` with sequence id `seq` and a
    /// payload of `len` bytes: whether to take its values. Sequence ids: the first one of a
    /// data id is taken; then one ahead by 1…32767 (modulo 2^16) is taken, the gap counted as
    /// lost; the same one is a duplicate; one behind is out of order. None is answered.
    pub fn on_data(&mut self, kind: PduType, id: u16, seq: u16, len: usize) -> DataVerdict {
        let Some(plan) = self.plan.as_ref().filter(|_| allowed(self.state, kind)) else {
            self.counters.data_refused += 1;
            return DataVerdict::Refused;
        };
        let list = if kind == PduType::DAT_parameter { &plan.tunables } else { &plan.inputs };
        let Some(p) = list.iter().find(|p| p.id == id && p.len == len) else {
            self.counters.data_refused += 1;
            return DataVerdict::Refused;
        };
        let in_run =
            !matches!(self.state, State::CONFIGURED | State::INITIALIZING | State::INITIALIZED | State::SENDING_I);
        if kind == PduType::DAT_input_output
            && ((in_run && !p.scope.in_run()) || (!in_run && !p.scope.in_initialization()))
        {
            self.counters.data_out_of_scope += 1;
            return DataVerdict::OutOfScope;
        }
        let key = (kind.code(), id);
        if let Some(&last) = self.data_seq.get(&key) {
            let d = seq.wrapping_sub(last);
            if d == 0 {
                self.counters.data_duplicates += 1;
                return DataVerdict::Duplicate;
            }
            if d >= 0x8000 {
                self.counters.data_out_of_order += 1;
                return DataVerdict::OutOfOrder;
            }
            self.counters.data_lost += (d - 1) as u64;
        }
        self.data_seq.insert(key, seq);
        self.counters.data_accepted += 1;
        DataVerdict::Accept
    }

    /// The end of an action the server carried out.
    pub fn finish(&mut self, done: Done, out: &mut Vec<Reply>) {
        use State::*;
        match (done, self.state) {
            (Done::Configured(true), CONFIGURING) => self.go(CONFIGURED, out),
            (Done::Initialized(true), INITIALIZING) => self.go(INITIALIZED, out),
            (Done::Synchronized, SYNCHRONIZING) => self.go(SYNCHRONIZED, out),
            (Done::Computed(true), COMPUTING) => self.go(COMPUTED, out),
            (Done::Sent, SENDING_I) => self.go(CONFIGURED, out),
            (Done::Sent, SENDING_D) => {
                let s = self.run_from;
                self.go(s, out)
            }
            (Done::Configured(false), CONFIGURING) => {
                if self.error == ErrorCode::NONE {
                    self.error = ErrorCode::INVALID_NETWORK_INFORMATION;
                }
                self.go(ERROR_HANDLING, out)
            }
            (Done::Initialized(false) | Done::Computed(false), _) => {
                self.error = ErrorCode::PROTOCOL_ERROR_GENERIC;
                self.go(ERROR_HANDLING, out)
            }
            (Done::Resolved, ERROR_HANDLING) => self.go(ERROR_RESOLVED, out),
            _ => {}
        }
    }

    /// The level and mode of logging of a category (`None`: not configured).
    pub fn logging(&self, category: u8) -> Option<(LogLevel, LogMode)> {
        self.config.logging.get(&category).copied()
    }

    /// The scope a data id's outputs are sent in.
    pub fn scope_of(&self, data_id: u16) -> Scope {
        self.config.scope.get(&data_id).copied().unwrap_or(Scope::Initialization_Run_NonRealTime)
    }
}
