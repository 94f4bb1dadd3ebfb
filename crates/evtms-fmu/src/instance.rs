//! One FMU instance in safe Rust: the FMI state machine, get and set of reals, `doStep` with
//! fixed internal steps. The C API (`fmi2`, `fmi3`) is a thin layer over this.

use crate::FmuError;
use crate::config::{DriveInput, Part, Setup};
use crate::variables::{Causality, OutputKind, ParamKind, Role, Starts, Variability, Variables};
use evtms_core::cycle::CycleSegment;
use evtms_core::powertrain::DriveCommand;
use evtms_core::schema::InputKind;
use evtms_core::tms::coupled::{CoupledModel, Source};
use evtms_core::tms::integral;
use evtms_core::units::{c_to_k, kmh_to_ms, lpm_to_m3s};
use evtms_model::{FixedDriver, RunConditions, Scenario, ScenarioError, layout_with};
use evtms_solve::FixedOptions;

/// The FMI state of an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// after instantiation (and reset)
    Instantiated,
    /// between enter and exit initialisation mode
    Initialization,
    /// stepping
    Step,
    /// after terminate
    Terminated,
    /// after an error: only reset, terminate and free
    Error,
}

/// An FMU instance.
pub struct Instance {
    setup: Setup,
    /// the variables
    pub vars: Variables,
    mode: Mode,
    /// the model, its state and the one fixed-step driver that steps it
    driver: FixedDriver,
    /// current time \[s\]
    t: f64,
    t_start: f64,
    inputs: Vec<f64>,
    params: Vec<f64>,
    /// time and speed set point of the previous communication point (part `full`) \[s, m/s\]
    setpoint_prev: Option<(f64, f64)>,
    flows_changed: bool,
    /// internal step in use \[s\]
    h: f64,
    /// what each input sets, by input index
    input_kinds: Vec<InputKind>,
    /// what each parameter sets, by parameter index
    param_kinds: Vec<ParamKind>,
    /// the layout with the flow targets in use (branch minimum flows follow from it)
    layout_now: evtms_core::circuit::Layout,
}

fn starts(setup: &Setup) -> Starts {
    Starts::of(&setup.config.conditions.to_run(), &setup.layout)
}

impl Instance {
    /// A new instance from a loaded setup; `token` must be the FMU's.
    pub fn new(setup: Setup, token: &str) -> Result<Self, FmuError> {
        if token != setup.config.token {
            return Err(FmuError::Token { given: token.to_string(), expected: setup.config.token.clone() });
        }
        let cond = setup.config.conditions.to_run();
        let (model, x) = Self::build(&setup, &cond, 0.0)?;
        let vars = Variables::new(&model, setup.config.part, setup.config.drive_input, &starts(&setup));
        let driver = Self::driver(&setup, model, x, 0.0, &vars)?;
        let input_kinds = vars
            .list
            .iter()
            .filter_map(|v| match v.role {
                Role::Input(_, k) => Some(k),
                _ => None,
            })
            .collect();
        let param_kinds = vars
            .list
            .iter()
            .filter_map(|v| match v.role {
                Role::Parameter(_, k) => Some(k),
                _ => None,
            })
            .collect();
        let mut inst = Self {
            input_kinds,
            param_kinds,
            inputs: vec![0.0; vars.n_inputs],
            params: vec![0.0; vars.n_params],
            vars,
            mode: Mode::Instantiated,
            driver,
            t: 0.0,
            t_start: 0.0,
            setpoint_prev: None,
            flows_changed: false,
            h: setup.config.step_s,
            layout_now: layout_with(&setup.layout, &cond),
            setup,
        };
        inst.load_starts();
        Ok(inst)
    }

    /// The model of the FMU's scenario (conditions checked by the model's own rules), the car
    /// at `v0` at the start (part `full`) \[m/s\].
    fn build(setup: &Setup, cond: &RunConditions, v0: f64) -> Result<(CoupledModel, Vec<f64>), FmuError> {
        let (source, vehicle) = match setup.config.part {
            Part::Tms => (Source::Held, None),
            Part::Full => (Source::DriveHeld, setup.vehicle.clone()),
        };
        let s = Scenario::new(setup.layout.clone(), vehicle, source, "fmu", *cond).map_err(|e| match e {
            ScenarioError::Condition(c) => FmuError::Value { name: c.key.into(), value: c.value, why: c.rule.into() },
            other => FmuError::Resources(other.to_string()),
        })?;
        Ok(s.with_start_speed(v0).build())
    }

    /// The driver of a freshly built model at time `t`.
    fn driver(
        setup: &Setup,
        model: CoupledModel,
        x: Vec<f64>,
        t: f64,
        vars: &Variables,
    ) -> Result<FixedDriver, FmuError> {
        let opts = FixedOptions {
            step: setup.config.step_s,
            // a speed reference that ramps within the step is explicit time dependence
            with_ft: setup.config.part == Part::Full && setup.config.drive_input == DriveInput::Speed,
            ..FixedOptions::default()
        };
        FixedDriver::new(model, x, t, opts, vars.inputs.clone()).map_err(|e| FmuError::Solver(e.to_string()))
    }

    fn load_starts(&mut self) {
        for v in &self.vars.list {
            match v.role {
                Role::Input(i, _) => self.inputs[i] = v.start.unwrap_or(0.0),
                Role::Parameter(i, _) => self.params[i] = v.start.unwrap_or(0.0),
                _ => {}
            }
        }
    }

    /// The FMI state.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The current time \[s\].
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The setup the instance was built from.
    pub fn setup(&self) -> &Setup {
        &self.setup
    }

    fn param(&self, kind: ParamKind) -> f64 {
        self.param_kinds.iter().position(|k| *k == kind).map(|i| self.params[i]).unwrap_or(f64::NAN)
    }

    fn input(&self, kind: InputKind) -> Option<f64> {
        self.input_kinds.iter().position(|k| *k == kind).map(|i| self.inputs[i])
    }

    fn fail<T>(&mut self, e: FmuError) -> Result<T, FmuError> {
        self.mode = Mode::Error;
        Err(e)
    }

    /// Sets the start time (FMI 2 `fmi2SetupExperiment`; FMI 3 passes it on entering
    /// initialisation).
    pub fn setup_experiment(&mut self, start: f64) -> Result<(), FmuError> {
        if self.mode != Mode::Instantiated {
            return Err(FmuError::State { call: "setup experiment", mode: self.mode });
        }
        if !start.is_finite() {
            return Err(FmuError::Value { name: "startTime".into(), value: start, why: "not finite".into() });
        }
        self.t_start = start;
        self.t = start;
        Ok(())
    }

    /// Enters initialisation mode.
    pub fn enter_initialization(&mut self) -> Result<(), FmuError> {
        if self.mode != Mode::Instantiated {
            return Err(FmuError::State { call: "enter initialization mode", mode: self.mode });
        }
        self.mode = Mode::Initialization;
        Ok(())
    }

    /// Leaves initialisation mode: builds the model with the parameters and inputs set so far,
    /// at the start time.
    pub fn exit_initialization(&mut self) -> Result<(), FmuError> {
        if self.mode != Mode::Initialization {
            return Err(FmuError::State { call: "exit initialization mode", mode: self.mode });
        }
        let mut cond = self.setup.config.conditions.to_run();
        cond.initial_temp_c = Some(self.param(ParamKind::InitialTemp));
        cond.motor_min_flow_lpm = Some(self.param(ParamKind::MotorMinFlow));
        cond.inverter_min_flow_lpm = Some(self.param(ParamKind::InverterMinFlow));
        cond.ambient_c = match self.setup.config.part {
            Part::Tms => self.input(InputKind::Ambient).unwrap_or(cond.ambient_c),
            Part::Full => self.param(ParamKind::Ambient),
        };
        // the car starts at its set point, or at the initial speed
        let v0 = match self.setup.config.drive_input {
            DriveInput::Speed => self.input(InputKind::SpeedSetpoint),
            DriveInput::Torque => Some(self.param(ParamKind::InitialSpeed)),
        }
        .map(|v| kmh_to_ms(v.max(0.0)))
        .unwrap_or(0.0);
        let (model, x) = match Self::build(&self.setup, &cond, v0) {
            Ok(m) => m,
            Err(e) => return self.fail(e),
        };
        self.set_min_flows();
        self.t = self.t_start;
        self.setpoint_prev = None;
        self.flows_changed = false;
        match Self::driver(&self.setup, model, x, self.t, &self.vars) {
            Ok(d) => self.driver = d,
            Err(e) => return self.fail(e),
        }
        self.apply_inputs(self.t, 0.0);
        self.h = self.setup.config.step_s;
        self.mode = Mode::Step;
        Ok(())
    }

    /// Applies the input values to the model for the communication step from `t` of length
    /// `hc` through the driver's one apply function, then what only an FMU has: the ambient
    /// parameter of part `full`, the set-point ramp, changed flow targets (no allocation).
    fn apply_inputs(&mut self, t: f64, hc: f64) {
        for (i, &v) in self.inputs.iter().enumerate() {
            // every value was checked when it was set
            let _ = self.driver.set_input(i, v);
        }
        self.driver.apply_inputs();
        self.driver.invalidate_outputs();
        let part = self.setup.config.part;
        let setpoint = self.input(InputKind::SpeedSetpoint).map(|v| v.max(0.0));
        let ambient = c_to_k(self.param(ParamKind::Ambient));
        let model = &mut self.driver.model;
        if part == Part::Full {
            let mut u = model.tms.inputs;
            u.ambient = ambient;
            model.set_inputs(u);
        }
        if let (Some(v), Some(d)) = (setpoint, model.drive.as_mut()) {
            // the reference runs from the previous set point to this one over the step: a
            // continuous, piecewise-linear reference one communication step behind the set
            // point (a held or extrapolated one would jump at every communication point and
            // the driver's proportional action would turn the jumps into torque spikes)
            let v1 = kmh_to_ms(v);
            let v0 = self.setpoint_prev.map(|(_, vp)| vp).unwrap_or(v1);
            let accel = if hc > 0.0 { (v1 - v0) / hc } else { 0.0 };
            d.command =
                DriveCommand::Speed(CycleSegment { t0: t, t1: t + hc, v0, accel, grade0: 0.0, grade_rate: 0.0 });
            self.setpoint_prev = Some((t, v1));
        }
        if self.flows_changed {
            self.set_min_flows();
            for (b, br) in self.driver.model.tms.net.branches.iter_mut().enumerate() {
                br.min_flow = self.layout_now.branch_min_flow(b);
            }
            self.flows_changed = false;
        }
    }

    /// The flow targets of the parameters on the layout in use.
    fn set_min_flows(&mut self) {
        let (qm, qi) = (self.param(ParamKind::MotorMinFlow), self.param(ParamKind::InverterMinFlow));
        self.layout_now.set_group_min_flow("motor", lpm_to_m3s(qm));
        self.layout_now.set_group_min_flow("inverter", lpm_to_m3s(qi));
    }

    /// Sets a real variable.
    pub fn set_real(&mut self, vr: u32, value: f64) -> Result<(), FmuError> {
        let Some(v) = self.vars.get(vr) else { return Err(FmuError::ValueReference(vr)) };
        if matches!(self.mode, Mode::Terminated | Mode::Error) {
            return Err(FmuError::State { call: "set", mode: self.mode });
        }
        let role = v.role;
        match (v.causality, v.variability) {
            (Causality::Independent, _) | (Causality::Output, _) => {
                return Err(FmuError::NotSettable { name: v.name.clone() });
            }
            (Causality::Parameter, Variability::Fixed) if self.mode == Mode::Step => {
                return Err(FmuError::NotSettable {
                    name: format!("{} (a fixed parameter, after initialisation)", v.name),
                });
            }
            _ => {}
        }
        // inputs: the schema's one policy (reject out-of-range and non-finite values)
        if let Role::Input(i, _) = role {
            self.vars.inputs[i].check(value)?;
        }
        if !value.is_finite() {
            return Err(FmuError::Value { name: v.name.clone(), value, why: "not finite".into() });
        }
        let range = match role {
            Role::Parameter(_, ParamKind::Ambient | ParamKind::InitialTemp) => {
                Some((-40.0, 90.0, "must lie in -40…90 °C"))
            }
            Role::Parameter(_, ParamKind::MotorMinFlow | ParamKind::InverterMinFlow) => {
                Some((0.0, 100.0, "must lie in 0…100 l/min"))
            }
            _ => None,
        };
        if let Some((lo, hi, why)) = range
            && !(lo..=hi).contains(&value)
        {
            return Err(FmuError::Value { name: v.name.clone(), value, why: why.into() });
        }
        match role {
            Role::Input(i, _) => self.inputs[i] = value,
            Role::Parameter(i, kind) => {
                self.params[i] = value;
                if self.mode == Mode::Step && matches!(kind, ParamKind::MotorMinFlow | ParamKind::InverterMinFlow) {
                    self.flows_changed = true;
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// Gets a real variable (the outputs are computed at the first get after a step).
    pub fn get_real(&mut self, vr: u32) -> Result<f64, FmuError> {
        let Some(v) = self.vars.get(vr) else { return Err(FmuError::ValueReference(vr)) };
        let role = v.role;
        let d = &mut self.driver;
        let i0 = d.model.tms0() + d.model.tms.integrals();
        Ok(match role {
            Role::Time => self.t,
            Role::Input(i, _) => self.inputs[i],
            Role::Parameter(i, _) => self.params[i],
            Role::Output(OutputKind::Column(c)) => d.outputs()[c],
            Role::Output(OutputKind::PumpEnergy) => d.x[i0 + integral::PUMP] * 1e-3,
            Role::Output(OutputKind::DriveHeatEnergy) => d.x[i0 + integral::DRIVE_HEAT] * 1e-3,
        })
    }

    /// One communication step from `t` of length `hc`: equal internal steps no longer than
    /// the configured step.
    pub fn do_step(&mut self, t: f64, hc: f64) -> Result<(), FmuError> {
        if self.mode != Mode::Step {
            return Err(FmuError::State { call: "do step", mode: self.mode });
        }
        if !(hc.is_finite() && hc > 0.0) {
            return Err(FmuError::Value { name: "communicationStepSize".into(), value: hc, why: "must be > 0".into() });
        }
        if !t.is_finite() || (t - self.t).abs() > 1e-9 * self.t.abs().max(1.0) {
            return Err(FmuError::Time { given: t, expected: self.t });
        }
        let n = (hc / self.setup.config.step_s * (1.0 - 1e-12)).ceil().max(1.0);
        if n > crate::MAX_INTERNAL_STEPS as f64 {
            return Err(FmuError::Argument(format!(
                "communicationStepSize = {hc} s needs {n:.0} internal steps of {} s, more than the {} one doStep may \
                 take (docs/limits.md): use communication steps of at most {} s",
                self.setup.config.step_s,
                crate::MAX_INTERNAL_STEPS,
                crate::MAX_INTERNAL_STEPS as f64 * self.setup.config.step_s
            )));
        }
        self.apply_inputs(self.t, hc);
        let h = hc / n;
        self.h = h;
        let t0 = self.t;
        for k in 0..n as u64 {
            let tk = t0 + k as f64 * h;
            self.driver.set_time(tk);
            if self.driver.step_by(h) == evtms_model::StepStatus::Failed {
                let e = FmuError::Step { t: tk };
                return self.fail(e);
            }
        }
        self.t = t0 + hc;
        self.driver.set_time(self.t);
        self.driver.invalidate_outputs();
        Ok(())
    }

    /// Ends the run.
    pub fn terminate(&mut self) -> Result<(), FmuError> {
        if !matches!(self.mode, Mode::Step | Mode::Error | Mode::Initialization) {
            return Err(FmuError::State { call: "terminate", mode: self.mode });
        }
        self.mode = Mode::Terminated;
        Ok(())
    }

    /// Back to the state after instantiation (start values).
    pub fn reset(&mut self) {
        let cond = self.setup.config.conditions.to_run();
        // the conditions of the resources passed when the instance was made
        if let Ok((model, x)) = Self::build(&self.setup, &cond, 0.0)
            && let Ok(d) = Self::driver(&self.setup, model, x, 0.0, &self.vars)
        {
            self.driver = d;
        }
        self.t = 0.0;
        self.t_start = 0.0;
        self.setpoint_prev = None;
        self.flows_changed = false;
        self.load_starts();
        self.mode = Mode::Instantiated;
    }

    /// The internal step of the last communication step \[s\].
    pub fn internal_step(&self) -> f64 {
        self.h
    }
}
