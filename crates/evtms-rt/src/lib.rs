//! # evtms-rt: real time and X-in-the-loop
//!
//! The coupled model of `evtms-core`, stepped with the fixed-step integrator of
//! `evtms-solve` against a monotonic clock, exchanging signals with test benches and other
//! labs over UDP.
//!
//! - [`protocol`]: the versioned little-endian datagram (EVTM v2: header with session and
//!   sequence number, f64 values, optional HMAC-SHA256 tag).
//! - [`receiver`]: the receive-side filter that drops and counts malformed, foreign,
//!   unauthentic, replayed, duplicate, stale and far-ahead datagrams.
//! - [`auth`]: the pre-shared link key and its HMAC-SHA256 tag.
//! - [`signals`]: which model inputs incoming values set and which outputs go out.
//! - [`signals_file`]: the signals TOML file (names, link settings, key file).
//! - [`link`]: the UDP link to one peer (non-blocking receive, missing-input policy,
//!   silence detection, lockstep waits with retransmission).
//! - [`pace`]: pacing against a monotonic clock; step-time histograms, jitter, overruns.
//! - [`host`]: what decides real-time quality on this host (kernel, isolated cores,
//!   governor, steal time, measured wake-up latency).
//! - [`stop`]: a graceful stop on SIGINT / SIGTERM (a flag checked between steps).
//! - [`runner`]: the real-time loop around the fixed-step integrator of `evtms-solve`.
//! - [`sil`]: split software-in-the-loop: the drive node, the delay-and-loss shim.
//! - [`sil_study`]: the split-SiL study: both nodes, the shim, the comparison with the
//!   monolithic run.

pub mod auth;
pub mod host;
pub mod link;
pub mod pace;
pub mod protocol;
pub mod receiver;
pub mod runner;
pub mod signals;
pub mod signals_file;
pub mod sil;
pub mod sil_study;
pub mod stop;
