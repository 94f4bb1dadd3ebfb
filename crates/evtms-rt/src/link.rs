//! The UDP link to one peer: non-blocking receive of its datagrams (only from its address
//! and sender id, in sequence order), the missing-input policy, silence detection, and
//! sending our outputs. Buffers are allocated once, when the link is made; the HMAC of a
//! keyed link is computed in the exchange part of a period, on those buffers.

use crate::protocol::{Counters, FLAG_SAFE_STATE, MAX_DATAGRAM, Receiver, Sender};
use crate::signals::{Missing, SignalMap};
use serde::Serialize;
use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

/// How received values are taken up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Consume {
    /// the newest datagram (free-running real-time peers: their clocks are their own)
    Latest,
    /// the newest datagram stamped at or before the current time (lockstep co-simulation:
    /// a datagram from the peer's next step waits for ours)
    UpToNow,
}

/// Datagrams received ahead of their time (lockstep), kept in a small ring.
const PENDING: usize = 16;

/// Why a pair of addresses cannot make a link (checked before anything runs).
pub fn check_addresses(bind: SocketAddr, peer: SocketAddr) -> Result<(), String> {
    if peer.port() == 0 {
        return Err(format!("--peer {peer}: port 0 is not a destination; give the port the peer listens on"));
    }
    if peer.ip().is_unspecified() {
        return Err(format!("--peer {peer}: {} is not a destination; give the peer's address", peer.ip()));
    }
    if bind.ip().is_loopback() && !peer.ip().is_loopback() {
        return Err(format!(
            "--bind {bind} is a loopback address but --peer {peer} is not: datagrams could not leave this host; bind the address of the interface towards the peer"
        ));
    }
    if bind.is_ipv4() != peer.is_ipv4() {
        let fam = |a: &SocketAddr| if a.is_ipv4() { "IPv4" } else { "IPv6" };
        return Err(format!(
            "--bind {bind} is {} but --peer {peer} is {}: bind an address of the peer's family",
            fam(&bind),
            fam(&peer)
        ));
    }
    Ok(())
}

/// The warning for a socket bound beyond loopback without a key (anyone who can reach the
/// port and forge the peer's address can set the model's inputs), or `None`.
pub fn exposure_warning(bound: SocketAddr, keyed: bool) -> Option<String> {
    (!keyed && !bound.ip().is_loopback()).then(|| {
        format!(
            "warning: {bound} is reachable from other hosts and the link has no key: anyone who can send to this port from the peer's address can inject inputs into the model; set [link] key_file in the signals file, or run the link inside a VPN (docs/xil.md)"
        )
    })
}

/// Counters and state of a link, for reports.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct LinkReport {
    /// receive-side counters of the protocol layer
    pub rx: Counters,
    /// datagrams from an address other than the peer's (dropped)
    pub wrong_peer: u64,
    /// datagrams sent
    pub sent: u64,
    /// sends that failed (the OS refused; not retried)
    pub send_errors: u64,
    /// steps at which no fresh datagram was there (inputs held or extrapolated)
    pub missing_steps: u64,
    /// times the peer fell silent longer than the timeout (safe state entered)
    pub timeouts: u64,
    /// simulated time spent in the safe state \[s\]
    pub safe_state_s: f64,
    /// datagrams sent again while waiting for the peer in lockstep
    pub retransmits: u64,
    /// restarts of the peer followed (a datagram flagged as a new session, with a newer
    /// session id)
    pub peer_restarts: u64,
    /// received input values refused (NaN or infinite heat, speed, torque, …: the last valid
    /// value is held instead); a NaN pump command is not counted (it means flow control)
    pub rejected_values: u64,
    /// whether datagrams are tagged and checked with a pre-shared key
    pub authenticated: bool,
    /// the local address and port bound
    pub bound: Option<SocketAddr>,
    /// the peer's address
    pub peer: Option<SocketAddr>,
}

/// A link to one peer.
#[derive(Debug)]
pub struct Link {
    socket: UdpSocket,
    peer: SocketAddr,
    rx: Receiver,
    /// the signals
    pub map: SignalMap,
    tx: Sender,
    inbuf: Vec<u8>,
    outbuf: Vec<u8>,
    /// last valid value of each input (NaN: none yet)
    valid: Vec<f64>,
    outvals: Vec<f64>,
    scratch: Vec<f64>,
    pending: Vec<(f64, Vec<f64>)>,
    pending_head: usize,
    pending_len: usize,
    last: Vec<f64>,
    prev: Vec<f64>,
    t_last: f64,
    t_prev: f64,
    received: u32,
    fresh: bool,
    last_rx: Instant,
    last_len: usize,
    report: LinkReport,
    consume: Consume,
}

impl Link {
    /// Binds `bind` and links to `peer` with the signals `map` (and its key, if any); our
    /// datagrams carry a fresh session id.
    pub fn new(bind: SocketAddr, peer: SocketAddr, map: SignalMap, consume: Consume) -> io::Result<Self> {
        check_addresses(bind, peer).map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e))?;
        let socket = UdpSocket::bind(bind)?;
        socket.set_nonblocking(true)?;
        let n_in = map.inputs.len();
        let n_out = map.outputs.len();
        let key = map.link.key.clone();
        let report = LinkReport {
            authenticated: key.is_some(),
            bound: socket.local_addr().ok(),
            peer: Some(peer),
            ..LinkReport::default()
        };
        Ok(Self {
            socket,
            peer,
            rx: Receiver::with_key(map.link.peer_id, n_in, key.clone()),
            tx: Sender::with_session(map.link.sender_id, crate::protocol::fresh_session_id(), key),
            inbuf: vec![0; MAX_DATAGRAM + 1],
            outbuf: vec![0; MAX_DATAGRAM],
            valid: vec![f64::NAN; n_in],
            outvals: vec![0.0; n_out],
            scratch: vec![0.0; n_in],
            pending: (0..PENDING).map(|_| (0.0, vec![0.0; n_in])).collect(),
            pending_head: 0,
            pending_len: 0,
            last: vec![f64::NAN; n_in],
            prev: vec![f64::NAN; n_in],
            t_last: f64::NAN,
            t_prev: f64::NAN,
            received: 0,
            fresh: false,
            last_rx: Instant::now(),
            last_len: 0,
            report,
            consume,
            map,
        })
    }

    /// The local address (to tell a peer where to send).
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Reads every datagram waiting on the socket (at most 256 per call); returns how many
    /// were accepted. Never blocks, never fails: what cannot be read is counted.
    pub fn poll(&mut self) -> usize {
        let mut accepted = 0;
        for _ in 0..256 {
            match self.socket.recv_from(&mut self.inbuf) {
                Ok((len, from)) => {
                    if from != self.peer {
                        self.report.wrong_peer += 1;
                        continue;
                    }
                    if let Ok(h) = self.rx.accept(&self.inbuf[..len], &mut self.scratch) {
                        accepted += 1;
                        self.last_rx = Instant::now();
                        self.refuse_non_finite();
                        self.push_pending(h.time);
                    }
                }
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => break,
                // ICMP port unreachable and the like: the peer is not there yet
                Err(_) => break,
            }
        }
        accepted
    }

    /// The schema's one policy on received values: a value outside its input's range
    /// (`evtms_core::schema`), or not finite, is replaced by the last valid one of its input and
    /// counted.
    fn refuse_non_finite(&mut self) {
        for ((v, valid), input) in self.scratch.iter_mut().zip(&mut self.valid).zip(&self.map.inputs) {
            let Some(spec) = input else { continue };
            if spec.accepts(*v) {
                *valid = *v;
            } else {
                self.report.rejected_values += 1;
                *v = *valid;
            }
        }
    }

    fn push_pending(&mut self, time: f64) {
        if self.pending_len == PENDING {
            // full: the oldest is taken up now (it is older than what follows)
            self.take_oldest();
        }
        let i = (self.pending_head + self.pending_len) % PENDING;
        self.pending[i].0 = time;
        self.pending[i].1.copy_from_slice(&self.scratch);
        self.pending_len += 1;
    }

    fn take_oldest(&mut self) {
        let i = self.pending_head;
        std::mem::swap(&mut self.prev, &mut self.last);
        self.t_prev = self.t_last;
        self.last.copy_from_slice(&self.pending[i].1);
        self.t_last = self.pending[i].0;
        self.received = self.received.saturating_add(1);
        self.fresh = true;
        self.pending_head = (self.pending_head + 1) % PENDING;
        self.pending_len -= 1;
    }

    /// Takes up the received datagrams due at simulated time `t` (all, or those stamped at
    /// or before `t`, by the link's [`Consume`] mode); returns whether a fresh one came.
    pub fn take_up(&mut self, t: f64) -> bool {
        self.fresh = false;
        while self.pending_len > 0 {
            let due = match self.consume {
                Consume::Latest => true,
                Consume::UpToNow => self.pending[self.pending_head].0 <= t + 1e-9,
            };
            if !due {
                break;
            }
            self.take_oldest();
        }
        if !self.fresh && self.received > 0 {
            self.report.missing_steps += 1;
        }
        self.fresh
    }

    /// Whether anything has been received yet.
    pub fn has_values(&self) -> bool {
        self.received > 0
    }

    /// Input `i` at simulated time `t` by the missing-input policy (NaN before anything came).
    #[inline]
    pub fn value(&self, i: usize, t: f64) -> f64 {
        let v = self.last[i];
        match self.map.link.missing {
            Missing::Hold => v,
            Missing::Extrapolate => {
                if self.received < 2
                    || self.t_last <= self.t_prev
                    || self.t_last.is_nan()
                    || !self.prev[i].is_finite()
                    || !v.is_finite()
                {
                    return v;
                }
                let dt = (t - self.t_last).clamp(0.0, self.map.link.timeout);
                v + dt * (v - self.prev[i]) / (self.t_last - self.t_prev)
            }
        }
    }

    /// Whether the peer has been silent longer than the timeout (wall clock).
    pub fn silent(&self, now: Instant) -> bool {
        now.duration_since(self.last_rx) > Duration::from_secs_f64(self.map.link.timeout)
    }

    /// Restarts the silence clock (at the start of a run).
    pub fn restart_clock(&mut self) {
        self.last_rx = Instant::now();
    }

    /// Newest time stamp taken up or pending (NaN: none).
    pub fn newest_stamp(&self) -> f64 {
        if self.pending_len > 0 {
            self.pending[(self.pending_head + self.pending_len - 1) % PENDING].0
        } else {
            self.t_last
        }
    }

    /// Sends the mapped outputs from the model's output row `row` at simulated time `t`.
    pub fn send(&mut self, t: f64, row: &[f64], safe: bool) {
        for (v, &c) in self.outvals.iter_mut().zip(&self.map.outputs) {
            *v = row[c];
        }
        let flags = if safe { FLAG_SAFE_STATE } else { 0 };
        match self.tx.encode(t, flags, &self.outvals, &mut self.outbuf) {
            Ok(len) => {
                self.last_len = len;
                self.transmit(len);
            }
            Err(_) => self.report.send_errors += 1,
        }
    }

    fn transmit(&mut self, len: usize) {
        match self.socket.send_to(&self.outbuf[..len], self.peer) {
            Ok(_) => self.report.sent += 1,
            Err(_) => self.report.send_errors += 1,
        }
    }

    /// Sends the last datagram again (same sequence number: the peer drops it as a
    /// duplicate if the first one arrived).
    pub fn resend(&mut self) {
        if self.last_len > 0 {
            self.report.retransmits += 1;
            self.transmit(self.last_len);
        }
    }

    /// Waits (blocking up to `max`) until a datagram stamped at or after `t_needed` has been
    /// received, resending our last datagram every `retransmit` while waiting (lockstep
    /// co-simulation over a lossy link); returns whether it came.
    pub fn wait_for(&mut self, t_needed: f64, retransmit: Duration, max: Duration) -> bool {
        let start = Instant::now();
        let mut last_send = start;
        loop {
            self.poll();
            let newest = self.newest_stamp();
            if newest.is_finite() && newest >= t_needed - 1e-9 {
                return true;
            }
            let now = Instant::now();
            if now.duration_since(start) >= max {
                return false;
            }
            if now.duration_since(last_send) >= retransmit {
                self.resend();
                last_send = now;
            }
            let wait = retransmit.saturating_sub(now.duration_since(last_send)).min(max - now.duration_since(start));
            wait_readable(&self.socket, wait);
        }
    }

    /// Notes time spent in the safe state and a timeout.
    pub fn note_safe(&mut self, dt: f64, entered: bool) {
        self.report.safe_state_s += dt;
        if entered {
            self.report.timeouts += 1;
        }
    }

    /// Counters.
    pub fn report(&self) -> LinkReport {
        let rx: Counters = *self.rx.counters();
        LinkReport { rx, peer_restarts: rx.restarts, ..self.report }
    }

    /// Whether the link tags and checks datagrams with a key.
    pub fn keyed(&self) -> bool {
        self.rx.keyed()
    }
}

/// Blocks until `socket` is readable or `timeout` passes.
fn wait_readable(socket: &UdpSocket, timeout: Duration) {
    #[cfg(unix)]
    {
        use std::os::fd::AsRawFd;
        let mut fds = libc::pollfd { fd: socket.as_raw_fd(), events: libc::POLLIN, revents: 0 };
        let ms = timeout.as_millis().clamp(1, i32::MAX as u128) as i32;
        // SAFETY: one valid pollfd for a socket we own, for the duration of the call.
        unsafe {
            libc::poll(&mut fds, 1, ms);
        }
    }
    #[cfg(not(unix))]
    {
        let _ = socket;
        std::thread::sleep(timeout.min(Duration::from_millis(1)));
    }
}
