//! Signals exchanged with a peer: which model inputs the incoming datagram's values set, and
//! which model outputs the outgoing datagram carries, in order.
//!
//! Input names are the model's inputs as the input schema (`evtms_core::schema`) declares them,
//! with their ranges and the one policy (a value out of range or not finite is rejected: the
//! input keeps its last valid value, and the rejection is counted). Units in the names, wheel
//! stations FL FR RL RR, components and pumps by their layout names:
//!
//! | name | sets |
//! |---|---|
//! | `ELEMENT_heat_w` (`motor_FL_heat_w`, `inverter_RR_heat_w`, `battery_heat_w`, …) | heat power of a heated component \[W\] (the model's input names, as in `tms_inputs.csv` and the FMU) |
//! | `speed_kmh` | vehicle speed (ram air, body-to-air convection) \[km/h\] |
//! | `torque_W_nm`, `motor_speed_W_rpm` | measured motor torque and speed (an e-drive bench): the heat follows from the efficiency maps |
//! | `brake_force_n` | friction-brake force with torques but no speeds (the vehicle model then moves the car) \[N\] |
//! | `ambient_c` | ambient temperature \[°C\] |
//! | `fan_cmd` | radiator fan command 0…1 |
//! | `pump_cmd_P` | command override of pump P, 0…1 (negative: back to flow control) |
//! | `_` | nothing: a position whose value is not used |
//!
//! Output names are the model's output columns (`evtms run --out` writes them all), for
//! example `motor_FL_body_c`, `flow_loop_FL_lpm`, `power_pump_FL_w`, `motor_FL_heat_w`.

use evtms_core::powertrain::N_WHEELS;
use evtms_core::schema::{self, InputKind, InputSpec};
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

/// A name that is not a known signal, or a combination that does not make a model.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SignalError {
    /// unknown input name
    #[error("inputs[{index}] `{name}`: not an input of this model (known: {known}; `_` for a value not used)")]
    UnknownInput {
        /// position in the list
        index: usize,
        /// the name
        name: String,
        /// the model's input names
        known: String,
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

/// The resolved signals: the model input each incoming value sets (from the input schema,
/// `evtms_core::schema`), the output column of each outgoing value.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalMap {
    /// the link settings
    pub link: LinkConfig,
    /// the input each incoming value sets, in datagram order (`None`: `_`, not used)
    pub inputs: Vec<Option<InputSpec>>,
    /// output column of each outgoing value
    pub outputs: Vec<usize>,
    /// where the drive inputs come from
    pub mode: InputMode,
}

impl SignalMap {
    /// Resolves `config` against the inputs a model can take (`available`, from
    /// `evtms_core::schema::all_inputs`) and its output columns; `cycle`: the model follows a
    /// driving cycle (then the network may not set its drive inputs).
    pub fn resolve(
        config: &SignalConfig,
        available: &[InputSpec],
        columns: &[String],
        cycle: bool,
    ) -> Result<Self, SignalError> {
        let mut inputs = Vec::with_capacity(config.inputs.len());
        for (index, name) in config.inputs.iter().enumerate() {
            if name == "_" {
                inputs.push(None);
                continue;
            }
            if config.inputs[..index].contains(name) {
                return Err(SignalError::Duplicate { list: "inputs", index, name: name.clone() });
            }
            let spec = schema::find(available, name).ok_or_else(|| SignalError::UnknownInput {
                index,
                name: name.clone(),
                known: available.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(" "),
            })?;
            inputs.push(Some(spec.clone()));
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
        let mode = mode_of(&inputs, cycle)?;
        Ok(Self { link: config.link.clone(), inputs, outputs, mode })
    }

    /// The inputs of the model's driver: the used ones in datagram order, and the driver
    /// input of each incoming value (`None`: not used).
    pub fn driver_inputs(&self) -> (Vec<InputSpec>, Vec<Option<usize>>) {
        let mut specs = Vec::new();
        let index = self
            .inputs
            .iter()
            .map(|i| {
                i.as_ref().map(|s| {
                    specs.push(s.clone());
                    specs.len() - 1
                })
            })
            .collect();
        (specs, index)
    }
}

/// Where the drive inputs come from, by the kinds of the inputs mapped.
fn mode_of(inputs: &[Option<InputSpec>], cycle: bool) -> Result<InputMode, SignalError> {
    let kinds: Vec<InputKind> = inputs.iter().flatten().map(|s| s.kind).collect();
    let has = |f: &dyn Fn(&InputKind) -> bool| kinds.iter().any(f);
    let heat = has(&|k| matches!(k, InputKind::Heat(_)));
    let torque = has(&|k| matches!(k, InputKind::Torque(_)));
    let speeds = has(&|k| matches!(k, InputKind::MotorSpeed(_)));
    let drive_inputs = heat || torque || speeds || has(&|k| matches!(k, InputKind::Speed | InputKind::BrakeForce));
    if cycle {
        if drive_inputs {
            return Err(SignalError::Inconsistent(
                "with --cycle the drive model sets heat, torque and speed; map only ambient_c, fan_cmd and pump_cmd_P"
                    .into(),
            ));
        }
        return Ok(InputMode::Cycle);
    }
    if heat {
        if torque || speeds {
            return Err(SignalError::Inconsistent(
                "heat powers and torques or speeds together: map either the heat (ELEMENT_heat_w) or the bench (torque_W_nm, motor_speed_W_rpm)".into(),
            ));
        }
        return Ok(InputMode::Heat);
    }
    if speeds {
        for w in 0..N_WHEELS {
            if !kinds.contains(&InputKind::Torque(w)) || !kinds.contains(&InputKind::MotorSpeed(w)) {
                return Err(SignalError::Inconsistent(format!(
                    "bench inputs need torque_W_nm and motor_speed_W_rpm of every motor; {} is missing one",
                    WHEELS[w]
                )));
            }
        }
        return Ok(InputMode::Bench);
    }
    Ok(if torque { InputMode::Torque } else { InputMode::Heat })
}

#[cfg(test)]
mod tests {
    use super::*;
    use evtms_core::schema::{ambient_input, bench_inputs, fan_input, heat_input, pump_cmd_input};

    fn cfg(inputs: &[&str], outputs: &[&str]) -> SignalConfig {
        SignalConfig {
            link: LinkConfig::default(),
            inputs: inputs.iter().map(|s| s.to_string()).collect(),
            outputs: outputs.iter().map(|s| s.to_string()).collect(),
        }
    }

    fn available(pump: &str) -> Vec<InputSpec> {
        let mut v = vec![heat_input("motor_FL_heat_w", 0), ambient_input(45.0), fan_input(), pump_cmd_input(pump, 0)];
        v.extend(bench_inputs());
        v
    }

    #[test]
    fn names_resolve_and_modes_follow_the_inputs() {
        let avail = available("pump_front");
        let cols = vec!["time_s".to_string(), "motor_FL_body_c".to_string()];
        let m = SignalMap::resolve(
            &cfg(&["motor_FL_heat_w", "_", "ambient_c", "pump_cmd_pump_front"], &["motor_FL_body_c"]),
            &avail,
            &cols,
            false,
        )
        .unwrap();
        let kinds: Vec<Option<InputKind>> = m.inputs.iter().map(|i| i.as_ref().map(|s| s.kind)).collect();
        assert_eq!(kinds, vec![Some(InputKind::Heat(0)), None, Some(InputKind::Ambient), Some(InputKind::PumpCmd(0))]);
        assert_eq!(m.outputs, vec![1]);
        assert_eq!(m.mode, InputMode::Heat);
        let (specs, index) = m.driver_inputs();
        assert_eq!(specs.len(), 3);
        assert_eq!(index, vec![Some(0), None, Some(1), Some(2)]);
        let bench: Vec<String> =
            WHEELS.iter().flat_map(|w| [format!("torque_{w}_nm"), format!("motor_speed_{w}_rpm")]).collect();
        let b: Vec<&str> = bench.iter().map(|s| s.as_str()).collect();
        assert_eq!(SignalMap::resolve(&cfg(&b, &[]), &avail, &cols, false).unwrap().mode, InputMode::Bench);
        assert_eq!(
            SignalMap::resolve(&cfg(&["torque_FL_nm"], &[]), &avail, &cols, false).unwrap().mode,
            InputMode::Torque
        );
        assert_eq!(SignalMap::resolve(&cfg(&["ambient_c"], &[]), &avail, &cols, true).unwrap().mode, InputMode::Cycle);
    }

    #[test]
    fn bad_names_and_combinations_are_refused() {
        let avail = available("p1");
        let cols = vec!["time_s".to_string()];
        let e = |i: &[&str], o: &[&str], cycle| SignalMap::resolve(&cfg(i, o), &avail, &cols, cycle).unwrap_err();
        assert!(matches!(e(&["motor_XX_heat_w"], &[], false), SignalError::UnknownInput { index: 0, .. }));
        assert!(matches!(e(&["pump_cmd_p2"], &[], false), SignalError::UnknownInput { .. }));
        assert!(e(&["pump_cmd_p2"], &[], false).to_string().contains("pump_cmd_p1"));
        assert!(matches!(e(&[], &["nope_c"], false), SignalError::UnknownOutput { index: 0, .. }));
        assert!(matches!(e(&["ambient_c", "ambient_c"], &[], false), SignalError::Duplicate { index: 1, .. }));
        assert!(matches!(e(&["motor_FL_heat_w"], &[], true), SignalError::Inconsistent(_)));
        assert!(matches!(e(&["motor_FL_heat_w", "torque_FL_nm"], &[], false), SignalError::Inconsistent(_)));
        assert!(matches!(e(&["torque_FL_nm", "motor_speed_FL_rpm"], &[], false), SignalError::Inconsistent(_)));
    }
}
