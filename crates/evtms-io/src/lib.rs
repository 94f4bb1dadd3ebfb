//! # evtms-io: what goes in and what comes out
//!
//! - [`cycles`]: the built-in driving cycles (embedded from `resources/cycles`) and user
//!   cycle CSV files (`time_s,speed_kmh[,grade_pct]`).
//! - [`vehicle`]: vehicle TOML files (Table 2 parameters, driver, motor and inverter).
//! - [`maps`]: efficiency-map files (CSV long format or TOML grids).
//! - [`csv_sink`]: a CSV [`evtms_solve::Sink`] that writes atomically.
//! - [`plot`]: PNG + SVG line charts, heat maps and bar charts.
//! - [`signals`]: signals files of the real-time link (input and output names, link settings).
//!
//! Every problem with a user's input is an [`error::InputError`]: one line naming the file,
//! the line (or key) and what is wrong.

pub mod components;
pub mod csv_sink;
mod csv_text;
pub mod cycles;
pub mod error;
pub mod grid_csv;
pub mod layouts;
pub mod limits;
pub mod maps;
pub mod plot;
pub mod points;
pub mod signals;
pub mod tms_inputs;
pub mod vehicle;

pub use error::InputError;
