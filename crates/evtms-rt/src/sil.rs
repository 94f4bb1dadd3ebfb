//! Split software-in-the-loop: the model as two processes, "drive" (vehicle and e-drives:
//! cycle → heat powers, speed) and "tms" (hydraulics and thermal network), coupled through
//! the UDP link, with a delay-and-loss shim between them.
//!
//! The nodes run in lockstep (unpaced): before each step a node sends its outputs of that
//! instant and waits for the peer's datagram of the same simulated time, resending its own
//! after a short silence (so a datagram lost on both sides at once does not stall them).
//! The shim forwards every datagram to the other side unless it drops it (loss, from a
//! seeded generator) and delays it: in simulated time, by adding the latency to its time
//! stamp (the receiver takes a datagram up when its own clock reaches the stamp); in real
//! time (paced nodes), by holding it for the latency of wall-clock time.

use crate::link::{Consume, Link, LinkReport};
use crate::pace::{StepTimer, TimingSummary};
use crate::protocol::{HEADER_LEN, MAX_DATAGRAM, TIME_OFFSET};
use crate::signals::{LinkConfig, Missing, SignalConfig, SignalMap, WHEELS};
use evtms_core::powertrain::CycleDrive;
use evtms_core::schema::InputSpec;
use evtms_model::{FixedDriver, StepStatus};
use evtms_solve::FixedOptions;
use serde::Serialize;
use std::collections::VecDeque;
use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Sender id of the drive node.
pub const DRIVE_ID: u32 = 1;
/// Sender id of the TMS node.
pub const TMS_ID: u32 = 2;

/// What the drive node sends: the TMS inputs of the coupled model.
pub fn drive_outputs() -> Vec<String> {
    let mut v: Vec<String> = WHEELS.iter().map(|w| format!("motor_{w}_heat_w")).collect();
    v.extend(WHEELS.iter().map(|w| format!("inverter_{w}_heat_w")));
    v.push("speed_kmh".into());
    v
}

/// What the TMS node sends back (the drive node takes them up as acknowledgements; a drive
/// with derating would read them).
pub fn tms_outputs() -> Vec<String> {
    ["motor_inlet_max_c", "inverter_inlet_max_c", "pump_power_w"].map(String::from).to_vec()
}

/// The signals of a node (`role_is_drive`) with the lockstep link settings.
pub fn node_signals(role_is_drive: bool, timeout: f64) -> SignalConfig {
    let (sender_id, peer_id) = if role_is_drive { (DRIVE_ID, TMS_ID) } else { (TMS_ID, DRIVE_ID) };
    let (inputs, outputs) =
        if role_is_drive { (tms_outputs(), drive_outputs()) } else { (drive_outputs(), tms_outputs()) };
    SignalConfig {
        link: LinkConfig { sender_id, peer_id, timeout, missing: Missing::Hold, send_every: 1, key: None },
        inputs,
        outputs,
    }
}

/// Report of the drive node.
#[derive(Debug, Clone, Serialize)]
pub struct DriveNodeReport {
    /// steps taken
    pub steps: u64,
    /// steps that could not be taken
    pub failed_steps: u64,
    /// compute time of the drive steps
    pub timing: TimingSummary,
    /// link counters
    pub link: LinkReport,
    /// wall-clock time \[s\]
    pub wall_s: f64,
}

/// Runs the drive node: the vehicle over its cycle with fixed steps `step` for `duration`
/// (through the one fixed-step driver, which takes no inputs here: the cycle drives it),
/// sending the TMS inputs each step and waiting (lockstep) for the TMS's answer.
pub fn run_drive_node(
    drive: CycleDrive,
    link: &mut Link,
    step: f64,
    duration: f64,
    retransmit: Duration,
) -> Result<DriveNodeReport, evtms_solve::SolveError> {
    let t0 = drive.cycle.t_start();
    let x = drive.initial_state().to_vec();
    let mut d = FixedDriver::new(drive, x, t0, FixedOptions { step, ..Default::default() }, Vec::new())?;
    let n = (duration / step).round() as u64;
    let mut timer = StepTimer::default();
    let mut failed = 0;
    let start = Instant::now();
    link.restart_clock();
    let timeout = Duration::from_secs_f64(link.map.link.timeout);
    for k in 0..n {
        let t = t0 + k as f64 * step;
        link.send(t, d.outputs(), false);
        link.wait_for(t, retransmit, timeout);
        link.take_up(t);
        let c = Instant::now();
        if d.step_by(step) == StepStatus::Failed {
            failed += 1;
        }
        d.set_time(t0 + (k + 1) as f64 * step);
        timer.record_compute(c.elapsed());
    }
    // the last instant, so the TMS can finish its last step
    let t_end = d.time();
    link.send(t_end, d.outputs(), false);
    linger(link, Duration::from_millis(50));
    Ok(DriveNodeReport {
        steps: n,
        failed_steps: failed,
        timing: timer.summary(),
        link: link.report(),
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// After its last step a node answers for a while longer, so that a peer still waiting for
/// a lost datagram of ours gets it again.
pub fn linger(link: &mut Link, how_long: Duration) {
    let start = Instant::now();
    while start.elapsed() < how_long {
        if link.poll() > 0 {
            link.resend();
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Makes the link of the drive node to the shim; `columns` are the drive model's output
/// columns.
pub fn drive_link(shim: SocketAddr, timeout: f64, columns: &[String]) -> io::Result<Link> {
    let cfg = node_signals(true, timeout);
    let outputs = cfg
        .outputs
        .iter()
        .map(|n| columns.iter().position(|c| c == n).ok_or_else(|| io::Error::other(format!("no drive output {n}"))))
        .collect::<io::Result<Vec<_>>>()?;
    let map = SignalMap {
        link: cfg.link.clone(),
        inputs: vec![None; cfg.inputs.len()],
        outputs,
        mode: crate::signals::InputMode::Heat,
    };
    Link::new("127.0.0.1:0".parse().expect("loopback address"), shim, map, Consume::UpToNow)
}

/// Makes the link of the TMS node to the shim; `inputs` and `columns` are the TMS model's
/// (its input schema and output columns).
pub fn tms_link(shim: SocketAddr, timeout: f64, inputs: &[InputSpec], columns: &[String]) -> io::Result<Link> {
    let cfg = node_signals(false, timeout);
    let map = SignalMap::resolve(&cfg, inputs, columns, false).map_err(|e| io::Error::other(e.to_string()))?;
    Link::new("127.0.0.1:0".parse().expect("loopback address"), shim, map, Consume::UpToNow)
}

/// Settings of the shim.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShimOptions {
    /// one-way latency \[s\]
    pub latency: f64,
    /// probability of dropping a datagram, 0…1
    pub loss: f64,
    /// seed of the loss generator
    pub seed: u64,
    /// delay in simulated time (lockstep nodes) rather than wall-clock time
    pub simulated_time: bool,
}

/// Counters of the shim.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct ShimReport {
    /// datagrams from the drive node
    pub from_drive: u64,
    /// datagrams from the TMS node
    pub from_tms: u64,
    /// dropped (loss)
    pub dropped: u64,
    /// forwarded
    pub forwarded: u64,
    /// too short to carry a time stamp (forwarded as they were)
    pub unreadable: u64,
    /// not forwarded: the receiving node had not sent anything yet (its address unknown)
    pub unroutable: u64,
}

/// The shim: a socket facing each node; it learns each node's address from its first
/// datagram.
pub struct Shim {
    drive_side: UdpSocket,
    tms_side: UdpSocket,
}

impl Shim {
    /// Binds both sockets on loopback.
    pub fn bind() -> io::Result<Self> {
        let drive_side = UdpSocket::bind("127.0.0.1:0")?;
        let tms_side = UdpSocket::bind("127.0.0.1:0")?;
        drive_side.set_read_timeout(Some(Duration::from_millis(1)))?;
        tms_side.set_nonblocking(true)?;
        Ok(Self { drive_side, tms_side })
    }
    /// The address the drive node sends to.
    pub fn drive_addr(&self) -> io::Result<SocketAddr> {
        self.drive_side.local_addr()
    }
    /// The address the TMS node sends to.
    pub fn tms_addr(&self) -> io::Result<SocketAddr> {
        self.tms_side.local_addr()
    }

    /// Relays until `stop` is set; returns the counters.
    pub fn run(self, opts: ShimOptions, stop: Arc<AtomicBool>) -> ShimReport {
        let mut rep = ShimReport::default();
        let mut rng = opts.seed.max(1);
        let mut buf = vec![0u8; MAX_DATAGRAM + 1];
        let mut drive_addr: Option<SocketAddr> = None;
        let mut tms_addr: Option<SocketAddr> = None;
        // held datagrams (wall-clock delay): (release time, to the TMS?, bytes)
        let mut held: VecDeque<(Instant, bool, Vec<u8>)> = VecDeque::new();
        let latency = Duration::from_secs_f64(opts.latency.max(0.0));
        let _ = self.drive_side.set_nonblocking(true);
        while !stop.load(Ordering::Relaxed) {
            for from_drive in [true, false] {
                let sock = if from_drive { &self.drive_side } else { &self.tms_side };
                while let Ok((len, from)) = sock.recv_from(&mut buf) {
                    if from_drive {
                        rep.from_drive += 1;
                        drive_addr = Some(from);
                    } else {
                        rep.from_tms += 1;
                        tms_addr = Some(from);
                    }
                    // xorshift64*: reproducible loss
                    rng ^= rng >> 12;
                    rng ^= rng << 25;
                    rng ^= rng >> 27;
                    let u = (rng.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
                    if u < opts.loss {
                        rep.dropped += 1;
                        continue;
                    }
                    let mut d = buf[..len].to_vec();
                    if opts.simulated_time {
                        if len >= HEADER_LEN {
                            let mut t = [0u8; 8];
                            t.copy_from_slice(&d[TIME_OFFSET..TIME_OFFSET + 8]);
                            let shifted = f64::from_le_bytes(t) + opts.latency;
                            d[TIME_OFFSET..TIME_OFFSET + 8].copy_from_slice(&shifted.to_le_bytes());
                        } else {
                            rep.unreadable += 1;
                        }
                        held.push_back((Instant::now(), from_drive, d));
                    } else {
                        held.push_back((Instant::now() + latency, from_drive, d));
                    }
                }
            }
            let now = Instant::now();
            while let Some((due, _, _)) = held.front() {
                if *due > now {
                    break;
                }
                let (_, from_drive, d) = held.pop_front().expect("front exists");
                let (sock, addr) = if from_drive { (&self.tms_side, tms_addr) } else { (&self.drive_side, drive_addr) };
                match addr {
                    Some(a) if sock.send_to(&d, a).is_ok() => rep.forwarded += 1,
                    // the other node has not spoken yet: its address is unknown
                    _ => rep.unroutable += 1,
                }
            }
            let wait = held.front().map(|(due, _, _)| due.saturating_duration_since(Instant::now()));
            wait_either(
                &self.drive_side,
                &self.tms_side,
                wait.unwrap_or(Duration::from_millis(1)).min(Duration::from_millis(1)),
            );
        }
        rep
    }
}

/// Blocks until either socket is readable or `timeout` passes.
fn wait_either(a: &UdpSocket, b: &UdpSocket, timeout: Duration) {
    #[cfg(unix)]
    {
        use std::os::fd::AsRawFd;
        let mut fds = [
            libc::pollfd { fd: a.as_raw_fd(), events: libc::POLLIN, revents: 0 },
            libc::pollfd { fd: b.as_raw_fd(), events: libc::POLLIN, revents: 0 },
        ];
        let ms = timeout.as_millis().min(i32::MAX as u128) as i32;
        // SAFETY: two valid pollfds for sockets we own, for the duration of the call.
        unsafe {
            libc::poll(fds.as_mut_ptr(), 2, ms);
        }
    }
    #[cfg(not(unix))]
    {
        let _ = (a, b);
        std::thread::sleep(timeout);
    }
}
