//! Component library files (TOML): the motor, inverter and radiator hydraulics, hose
//! defaults and pump types, in user units (l/min, kPa, l, mm²). The built-in library is
//! `resources/components.toml`, shared by every built-in layout.
//!
//! ```toml
//! [motor]                       # in-wheel motor cooling jacket
//! kp1_kpa_per_lpm2 = 0.3        # Δp[kPa] = kp1 Q[l/min]² + kp2 Q[l/min]
//! kp2_kpa_per_lpm = 0.2
//! reference_temp_c = 45         # optional: kp2 scales with viscosity relative to this
//! volume_l = 0.6
//! flow_length_m = 8.5           # duct length and area: inertance ρL/A
//! flow_area_mm2 = 72
//! min_flow_lpm = 8
//! [hose]
//! wall_compliance_per_mpa = 0.16
//! [pump.ecp65]
//! k1_kpa = 85.0                 # Δp[kPa] = k1 Cmd² − k2 Cmd Q − k3 Q², Q in l/min
//! k2_kpa_per_lpm = 0.5
//! k3_kpa_per_lpm2 = 0.02
//! max_power_w = 65.0
//! [pump.ecp65.efficiency]       # a model … or `map = "file.csv"` (flow_lpm,dp_kpa,efficiency)
//! bep_flow_lpm = 28.0
//! ```

use crate::error::{InputError, key_line, toml_error};
use evtms_core::circuit::{
    ComponentHydraulics, ComponentLibrary, HoseDefaults, InverterThermal, MotorThermal, PumpType, RadiatorThermal,
    ThreeMassData,
};
use evtms_core::fluid::Coolant;
use evtms_core::hydraulic::{FlowController, PolyResistance, PumpEfficiencyModel, PumpModel};
use evtms_core::interp::Grid2;
use evtms_core::thermal::models::{CoilJacket, ColdPlate, RadiatorCore, SurfaceConvection};
use evtms_core::units::{c_to_k, lpm_to_m3s};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

const BUILTIN: &str = include_str!("../../../resources/components.toml");

/// Text of the built-in component library.
pub fn builtin_text() -> &'static str {
    BUILTIN
}

/// Origin name of the built-in library in messages.
pub const BUILTIN_ORIGIN: &str = "built-in components.toml";

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ThreeMassToml {
    body_heat_capacity_kj_per_k: f64,
    k_heat_fluid: f64,
    air_volume_l: f64,
    surface_area_m2: f64,
    surface_length_m: f64,
    air_speed_factor: f64,
    air_flow_area_m2: f64,
    natural_air_speed_m_per_s: f64,
    max_inlet_temp_c: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JacketToml {
    channel_width_mm: f64,
    channel_height_mm: f64,
    turns: f64,
    coil_diameter_mm: f64,
    rib_thickness_mm: f64,
    wall_conductivity_w_per_mk: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PlateToml {
    channels: f64,
    channel_width_mm: f64,
    channel_height_mm: f64,
    length_mm: f64,
    fin_thickness_mm: f64,
    plate_conductivity_w_per_mk: f64,
    series_resistance_k_per_w: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RadThermalToml {
    body_heat_capacity_kj_per_k: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CoreToml {
    width_mm: f64,
    height_mm: f64,
    depth_mm: f64,
    tubes: f64,
    tube_pitch_mm: f64,
    tube_thickness_mm: f64,
    tube_wall_mm: f64,
    fin_pitch_mm: f64,
    fin_thickness_mm: f64,
    louver_pitch_mm: f64,
    louver_length_mm: f64,
    louver_angle_deg: f64,
    fin_conductivity_w_per_mk: f64,
    ram_air_ratio: f64,
    natural_face_velocity_m_per_s: f64,
    fan_face_velocity_m_per_s: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MotorToml {
    #[serde(flatten)]
    hyd: HydToml,
    thermal: ThreeMassToml,
    jacket: JacketToml,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct InverterToml {
    #[serde(flatten)]
    hyd: HydToml,
    thermal: ThreeMassToml,
    cold_plate: PlateToml,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RadiatorToml {
    #[serde(flatten)]
    hyd: HydToml,
    thermal: RadThermalToml,
    core: CoreToml,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HydToml {
    kp1_kpa_per_lpm2: f64,
    kp2_kpa_per_lpm: f64,
    reference_temp_c: Option<f64>,
    volume_l: f64,
    flow_length_m: f64,
    flow_area_mm2: f64,
    #[serde(default)]
    min_flow_lpm: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HoseToml {
    wall_compliance_per_mpa: f64,
    segment_length_m: f64,
    ambient_htc_w_per_m2k: f64,
    wall_thickness_mm: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EffModelToml {
    bep_flow_lpm: f64,
    hydraulic_max: f64,
    x_width: f64,
    drive_max: f64,
    fixed_loss_w: f64,
    #[serde(default)]
    copper_loss_per_w: f64,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum EffToml {
    Map { map: String },
    Model(EffModelToml),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CtlToml {
    kp: f64,
    ki_per_s: f64,
    kaw_per_s: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PumpToml {
    k1_kpa: f64,
    k2_kpa_per_lpm: f64,
    k3_kpa_per_lpm2: f64,
    max_power_w: f64,
    #[serde(default = "one")]
    max_cmd: f64,
    #[serde(default)]
    check_valve: bool,
    volume_l: f64,
    flow_length_m: f64,
    flow_area_mm2: f64,
    efficiency: EffToml,
    controller: Option<CtlToml>,
}

fn one() -> f64 {
    1.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LibToml {
    motor: MotorToml,
    inverter: InverterToml,
    radiator: RadiatorToml,
    hose: HoseToml,
    pump: BTreeMap<String, PumpToml>,
}

/// Loads a component library (`None`: the built-in one).
pub fn load_components(path: Option<&Path>) -> Result<ComponentLibrary, InputError> {
    match path {
        None => parse_components(BUILTIN_ORIGIN, BUILTIN, None),
        Some(p) => {
            let origin = p.display().to_string();
            let text = std::fs::read_to_string(p).map_err(|e| InputError::new(&origin, format!("cannot read: {e}")))?;
            parse_components(&origin, &text, p.parent())
        }
    }
}

struct Ctx<'a> {
    origin: &'a str,
    text: &'a str,
}

impl Ctx<'_> {
    fn bad(&self, section: &str, key: &str, value: f64, why: &str) -> InputError {
        let msg = format!("[{section}] `{key}` = {value}: {why}");
        match key_line(self.text, Some(section), key) {
            Some(l) => InputError::at(self.origin, l, msg),
            None => InputError::new(self.origin, msg),
        }
    }
    fn positive(&self, section: &str, key: &str, v: f64) -> Result<f64, InputError> {
        if v.is_finite() && v > 0.0 { Ok(v) } else { Err(self.bad(section, key, v, "must be a finite number > 0")) }
    }
    fn non_negative(&self, section: &str, key: &str, v: f64) -> Result<f64, InputError> {
        if v.is_finite() && v >= 0.0 { Ok(v) } else { Err(self.bad(section, key, v, "must be a finite number ≥ 0")) }
    }
    fn fraction(&self, section: &str, key: &str, v: f64) -> Result<f64, InputError> {
        if v.is_finite() && (0.0..=1.0).contains(&v) {
            Ok(v)
        } else {
            Err(self.bad(section, key, v, "must lie in 0…1"))
        }
    }
    fn three_mass(&self, section: &str, t: &ThreeMassToml) -> Result<ThreeMassData, InputError> {
        let max_inlet = t.max_inlet_temp_c;
        if !(max_inlet.is_finite() && (-40.0..=130.0).contains(&max_inlet)) {
            return Err(self.bad(section, "max_inlet_temp_c", max_inlet, "must lie in -40…130 °C"));
        }
        Ok(ThreeMassData {
            body_capacity: self.positive(section, "body_heat_capacity_kj_per_k", t.body_heat_capacity_kj_per_k)? * 1e3,
            air_volume: self.positive(section, "air_volume_l", t.air_volume_l)? * 1e-3,
            k_heat_fluid: self.fraction(section, "k_heat_fluid", t.k_heat_fluid)?,
            surface: SurfaceConvection {
                area: self.positive(section, "surface_area_m2", t.surface_area_m2)?,
                length: self.positive(section, "surface_length_m", t.surface_length_m)?,
                speed_factor: self.non_negative(section, "air_speed_factor", t.air_speed_factor)?,
            },
            air_flow_area: self.positive(section, "air_flow_area_m2", t.air_flow_area_m2)?,
            natural_air_speed: self.positive(section, "natural_air_speed_m_per_s", t.natural_air_speed_m_per_s)?,
            max_inlet_temp: c_to_k(max_inlet),
        })
    }
    fn hyd(&self, section: &str, h: &HydToml) -> Result<ComponentHydraulics, InputError> {
        let kp1 = self.non_negative(section, "kp1_kpa_per_lpm2", h.kp1_kpa_per_lpm2)?;
        let kp2 = self.non_negative(section, "kp2_kpa_per_lpm", h.kp2_kpa_per_lpm)?;
        if kp1 + kp2 <= 0.0 {
            return Err(self.bad(section, "kp1_kpa_per_lpm2", kp1, "kp1 and kp2 cannot both be zero"));
        }
        let volume = self.positive(section, "volume_l", h.volume_l)? * 1e-3;
        let len = self.positive(section, "flow_length_m", h.flow_length_m)?;
        let area = self.positive(section, "flow_area_mm2", h.flow_area_mm2)? * 1e-6;
        let min_flow = lpm_to_m3s(self.non_negative(section, "min_flow_lpm", h.min_flow_lpm)?);
        let mu_ref = match h.reference_temp_c {
            Some(t) if (-40.0..=130.0).contains(&t) => Some(Coolant.viscosity(c_to_k(t))),
            Some(t) => return Err(self.bad(section, "reference_temp_c", t, "must lie in -40…130 °C")),
            None => None,
        };
        Ok(ComponentHydraulics {
            // kPa/(l/min)² → Pa/(m³/s)²: ×1e3 × 6e4²; kPa/(l/min) → Pa/(m³/s): ×1e3 × 6e4
            resistance: PolyResistance { kp1: kp1 * 1e3 * 3.6e9, kp2: kp2 * 1e3 * 6e4, mu_ref },
            volume,
            inertance: len / area,
            min_flow,
        })
    }
}

/// Parses a component library; map paths are relative to `base`.
pub fn parse_components(origin: &str, text: &str, base: Option<&Path>) -> Result<ComponentLibrary, InputError> {
    let t: LibToml = toml::from_str(text).map_err(|e| toml_error(origin, text, &e))?;
    let cx = Ctx { origin, text };
    let motor = cx.hyd("motor", &t.motor.hyd)?;
    let inverter = cx.hyd("inverter", &t.inverter.hyd)?;
    let radiator = cx.hyd("radiator", &t.radiator.hyd)?;
    let hose = HoseDefaults {
        wall_compliance: cx.non_negative("hose", "wall_compliance_per_mpa", t.hose.wall_compliance_per_mpa)? * 1e-6,
        segment_length: cx.positive("hose", "segment_length_m", t.hose.segment_length_m)?,
        ambient_htc: cx.non_negative("hose", "ambient_htc_w_per_m2k", t.hose.ambient_htc_w_per_m2k)?,
        wall_thickness: cx.non_negative("hose", "wall_thickness_mm", t.hose.wall_thickness_mm)? * 1e-3,
    };
    let mm = |sec: &str, key: &str, v: f64| cx.positive(sec, key, v).map(|x| x * 1e-3);
    let j = &t.motor.jacket;
    let motor_thermal = MotorThermal {
        three_mass: cx.three_mass("motor.thermal", &t.motor.thermal)?,
        jacket: CoilJacket {
            width: mm("motor.jacket", "channel_width_mm", j.channel_width_mm)?,
            height: mm("motor.jacket", "channel_height_mm", j.channel_height_mm)?,
            turns: cx.positive("motor.jacket", "turns", j.turns)?,
            coil_diameter: mm("motor.jacket", "coil_diameter_mm", j.coil_diameter_mm)?,
            rib_thickness: mm("motor.jacket", "rib_thickness_mm", j.rib_thickness_mm)?,
            k_wall: cx.positive("motor.jacket", "wall_conductivity_w_per_mk", j.wall_conductivity_w_per_mk)?,
        },
    };
    let p = &t.inverter.cold_plate;
    let inverter_thermal = InverterThermal {
        three_mass: cx.three_mass("inverter.thermal", &t.inverter.thermal)?,
        plate: ColdPlate {
            channels: cx.positive("inverter.cold_plate", "channels", p.channels)?,
            width: mm("inverter.cold_plate", "channel_width_mm", p.channel_width_mm)?,
            height: mm("inverter.cold_plate", "channel_height_mm", p.channel_height_mm)?,
            length: mm("inverter.cold_plate", "length_mm", p.length_mm)?,
            fin_thickness: mm("inverter.cold_plate", "fin_thickness_mm", p.fin_thickness_mm)?,
            k_plate: cx.positive(
                "inverter.cold_plate",
                "plate_conductivity_w_per_mk",
                p.plate_conductivity_w_per_mk,
            )?,
            series_resistance: cx.non_negative(
                "inverter.cold_plate",
                "series_resistance_k_per_w",
                p.series_resistance_k_per_w,
            )?,
        },
    };
    let c = &t.radiator.core;
    let sec = "radiator.core";
    let core = RadiatorCore {
        width: mm(sec, "width_mm", c.width_mm)?,
        height: mm(sec, "height_mm", c.height_mm)?,
        depth: mm(sec, "depth_mm", c.depth_mm)?,
        tubes: cx.positive(sec, "tubes", c.tubes)?,
        tube_pitch: mm(sec, "tube_pitch_mm", c.tube_pitch_mm)?,
        tube_thickness: mm(sec, "tube_thickness_mm", c.tube_thickness_mm)?,
        tube_wall: mm(sec, "tube_wall_mm", c.tube_wall_mm)?,
        fin_pitch: mm(sec, "fin_pitch_mm", c.fin_pitch_mm)?,
        fin_thickness: mm(sec, "fin_thickness_mm", c.fin_thickness_mm)?,
        louver_pitch: mm(sec, "louver_pitch_mm", c.louver_pitch_mm)?,
        louver_length: mm(sec, "louver_length_mm", c.louver_length_mm)?,
        louver_angle_deg: cx.positive(sec, "louver_angle_deg", c.louver_angle_deg)?,
        k_fin: cx.positive(sec, "fin_conductivity_w_per_mk", c.fin_conductivity_w_per_mk)?,
        ram_air_ratio: cx.non_negative(sec, "ram_air_ratio", c.ram_air_ratio)?,
        natural_face_velocity: cx.positive(sec, "natural_face_velocity_m_per_s", c.natural_face_velocity_m_per_s)?,
        fan_face_velocity: cx.non_negative(sec, "fan_face_velocity_m_per_s", c.fan_face_velocity_m_per_s)?,
    };
    if core.tube_thickness <= 2.0 * core.tube_wall
        || core.tube_pitch <= core.tube_thickness
        || core.fin_pitch <= core.fin_thickness
    {
        return Err(cx.bad(
            sec,
            "tube_thickness_mm",
            c.tube_thickness_mm,
            "core geometry is inconsistent (tube walls, pitches)",
        ));
    }
    if core.tubes * core.tube_pitch > core.height * 1.05 {
        return Err(cx.bad(sec, "tubes", c.tubes, "tubes × tube pitch exceed the core height"));
    }
    let radiator_thermal = RadiatorThermal {
        body_capacity: cx.positive(
            "radiator.thermal",
            "body_heat_capacity_kj_per_k",
            t.radiator.thermal.body_heat_capacity_kj_per_k,
        )? * 1e3,
        core,
    };
    let mut pumps = BTreeMap::new();
    if t.pump.is_empty() {
        return Err(InputError::new(origin, "no [pump.NAME] section: a library needs at least one pump type"));
    }
    for (name, p) in &t.pump {
        let sec = format!("pump.{name}");
        let k1 = cx.positive(&sec, "k1_kpa", p.k1_kpa)? * 1e3;
        let k2 = cx.non_negative(&sec, "k2_kpa_per_lpm", p.k2_kpa_per_lpm)? * 1e3 * 6e4;
        let k3 = cx.non_negative(&sec, "k3_kpa_per_lpm2", p.k3_kpa_per_lpm2)? * 1e3 * 3.6e9;
        let max_power = cx.positive(&sec, "max_power_w", p.max_power_w)?;
        let max_cmd = cx.positive(&sec, "max_cmd", p.max_cmd)?;
        if max_cmd > 1.0 {
            return Err(cx.bad(&sec, "max_cmd", max_cmd, "a PWM duty cannot exceed 1"));
        }
        let volume = cx.positive(&sec, "volume_l", p.volume_l)? * 1e-3;
        let inertance = cx.positive(&sec, "flow_length_m", p.flow_length_m)?
            / (cx.positive(&sec, "flow_area_mm2", p.flow_area_mm2)? * 1e-6);
        // the curve, before the efficiency (the model needs it)
        let q_free = {
            // free delivery at full command: k1 − k2 q − k3 q² = 0
            let (a, b, c) = (k3, k2, -k1);
            if a > 0.0 { (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a) } else { k1 / k2.max(1e-30) }
        };
        let mut model = PumpModel {
            k1,
            k2,
            k3,
            efficiency: Grid2::new(vec![0.0, 1.0], vec![0.0, 1.0], vec![1.0; 4]).expect("grid"),
            eta_floor: 0.02,
            max_power,
            max_cmd,
            check_valve: p.check_valve,
        };
        model.efficiency = match &p.efficiency {
            EffToml::Model(m) => {
                let esec = format!("{sec}.efficiency");
                let em = PumpEfficiencyModel {
                    q_bep: lpm_to_m3s(cx.positive(&esec, "bep_flow_lpm", m.bep_flow_lpm)?),
                    eta_hydraulic_max: cx.positive(&esec, "hydraulic_max", m.hydraulic_max)?,
                    x_width: cx.positive(&esec, "x_width", m.x_width)?,
                    eta_drive_max: cx.positive(&esec, "drive_max", m.drive_max)?,
                    fixed_loss: cx.non_negative(&esec, "fixed_loss_w", m.fixed_loss_w)?,
                    copper_loss: cx.non_negative(&esec, "copper_loss_per_w", m.copper_loss_per_w)?,
                };
                if em.eta_hydraulic_max > 1.0 || em.eta_drive_max > 1.0 {
                    return Err(cx.bad(&esec, "hydraulic_max", em.eta_hydraulic_max, "efficiencies cannot exceed 1"));
                }
                let nq = 61;
                let ndp = 61;
                let qs: Vec<f64> = (0..nq).map(|i| q_free * i as f64 / (nq - 1) as f64).collect();
                let dps: Vec<f64> = (0..ndp).map(|j| k1 * j as f64 / (ndp - 1) as f64).collect();
                let z: Vec<f64> = qs
                    .iter()
                    .flat_map(|&q| dps.iter().map(|&dp| em.eta(&model, q, dp).max(model.eta_floor)).collect::<Vec<_>>())
                    .collect();
                Grid2::with_axis_names(qs, dps, z, "flow", "dp")
                    .map_err(|e| InputError::new(origin, format!("[{esec}] {e}")))?
            }
            EffToml::Map { map } => {
                let p = match base {
                    Some(b) => b.join(map),
                    None => Path::new(map).to_path_buf(),
                };
                load_pump_map(&p)?
            }
        };
        let controller = match &p.controller {
            Some(c) => FlowController {
                kp: cx.non_negative(&format!("{sec}.controller"), "kp", c.kp)?,
                ki: cx.positive(&format!("{sec}.controller"), "ki_per_s", c.ki_per_s)?,
                kaw: cx.non_negative(&format!("{sec}.controller"), "kaw_per_s", c.kaw_per_s)?,
            },
            None => FlowController::default(),
        };
        pumps.insert(name.clone(), PumpType { model, controller, volume, inertance });
    }
    Ok(ComponentLibrary { motor, inverter, radiator, pumps, hose, motor_thermal, inverter_thermal, radiator_thermal })
}

/// Loads a pump efficiency map CSV: `flow_lpm,dp_kpa,efficiency`, a complete rectangular grid.
pub fn load_pump_map(path: &Path) -> Result<Grid2, InputError> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| InputError::new(&origin, format!("cannot read: {e}")))?;
    parse_pump_map(&origin, &text)
}

/// Parses a pump efficiency map CSV.
pub fn parse_pump_map(origin: &str, text: &str) -> Result<Grid2, InputError> {
    let eta_ok = |_, v: f64| (!(v > 0.0 && v <= 1.0)).then(|| "must satisfy 0 < η ≤ 1".to_string());
    let g = crate::grid_csv::read_grid(origin, text, "flow_lpm", "dp_kpa", &["efficiency"], eta_ok)?;
    let z = g.values.into_iter().next().expect("efficiency");
    Grid2::with_axis_names(
        g.x.iter().map(|&q| lpm_to_m3s(q)).collect(),
        g.y.iter().map(|&p| p * 1e3).collect(),
        z,
        "flow_lpm",
        "dp_kpa",
    )
    .map_err(|e| InputError::new(origin, e.to_string()))
}
