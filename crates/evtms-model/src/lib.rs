//! # evtms-model: from a scenario to a model, and the one fixed-step driver
//!
//! - [`scenario`]: layout, vehicle, input source and conditions, validated once; every model
//!   is built from one.
//! - [`conditions`]: what a run is set to (ambient, flows, limits, fan, integrator), with
//!   their valid ranges.
//! - [`build`]: the one place a coupled model and its initial state are built from a layout,
//!   a vehicle and the conditions.
//! - [`steady`]: the hydraulic operating point a run starts from.
//! - [`driver`]: the one fixed-step driver (`set_input`, `do_step`, `outputs`) that the
//!   verification loop, the real-time loop, the SiL nodes and the FMU's `doStep` step with.
//!
//! No plots, no thread pool: the FMU builds on this crate alone.

pub mod build;
pub mod conditions;
pub mod driver;
pub mod overrides;
pub mod scenario;
pub mod steady;

pub use build::{build, build_with, heat_input_names, layout_with};
pub use conditions::{ConditionError, ConditionSettings, RunConditions};
pub use driver::{Bench, DriverOptions, FixedDriver, FixedReport, StepStatus, run_fixed};
pub use scenario::{Scenario, ScenarioError};
