//! Signals exchanged with a peer: which model inputs the incoming datagram's values set, and
//! which model outputs the outgoing datagram carries, in order.
//!
//! Input names (units in the names, wheel stations FL FR RL RR, pumps by their layout name):
//!
//! | name | sets |
//! |---|---|
//! | `motor_W_heat_w`, `inverter_W_heat_w` | heat power of a motor / inverter \[W\] (the model's input names, as in `tms_inputs.csv` and the FMU) |
//! | `speed_kmh` | vehicle speed (ram air, body-to-air convection) \[km/h\] |
//! | `torque_W_nm`, `motor_speed_W_rpm` | measured motor torque and speed (an e-drive bench): the heat follows from the efficiency maps |
//! | `brake_force_n` | friction-brake force with torques but no speeds (the vehicle model then moves the car) \[N\] |
//! | `ambient_c` | ambient temperature \[°C\] |
//! | `fan_cmd` | radiator fan command 0…1 |
//! | `pump_cmd_P` | command override of pump P, 0…1 (NaN or negative: back to flow control) |
//! | `_` | nothing: a position whose value is not used |
//!
//! Output names are the model's output columns (`evtms run --out` writes them all), for
//! example `motor_FL_body_c`, `flow_loop_FL_lpm`, `power_pump_FL_w`, `motor_FL_heat_w`.

use evtms_core::powertrain::N_WHEELS;
use serde::Serialize;

/// Wheel station names, in state order.
pub use evtms_core::powertrain::WHEEL_NAMES as WHEELS;

/// What a missing input (no fresh datagram for this step) is set to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Missing {
    /// the last received value
    Hold,
    /// the line through the last two received values (at most one timeout ahead)
    Extrapolate,
}

/// Link settings of a signals file.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkConfig {
    /// our sender id in outgoing datagrams
    pub sender_id: u32,
    /// the peer's sender id: datagrams with any other are dropped
    pub peer_id: u32,
    /// silence after which the model goes to its safe state \[s\]
    pub timeout: f64,
    /// missing-input policy
    pub missing: Missing,
    /// steps between outgoing datagrams (1: every step)
    pub send_every: usize,
    /// pre-shared key: every datagram is tagged with it and untagged or wrongly tagged ones
    /// are dropped (`None`: no authentication)
    pub key: Option<crate::auth::Key>,
}

impl Default for LinkConfig {
    fn default() -> Self {
        Self { sender_id: 1, peer_id: 2, timeout: 0.1, missing: Missing::Hold, send_every: 1, key: None }
    }
}

/// A signals file: the link and the ordered input and output names.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SignalConfig {
    /// link settings
    pub link: LinkConfig,
    /// values of incoming datagrams, in order
    pub inputs: Vec<String>,
    /// values of outgoing datagrams, in order
    pub outputs: Vec<String>,
}

/// A model input an incoming value sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    /// heat power of a motor \[W\]
    MotorHeat(usize),
    /// heat power of an inverter \[W\]
    InverterHeat(usize),
    /// vehicle speed \[km/h\]
    Speed,
    /// motor torque \[N·m\]
    Torque(usize),
    /// motor speed \[rpm\]
    MotorSpeed(usize),
    /// friction-brake force \[N\]
    BrakeForce,
    /// ambient temperature \[°C\]
    Ambient,
    /// fan command \[-\]
    Fan,
    /// pump command override \[-\]
    PumpCmd(usize),
    /// a value received and not used (`_` in a signals file)
    Ignored,
}

/// A name that is not a known signal, or a combination that does not make a model.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SignalError {
    /// unknown input name
    #[error(
        "inputs[{index}] `{name}`: not an input signal (known: motor_W_heat_w, inverter_W_heat_w, speed_kmh, torque_W_nm, motor_speed_W_rpm, brake_force_n, ambient_c, fan_cmd, pump_cmd_P with W in FL FR RL RR and P one of: {pumps}; `_` for a value not used)"
    )]
    UnknownInput {
        /// position in the list
        index: usize,
        /// the name
        name: String,
        /// the layout's pumps
        pumps: String,
    },
    /// unknown output name
    #[error("outputs[{index}] `{name}`: not an output of this model (see the columns of `evtms run --out`)")]
    UnknownOutput {
        /// position in the list
        index: usize,
        /// the name
        name: String,
    },
    /// a name twice
    #[error("{list}[{index}] `{name}`: given twice")]
    Duplicate {
        /// `inputs` or `outputs`
        list: &'static str,
        /// position in the list
        index: usize,
        /// the name
        name: String,
    },
    /// inputs that do not fit together
    #[error("inputs: {0}")]
    Inconsistent(String),
}

/// Where the model's drive inputs come from, decided by the inputs a signals file maps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum InputMode {
    /// the drive model follows a cycle; the network may set ambient, fan, pump overrides
    Cycle,
    /// heat powers and vehicle speed from the network (TMS only)
    Heat,
    /// measured torque and speed of every motor (an e-drive bench): heat from the maps
    Bench,
    /// motor torques (and brake force) drive the vehicle model
    Torque,
}

fn wheel_of(s: &str) -> Option<usize> {
    WHEELS.iter().position(|w| *w == s)
}

/// Parses an input name.
pub fn parse_input(name: &str, pumps: &[String]) -> Option<Input> {
    let per_wheel = |prefix: &str, suffix: &str| name.strip_prefix(prefix)?.strip_suffix(suffix).and_then(wheel_of);
    if let Some(w) = per_wheel("motor_", "_heat_w") {
        return Some(Input::MotorHeat(w));
    }
    if let Some(w) = per_wheel("inverter_", "_heat_w") {
        return Some(Input::InverterHeat(w));
    }
    if let Some(w) = per_wheel("torque_", "_nm") {
        return Some(Input::Torque(w));
    }
    if let Some(w) = per_wheel("motor_speed_", "_rpm") {
        return Some(Input::MotorSpeed(w));
    }
    if let Some(p) = name.strip_prefix("pump_cmd_") {
        return pumps.iter().position(|n| n == p).map(Input::PumpCmd);
    }
    match name {
        "_" => Some(Input::Ignored),
        "speed_kmh" => Some(Input::Speed),
        "brake_force_n" => Some(Input::BrakeForce),
        "ambient_c" => Some(Input::Ambient),
        "fan_cmd" => Some(Input::Fan),
        _ => None,
    }
}

/// The resolved signals: inputs by kind, outputs by column index.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalMap {
    /// the link settings
    pub link: LinkConfig,
    /// the inputs, in datagram order
    pub inputs: Vec<Input>,
    /// output column of each outgoing value
    pub outputs: Vec<usize>,
    /// where the drive inputs come from
    pub mode: InputMode,
}

impl SignalMap {
    /// Resolves `config` against a model's pump names and output columns; `cycle`: the
    /// model follows a driving cycle (then the network may not set its drive inputs).
    pub fn resolve(
        config: &SignalConfig,
        pumps: &[String],
        columns: &[String],
        cycle: bool,
    ) -> Result<Self, SignalError> {
        let mut inputs = Vec::with_capacity(config.inputs.len());
        for (index, name) in config.inputs.iter().enumerate() {
            if name != "_" && config.inputs[..index].contains(name) {
                return Err(SignalError::Duplicate { list: "inputs", index, name: name.clone() });
            }
            let i = parse_input(name, pumps).ok_or_else(|| SignalError::UnknownInput {
                index,
                name: name.clone(),
                pumps: pumps.join(" "),
            })?;
            inputs.push(i);
        }
        let mut outputs = Vec::with_capacity(config.outputs.len());
        for (index, name) in config.outputs.iter().enumerate() {
            if config.outputs[..index].contains(name) {
                return Err(SignalError::Duplicate { list: "outputs", index, name: name.clone() });
            }
            let c = columns
                .iter()
                .position(|c| c == name)
                .ok_or_else(|| SignalError::UnknownOutput { index, name: name.clone() })?;
            outputs.push(c);
        }
        let has = |f: &dyn Fn(&Input) -> bool| inputs.iter().any(f);
        let heat = has(&|i| matches!(i, Input::MotorHeat(_) | Input::InverterHeat(_)));
        let torque = has(&|i| matches!(i, Input::Torque(_)));
        let speeds = has(&|i| matches!(i, Input::MotorSpeed(_)));
        let drive_inputs = heat || torque || speeds || has(&|i| matches!(i, Input::Speed | Input::BrakeForce));
        let mode = if cycle {
            if drive_inputs {
                return Err(SignalError::Inconsistent(
                    "with --cycle the drive model sets heat, torque and speed; map only ambient_c, fan_cmd and pump_cmd_P"
                        .into(),
                ));
            }
            InputMode::Cycle
        } else if heat {
            if torque || speeds {
                return Err(SignalError::Inconsistent(
                    "heat powers and torques or speeds together: map either the heat (motor_W_heat_w, inverter_W_heat_w) or the bench (torque_W_nm, motor_speed_W_rpm)".into(),
                ));
            }
            InputMode::Heat
        } else if speeds {
            for w in 0..N_WHEELS {
                if !inputs.contains(&Input::Torque(w)) || !inputs.contains(&Input::MotorSpeed(w)) {
                    return Err(SignalError::Inconsistent(format!(
                        "bench inputs need torque_W_nm and motor_speed_W_rpm of every motor; {} is missing one",
                        WHEELS[w]
                    )));
                }
            }
            InputMode::Bench
        } else if torque {
            InputMode::Torque
        } else {
            InputMode::Heat
        };
        Ok(Self { link: config.link.clone(), inputs, outputs, mode })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(inputs: &[&str], outputs: &[&str]) -> SignalConfig {
        SignalConfig {
            link: LinkConfig::default(),
            inputs: inputs.iter().map(|s| s.to_string()).collect(),
            outputs: outputs.iter().map(|s| s.to_string()).collect(),
        }
    }

    #[test]
    fn names_resolve_and_modes_follow_the_inputs() {
        let pumps = vec!["pump_front".to_string()];
        let cols = vec!["time_s".to_string(), "motor_FL_body_c".to_string()];
        let m = SignalMap::resolve(
            &cfg(&["motor_FL_heat_w", "ambient_c", "pump_cmd_pump_front"], &["motor_FL_body_c"]),
            &pumps,
            &cols,
            false,
        )
        .unwrap();
        assert_eq!(m.inputs, vec![Input::MotorHeat(0), Input::Ambient, Input::PumpCmd(0)]);
        assert_eq!(m.outputs, vec![1]);
        assert_eq!(m.mode, InputMode::Heat);
        let bench: Vec<String> =
            WHEELS.iter().flat_map(|w| [format!("torque_{w}_nm"), format!("motor_speed_{w}_rpm")]).collect();
        let b: Vec<&str> = bench.iter().map(|s| s.as_str()).collect();
        assert_eq!(SignalMap::resolve(&cfg(&b, &[]), &pumps, &cols, false).unwrap().mode, InputMode::Bench);
        assert_eq!(
            SignalMap::resolve(&cfg(&["torque_FL_nm"], &[]), &pumps, &cols, false).unwrap().mode,
            InputMode::Torque
        );
        assert_eq!(SignalMap::resolve(&cfg(&["ambient_c"], &[]), &pumps, &cols, true).unwrap().mode, InputMode::Cycle);
    }

    #[test]
    fn bad_names_and_combinations_are_refused() {
        let pumps = vec!["p1".to_string()];
        let cols = vec!["time_s".to_string()];
        let e = |i: &[&str], o: &[&str], cycle| SignalMap::resolve(&cfg(i, o), &pumps, &cols, cycle).unwrap_err();
        assert!(matches!(e(&["motor_XX_heat_w"], &[], false), SignalError::UnknownInput { index: 0, .. }));
        assert!(matches!(e(&["pump_cmd_p2"], &[], false), SignalError::UnknownInput { .. }));
        assert!(matches!(e(&[], &["nope_c"], false), SignalError::UnknownOutput { index: 0, .. }));
        assert!(matches!(e(&["ambient_c", "ambient_c"], &[], false), SignalError::Duplicate { index: 1, .. }));
        assert!(matches!(e(&["motor_FL_heat_w"], &[], true), SignalError::Inconsistent(_)));
        assert!(matches!(e(&["motor_FL_heat_w", "torque_FL_nm"], &[], false), SignalError::Inconsistent(_)));
        assert!(matches!(e(&["torque_FL_nm", "motor_speed_FL_rpm"], &[], false), SignalError::Inconsistent(_)));
    }
}
