//! The UDP server of the slave: receives datagrams on the control port (and on data ports
//! the master configures elsewhere), feeds them to the state machine, carries out its actions
//! on the model, sends answers, notifications and outputs. Soft real time: the slave paces
//! itself from the run's start time, one step of the time resolution per period (spinning,
//! as `evtms rt` does by default: a sleeping loop wakes milliseconds late here). Non-real time:
//! the master steps with STC_do_step. The socket I/O is between steps: a step allocates
//! nothing, takes no lock and does no I/O.

use crate::codes::{ErrorCode, LogLevel, LogMode, OpMode, PduType, State};
use crate::log::{self, Arg, Entry, LogBook};
use crate::machine::{Action, Counters, DataVerdict, Done, Machine, Reply, SlaveInfo};
use crate::model::{ModelError, SlaveModel};
use crate::pdu::{self, DecodeError, Pdu};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::ErrorKind;
use std::net::{SocketAddr, SocketAddrV4, UdpSocket};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Default time without input data after which the safe state applies \[s\].
pub const INPUT_TIMEOUT_S: f64 = 0.5;
/// Timing samples kept (preallocated; later ones are counted, not kept).
const SAMPLES: usize = 1 << 20;

/// Settings of the server.
#[derive(Debug, Clone, Copy)]
pub struct ServeOptions {
    /// time without input data after which the safe state applies (wall time in SRT,
    /// simulated time in NRT) \[s\]
    pub input_timeout_s: f64,
    /// end after the first master deregisters
    pub once: bool,
}

impl Default for ServeOptions {
    fn default() -> Self {
        Self { input_timeout_s: INPUT_TIMEOUT_S, once: false }
    }
}

/// Percentiles of a timing \[µs\].
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Timing {
    /// samples
    pub n: u64,
    /// median \[µs\]
    pub p50_us: f64,
    /// 99th percentile \[µs\]
    pub p99_us: f64,
    /// largest \[µs\]
    pub max_us: f64,
}

fn timing(samples: &[f32]) -> Timing {
    if samples.is_empty() {
        return Timing::default();
    }
    let mut v = samples.to_vec();
    v.sort_by(f32::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize] as f64;
    Timing { n: v.len() as u64, p50_us: q(0.5), p99_us: q(0.99), max_us: q(1.0) }
}

/// The soft-real-time figures of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SrtReport {
    /// steps taken (of the time resolution)
    pub steps: u64,
    /// steps that began more than one period after their due time
    pub missed_steps: u64,
    /// time resolution (the period) \[s\]
    pub period_s: f64,
    /// compute time of a step \[µs\]
    pub compute: Timing,
    /// how late a step began after its due time \[µs\]
    pub lateness: Timing,
    /// wall time from the start time to the last step \[s\]
    pub wall_s: f64,
}

/// The summary of `evtms dcp serve --json`.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Summary {
    /// the control address
    pub bound: String,
    /// masters that registered
    pub sessions: u64,
    /// state at the end
    pub final_state: String,
    /// operating mode of the last session
    pub op_mode: String,
    /// counters of the protocol layer
    pub protocol: Counters,
    /// data PDUs sent
    pub data_sent: u64,
    /// sends the OS refused
    pub send_errors: u64,
    /// STC_do_step computed (NRT)
    pub do_steps: u64,
    /// compute time of an STC_do_step (NRT) \[µs\]
    pub do_step_compute: Timing,
    /// SRT figures of the last run
    pub srt: Option<SrtReport>,
    /// simulated time of the last run \[s\]
    pub simulated_s: f64,
    /// steps that failed
    pub failed_steps: u64,
    /// input values refused by the schema's policy, per input name
    pub rejected_inputs: BTreeMap<String, u64>,
    /// times the safe state was entered
    pub safe_state_entries: u64,
    /// simulated time in the safe state \[s\]
    pub safe_state_s: f64,
    /// log entries dropped from the full ring
    pub log_dropped: u64,
}

struct Srt {
    start: Instant,
    period: Duration,
    res_s: f64,
    k: u64,
    compute: Vec<f32>,
    late: Vec<f32>,
    missed: u64,
    last: Instant,
}

/// The slave's UDP server.
pub struct Server {
    sock: UdpSocket,
    local: SocketAddrV4,
    data_socks: Vec<UdpSocket>,
    /// the state machine
    pub machine: Machine,
    /// the model
    pub model: SlaveModel,
    master: Option<SocketAddr>,
    replies: Vec<Reply>,
    rx: Vec<u8>,
    tx: Vec<u8>,
    out_seq: Vec<u16>,
    log: LogBook,
    srt: Option<Srt>,
    do_step_us: Vec<f32>,
    last_input_wall: Instant,
    last_input_sim: f64,
    safe_since_sim: f64,
    opts: ServeOptions,
    deregistered: bool,
    /// steps of the time resolution since the run's time 0 (the time is their count)
    ticks: u64,
    logged_reject: Vec<bool>,
    /// the summary so far
    pub summary: Summary,
}

fn unix_now() -> (i64, f64) {
    let d = SystemTime::now().duration_since(UNIX_EPOCH).unwrap_or_default();
    (d.as_secs() as i64, d.as_secs_f64())
}

impl Server {
    /// Binds the control port at `bind` (IPv4; port 0: any free one) for `model`, whose
    /// UUID is `uuid`.
    pub fn bind(bind: SocketAddrV4, model: SlaveModel, uuid: [u8; 16], opts: ServeOptions) -> std::io::Result<Self> {
        let sock = UdpSocket::bind(bind)?;
        let local = match sock.local_addr()? {
            SocketAddr::V4(a) => a,
            SocketAddr::V6(_) => return Err(std::io::Error::other("bound an IPv6 address")),
        };
        let info = SlaveInfo {
            uuid,
            variables: model.roles(),
            max_step_s: model.max_comm_step_s(),
            log_categories: vec![log::CATEGORY],
        };
        let n_in = model.vars.inputs.len();
        Ok(Self {
            sock,
            local,
            data_socks: Vec::new(),
            machine: Machine::new(info),
            model,
            master: None,
            replies: Vec::with_capacity(16),
            rx: vec![0u8; 65_536],
            tx: Vec::with_capacity(65_536),
            out_seq: Vec::new(),
            log: LogBook::default(),
            srt: None,
            do_step_us: Vec::with_capacity(SAMPLES),
            last_input_wall: Instant::now(),
            last_input_sim: 0.0,
            safe_since_sim: 0.0,
            opts,
            deregistered: false,
            ticks: 0,
            logged_reject: vec![false; n_in],
            summary: Summary { bound: local.to_string(), ..Summary::default() },
        })
    }

    /// The control address.
    pub fn local_addr(&self) -> SocketAddrV4 {
        self.local
    }

    /// Serves until `stop()` says so, or (with `once`) the first master deregistered; returns
    /// the summary.
    pub fn serve(&mut self, stop: &dyn Fn() -> bool) -> std::io::Result<Summary> {
        loop {
            if stop() || (self.opts.once && self.deregistered) {
                break;
            }
            let now = Instant::now();
            let due = self.srt.as_ref().map(|s| s.start + s.period.mul_f64(s.k as f64));
            let pacing = due.is_some()
                && matches!(self.machine.state(), State::SYNCHRONIZING | State::SYNCHRONIZED | State::RUNNING);
            if pacing
                && let Some(d) = due
                && now >= d
            {
                self.tick(d);
                continue;
            }
            if let (true, Some(d)) = (pacing, due)
                && d.saturating_duration_since(now) > Duration::from_millis(3)
            {
                // a start time ahead: wait blocking until 2 ms before it, then spin
                self.poll_blocking((d - now - Duration::from_millis(2)).min(Duration::from_millis(50)))?;
            } else if pacing {
                // spin: poll every socket without blocking until the step is due
                self.poll_nonblocking()?;
            } else {
                self.poll_blocking(Duration::from_millis(50))?;
            }
        }
        Ok(self.finish_summary())
    }

    fn poll_blocking(&mut self, wait: Duration) -> std::io::Result<()> {
        if self.data_socks.is_empty() {
            self.sock.set_nonblocking(false)?;
            self.sock.set_read_timeout(Some(wait))?;
            return match self.sock.recv_from(&mut self.rx) {
                Ok((n, from)) => {
                    self.handle(n, from);
                    Ok(())
                }
                // a timeout, or a signal (the loop then asks `stop`)
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted) => {
                    Ok(())
                }
                // an ICMP port-unreachable of an earlier send, reported on this socket
                Err(e) if e.kind() == ErrorKind::ConnectionRefused => Ok(()),
                Err(e) => Err(e),
            };
        }
        let end = Instant::now() + wait;
        while Instant::now() < end {
            if self.poll_nonblocking()? {
                return Ok(());
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        Ok(())
    }

    /// Takes every datagram waiting on any socket; whether there was one.
    fn poll_nonblocking(&mut self) -> std::io::Result<bool> {
        let mut any = false;
        for i in 0..=self.data_socks.len() {
            loop {
                let s = if i == 0 { &self.sock } else { &self.data_socks[i - 1] };
                s.set_nonblocking(true)?;
                match s.recv_from(&mut self.rx) {
                    Ok((n, from)) => {
                        any = true;
                        self.handle(n, from);
                    }
                    Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::Interrupted) => break,
                    Err(e) if e.kind() == ErrorKind::ConnectionRefused => continue,
                    Err(e) => return Err(e),
                }
            }
        }
        Ok(any)
    }

    fn send(&mut self, to: SocketAddr) {
        match self.sock.send_to(&self.tx, to) {
            Ok(_) => {}
            Err(_) => self.summary.send_errors += 1,
        }
    }

    /// Sends the replies: answers to `to`, notifications to the master.
    fn flush(&mut self, to: SocketAddr) {
        let sender = self.machine.dcp_id();
        let mut i = 0;
        while i < self.replies.len() {
            let r = self.replies[i];
            i += 1;
            self.tx.clear();
            let resp = |kind, resp_seq, exp_seq, error, state| Pdu::Response {
                kind,
                resp_seq,
                sender,
                exp_seq,
                error,
                state,
                entries: &[],
            };
            let dest = match r {
                Reply::Ack(s) => {
                    pdu::encode(&resp(PduType::RSP_ack, s, 0, ErrorCode::NONE, None), &mut self.tx);
                    to
                }
                Reply::Nack { seq, exp, code } => {
                    pdu::encode(&resp(PduType::RSP_nack, seq, exp, code, None), &mut self.tx);
                    to
                }
                Reply::StateAck(s, st) => {
                    pdu::encode(&resp(PduType::RSP_state_ack, s, 0, ErrorCode::NONE, Some(st)), &mut self.tx);
                    to
                }
                Reply::ErrorAck(s, code) => {
                    pdu::encode(&resp(PduType::RSP_error_ack, s, 0, code, None), &mut self.tx);
                    to
                }
                Reply::LogAck { seq, max, .. } => {
                    pdu::encode(&resp(PduType::RSP_log_ack, seq, 0, ErrorCode::NONE, None), &mut self.tx);
                    self.log.take(max, &mut self.tx);
                    to
                }
                Reply::StateChanged(st) => {
                    pdu::encode(&Pdu::StateChanged { sender, state: st }, &mut self.tx);
                    self.master.unwrap_or(to)
                }
            };
            self.send(dest);
        }
        self.replies.clear();
    }

    fn handle(&mut self, n: usize, from: SocketAddr) {
        let rx = std::mem::take(&mut self.rx);
        self.handle_datagram(&rx[..n], from);
        self.rx = rx;
    }

    /// One datagram from `from`.
    pub fn handle_datagram(&mut self, b: &[u8], from: SocketAddr) {
        self.machine.counters.received += 1;
        let (now_s, _) = unix_now();
        let from_master = self.machine.state() == State::ALIVE || self.master == Some(from);
        match pdu::decode(b) {
            Err(DecodeError::Unreadable(_)) => self.machine.counters.malformed += 1,
            Err(e) => {
                if !from_master {
                    self.machine.counters.wrong_sender += 1;
                    return;
                }
                self.machine.on_invalid(&e, &mut self.replies);
                self.flush(from);
            }
            Ok(Pdu::Data { kind, seq, id, payload }) => {
                if self.machine.on_data(kind, id, seq, payload.len()) == DataVerdict::Accept {
                    self.take_data(kind, id, payload);
                }
            }
            Ok(Pdu::Response { .. } | Pdu::StateChanged { .. } | Pdu::NtfLog { .. }) => {
                // what a master receives, not a slave
                self.machine.counters.malformed += 1;
            }
            Ok(req) => {
                if !from_master {
                    self.machine.counters.wrong_sender += 1;
                    return;
                }
                let action = self.machine.on_request(&req, now_s, &mut self.replies);
                if let Action::Registered(_) = action {
                    self.master = Some(from);
                }
                self.flush(from);
                self.act(action, from);
            }
        }
    }

    fn take_data(&mut self, kind: PduType, id: u16, payload: &[u8]) {
        let Some(plan) = self.machine.plan() else { return };
        let list = if kind == PduType::DAT_parameter { &plan.tunables } else { &plan.inputs };
        let Some(p) = list.iter().find(|p| p.id == id) else { return };
        let t = self.model.time();
        let (now_s, _) = unix_now();
        for s in &p.slots {
            let Some(v) = payload.get(s.offset..).and_then(|b| s.dtype.read_f64(b)) else { continue };
            match self.model.set(s.vr, v) {
                Ok(()) => {}
                Err(ModelError::Rejected(r)) => {
                    *self.summary.rejected_inputs.entry(r.name.clone()).or_default() += 1;
                    let i = self.model.vars.inputs.iter().position(|x| x.name == r.name).unwrap_or(0);
                    if !self.logged_reject.get(i).copied().unwrap_or(true) {
                        self.logged_reject[i] = true;
                        let e = Entry::new(now_s, log::INPUT_REJECTED, &[Arg::F(t), Arg::U(s.vr), Arg::F(v)]);
                        Self::log_entry(&self.machine, &mut self.log, &self.sock, self.master, e);
                    }
                }
                Err(_) => {}
            }
        }
        if kind == PduType::DAT_input_output {
            self.last_input_wall = Instant::now();
            self.last_input_sim = t;
            if self.model.safe() {
                self.model.set_safe(false);
                let e = Entry::new(now_s, log::SAFE_OFF, &[Arg::F(t), Arg::F(t - self.safe_since_sim)]);
                Self::log_entry(&self.machine, &mut self.log, &self.sock, self.master, e);
            }
        }
    }

    /// Keeps or sends a log entry as the master configured its category.
    fn log_entry(machine: &Machine, book: &mut LogBook, sock: &UdpSocket, master: Option<SocketAddr>, e: Entry) {
        let id = e.bytes()[8];
        let Some((level, mode)) = machine.logging(log::CATEGORY) else { return };
        if log::level_of(id).code() > level.code() {
            return;
        }
        match mode {
            LogMode::NO_LOGGING => {}
            LogMode::LOG_ON_REQUEST => book.push(e),
            LogMode::LOG_ON_NOTIFICATION => {
                if let Some(m) = master {
                    let mut b = [0u8; 2 + log::ENTRY_MAX];
                    b[0] = PduType::NTF_log.code();
                    b[1] = machine.dcp_id();
                    let n = e.bytes().len();
                    b[2..2 + n].copy_from_slice(e.bytes());
                    let _ = sock.send_to(&b[..2 + n], m);
                }
            }
        }
    }

    fn act(&mut self, action: Action, from: SocketAddr) {
        match action {
            Action::Registered(mode) => {
                self.summary.sessions += 1;
                self.summary.op_mode = mode.name().to_string();
                self.deregistered = false;
                self.log.clear();
            }
            Action::Deregistered => {
                self.master = None;
                self.data_socks.clear();
                self.srt = None;
                self.deregistered = true;
            }
            Action::Reset => {
                self.data_socks.clear();
                self.srt = None;
            }
            Action::Configure => {
                let ok = self.configure();
                self.machine.finish(Done::Configured(ok), &mut self.replies);
                if !ok {
                    self.model.set_safe(true);
                    self.machine.finish(Done::Resolved, &mut self.replies);
                }
            }
            Action::Initialize => {
                self.model.driver.apply_inputs();
                self.model.driver.invalidate_outputs();
                self.machine.finish(Done::Initialized(true), &mut self.replies);
            }
            Action::SendOutputs { initialization } => {
                self.send_outputs(Some(initialization), 0);
                self.machine.finish(Done::Sent, &mut self.replies);
            }
            Action::Run { start_time } => {
                self.last_input_sim = self.model.time();
                self.last_input_wall = Instant::now();
                if self.machine.op_mode() == OpMode::NRT {
                    self.machine.finish(Done::Synchronized, &mut self.replies);
                } else {
                    let res_s = self.machine.plan().map(|p| p.res_s).unwrap_or(1e-3);
                    let (_, now_f) = unix_now();
                    let delay = if start_time == 0 { 0.0 } else { (start_time as f64 - now_f).max(0.0) };
                    let start = Instant::now() + Duration::from_secs_f64(delay);
                    self.last_input_wall = start;
                    self.srt = Some(Srt {
                        start,
                        period: Duration::from_secs_f64(res_s),
                        res_s,
                        k: 0,
                        compute: Vec::with_capacity(SAMPLES),
                        late: Vec::with_capacity(SAMPLES),
                        missed: 0,
                        last: start,
                    });
                }
            }
            Action::DoStep { steps } => {
                // inputs sent just before the step on another port are taken first
                if !self.data_socks.is_empty() {
                    let _ = self.poll_data_only();
                }
                let res_s = self.machine.plan().map(|p| p.res_s).unwrap_or(1e-3);
                self.check_inputs(self.model.time() - self.last_input_sim);
                let t0 = Instant::now();
                let ok = self.step(steps, res_s);
                if self.do_step_us.len() < SAMPLES {
                    self.do_step_us.push(t0.elapsed().as_secs_f32() * 1e6);
                }
                self.summary.do_steps += 1;
                self.machine.finish(Done::Computed(ok), &mut self.replies);
                if !ok {
                    self.resolve_failure();
                }
            }
            Action::Stop => {
                if let Some(s) = &self.srt {
                    self.summary.srt = Some(self.srt_report(s));
                }
                self.srt = None;
            }
            Action::Running | Action::Parameter | Action::Logging | Action::None => {}
        }
        if !self.replies.is_empty() {
            self.flush(from);
        }
    }

    fn poll_data_only(&mut self) -> std::io::Result<()> {
        for i in 0..self.data_socks.len() {
            loop {
                self.data_socks[i].set_nonblocking(true)?;
                match self.data_socks[i].recv_from(&mut self.rx) {
                    Ok((n, from)) => self.handle(n, from),
                    Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                    Err(_) => break,
                }
            }
        }
        Ok(())
    }

    fn resolve_failure(&mut self) {
        let (now_s, _) = unix_now();
        let t = self.model.time();
        let e = Entry::new(now_s, log::STEP_FAILED, &[Arg::F(t)]);
        Self::log_entry(&self.machine, &mut self.log, &self.sock, self.master, e);
        self.model.set_safe(true);
        self.srt = None;
        self.machine.finish(Done::Resolved, &mut self.replies);
    }

    /// The safe state when inputs have stopped for longer than the timeout (`age` \[s\]).
    fn check_inputs(&mut self, age: f64) {
        let has_inputs = self.machine.plan().is_some_and(|p| !p.inputs.is_empty());
        if has_inputs && !self.model.safe() && age > self.opts.input_timeout_s {
            self.model.set_safe(true);
            self.summary.safe_state_entries += 1;
            let t = self.model.time();
            self.safe_since_sim = t;
            let (now_s, _) = unix_now();
            let e = Entry::new(now_s, log::SAFE_ON, &[Arg::F(t), Arg::F(age)]);
            Self::log_entry(&self.machine, &mut self.log, &self.sock, self.master, e);
        }
    }

    /// One communication step of `steps` steps of the time resolution `res_s` \[s\]. No
    /// allocation, lock or I/O.
    fn step(&mut self, steps: u32, res_s: f64) -> bool {
        let safe = self.model.safe();
        let hc = steps as f64 * res_s;
        let ok = self.model.advance(hc);
        // the time as a count of steps, so that it does not drift
        self.ticks += steps as u64;
        self.model.set_time(self.ticks as f64 * res_s);
        if safe {
            self.summary.safe_state_s += hc;
        }
        if !ok {
            self.summary.failed_steps += 1;
        }
        self.summary.simulated_s = self.model.time();
        ok
    }

    /// One SRT step due at `due`.
    fn tick(&mut self, due: Instant) {
        let Some(s) = self.srt.as_mut() else { return };
        let start = Instant::now();
        let late = start.saturating_duration_since(due);
        if late > s.period {
            s.missed += 1;
        }
        if s.late.len() < SAMPLES {
            s.late.push(late.as_secs_f32() * 1e6);
        }
        let res_s = s.res_s;
        let age = start.saturating_duration_since(self.last_input_wall).as_secs_f64();
        self.check_inputs(age);
        let t0 = Instant::now();
        let ok = self.step(1, res_s);
        let s = self.srt.as_mut().expect("pacing");
        if s.compute.len() < SAMPLES {
            s.compute.push(t0.elapsed().as_secs_f32() * 1e6);
        }
        s.k += 1;
        s.last = Instant::now();
        let k = s.k;
        if !ok {
            self.machine.finish(Done::Computed(false), &mut self.replies);
            self.resolve_failure();
        } else {
            self.send_outputs(None, k);
            if self.machine.state() == State::SYNCHRONIZING {
                self.machine.finish(Done::Synchronized, &mut self.replies);
            }
        }
        if !self.replies.is_empty()
            && let Some(m) = self.master
        {
            self.flush(m);
        }
    }

    /// Sends the outputs: of the initialisation scope (`Some(true)`), of the run
    /// (`Some(false)`), or of the run at SRT step `k` (`None`: the data ids whose steps divide it).
    fn send_outputs(&mut self, initialization: Option<bool>, k: u64) {
        let Some(plan) = self.machine.plan() else { return };
        for (j, o) in plan.outputs.iter().enumerate() {
            let in_scope = match initialization {
                Some(true) => o.scope.in_initialization(),
                _ => o.scope.in_run(),
            };
            if !in_scope || (initialization.is_none() && !k.is_multiple_of(o.steps as u64)) {
                continue;
            }
            let seq = self.out_seq.get(j).copied().unwrap_or(0);
            if let Some(s) = self.out_seq.get_mut(j) {
                *s = s.wrapping_add(1);
            }
            self.tx.clear();
            self.tx.push(PduType::DAT_input_output.code());
            self.tx.extend_from_slice(&seq.to_le_bytes());
            self.tx.extend_from_slice(&o.id.to_le_bytes());
            for &vr in &o.vrs {
                let v = self.model.get(vr);
                self.tx.extend_from_slice(&v.to_le_bytes());
            }
            match self.sock.send_to(&self.tx, o.target) {
                Ok(_) => self.summary.data_sent += 1,
                Err(_) => self.summary.send_errors += 1,
            }
        }
    }

    /// STC_configure: the data ports, the parameters, the model built anew at time 0.
    fn configure(&mut self) -> bool {
        self.data_socks.clear();
        let Some(plan) = self.machine.plan().cloned() else { return false };
        for p in plan.inputs.iter().chain(&plan.tunables) {
            let a = p.source;
            let same_port = a.port() == self.local.port()
                && (a.ip() == self.local.ip() || a.ip().is_unspecified() || self.local.ip().is_unspecified());
            if same_port || self.data_socks.iter().any(|s| s.local_addr().ok() == Some(SocketAddr::V4(a))) {
                continue;
            }
            match UdpSocket::bind(a) {
                Ok(s) => self.data_socks.push(s),
                Err(_) => {
                    self.machine.set_error(ErrorCode::INVALID_NETWORK_INFORMATION);
                    return false;
                }
            }
        }
        for &(vr, v) in &plan.parameters {
            if self.model.set(vr, v).is_err() {
                self.machine.set_error(ErrorCode::INVALID_PAYLOAD);
                return false;
            }
        }
        if self.model.rebuild(0.0).is_err() {
            self.machine.set_error(ErrorCode::PROTOCOL_ERROR_GENERIC);
            return false;
        }
        self.out_seq = vec![0; plan.outputs.len()];
        self.ticks = 0;
        self.logged_reject.iter_mut().for_each(|x| *x = false);
        self.summary.srt = None;
        true
    }

    fn srt_report(&self, s: &Srt) -> SrtReport {
        SrtReport {
            steps: s.k,
            missed_steps: s.missed,
            period_s: s.res_s,
            compute: timing(&s.compute),
            lateness: timing(&s.late),
            wall_s: s.last.saturating_duration_since(s.start).as_secs_f64(),
        }
    }

    fn finish_summary(&mut self) -> Summary {
        if let Some(s) = &self.srt {
            self.summary.srt = Some(self.srt_report(s));
        }
        self.summary.final_state = self.machine.state().name().to_string();
        self.summary.protocol = self.machine.counters;
        self.summary.do_step_compute = timing(&self.do_step_us);
        self.summary.log_dropped = self.log.dropped;
        self.summary.clone()
    }

    /// The log level of a category as configured (for tests).
    pub fn log_level(&self) -> Option<LogLevel> {
        self.machine.logging(log::CATEGORY).map(|(l, _)| l)
    }
}
