//! # evtms-dcp: evtms as a DCP 1.0 slave
//!
//! The Distributed Co-Simulation Protocol (DCP 1.0, Modelica Association) couples simulators
//! and test benches over UDP in real time (SRT) and non-real time (NRT). This crate makes the
//! evtms model a DCP slave:
//!
//! - [`codes`]: the protocol's numbers (PDU types, states, error codes, …);
//! - [`pdu`]: PDU encode/decode with bounds checks (every datagram validated, never a panic);
//! - [`config`]: the configuration the master sends and the plan checked from it;
//! - [`machine`]: the slave state machine as a pure function of (state, PDU) → (new state,
//!   replies, action), testable without a socket;
//! - [`model`]: the model behind the slave, on the one fixed-step driver;
//! - [`server`]: the UDP server loop (SRT pacing, NRT stepping, sequence counters, safe state);
//! - [`description`]: the slave description XML (`slave.dcpx`);
//! - [`log`]: the slave's log (INF_log, NTF_log).
//!
//! DCP has no authentication: anyone who can send to the slave's ports can drive it. Run it
//! on loopback or inside a VPN (docs/dcp.md).

pub mod codes;
pub mod config;
pub mod description;
pub mod log;
pub mod machine;
pub mod model;
pub mod pdu;
pub mod server;

pub use codes::{ErrorCode, OpMode, PduType, State};
pub use machine::{Machine, Reply};
pub use model::{ModelSetup, SlaveModel};
pub use server::{ServeOptions, Server, Summary};
