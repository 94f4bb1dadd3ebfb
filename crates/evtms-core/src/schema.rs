//! The model's inputs and outputs, declared once: name (unit in the name), unit, valid range,
//! start value, what it sets. CSV input tables, real-time signals files, the FMU's variables
//! and the split software-in-the-loop nodes are all generated from these lists, and every
//! driver checks a value with [`InputSpec::check`] before it applies it.
//!
//! **The one policy for out-of-range and non-finite inputs: reject.** A value outside its
//! range, or not finite, is not applied: the input keeps its last valid value, and the driver
//! reports the rejection — an FMU returns an error status with a log message, the real-time
//! loop counts it per input in its report, a table fails to load naming its line. Nothing is
//! clamped silently.
//!
//! Names: one per signal everywhere — `motor_FL_heat_w` (a component's heat: element name,
//! quantity, unit), `speed_kmh`, `ambient_c`, `fan_cmd`, `pump_cmd_PUMP`, and for the drive
//! `torque_FL_nm`, `motor_speed_FL_rpm`, `brake_force_n`, `speed_setpoint_kmh`.

use crate::powertrain::{N_WHEELS, WHEEL_NAMES};
use crate::tms::TmsModel;

/// What an input sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    /// heat power of a heated component, by the model's heat input \[W\]
    Heat(usize),
    /// vehicle speed (ram air, convection) \[km/h\]
    Speed,
    /// speed set point of the driver model \[km/h\]
    SpeedSetpoint,
    /// torque of the motor of a wheel station \[N·m\]
    Torque(usize),
    /// speed of the motor of a wheel station (an e-drive bench) \[rpm\]
    MotorSpeed(usize),
    /// friction-brake force, a magnitude \[N\]
    BrakeForce,
    /// ambient temperature \[°C\]
    Ambient,
    /// radiator fan command \[-\]
    Fan,
    /// command override of a pump; negative: back to flow control \[-\]
    PumpCmd(usize),
}

/// One input.
#[derive(Debug, Clone, PartialEq)]
pub struct InputSpec {
    /// name, unit in the name
    pub name: String,
    /// unit (FMI style: `W`, `km/h`, `degC`, `1`)
    pub unit: &'static str,
    /// smallest valid value
    pub lo: f64,
    /// largest valid value
    pub hi: f64,
    /// start value
    pub start: f64,
    /// what it sets
    pub kind: InputKind,
    /// what it is
    pub description: String,
}

/// A value the policy refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{name} = {value}: must lie in {lo}…{hi} {unit}")]
pub struct InputRejected {
    /// input name
    pub name: String,
    /// the value given
    pub value: f64,
    /// smallest valid value
    pub lo: f64,
    /// largest valid value
    pub hi: f64,
    /// unit
    pub unit: &'static str,
}

impl InputSpec {
    /// Whether the policy lets `v` pass (no allocation: for real-time loops).
    #[inline]
    pub fn accepts(&self, v: f64) -> bool {
        v.is_finite() && v >= self.lo && v <= self.hi
    }

    /// The policy: a finite value in `lo…hi` passes, anything else is rejected.
    #[inline]
    pub fn check(&self, v: f64) -> Result<f64, InputRejected> {
        if self.accepts(v) {
            Ok(v)
        } else {
            Err(InputRejected { name: self.name.clone(), value: v, lo: self.lo, hi: self.hi, unit: self.unit })
        }
    }
}

/// Largest heat power of one component input \[W\].
pub const HEAT_MAX_W: f64 = 1e6;
/// Vehicle speeds accepted \[km/h\]: a stopping car may read a hair below zero (standstill).
pub const SPEED_RANGE_KMH: (f64, f64) = (-1.0, 400.0);
/// Ambient temperatures accepted \[°C\] (the coolant properties' range is −40…130 °C).
pub const AMBIENT_RANGE_C: (f64, f64) = (-40.0, 90.0);
/// Motor torques accepted \[N·m\] (twice the built-in motor's peak torque).
pub const TORQUE_MAX_NM: f64 = 2000.0;
/// Motor speeds accepted \[rpm\] (250 km/h on a 0.365 m wheel is 1820 rpm).
pub const MOTOR_SPEED_MAX_RPM: f64 = 2500.0;
/// Friction-brake forces accepted \[N\].
pub const BRAKE_MAX_N: f64 = 1e5;

fn spec(name: String, unit: &'static str, (lo, hi): (f64, f64), start: f64, kind: InputKind, d: String) -> InputSpec {
    InputSpec { name, unit, lo, hi, start, kind, description: d }
}

/// The inputs of a TMS model fed from outside: its heat inputs, vehicle speed, ambient
/// (start `ambient_c`), fan, and a command override per pump.
pub fn tms_inputs(tms: &TmsModel, ambient_c: f64) -> Vec<InputSpec> {
    let mut v: Vec<InputSpec> =
        tms.heat_inputs[..tms.n_external_heat].iter().enumerate().map(|(slot, h)| heat_input(&h.name, slot)).collect();
    v.push(speed_input());
    v.push(ambient_input(ambient_c));
    v.extend(common_inputs(tms));
    v
}

/// The heat power input `name` (`ELEMENT_heat_w`) of the model's heat input `slot`.
pub fn heat_input(name: &str, slot: usize) -> InputSpec {
    let who = name.trim_end_matches("_heat_w").replace('_', " ");
    spec(name.into(), "W", (0.0, HEAT_MAX_W), 0.0, InputKind::Heat(slot), format!("heat power of {who}"))
}

/// The vehicle speed input (ram air, convection).
pub fn speed_input() -> InputSpec {
    spec(
        "speed_kmh".into(),
        "km/h",
        SPEED_RANGE_KMH,
        0.0,
        InputKind::Speed,
        "vehicle speed (ram air, convection)".into(),
    )
}

/// The ambient temperature input.
pub fn ambient_input(ambient_c: f64) -> InputSpec {
    spec("ambient_c".into(), "degC", AMBIENT_RANGE_C, ambient_c, InputKind::Ambient, "ambient temperature".into())
}

/// The radiator fan command input.
pub fn fan_input() -> InputSpec {
    spec("fan_cmd".into(), "1", (0.0, 1.0), 0.0, InputKind::Fan, "radiator fan command 0…1 (0: off)".into())
}

/// The command override input of pump `p`, named `pump`.
pub fn pump_cmd_input(pump: &str, p: usize) -> InputSpec {
    spec(
        format!("pump_cmd_{pump}"),
        "1",
        (-1.0, 1.0),
        -1.0,
        InputKind::PumpCmd(p),
        format!("command override of {pump} 0…1; negative: flow control"),
    )
}

/// Inputs every model takes: the fan command and a command override per pump.
pub fn common_inputs(tms: &TmsModel) -> Vec<InputSpec> {
    let mut v = vec![fan_input()];
    v.extend(tms.net.pumps.iter().enumerate().map(|(p, pump)| pump_cmd_input(&pump.name, p)));
    v
}

/// The inputs of a drive model driven by a speed set point.
pub fn setpoint_inputs() -> Vec<InputSpec> {
    vec![spec(
        "speed_setpoint_kmh".into(),
        "km/h",
        SPEED_RANGE_KMH,
        0.0,
        InputKind::SpeedSetpoint,
        "vehicle speed set point of the driver model (the driving cycle)".into(),
    )]
}

/// The inputs of a drive model driven by motor torques (and a friction brake).
pub fn torque_inputs() -> Vec<InputSpec> {
    let mut v: Vec<InputSpec> = (0..N_WHEELS)
        .map(|w| {
            let n = WHEEL_NAMES[w];
            spec(
                format!("torque_{n}_nm"),
                "N.m",
                (-TORQUE_MAX_NM, TORQUE_MAX_NM),
                0.0,
                InputKind::Torque(w),
                format!("torque demand of motor {n} (limited by its envelope; negative: regeneration)"),
            )
        })
        .collect();
    v.push(spec(
        "brake_force_n".into(),
        "N",
        (-BRAKE_MAX_N, BRAKE_MAX_N),
        0.0,
        InputKind::BrakeForce,
        "friction-brake force on the car, a magnitude (heats no coolant)".into(),
    ));
    v
}

/// The inputs of an e-drive bench: measured torque and speed of every motor.
pub fn bench_inputs() -> Vec<InputSpec> {
    let mut v = torque_inputs();
    v.pop();
    for w in 0..N_WHEELS {
        let n = WHEEL_NAMES[w];
        v.push(spec(
            format!("motor_speed_{n}_rpm"),
            "rpm",
            (-MOTOR_SPEED_MAX_RPM, MOTOR_SPEED_MAX_RPM),
            0.0,
            InputKind::MotorSpeed(w),
            format!("measured speed of motor {n}"),
        ));
    }
    v.push(spec(
        "brake_force_n".into(),
        "N",
        (-BRAKE_MAX_N, BRAKE_MAX_N),
        0.0,
        InputKind::BrakeForce,
        "friction-brake force on the car, a magnitude (heats no coolant)".into(),
    ));
    v
}

/// Every input a real-time signals file may name for `tms` (heat, speed, ambient, fan,
/// pumps, and the drive's torques, motor speeds, brake force).
pub fn all_inputs(tms: &TmsModel, ambient_c: f64) -> Vec<InputSpec> {
    let mut v = tms_inputs(tms, ambient_c);
    v.extend(bench_inputs());
    v
}

/// The input named `name` in `specs`.
pub fn find<'a>(specs: &'a [InputSpec], name: &str) -> Option<&'a InputSpec> {
    specs.iter().find(|s| s.name == name)
}

pub use crate::system::OutputSpec;

/// A typed handle on an output column: looked up by name once, read by index after.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Output(pub usize);

impl Output {
    /// The output of that name in `outputs`.
    pub fn find(outputs: &[OutputSpec], name: &str) -> Option<Self> {
        outputs.iter().position(|o| o.name == name).map(Output)
    }
    /// Its value in a row of outputs.
    #[inline]
    pub fn of(self, row: &[f64]) -> f64 {
        row[self.0]
    }
}
