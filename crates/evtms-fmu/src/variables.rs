//! The FMU's variables: one list, built from the model, that both the model description
//! (`evtms fmu`) and the running instance use, so value references always agree.
//!
//! Order of value references: 0 `time`; then the inputs; then the parameters; then the
//! outputs (the model's output columns that are not inputs or parameters, then the energy
//! integrals).

use crate::config::{DriveInput, Part};
use evtms_core::powertrain::WHEEL_NAMES as WHEELS;
use evtms_core::system::Observed;
use evtms_core::tms::coupled::CoupledModel;

/// FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// the independent variable (time)
    Independent,
    /// set by the importer
    Input,
    /// set by the importer before the run (fixed) or between steps (tunable)
    Parameter,
    /// computed by the FMU
    Output,
}

impl Causality {
    /// The FMI attribute value.
    pub fn name(self) -> &'static str {
        match self {
            Causality::Independent => "independent",
            Causality::Input => "input",
            Causality::Parameter => "parameter",
            Causality::Output => "output",
        }
    }
}

/// FMI variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// only before initialisation ends
    Fixed,
    /// at communication points
    Tunable,
    /// any time
    Continuous,
}

impl Variability {
    /// The FMI attribute value.
    pub fn name(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Continuous => "continuous",
        }
    }
}

pub use evtms_core::schema::InputKind;
use evtms_core::schema::InputSpec;

/// What a parameter sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    /// initial temperature of every mass \[°C\]
    InitialTemp,
    /// minimum coolant flow per motor \[l/min\]
    MotorMinFlow,
    /// minimum coolant flow per inverter \[l/min\]
    InverterMinFlow,
    /// ambient temperature (part `full`) \[°C\]
    Ambient,
    /// initial vehicle speed (part `full` driven by torques) \[km/h\]
    InitialSpeed,
}

/// Where an output's value comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    /// a column of the model's outputs
    Column(usize),
    /// cumulative electric energy of the pumps \[kJ\]
    PumpEnergy,
    /// cumulative heat of motors and inverters into the coolant \[kJ\]
    DriveHeatEnergy,
}

/// The role of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// time \[s\]
    Time,
    /// input number `i` (index into the instance's input values)
    Input(usize, InputKind),
    /// parameter number `i`
    Parameter(usize, ParamKind),
    /// an output
    Output(OutputKind),
}

/// One variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// name (units in the name, as every evtms column)
    pub name: String,
    /// value reference
    pub vr: u32,
    /// causality
    pub causality: Causality,
    /// variability
    pub variability: Variability,
    /// start value (inputs and parameters)
    pub start: Option<f64>,
    /// FMI unit name (`degC`, `W`, `l/min`, …; empty: none)
    pub unit: &'static str,
    /// what it is
    pub description: String,
    /// role
    pub role: Role,
}

/// The variable list of a model.
#[derive(Debug, Clone, PartialEq)]
pub struct Variables {
    /// all variables, by value reference
    pub list: Vec<Variable>,
    /// number of inputs
    pub n_inputs: usize,
    /// the inputs as the schema declares them (names, units, ranges), in input order
    pub inputs: Vec<InputSpec>,
    /// number of parameters
    pub n_params: usize,
}

/// Starting values the variable list takes its start values from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Starts {
    /// ambient \[°C\]
    pub ambient_c: f64,
    /// initial temperature \[°C\]
    pub initial_temp_c: f64,
    /// motor minimum flow \[l/min\]
    pub motor_min_flow_lpm: f64,
    /// inverter minimum flow \[l/min\]
    pub inverter_min_flow_lpm: f64,
    /// fan command
    pub fan: f64,
}

impl Starts {
    /// The start values of run conditions `c` on `layout` (the minimum flows, where the
    /// conditions leave them open, the layout's own).
    pub fn of(c: &evtms_model::RunConditions, layout: &evtms_core::circuit::Layout) -> Self {
        use evtms_core::units::m3s_to_lpm;
        Self {
            ambient_c: c.ambient_c,
            initial_temp_c: c.initial_temp_c.unwrap_or(c.ambient_c),
            motor_min_flow_lpm: c.motor_min_flow_lpm.unwrap_or(m3s_to_lpm(layout.group_min_flow("motor"))),
            inverter_min_flow_lpm: c.inverter_min_flow_lpm.unwrap_or(m3s_to_lpm(layout.group_min_flow("inverter"))),
            fan: c.fan,
        }
    }
}

/// A description of a model output column from its name.
pub fn describe(name: &str) -> String {
    let s = |t: &str| t.to_string();
    if let Some(rest) = name.strip_prefix("flow_") {
        return format!("coolant flow in branch {}", rest.trim_end_matches("_lpm"));
    }
    if let Some(p) = name.strip_prefix("cmd_") {
        return format!("command (PWM duty) of {p}");
    }
    if let Some(p) = name.strip_prefix("power_") {
        return format!("electric power of {}", p.trim_end_matches("_w"));
    }
    if let Some(p) = name.strip_prefix("efficiency_") {
        return format!("efficiency of {p} (hydraulic power over electric power)");
    }
    let parts: Vec<&str> = name.split('_').collect();
    if parts.len() >= 3 && ["motor", "inverter"].contains(&parts[0]) && WHEELS.contains(&parts[1]) {
        let who = format!("{} {}", parts[0], parts[1]);
        let what = parts[2..].join("_");
        return match what.as_str() {
            "heat_w" => format!("heat power of {who}"),
            "inlet_c" => format!("coolant inlet temperature of {who}"),
            "fluid_c" => format!("coolant (fluid mass) temperature of {who}"),
            "body_c" => format!("body temperature of {who}"),
            "air_c" => format!("air mass temperature of {who}"),
            "ua_fluid_body_w_per_k" => format!("fluid-to-body heat transfer coefficient of {who}"),
            "ua_body_air_w_per_k" => format!("body-to-air heat transfer coefficient of {who}"),
            _ => format!("{what} of {who}"),
        };
    }
    match name {
        "speed_kmh" => s("vehicle speed"),
        "wheel_power_kw" => s("traction power at the wheels (negative: braking)"),
        "drive_heat_kw" => s("heat of all motors and inverters into the coolant"),
        "radiator_heat_kw" => s("heat the radiator gives to the air"),
        "ambient_c" => s("ambient temperature"),
        "pump_power_w" => s("electric power of all pumps"),
        "motor_body_max_c" => s("warmest motor body"),
        "inverter_body_max_c" => s("warmest inverter body"),
        "motor_inlet_max_c" => s("warmest motor coolant inlet"),
        "inverter_inlet_max_c" => s("warmest inverter coolant inlet"),
        "derating_margin_min_k" => s("smallest margin of any inlet below its derating limit"),
        "motor_flow_min_lpm" => s("smallest motor flow"),
        "inverter_flow_min_lpm" => s("smallest inverter flow"),
        "pump_efficiency_min" => s("lowest pump efficiency"),
        "pump_efficiency_max" => s("highest pump efficiency"),
        "radiator_inlet_c" => s("radiator coolant inlet temperature"),
        "radiator_fluid_c" => s("radiator coolant (fluid mass) temperature"),
        "radiator_body_c" => s("radiator body (tubes and fins) temperature"),
        "radiator_air_c" => s("radiator air mass temperature"),
        "radiator_ua_fluid_body_w_per_k" => s("radiator fluid-to-body heat transfer coefficient"),
        "radiator_ua_body_air_w_per_k" => s("radiator body-to-air heat transfer coefficient"),
        _ => name.replace('_', " "),
    }
}

impl Variables {
    /// The variables of `model` (built for `part`), start values from `starts`.
    pub fn new(model: &CoupledModel, part: Part, drive_input: DriveInput, starts: &Starts) -> Self {
        let mut list = vec![Variable {
            name: "time".into(),
            vr: 0,
            causality: Causality::Independent,
            variability: Variability::Continuous,
            start: None,
            unit: "s",
            description: "simulation time".into(),
            role: Role::Time,
        }];
        let tms = &model.tms;
        // part `tms`: heat, speed, ambient, fan, pumps; part `full`: the drive's inputs, fan, pumps
        let mut inputs: Vec<InputSpec> = match part {
            Part::Tms => evtms_core::schema::tms_inputs(tms, starts.ambient_c),
            Part::Full => {
                let mut v = if drive_input == DriveInput::Speed {
                    evtms_core::schema::setpoint_inputs()
                } else {
                    evtms_core::schema::torque_inputs()
                };
                v.extend(evtms_core::schema::common_inputs(tms));
                v
            }
        };
        for i in &mut inputs {
            if i.kind == InputKind::Fan {
                i.start = starts.fan;
            }
        }
        let n_inputs = inputs.len();
        for (i, spec) in inputs.iter().enumerate() {
            list.push(Variable {
                vr: list.len() as u32,
                unit: spec.unit,
                name: spec.name.clone(),
                causality: Causality::Input,
                variability: Variability::Continuous,
                start: Some(spec.start),
                description: spec.description.clone(),
                role: Role::Input(i, spec.kind),
            });
        }
        let mut params = vec![
            (
                "initial_temp_c",
                ParamKind::InitialTemp,
                Variability::Fixed,
                starts.initial_temp_c,
                "degC",
                "initial temperature of every mass and of the coolant",
            ),
            (
                "motor_min_flow_lpm",
                ParamKind::MotorMinFlow,
                Variability::Tunable,
                starts.motor_min_flow_lpm,
                "l/min",
                "minimum coolant flow the flow control keeps in each motor",
            ),
            (
                "inverter_min_flow_lpm",
                ParamKind::InverterMinFlow,
                Variability::Tunable,
                starts.inverter_min_flow_lpm,
                "l/min",
                "minimum coolant flow the flow control keeps in each inverter",
            ),
        ];
        if part == Part::Full {
            params.push((
                "ambient_c",
                ParamKind::Ambient,
                Variability::Tunable,
                starts.ambient_c,
                "degC",
                "ambient temperature",
            ));
            if drive_input == DriveInput::Torque {
                params.push((
                    "initial_speed_kmh",
                    ParamKind::InitialSpeed,
                    Variability::Fixed,
                    0.0,
                    "km/h",
                    "vehicle speed at the start",
                ));
            }
        }
        let n_params = params.len();
        for (i, (name, kind, variability, start, unit, description)) in params.into_iter().enumerate() {
            list.push(Variable {
                name: name.into(),
                vr: list.len() as u32,
                causality: Causality::Parameter,
                variability,
                start: Some(start),
                unit,
                description: description.into(),
                role: Role::Parameter(i, kind),
            });
        }
        let taken: Vec<String> = list.iter().map(|v| v.name.clone()).collect();
        for (c, out) in model.outputs().into_iter().enumerate() {
            // time is `time`; a TMS alone has no wheel power
            if taken.contains(&out.name) || out.name == "time_s" || (part == Part::Tms && out.name == "wheel_power_kw")
            {
                continue;
            }
            list.push(Variable {
                vr: list.len() as u32,
                unit: out.unit,
                description: describe(&out.name),
                name: out.name,
                causality: Causality::Output,
                variability: Variability::Continuous,
                start: None,
                role: Role::Output(OutputKind::Column(c)),
            });
        }
        for (name, kind, description) in [
            ("pump_energy_kj", OutputKind::PumpEnergy, "electric energy of all pumps since the start"),
            (
                "drive_heat_energy_kj",
                OutputKind::DriveHeatEnergy,
                "heat of all motors and inverters into the coolant since the start",
            ),
        ] {
            list.push(Variable {
                name: name.into(),
                vr: list.len() as u32,
                causality: Causality::Output,
                variability: Variability::Continuous,
                start: None,
                unit: "kJ",
                description: description.into(),
                role: Role::Output(kind),
            });
        }
        Self { list, n_inputs, n_params, inputs }
    }

    /// The variable of a value reference.
    #[inline]
    pub fn get(&self, vr: u32) -> Option<&Variable> {
        self.list.get(vr as usize)
    }
}
