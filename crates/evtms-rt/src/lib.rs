//! # evtms-rt: real time and X-in-the-loop
//!
//! The coupled model of `evtms-core`, stepped with the fixed-step integrator of
//! `evtms-solve` against a monotonic clock, exchanging signals with test benches and other
//! labs over UDP.
//!
//! - [`protocol`]: the versioned little-endian datagram (header, f64 values) and the
//!   receive-side filter that drops and counts malformed, foreign, duplicate and stale
//!   datagrams.
//! - [`signals`]: which model inputs incoming values set and which outputs go out.
//! - [`link`]: the UDP link to one peer (non-blocking receive, missing-input policy,
//!   silence detection, lockstep waits with retransmission).
//! - [`pace`]: pacing against a monotonic clock; step-time histograms, jitter, overruns.
//! - [`runner`]: the real-time loop around the fixed-step integrator of `evtms-solve`.
//! - [`sil`]: split software-in-the-loop: the drive node, the delay-and-loss shim.

pub mod link;
pub mod pace;
pub mod protocol;
pub mod runner;
pub mod signals;
pub mod sil;
