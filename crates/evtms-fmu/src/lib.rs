//! The evtms TMS model as a co-simulation FMU (FMI 2.0 and FMI 3.0).
//!
//! `evtms fmu --layout B3 --part tms --fmi 3 -o B3.fmu` builds the FMU with [`package`]: a zip with
//! `modelDescription.xml` (written by [`description`]), this crate's shared library under
//! `binaries/<platform>/` and, under `resources/`, the layout, the component library, the
//! vehicle (part `full`) and `evtms-fmu.toml` ([`config`]). An importer loads the library,
//! which exports the FMI 2.0 functions ([`fmi2`]) and the FMI 3.0 functions ([`fmi3`]); each
//! instance ([`instance::Instance`]) reads the resources, builds the same coupled model as
//! `evtms run` and steps it in `doStep` with the fixed-step integrator of real time
//! (`evtms_solve::FixedStepper`): a communication step is split into equal internal steps no
//! longer than `step_s` (1 ms by default).
//!
//! Variables ([`variables`]): `time`; inputs (part `tms`: per-motor and per-inverter heat
//! power, vehicle speed, ambient temperature; part `full`: the speed set point; both: fan
//! command and pump command overrides); parameters (initial temperature, fixed; minimum
//! motor and inverter flows, tunable; part `full`: ambient, tunable); outputs (every model
//! output column: temperatures of every mass, flows of every branch, pump commands and
//! electric powers, heat-transfer coefficients, and the pump and drive-heat energies).
//!
//! No panic crosses the C boundary: every exported function catches it and returns an error
//! status with a logged message; wrong calls (unknown value reference, a call in the wrong
//! state, NULL pointers) return an error status and log why.

pub mod config;
pub mod description;
pub mod fmi2;
pub mod fmi3;
mod guard;
pub mod instance;
pub mod package;
#[doc(hidden)]
pub mod testing;
pub mod variables;

pub use config::{FmuConfig, Part, Setup};

/// Most internal steps one `doStep` call may take \[-\]: bounds the time a call blocks (a
/// communication step of 1e5 s at 1 ms would take 1e8 steps); a longer step is refused
/// with an error status and a logged message naming the largest allowed step.
pub const MAX_INTERNAL_STEPS: u64 = 200_000;
pub use instance::{Instance, Mode};

/// Errors of an FMU instance.
#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    /// the resources could not be read or are invalid
    #[error("resources: {0}")]
    Resources(String),
    /// the importer's token is not the FMU's
    #[error("instantiation token / GUID `{given}` is not this FMU's `{expected}`")]
    Token {
        /// given
        given: String,
        /// expected
        expected: String,
    },
    /// no such value reference
    #[error("no variable with value reference {0}")]
    ValueReference(u32),
    /// a call in the wrong state
    #[error("{call}: not allowed in state {mode:?}")]
    State {
        /// the call
        call: &'static str,
        /// the state
        mode: Mode,
    },
    /// a variable that cannot be set now
    #[error("{name} cannot be set")]
    NotSettable {
        /// variable name
        name: String,
    },
    /// an out-of-range value
    #[error("{name} = {value}: {why}")]
    Value {
        /// variable or argument name
        name: String,
        /// the value
        value: f64,
        /// the rule
        why: std::borrow::Cow<'static, str>,
    },
    /// doStep at another time than the instance's
    #[error("doStep at t = {given} s, but the instance is at t = {expected} s")]
    Time {
        /// given
        given: f64,
        /// the instance's time
        expected: f64,
    },
    /// the integrator failed
    #[error("the integrator failed: {0}")]
    Solver(String),
    /// a step could not be taken
    #[error("a step at t = {t} s could not be taken (singular matrix or non-finite state)")]
    Step {
        /// time \[s\]
        t: f64,
    },
    /// an argument of the C API
    #[error("{0}")]
    Argument(String),
}

impl From<evtms_core::schema::InputRejected> for FmuError {
    /// The schema's one policy rejected an input value.
    fn from(e: evtms_core::schema::InputRejected) -> Self {
        FmuError::Value {
            name: e.name,
            value: e.value,
            why: format!("must lie in {}…{} {}", e.lo, e.hi, e.unit).into(),
        }
    }
}
