//! The model behind the slave: the one fixed-step driver (`evtms_model::FixedDriver`) built
//! as the FMU builds it (an `evtms_model::Scenario`, the FMU's variable list
//! `evtms_fmu::variables::Variables`, so value references are the FMU's), set and read by value
//! reference, advanced by communication steps split into equal internal steps, with the safe
//! state of `evtms rt` (every pump at its full command) while inputs have stopped.

use evtms_core::circuit::Layout;
use evtms_core::cycle::CycleSegment;
use evtms_core::powertrain::DriveCommand;
use evtms_core::schema::{InputKind, InputRejected};
use evtms_core::tms::coupled::{CoupledModel, Source};
use evtms_core::tms::integral;
use evtms_core::units::{c_to_k, kmh_to_ms, lpm_to_m3s};
/// The role of a variable in the FMU's list.
pub use evtms_fmu::variables::Role as VarRole;
use evtms_fmu::variables::{Causality, OutputKind, ParamKind, Starts, Variability, Variables};
use evtms_fmu::{MAX_INTERNAL_STEPS, Part};
use evtms_io::vehicle::VehicleConfig;
use evtms_model::{ConditionError, FixedDriver, RunConditions, Scenario, ScenarioError, StepStatus, layout_with};
use evtms_solve::FixedOptions;

use crate::machine::Role;

/// Why the model cannot be built or a value not set.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// the solver could not start
    #[error("the model cannot start: {0}")]
    Solver(String),
    /// the part needs a vehicle
    #[error("part `full` needs a vehicle")]
    NoVehicle,
    /// a run condition out of its range
    #[error(transparent)]
    Condition(#[from] ConditionError),
    /// no variable of that value reference can be set
    #[error("value reference {0} is not an input or parameter")]
    NotSettable(u64),
    /// a value the schema's policy refused
    #[error(transparent)]
    Rejected(#[from] InputRejected),
    /// a parameter out of its range
    #[error("parameter {name} = {value}: {why}")]
    Parameter {
        /// its name
        name: String,
        /// the value
        value: f64,
        /// the range
        why: &'static str,
    },
}

/// What the slave model is built from.
#[derive(Debug, Clone)]
pub struct ModelSetup {
    /// the layout
    pub layout: Layout,
    /// the vehicle (part `full`)
    pub vehicle: Option<VehicleConfig>,
    /// the part
    pub part: Part,
    /// the run's conditions (start values of the parameters)
    pub conditions: RunConditions,
    /// largest internal step \[s\]
    pub step_s: f64,
}

fn build(s: &ModelSetup, c: &RunConditions, v0: f64) -> Result<(CoupledModel, Vec<f64>), ModelError> {
    let (source, vehicle) = match s.part {
        Part::Tms => (Source::Held, None),
        Part::Full => (Source::DriveHeld, Some(s.vehicle.clone().ok_or(ModelError::NoVehicle)?)),
    };
    let scenario = Scenario::new(s.layout.clone(), vehicle, source, "dcp", *c).map_err(|e| match e {
        ScenarioError::Condition(e) => ModelError::Condition(e),
        ScenarioError::NoVehicle => ModelError::NoVehicle,
        other => ModelError::Solver(other.to_string()),
    })?;
    Ok(scenario.with_start_speed(v0).build())
}

/// The driver of a freshly built model at time `t` (the FMU's options).
fn driver(
    s: &ModelSetup,
    model: CoupledModel,
    x: Vec<f64>,
    t: f64,
    vars: &Variables,
) -> Result<FixedDriver, ModelError> {
    let opts = FixedOptions { step: s.step_s, with_ft: s.part == Part::Full, ..FixedOptions::default() };
    FixedDriver::new(model, x, t, opts, vars.inputs.clone()).map_err(|e| ModelError::Solver(e.to_string()))
}

/// The slave's model.
pub struct SlaveModel {
    setup: ModelSetup,
    /// the variables (value references as the FMU's)
    pub vars: Variables,
    /// the driver
    pub driver: FixedDriver,
    params: Vec<f64>,
    param_kinds: Vec<ParamKind>,
    setpoint_prev: Option<f64>,
    layout_now: Layout,
    flows_changed: bool,
    safe: bool,
    t: f64,
    /// the value references a master may configure (`None`: every one)
    exposed: Option<std::collections::BTreeSet<u32>>,
}

impl SlaveModel {
    /// The model of `setup` at its start values, time 0.
    pub fn new(setup: ModelSetup) -> Result<Self, ModelError> {
        let (model, x) = build(&setup, &setup.conditions, 0.0)?;
        let vars = Variables::new(
            &model,
            setup.part,
            evtms_fmu::config::DriveInput::Speed,
            &Starts::of(&setup.conditions, &setup.layout),
        );
        let driver = driver(&setup, model, x, 0.0, &vars)?;
        let mut params = Vec::new();
        let mut param_kinds = Vec::new();
        for v in &vars.list {
            if let VarRole::Parameter(_, k) = v.role {
                params.push(v.start.unwrap_or(0.0));
                param_kinds.push(k);
            }
        }
        let layout_now = layout_with(&setup.layout, &setup.conditions);
        Ok(Self {
            setup,
            vars,
            driver,
            params,
            param_kinds,
            setpoint_prev: None,
            layout_now,
            flows_changed: false,
            safe: false,
            t: 0.0,
            exposed: None,
        })
    }

    /// Offers the master only the inputs and outputs named (and every parameter), as a
    /// signals file lists them; an unknown name is an error naming it.
    pub fn restrict(&mut self, inputs: &[String], outputs: &[String]) -> Result<(), String> {
        let mut set = std::collections::BTreeSet::new();
        for (names, c, what) in [(inputs, Causality::Input, "input"), (outputs, Causality::Output, "output")] {
            for n in names {
                let Some(v) = self.vars.list.iter().find(|v| &v.name == n && v.causality == c) else {
                    let known: Vec<&str> =
                        self.vars.list.iter().filter(|v| v.causality == c).map(|v| v.name.as_str()).collect();
                    return Err(format!("`{n}` is no {what} of this model (its {what}s: {})", known.join(", ")));
                };
                set.insert(v.vr);
            }
        }
        set.extend(self.vars.list.iter().filter(|v| v.causality == Causality::Parameter).map(|v| v.vr));
        self.exposed = Some(set);
        Ok(())
    }

    /// Whether the master may configure a variable (and the description lists it).
    pub fn exposed(&self, vr: u32) -> bool {
        self.exposed.as_ref().is_none_or(|s| s.contains(&vr))
    }

    /// Every variable the master may configure: value reference → role (time, vr 0, is not one).
    pub fn roles(&self) -> std::collections::BTreeMap<u64, Role> {
        self.vars
            .list
            .iter()
            .filter(|v| self.exposed(v.vr))
            .filter_map(|v| {
                let r = match v.causality {
                    Causality::Input => Role::Input,
                    Causality::Output => Role::Output,
                    Causality::Parameter => Role::Parameter { tunable: v.variability == Variability::Tunable },
                    Causality::Independent => return None,
                };
                Some((v.vr as u64, r))
            })
            .collect()
    }

    /// The largest internal step \[s\].
    pub fn step_s(&self) -> f64 {
        self.setup.step_s
    }

    /// The longest communication step \[s\].
    pub fn max_comm_step_s(&self) -> f64 {
        MAX_INTERNAL_STEPS as f64 * self.setup.step_s
    }

    fn param(&self, k: ParamKind) -> Option<f64> {
        self.param_kinds.iter().position(|p| *p == k).map(|i| self.params[i])
    }

    /// Builds the model anew at time `t0` with the parameters set so far and the current input
    /// values (at STC_configure; the run starts at its time 0).
    pub fn rebuild(&mut self, t0: f64) -> Result<(), ModelError> {
        let mut c = self.setup.conditions;
        c.initial_temp_c = self.param(ParamKind::InitialTemp).or(c.initial_temp_c);
        c.motor_min_flow_lpm = self.param(ParamKind::MotorMinFlow).or(c.motor_min_flow_lpm);
        c.inverter_min_flow_lpm = self.param(ParamKind::InverterMinFlow).or(c.inverter_min_flow_lpm);
        if self.setup.part == Part::Full {
            c.ambient_c = self.param(ParamKind::Ambient).unwrap_or(c.ambient_c);
        } else if let Some(i) = self.vars.inputs.iter().position(|s| s.kind == InputKind::Ambient) {
            c.ambient_c = self.driver.input_value(i);
        }
        let values: Vec<f64> = (0..self.vars.inputs.len()).map(|i| self.driver.input_value(i)).collect();
        let v0 = self
            .vars
            .inputs
            .iter()
            .position(|s| s.kind == InputKind::SpeedSetpoint)
            .map(|i| kmh_to_ms(values[i].max(0.0)))
            .unwrap_or(0.0);
        let (model, x) = build(&self.setup, &c, v0)?;
        let mut d = driver(&self.setup, model, x, t0, &self.vars)?;
        for (i, v) in values.into_iter().enumerate() {
            let _ = d.set_input(i, v);
        }
        self.driver = d;
        self.layout_now = layout_with(&self.setup.layout, &c);
        self.setpoint_prev = None;
        self.flows_changed = false;
        self.safe = false;
        self.t = t0;
        Ok(())
    }

    /// Sets an input or a parameter by value reference: an input by the schema's one policy
    /// (a refused value is counted and the input keeps its last value), a parameter within
    /// the FMU's ranges.
    pub fn set(&mut self, vr: u64, value: f64) -> Result<(), ModelError> {
        let Some(v) = self.vars.get(u32::try_from(vr).unwrap_or(u32::MAX)) else {
            return Err(ModelError::NotSettable(vr));
        };
        match v.role {
            VarRole::Input(i, _) => {
                self.driver.set_input(i, value)?;
                Ok(())
            }
            VarRole::Parameter(i, kind) => {
                let (lo, hi, why) = match kind {
                    ParamKind::Ambient | ParamKind::InitialTemp => (-40.0, 90.0, "must lie in -40…90 °C"),
                    ParamKind::MotorMinFlow | ParamKind::InverterMinFlow => (0.0, 100.0, "must lie in 0…100 l/min"),
                    ParamKind::InitialSpeed => (0.0, 400.0, "must lie in 0…400 km/h"),
                };
                if !(value.is_finite() && (lo..=hi).contains(&value)) {
                    return Err(ModelError::Parameter { name: v.name.clone(), value, why });
                }
                self.params[i] = value;
                if matches!(kind, ParamKind::MotorMinFlow | ParamKind::InverterMinFlow) {
                    self.flows_changed = true;
                }
                Ok(())
            }
            _ => Err(ModelError::NotSettable(vr)),
        }
    }

    /// The value of a variable \[its unit\] (NaN: no such variable).
    pub fn get(&mut self, vr: u64) -> f64 {
        let Some(v) = self.vars.get(u32::try_from(vr).unwrap_or(u32::MAX)) else { return f64::NAN };
        let role = v.role;
        let d = &mut self.driver;
        let i0 = d.model.tms0() + d.model.tms.integrals();
        match role {
            VarRole::Time => self.t,
            VarRole::Input(i, _) => d.input_value(i),
            VarRole::Parameter(i, _) => self.params[i],
            VarRole::Output(OutputKind::Column(c)) => d.outputs()[c],
            VarRole::Output(OutputKind::PumpEnergy) => d.x[i0 + integral::PUMP] * 1e-3,
            VarRole::Output(OutputKind::DriveHeatEnergy) => d.x[i0 + integral::DRIVE_HEAT] * 1e-3,
        }
    }

    /// The current time \[s\].
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Sets the time without stepping (a caller that counts steps of the time resolution keeps
    /// the time exact) \[s\].
    pub fn set_time(&mut self, t: f64) {
        self.t = t;
        self.driver.set_time(t);
    }

    /// Whether the safe state is on.
    pub fn safe(&self) -> bool {
        self.safe
    }

    /// Turns the safe state of `evtms rt` on (every pump at its full command) or off (the pump
    /// inputs again); the Jacobian is refreshed after the jump.
    pub fn set_safe(&mut self, on: bool) {
        if on != self.safe {
            self.safe = on;
            self.driver.refresh_jacobian_soon();
        }
    }

    /// Applies the inputs for a communication step of `hc` from the current time (no allocation).
    fn apply(&mut self, hc: f64) {
        self.driver.apply_inputs();
        self.driver.invalidate_outputs();
        let t = self.t;
        let part = self.setup.part;
        let ambient = self.param(ParamKind::Ambient).map(c_to_k);
        let setpoint = self
            .vars
            .inputs
            .iter()
            .position(|s| s.kind == InputKind::SpeedSetpoint)
            .map(|i| self.driver.input_value(i).max(0.0));
        let m = &mut self.driver.model;
        if part == Part::Full
            && let Some(a) = ambient
        {
            let mut u = m.tms.inputs;
            u.ambient = a;
            m.set_inputs(u);
        }
        if let (Some(v), Some(d)) = (setpoint, m.drive.as_mut()) {
            // the reference ramps from the previous set point to this one over the step (as the
            // FMU's: a held one would jump at every communication point)
            let v1 = kmh_to_ms(v);
            let v0 = self.setpoint_prev.unwrap_or(v1);
            let accel = if hc > 0.0 { (v1 - v0) / hc } else { 0.0 };
            d.command =
                DriveCommand::Speed(CycleSegment { t0: t, t1: t + hc, v0, accel, grade0: 0.0, grade_rate: 0.0 });
            self.setpoint_prev = Some(v1);
        }
        if self.flows_changed {
            let (qm, qi) = (self.param(ParamKind::MotorMinFlow), self.param(ParamKind::InverterMinFlow));
            if let Some(q) = qm {
                self.layout_now.set_group_min_flow("motor", lpm_to_m3s(q));
            }
            if let Some(q) = qi {
                self.layout_now.set_group_min_flow("inverter", lpm_to_m3s(q));
            }
            for (b, br) in self.driver.model.tms.net.branches.iter_mut().enumerate() {
                br.min_flow = self.layout_now.branch_min_flow(b);
            }
            self.flows_changed = false;
        }
        if self.safe {
            for p in self.driver.model.tms.net.pumps.iter_mut() {
                p.cmd_override = Some(p.model.max_cmd);
            }
        }
    }

    /// Internal steps of a communication step of `hc` \[s\] (equal, no longer than the step).
    pub fn internal_steps(&self, hc: f64) -> u64 {
        (hc / self.setup.step_s * (1.0 - 1e-12)).ceil().max(1.0) as u64
    }

    /// One communication step of `hc` \[s\] with the inputs set so far: `false` if a step
    /// failed (the state is held). No allocation.
    pub fn advance(&mut self, hc: f64) -> bool {
        let n = self.internal_steps(hc);
        self.apply(hc);
        let h = hc / n as f64;
        let t0 = self.t;
        let mut ok = true;
        for k in 0..n {
            self.driver.set_time(t0 + k as f64 * h);
            if self.driver.step_by(h) == StepStatus::Failed {
                ok = false;
                break;
            }
        }
        self.t = t0 + hc;
        self.driver.set_time(self.t);
        self.driver.invalidate_outputs();
        ok
    }
}
