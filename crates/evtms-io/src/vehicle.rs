//! Vehicle files (TOML): the car, its driver and its in-wheel e-drives.
//!
//! ```toml
//! [vehicle]              # Table 2 of the paper; every key optional (defaults = Table 2)
//! mass_kg = 3130.0
//! [driver]
//! front_torque_share = 0.5
//! [motor.envelope]
//! peak_torque_nm = 1000.0
//! [motor.loss_model]     # generates the motor map …
//! copper_w_per_nm2 = 4.8e-3
//! [inverter.loss_model]  # … and the inverter map
//! fixed_w = 20.0
//! # or measured maps instead of loss models (paths relative to this file):
//! # motor.efficiency_map = "motor_map.csv"
//! # inverter.efficiency_map = "inverter_map.toml"
//! ```

use crate::error::{InputError, key_line, toml_error};
use crate::maps::load_efficiency_map;
use evtms_core::powertrain::vehicle::ParamError;
use evtms_core::powertrain::{
    DriveModel, DriverParams, EDrive, InverterLossModel, MapGrid, MotorLossModel, TorqueEnvelope, VehicleParams,
    generate_maps,
};
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct MotorSection {
    envelope: Option<TorqueEnvelope>,
    loss_model: Option<MotorLossModel>,
    efficiency_map: Option<PathBuf>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct InverterSection {
    loss_model: Option<InverterLossModel>,
    efficiency_map: Option<PathBuf>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleFile {
    vehicle: Option<VehicleParams>,
    driver: Option<DriverParams>,
    motor: Option<MotorSection>,
    inverter: Option<InverterSection>,
}

/// A vehicle description, validated, with its maps resolved.
#[derive(Debug, Clone)]
pub struct VehicleConfig {
    /// where it came from (`built-in` or a path)
    pub origin: String,
    /// car parameters
    pub vehicle: VehicleParams,
    /// driver parameters
    pub driver: DriverParams,
    /// motor and inverter of each wheel station
    pub edrive: EDrive,
    /// the loss models, when the maps were generated from them
    pub loss_models: Option<(MotorLossModel, InverterLossModel)>,
}

impl VehicleConfig {
    /// The built-in vehicle: Table 2 and the default e-drive of `docs/edrive.md`.
    pub fn builtin() -> Self {
        from_file(VehicleFile::default(), "built-in", "", None).expect("built-in vehicle is valid")
    }
    /// A fresh drive model of this vehicle.
    pub fn drive_model(&self) -> DriveModel {
        DriveModel::new(self.vehicle.clone(), self.driver.clone(), self.edrive.clone())
    }
}

fn param(origin: &str, text: &str, section: &str, e: ParamError) -> InputError {
    let msg = format!("[{section}] {}", e);
    match key_line(text, Some(section), &e.key) {
        Some(l) => InputError::at(origin, l, msg),
        None => InputError::new(origin, msg),
    }
}

/// Upper bounds of the `[vehicle]` parameters (the core checks signs): beyond them no road
/// vehicle exists and the drive model's Newton iteration would fail with no useful message.
pub const VEHICLE_UPPER_BOUNDS: [(&str, f64); 10] = [
    ("mass_kg", 1e5),
    ("wheel_radius_m", 2.0),
    ("wheel_inertia_kgm2", 1e3),
    ("drag_coefficient", 5.0),
    ("frontal_area_m2", 50.0),
    ("rolling_f0", 1.0),
    ("rolling_kv_s2_per_m2", 1.0),
    ("air_density_kg_per_m3", 10.0),
    ("gravity_m_per_s2", 100.0),
    ("standstill_speed_m_per_s", 10.0),
];

fn plausible(v: &VehicleParams) -> Result<(), ParamError> {
    let values = [
        v.mass_kg,
        v.wheel_radius_m,
        v.wheel_inertia_kgm2,
        v.drag_coefficient,
        v.frontal_area_m2,
        v.rolling_f0,
        v.rolling_kv_s2_per_m2,
        v.air_density_kg_per_m3,
        v.gravity_m_per_s2,
        v.standstill_speed_m_per_s,
    ];
    for ((key, hi), value) in VEHICLE_UPPER_BOUNDS.iter().zip(values) {
        if value.is_nan() || value > *hi {
            return Err(ParamError { key: key.to_string(), value, reason: format!("must be at most {hi}") });
        }
    }
    Ok(())
}

/// Loads a vehicle file (`None`: the built-in vehicle).
pub fn load_vehicle(path: Option<&Path>) -> Result<VehicleConfig, InputError> {
    let Some(path) = path else { return Ok(VehicleConfig::builtin()) };
    let origin = path.display().to_string();
    let text = crate::limits::read_toml_file(path)?;
    parse_vehicle(&origin, &text, path.parent())
}

/// Parses vehicle TOML text; map paths are relative to `base`.
pub fn parse_vehicle(origin: &str, text: &str, base: Option<&Path>) -> Result<VehicleConfig, InputError> {
    let file: VehicleFile = toml::from_str(text).map_err(|e| toml_error(origin, text, &e))?;
    from_file(file, origin, text, base)
}

fn from_file(file: VehicleFile, origin: &str, text: &str, base: Option<&Path>) -> Result<VehicleConfig, InputError> {
    let vehicle = file.vehicle.unwrap_or_default();
    vehicle.validate().map_err(|e| param(origin, text, "vehicle", e))?;
    plausible(&vehicle).map_err(|e| param(origin, text, "vehicle", e))?;
    let driver = file.driver.unwrap_or_default();
    driver.validate().map_err(|e| param(origin, text, "driver", e))?;
    let motor = file.motor.unwrap_or_default();
    let inverter = file.inverter.unwrap_or_default();
    let envelope = motor.envelope.unwrap_or_default();
    envelope.validate().map_err(|e| param(origin, text, "motor.envelope", e))?;
    let ml = motor.loss_model.unwrap_or_default();
    ml.validate().map_err(|e| param(origin, text, "motor.loss_model", e))?;
    let il = inverter.loss_model.unwrap_or_default();
    il.validate().map_err(|e| param(origin, text, "inverter.loss_model", e))?;
    let (gen_m, gen_i) = generate_maps(&envelope, &ml, &il, &MapGrid::default())
        .map_err(|e| InputError::new(origin, format!("loss model gives an invalid map: {e}")))?;
    let resolve = |p: &PathBuf| match base {
        Some(b) if p.is_relative() => b.join(p),
        _ => p.clone(),
    };
    let generated = motor.efficiency_map.is_none() && inverter.efficiency_map.is_none();
    let load = |p: &PathBuf, section: &str| {
        load_efficiency_map(&resolve(p)).map_err(|e| {
            let msg = format!("[{section}] efficiency_map: {e}");
            match key_line(text, Some(section), "efficiency_map") {
                Some(l) => InputError::at(origin, l, msg),
                None => InputError::new(origin, msg),
            }
        })
    };
    let motor_map = match &motor.efficiency_map {
        Some(p) => load(p, "motor")?,
        None => gen_m,
    };
    let inverter_map = match &inverter.efficiency_map {
        Some(p) => load(p, "inverter")?,
        None => gen_i,
    };
    Ok(VehicleConfig {
        origin: origin.to_string(),
        vehicle,
        driver,
        edrive: EDrive { envelope, motor: motor_map, inverter: inverter_map },
        loss_models: generated.then_some((ml, il)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_keys_and_bad_values_are_named() {
        let e = parse_vehicle("v.toml", "[vehicle]\nmass_kgs = 3000\n", None).unwrap_err();
        assert!(e.to_string().starts_with("v.toml:2:"), "{e}");
        assert!(e.message.contains("mass_kgs"), "{e}");
        let e = parse_vehicle("v.toml", "[vehicle]\nmass_kg = -5\n", None).unwrap_err();
        assert_eq!(e.line, Some(2));
        assert!(e.message.contains("mass_kg"), "{e}");
        let e = parse_vehicle("v.toml", "[vehicle]\nwheel_radius_m = 0.0\n", None).unwrap_err();
        assert!(e.message.contains("wheel_radius_m"), "{e}");
        let e = parse_vehicle("v.toml", "[vehicle]\nfrontal_area_m2 = -1.0\n", None).unwrap_err();
        assert!(e.message.contains("frontal_area_m2"), "{e}");
    }

    #[test]
    fn partial_files_keep_defaults() {
        let c = parse_vehicle("v.toml", "[vehicle]\nmass_kg = 2000\n", None).unwrap();
        assert_eq!(c.vehicle.mass_kg, 2000.0);
        assert_eq!(c.vehicle.wheel_radius_m, 0.365);
    }
}
