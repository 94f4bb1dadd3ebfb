//! A small DCP test master over UDP loopback, and a slave of layout B3 (part `tms`) served in
//! a thread.

#![allow(dead_code)]

use evtms_dcp::codes::{DataType, LogLevel, LogMode, OpMode, PduType, Scope, State};
use evtms_dcp::pdu::{Pdu, decode, encode};
use evtms_dcp::{ModelSetup, ServeOptions, Server, SlaveModel, Summary};
use evtms_fmu::Part;
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

pub const UUID: [u8; 16] = [0x11; 16];
pub const ID: u8 = 1;
pub const DATA_IN: u16 = 1;
pub const DATA_OUT: u16 = 2;

pub fn setup() -> ModelSetup {
    let layout = evtms_io::layouts::load_layout("B3", None).expect("B3").layout;
    ModelSetup { layout, vehicle: None, part: Part::Tms, conditions: Default::default(), step_s: 1e-3 }
}

pub fn setup_full() -> ModelSetup {
    let vehicle = evtms_io::vehicle::load_vehicle(None).expect("built-in vehicle");
    ModelSetup { part: Part::Full, vehicle: Some(vehicle), ..setup() }
}

/// A slave served in a thread until the first master deregisters (or `stop`).
pub struct Slave {
    pub addr: SocketAddrV4,
    pub stop: Arc<AtomicBool>,
    pub handle: JoinHandle<Summary>,
}

pub fn spawn_slave(opts: ServeOptions) -> Slave {
    spawn_slave_of(setup(), opts)
}

pub fn spawn_slave_of(setup: ModelSetup, opts: ServeOptions) -> Slave {
    let model = SlaveModel::new(setup).expect("model");
    let mut server = Server::bind(SocketAddrV4::new(Ipv4Addr::LOCALHOST, 0), model, UUID, opts).expect("bind");
    let addr = server.local_addr();
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let handle = std::thread::spawn(move || server.serve(&|| s.load(Ordering::Relaxed)).expect("serve"));
    Slave { addr, stop, handle }
}

/// What the master received.
#[derive(Debug, Default)]
pub struct Inbox {
    pub states: Vec<State>,
    pub data: Vec<(u16, Vec<f64>)>,
}

pub struct Master {
    pub sock: UdpSocket,
    pub slave: SocketAddr,
    pub seq: u16,
    pub data_seq: u16,
    pub inbox: Inbox,
    /// logging to configure (category 1)
    pub logging: Option<(LogLevel, LogMode)>,
    /// parameters to set before the run (value reference, value)
    pub parameters: Vec<(u64, f64)>,
}

impl Master {
    pub fn new(slave: SocketAddrV4) -> Self {
        let sock = UdpSocket::bind("127.0.0.1:0").expect("bind");
        sock.set_read_timeout(Some(Duration::from_secs(20))).expect("timeout");
        Self {
            sock,
            slave: SocketAddr::V4(slave),
            seq: 0,
            data_seq: 0,
            inbox: Inbox::default(),
            logging: None,
            parameters: Vec::new(),
        }
    }

    pub fn addr(&self) -> SocketAddrV4 {
        match self.sock.local_addr().expect("addr") {
            SocketAddr::V4(a) => a,
            _ => unreachable!(),
        }
    }

    pub fn raw(&self, b: &[u8]) {
        self.sock.send_to(b, self.slave).expect("send");
    }

    fn take(&mut self, b: &[u8]) -> Option<Pdu<'static>> {
        let p = decode(b).expect("the slave sends valid PDUs");
        match p {
            Pdu::StateChanged { state, .. } => {
                self.inbox.states.push(state);
                None
            }
            Pdu::Data { id, payload, .. } => {
                let v = payload.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
                self.inbox.data.push((id, v));
                None
            }
            _ => {
                let owned: &'static [u8] = Box::leak(b.to_vec().into_boxed_slice());
                Some(decode(owned).expect("valid"))
            }
        }
    }

    /// Receives until `done` says so.
    pub fn until(&mut self, done: impl Fn(&Inbox) -> bool) {
        let mut buf = [0u8; 65_536];
        while !done(&self.inbox) {
            let (n, _) = self.sock.recv_from(&mut buf).expect("the slave answers within 20 s");
            let _ = self.take(&buf[..n]);
        }
    }

    /// Sends a request made with the next sequence id; returns the response.
    pub fn request(&mut self, f: impl Fn(u16) -> Pdu<'static>) -> Pdu<'static> {
        self.seq = self.seq.wrapping_add(1);
        let mut b = Vec::new();
        encode(&f(self.seq), &mut b);
        self.raw(&b);
        let mut buf = [0u8; 65_536];
        loop {
            let (n, _) = self.sock.recv_from(&mut buf).expect("the slave answers within 20 s");
            if let Some(p) = self.take(&buf[..n]) {
                return p;
            }
        }
    }

    /// A request that must be acknowledged.
    pub fn ok(&mut self, f: impl Fn(u16) -> Pdu<'static>) {
        let r = self.request(f);
        assert!(
            matches!(r, Pdu::Response { kind: PduType::RSP_ack, resp_seq, .. } if resp_seq == self.seq),
            "expected RSP_ack for {}, got {r:?}",
            self.seq
        );
    }

    pub fn stc(&mut self, kind: PduType, state: State) {
        self.ok(|seq| Pdu::Stc { kind, seq, receiver: ID, state });
    }

    pub fn wait_state(&mut self, s: State) {
        self.until(|i| i.states.last() == Some(&s));
    }

    pub fn send_inputs(&mut self, values: &[f64]) {
        let mut payload = Vec::new();
        for v in values {
            payload.extend_from_slice(&v.to_le_bytes());
        }
        let mut b = Vec::new();
        encode(
            &Pdu::Data { kind: PduType::DAT_input_output, seq: self.data_seq, id: DATA_IN, payload: &payload },
            &mut b,
        );
        self.data_seq = self.data_seq.wrapping_add(1);
        self.raw(&b);
    }

    /// Registers and configures: every input in data id 1, every output in data id 2, time
    /// resolution 1 ms; ends in CONFIGURED.
    pub fn configure(&mut self, mode: OpMode, inputs: &[u64], outputs: &[u64]) {
        self.ok(|seq| Pdu::Register {
            seq,
            receiver: ID,
            state: State::ALIVE,
            uuid: UUID,
            op_mode: mode,
            major: 1,
            minor: 0,
        });
        self.wait_state(State::CONFIGURATION);
        self.ok(|seq| Pdu::TimeRes { seq, receiver: ID, numerator: 1, denominator: 1000 });
        for (i, &vr) in inputs.iter().enumerate() {
            self.ok(|seq| Pdu::Input {
                seq,
                receiver: ID,
                data_id: DATA_IN,
                pos: i as u16,
                target_vr: vr,
                source_type: DataType::float64,
            });
        }
        for (i, &vr) in outputs.iter().enumerate() {
            self.ok(|seq| Pdu::Output { seq, receiver: ID, data_id: DATA_OUT, pos: i as u16, source_vr: vr });
        }
        self.ok(|seq| Pdu::ScopePdu {
            seq,
            receiver: ID,
            data_id: DATA_OUT,
            scope: Scope::Initialization_Run_NonRealTime,
        });
        let (slave, me) = (self.slave, self.addr());
        let SocketAddr::V4(slave) = slave else { unreachable!() };
        self.ok(|seq| Pdu::NetworkInfo {
            kind: PduType::CFG_source_network_information,
            seq,
            receiver: ID,
            id: DATA_IN,
            port: slave.port(),
            ip: *slave.ip(),
        });
        self.ok(|seq| Pdu::NetworkInfo {
            kind: PduType::CFG_target_network_information,
            seq,
            receiver: ID,
            id: DATA_OUT,
            port: me.port(),
            ip: *me.ip(),
        });
        if let Some((level, mode)) = self.logging {
            self.ok(|seq| Pdu::Logging { seq, receiver: ID, category: 1, level, mode });
        }
        for (vr, v) in self.parameters.clone() {
            let value: &'static [u8] = Box::leak(v.to_le_bytes().to_vec().into_boxed_slice());
            self.ok(|seq| Pdu::Parameter { seq, receiver: ID, vr, source_type: DataType::float64, value });
        }
        self.stc(PduType::STC_prepare, State::CONFIGURATION);
        self.wait_state(State::PREPARED);
        self.stc(PduType::STC_configure, State::PREPARED);
        self.wait_state(State::CONFIGURED);
    }

    /// From CONFIGURED to RUNNING.
    pub fn run(&mut self) {
        self.ok(|seq| Pdu::Run { seq, receiver: ID, state: State::CONFIGURED, start_time: 0 });
        self.wait_state(State::SYNCHRONIZED);
        self.ok(|seq| Pdu::Run { seq, receiver: ID, state: State::SYNCHRONIZED, start_time: 0 });
        self.wait_state(State::RUNNING);
    }

    /// One NRT step of `steps` ms: inputs, STC_do_step, STC_send_outputs; the outputs.
    pub fn step(&mut self, inputs: Option<&[f64]>, steps: u32) -> Vec<f64> {
        if let Some(v) = inputs {
            self.send_inputs(v);
        }
        self.ok(|seq| Pdu::DoStep { seq, receiver: ID, state: State::RUNNING, steps });
        self.wait_state(State::COMPUTED);
        let n = self.inbox.data.len();
        self.stc(PduType::STC_send_outputs, State::COMPUTED);
        self.until(|i| i.states.last() == Some(&State::RUNNING) && i.data.len() > n);
        self.inbox.data.last().expect("outputs").1.clone()
    }

    /// Stop and deregister.
    pub fn end(&mut self) {
        self.stc(PduType::STC_stop, State::RUNNING);
        self.wait_state(State::STOPPED);
        self.stc(PduType::STC_deregister, State::STOPPED);
        self.wait_state(State::ALIVE);
    }
}
