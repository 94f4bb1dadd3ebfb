//! The FMU's own configuration file, `resources/evtms-fmu.toml`, written by `evtms fmu` and
//! read at instantiation together with the layout, component and vehicle files beside it.

use crate::FmuError;
use evtms_core::circuit::Layout;
use evtms_io::layouts::load_layout;
use evtms_io::vehicle::{VehicleConfig, load_vehicle};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Name of the configuration file in the FMU's resources.
pub const CONFIG_FILE: &str = "evtms-fmu.toml";
/// Name of the embedded layout file.
pub const LAYOUT_FILE: &str = "layout.toml";
/// Name of the embedded component library.
pub const COMPONENTS_FILE: &str = "components.toml";
/// Name of the embedded vehicle file (part `full`).
pub const VEHICLE_FILE: &str = "vehicle.toml";

/// Which part of the model the FMU holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Part {
    /// hydraulics and thermal network: heat powers and vehicle speed in
    Tms,
    /// vehicle, e-drives, hydraulics and thermal network: a speed set point in
    Full,
}

impl Part {
    /// `tms` or `full`.
    pub fn name(self) -> &'static str {
        match self {
            Part::Tms => "tms",
            Part::Full => "full",
        }
    }
}

/// What drives the vehicle of part `full`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DriveInput {
    /// a speed set point that the driver model follows (a driving cycle)
    #[default]
    Speed,
    /// the four motor torques and a friction-brake force (a driver or a bench outside)
    Torque,
}

/// Run conditions embedded in the FMU (the start values of its parameters).
pub use evtms_model::ConditionSettings as Conditions;

/// `resources/evtms-fmu.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FmuConfig {
    /// FMI 2.0 `guid` / FMI 3.0 `instantiationToken`
    pub token: String,
    /// FMI major version of the model description (2 or 3)
    pub fmi: u8,
    /// the part of the model
    pub part: Part,
    /// what drives the vehicle (part `full`)
    #[serde(default)]
    pub drive_input: DriveInput,
    /// model identifier (the binary's file name)
    pub model_identifier: String,
    /// name of the layout
    pub layout_name: String,
    /// internal integration step (the largest; a communication step is split into equal
    /// steps no longer than this) \[s\]
    pub step_s: f64,
    /// embedded conditions
    pub conditions: Conditions,
}

/// What an instance is built from: the configuration and the loaded, validated inputs.
#[derive(Debug, Clone)]
pub struct Setup {
    /// the configuration
    pub config: FmuConfig,
    /// the layout (with the embedded component library)
    pub layout: Layout,
    /// the vehicle (part `full`)
    pub vehicle: Option<VehicleConfig>,
}

impl Setup {
    /// Loads and validates the resources directory of an FMU.
    pub fn load(resources: &Path) -> Result<Self, FmuError> {
        let cfg_path = resources.join(CONFIG_FILE);
        let text = std::fs::read_to_string(&cfg_path)
            .map_err(|e| FmuError::Resources(format!("{}: cannot read: {e}", cfg_path.display())))?;
        let config: FmuConfig = toml::from_str(&text)
            .map_err(|e| FmuError::Resources(format!("{}: {}", cfg_path.display(), e.message())))?;
        if !(config.step_s.is_finite() && config.step_s > 0.0 && config.step_s <= 1.0) {
            return Err(FmuError::Resources(format!("{}: step_s must lie in (0, 1] s", cfg_path.display())));
        }
        let components = resources.join(COMPONENTS_FILE);
        let layout_path = resources.join(LAYOUT_FILE);
        let layout = load_layout(&layout_path.display().to_string(), Some(&components))
            .map_err(|e| FmuError::Resources(e.to_string()))?
            .layout;
        let vehicle = match config.part {
            Part::Tms => None,
            Part::Full => {
                let p = resources.join(VEHICLE_FILE);
                let v = if p.exists() { load_vehicle(Some(&p)) } else { load_vehicle(None) };
                Some(v.map_err(|e| FmuError::Resources(e.to_string()))?)
            }
        };
        Ok(Self { config, layout, vehicle })
    }
}

/// Writes the resources of an FMU into `dir`: the layout (its own `components = …` key
/// commented out: the embedded library is used), the component library, the vehicle (if any)
/// and the configuration.
pub fn write_resources(
    dir: &Path,
    config: &FmuConfig,
    layout_text: &str,
    components_text: &str,
    vehicle_text: Option<&str>,
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    std::fs::write(dir.join(LAYOUT_FILE), strip_components_key(layout_text))?;
    std::fs::write(dir.join(COMPONENTS_FILE), components_text)?;
    if let Some(v) = vehicle_text {
        std::fs::write(dir.join(VEHICLE_FILE), v)?;
    }
    let text = toml::to_string(config).map_err(std::io::Error::other)?;
    std::fs::write(
        dir.join(CONFIG_FILE),
        format!("# evtms FMU configuration (written by `evtms fmu`; read at instantiation)\n{text}"),
    )
}

/// The layout text without its top-level `components = …` key.
fn strip_components_key(text: &str) -> String {
    let mut out = String::new();
    let mut in_table = false;
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with('[') {
            in_table = true;
        }
        if !in_table && t.strip_prefix("components").is_some_and(|r| r.trim_start().starts_with('=')) {
            out.push_str("# ");
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// A fresh token in GUID form `{8-4-4-4-12}`, from `parts`, the clock and the process.
pub fn new_token(parts: &[&str]) -> String {
    use std::hash::{Hash, Hasher};
    let mut words = [0u64; 2];
    for (k, w) in words.iter_mut().enumerate() {
        let mut h = std::collections::hash_map::DefaultHasher::new();
        k.hash(&mut h);
        parts.hash(&mut h);
        std::time::SystemTime::now().hash(&mut h);
        std::process::id().hash(&mut h);
        *w = h.finish();
    }
    let hex: String = words.iter().flat_map(|w| w.to_le_bytes()).map(|x| format!("{x:02x}")).collect();
    format!("{{{}-{}-{}-{}-{}}}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
}

/// The model identifier of a layout's FMU: a C identifier.
pub fn model_identifier(layout: &str, part: Part) -> String {
    let clean: String = layout.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
    format!("evtms_{clean}_{}", part.name())
}
