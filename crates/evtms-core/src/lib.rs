//! # evtms-core: the physics of evtms
//!
//! Lumped-parameter models, in bond-graph style, of an electric vehicle and its thermal
//! management system (TMS). Everything is SI inside (m, s, kg, K, Pa, W, m³/s); the
//! [`units`] module converts at the edges.
//!
//! - [`cycle`]: driving cycles (speed against time), their segments and statistics.
//! - [`powertrain`]: longitudinal vehicle dynamics (the paper's Table 2 car), the driver
//!   model, the torque split over four in-wheel motors, motor and inverter efficiency maps
//!   (loaded or generated from physical loss models) and the heat powers they produce.
//! - [`system`]: the [`system::OdeSystem`] trait every model implements: an in-place,
//!   allocation-free right-hand side, a structural Jacobian pattern, state descriptions.
//! - [`interp`]: validated, clamped 1-D and 2-D interpolation tables.
//!
//! A model never steps itself and keeps no history: drivers in `evtms-solve` own the time
//! loop and send results to sinks.
//!
//! ```
//! use evtms_core::powertrain::{self, DriveModel, EDrive, MapGrid};
//! let env = powertrain::TorqueEnvelope::default();
//! let (motor, inverter) = powertrain::generate_maps(
//!     &env, &Default::default(), &Default::default(), &MapGrid::default()).unwrap();
//! let drive = DriveModel::new(Default::default(), Default::default(),
//!     EDrive { envelope: env, motor, inverter });
//! let x = drive.initial_state(20.0);
//! let e = drive.eval(0.0, &x);
//! assert!(e.wheel[0].motor_heat >= 0.0);
//! ```

pub mod circuit;
pub mod component;
pub mod cycle;
pub mod fluid;
pub mod hydraulic;
pub mod interp;
pub mod powertrain;
pub mod schema;
pub mod system;
pub mod thermal;
pub mod tms;
pub mod units;
