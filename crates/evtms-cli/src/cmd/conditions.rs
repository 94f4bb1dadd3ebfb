//! Run conditions shared by `evtms run` and `evtms compare`, validated once.

use crate::UsageError;
use evtms_study::run::{ConditionError, ScenarioError};
use evtms_study::run::{ConditionSettings, RunConditions};
use std::path::PathBuf;

/// Conditions of coupled runs (defaults: the paper's section 4).
#[derive(clap::Args, Debug, Clone)]
pub struct ConditionArgs {
    /// Ambient temperature [°C] (−40…60; the paper: 45)
    #[arg(long, default_value_t = 45.0, value_name = "C", allow_hyphen_values = true)]
    pub ambient_c: f64,
    /// Initial temperature of coolant, bodies and air [°C] (default: ambient; a warm start above it)
    #[arg(long, value_name = "C", allow_hyphen_values = true)]
    pub initial_temp_c: Option<f64>,
    /// Minimum coolant flow of each motor [l/min] (default: the component library's, 8)
    #[arg(long, value_name = "LPM", allow_hyphen_values = true)]
    pub motor_min_flow_lpm: Option<f64>,
    /// Minimum coolant flow of each inverter [l/min] (default: the component library's, 5)
    #[arg(long, value_name = "LPM", allow_hyphen_values = true)]
    pub inverter_min_flow_lpm: Option<f64>,
    /// Motor coolant inlet temperature limit for derating [°C] (default: the library's, 65)
    #[arg(long, value_name = "C", allow_hyphen_values = true)]
    pub motor_max_inlet_c: Option<f64>,
    /// Inverter coolant inlet temperature limit for derating [°C] (default: the library's, 65)
    #[arg(long, value_name = "C", allow_hyphen_values = true)]
    pub inverter_max_inlet_c: Option<f64>,
    /// Radiator fan command, 0…1 (0: off, as in the paper)
    #[arg(long, default_value_t = 0.0, value_name = "CMD", allow_hyphen_values = true)]
    pub fan: f64,
    /// Derate a wheel's motor torque linearly to zero over 10 K above its motor or inverter inlet limit (off in the paper)
    #[arg(long)]
    pub derating: bool,
    /// Vehicle TOML file (default: the built-in Table 2 car)
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
    /// Component library TOML (default: the layout's, else the built-in one)
    #[arg(long, value_name = "FILE")]
    pub components: Option<PathBuf>,
    /// Relative tolerance of the integrator (1e-8…1e-3)
    #[arg(long, default_value_t = 1e-4, value_name = "RTOL", allow_hyphen_values = true)]
    pub rtol: f64,
}

impl ConditionArgs {
    /// The same conditions as command-line arguments (for a child process).
    pub fn to_args(&self) -> Vec<String> {
        let mut v = vec!["--ambient-c".to_string(), self.ambient_c.to_string()];
        let mut opt = |name: &str, x: Option<f64>| {
            if let Some(x) = x {
                v.push(format!("--{name}"));
                v.push(x.to_string());
            }
        };
        opt("initial-temp-c", self.initial_temp_c);
        opt("motor-min-flow-lpm", self.motor_min_flow_lpm);
        opt("inverter-min-flow-lpm", self.inverter_min_flow_lpm);
        opt("motor-max-inlet-c", self.motor_max_inlet_c);
        opt("inverter-max-inlet-c", self.inverter_max_inlet_c);
        v.extend(["--fan".to_string(), self.fan.to_string(), "--rtol".to_string(), self.rtol.to_string()]);
        if self.derating {
            v.push("--derating".into());
        }
        for (name, p) in [("--vehicle", &self.vehicle), ("--components", &self.components)] {
            if let Some(p) = p {
                v.push(name.into());
                v.push(p.display().to_string());
            }
        }
        v
    }

    /// The run conditions, checked once by the model's own rules (`RunConditions::validate`),
    /// or a usage error naming the argument.
    pub fn conditions(&self) -> Result<RunConditions, UsageError> {
        let mut c = ConditionSettings {
            ambient_c: self.ambient_c,
            initial_temp_c: self.initial_temp_c,
            motor_min_flow_lpm: self.motor_min_flow_lpm,
            inverter_min_flow_lpm: self.inverter_min_flow_lpm,
            motor_max_inlet_c: self.motor_max_inlet_c,
            inverter_max_inlet_c: self.inverter_max_inlet_c,
            fan: self.fan,
            derating: self.derating,
        }
        .to_run();
        c.set_rtol(self.rtol);
        c.validate().map_err(usage)?;
        Ok(c)
    }
}

/// A condition out of range as a usage error naming the command-line argument.
pub fn usage(e: ConditionError) -> UsageError {
    UsageError(format!("--{} {}: {}", e.key.replace('_', "-"), evtms_io::error::num(e.value), e.rule))
}

/// A scenario that cannot be made, as a usage error naming the argument.
pub fn scenario_error(e: ScenarioError) -> UsageError {
    match e {
        ScenarioError::Condition(c) => usage(c),
        other => UsageError(other.to_string()),
    }
}

/// Where results go and how they are shown: the options every study command shares.
#[derive(clap::Args, Debug, Clone)]
pub struct OutputArgs {
    /// Print the summary as one JSON object on stdout
    #[arg(long)]
    pub json: bool,
    /// Write the results (files named in the command's help) to this directory: the whole set or nothing
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// With --out: replace the results of an earlier run in DIR (the whole set)
    #[arg(long)]
    pub force: bool,
}
