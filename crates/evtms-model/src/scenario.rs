//! A scenario: layout, vehicle, input source and run conditions, all SI, validated once when
//! made. Every model is built from one ([`Scenario::build`]): the offline runs, the
//! real-time loop, the SiL nodes, the FMU, the sweeps.

use crate::build::build_with;
use crate::conditions::{ConditionError, RunConditions};
use evtms_core::circuit::Layout;
use evtms_core::schema::{self, InputSpec};
use evtms_core::tms::coupled::{CoupledModel, Source};
use evtms_core::units::k_to_c;
use evtms_io::vehicle::VehicleConfig;

/// Why a scenario cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// A run condition out of its range.
    #[error(transparent)]
    Condition(#[from] ConditionError),
    /// A source that moves the vehicle without a vehicle.
    #[error("a driving cycle or a drive command needs a vehicle")]
    NoVehicle,
    /// An input table without rows.
    #[error("the input table has no rows")]
    EmptyTable,
}

/// A scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// the layout, with its component library
    pub layout: Layout,
    /// the vehicle (`None`: a TMS-only scenario)
    pub vehicle: Option<VehicleConfig>,
    /// where the TMS inputs come from
    pub source: Source,
    /// what the run is called in its summary: the cycle's or the table's name
    pub name: String,
    /// vehicle speed at the start of a drive driven from outside (`Source::DriveHeld`) \[m/s\]
    pub start_speed: f64,
    /// the run conditions
    pub conditions: RunConditions,
}

impl Scenario {
    /// A scenario, its conditions checked once; for a table source the ambient temperature
    /// is the table's first row's.
    pub fn new(
        layout: Layout,
        vehicle: Option<VehicleConfig>,
        source: Source,
        name: impl Into<String>,
        conditions: RunConditions,
    ) -> Result<Self, ScenarioError> {
        conditions.validate()?;
        let mut conditions = conditions;
        match &source {
            Source::Cycle(_) | Source::DriveHeld if vehicle.is_none() => return Err(ScenarioError::NoVehicle),
            Source::Table(t) => {
                let first = t.rows.first().ok_or(ScenarioError::EmptyTable)?;
                conditions.ambient_c = k_to_c(first.ambient);
            }
            _ => {}
        }
        Ok(Self { layout, vehicle, source, name: name.into(), start_speed: 0.0, conditions })
    }

    /// The same scenario with the vehicle at `v` \[m/s\] at the start (a drive driven from
    /// outside).
    pub fn with_start_speed(mut self, v: f64) -> Self {
        self.start_speed = v;
        self
    }

    /// Builds the coupled model and its initial state: every temperature at the initial
    /// temperature, the coolant network at its operating point there. The one place a model
    /// is made.
    pub fn build(&self) -> (CoupledModel, Vec<f64>) {
        let (vehicle, v0) = match &self.source {
            Source::Cycle(c) => (self.vehicle.as_ref(), c.speed()[0]),
            Source::DriveHeld => (self.vehicle.as_ref(), self.start_speed),
            Source::Table(_) | Source::Held => (None, 0.0),
        };
        build_with(&self.layout, vehicle, self.source.clone(), v0, &self.conditions)
    }

    /// Start and end of an offline run (a cycle or a table; `None`: inputs set by a driver,
    /// no end of their own) \[s\].
    pub fn span(&self) -> Option<(f64, f64)> {
        match &self.source {
            Source::Cycle(c) => Some((c.t_start(), c.t_end())),
            Source::Table(t) => Some((t.time[0], t.time[t.time.len() - 1])),
            Source::DriveHeld | Source::Held => None,
        }
    }

    /// The inputs a driver of this scenario's model takes, from the input schema: a TMS fed
    /// from outside takes heat powers, speed and ambient; a drive driven from outside its
    /// torques and brake; every model the fan and pump overrides.
    pub fn inputs(&self, tms: &evtms_core::tms::TmsModel) -> Vec<InputSpec> {
        match &self.source {
            Source::Held => schema::tms_inputs(tms, self.conditions.ambient_c),
            Source::DriveHeld => {
                let mut v = schema::torque_inputs();
                v.extend(schema::common_inputs(tms));
                v
            }
            Source::Cycle(_) | Source::Table(_) => schema::common_inputs(tms),
        }
    }
}
