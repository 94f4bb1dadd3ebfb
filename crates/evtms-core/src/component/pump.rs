//! `pump`: an electric coolant pump — the command-dependent curve Δp = k1 Cmd² − k2 Cmd Q −
//! k3 Q|Q|, an efficiency map (measured, or from a physical loss model) giving the electric
//! power, limits of command and power, an optional check valve — with the PI flow controller
//! that keeps the minimum flows of the branches it `serves`. Named library entries
//! `[pump.NAME]`, chosen by an element's `model`.

use super::params::{ParamKind, ParamSet, ParamSpec, Unit};
use super::{BuildContext, Component, ComponentType, Entries, FlowSpec, HydraulicElement, ParamError};
use crate::hydraulic::{FlowController, PumpEfficiencyModel, PumpModel};
use crate::interp::Grid2;

/// The type.
pub struct PumpType;

const EFF_MODEL: [&str; 5] = [
    "efficiency.bep_flow_lpm",
    "efficiency.hydraulic_max",
    "efficiency.x_width",
    "efficiency.drive_max",
    "efficiency.fixed_loss_w",
];
const CONTROLLER: [&str; 3] = ["controller.kp", "controller.ki_per_s", "controller.kaw_per_s"];
const EFFICIENCY: ParamKind = ParamKind::Number { unit: Unit::SI, lo: 0.0, lo_open: true, hi: 1.0 };

const LIBRARY: [ParamSpec; 19] = [
    ParamSpec::number("k1_kpa", ParamKind::positive(Unit::KPA), "shut-off pressure at full command"),
    ParamSpec::number("k2_kpa_per_lpm", ParamKind::non_negative(Unit::KPA_PER_LPM), "curve coefficient k2"),
    ParamSpec::number("k3_kpa_per_lpm2", ParamKind::non_negative(Unit::KPA_PER_LPM2), "curve coefficient k3"),
    ParamSpec::number("max_power_w", ParamKind::positive(Unit::SI), "largest electric power"),
    ParamSpec::number_or("max_cmd", EFFICIENCY, 1.0, "largest command (PWM duty)"),
    ParamSpec::flag("check_valve", false, "a check valve blocks reverse flow"),
    ParamSpec::number("volume_l", ParamKind::positive(Unit::LITRE), "coolant volume"),
    ParamSpec::number("flow_length_m", ParamKind::positive(Unit::SI), "flow path length (inertance)"),
    ParamSpec::number("flow_area_mm2", ParamKind::positive(Unit::MM2), "flow area (inertance)"),
    ParamSpec::optional(
        "efficiency.map",
        ParamKind::Map { x: ("flow_lpm", Unit::LPM), y: ("dp_kpa", Unit::KPA), z: "efficiency", z_lo: 0.0, z_hi: 1.0 },
        "measured efficiency map, CSV flow_lpm,dp_kpa,efficiency (instead of the loss model)",
    ),
    ParamSpec::optional(
        "efficiency.bep_flow_lpm",
        ParamKind::positive(Unit::LPM),
        "best-efficiency flow at full command",
    ),
    ParamSpec::optional("efficiency.hydraulic_max", EFFICIENCY, "peak hydraulic efficiency of the impeller"),
    ParamSpec::optional(
        "efficiency.x_width",
        ParamKind::positive(Unit::SI),
        "width of the η_h parabola in Q/(Cmd Q_bep)",
    ),
    ParamSpec::optional("efficiency.drive_max", EFFICIENCY, "peak efficiency of BLDC motor and driver"),
    ParamSpec::optional("efficiency.fixed_loss_w", ParamKind::non_negative(Unit::SI), "electronics loss"),
    ParamSpec::number_or(
        "efficiency.copper_loss_per_w",
        ParamKind::non_negative(Unit::SI),
        0.0,
        "copper loss P_cu = c (P_shaft / Cmd)²",
    ),
    ParamSpec::optional("controller.kp", ParamKind::non_negative(Unit::SI), "proportional gain"),
    ParamSpec::optional("controller.ki_per_s", ParamKind::positive(Unit::SI), "integral gain"),
    ParamSpec::optional("controller.kaw_per_s", ParamKind::non_negative(Unit::SI), "anti-windup gain"),
];

const ELEMENT: [ParamSpec; 1] =
    [ParamSpec::required("serves", ParamKind::Names, "branches whose minimum flow this pump guarantees")];

impl ComponentType for PumpType {
    fn name(&self) -> &'static str {
        "pump"
    }
    fn summary(&self) -> &'static str {
        "electric coolant pump: command-dependent curve, efficiency map, power limit, PI flow control"
    }
    fn entries(&self) -> Entries {
        Entries::Named
    }
    fn library_params(&self) -> &'static [ParamSpec] {
        &LIBRARY
    }
    fn element_params(&self) -> &'static [ParamSpec] {
        &ELEMENT
    }
    fn check_entry(&self, p: &ParamSet) -> Result<(), ParamError> {
        let model_keys = EFF_MODEL.iter().filter(|k| p.has(k)).count();
        match (p.has("efficiency.map"), model_keys) {
            (true, 0) => {}
            (true, _) => {
                return Err(ParamError::new("efficiency.map", "give either a map or the loss model, not both"));
            }
            (false, n) if n == EFF_MODEL.len() => {}
            (false, _) => {
                let missing = EFF_MODEL.iter().find(|k| !p.has(k)).copied().unwrap_or("efficiency");
                return Err(ParamError::new(missing, "is required (or give efficiency.map)"));
            }
        }
        let ctl = CONTROLLER.iter().filter(|k| p.has(k)).count();
        if ctl != 0 && ctl != CONTROLLER.len() {
            let missing = CONTROLLER.iter().find(|k| !p.has(k)).copied().unwrap_or("controller");
            return Err(ParamError::new(missing, "is required with the other controller gains"));
        }
        Ok(())
    }
    fn build(&self, p: &ParamSet, el: &ParamSet, ctx: &BuildContext) -> Result<Box<dyn Component>, ParamError> {
        let (k1, k2, k3) = (p.num("k1_kpa")?, p.num("k2_kpa_per_lpm")?, p.num("k3_kpa_per_lpm2")?);
        // free delivery at full command: k1 − k2 q − k3 q² = 0
        let q_free = {
            let (a, b, c) = (k3, k2, -k1);
            if a > 0.0 { (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a) } else { k1 / k2.max(1e-30) }
        };
        let placeholder = Grid2::new(vec![0.0, 1.0], vec![0.0, 1.0], vec![1.0; 4])
            .map_err(|e| ParamError::new("efficiency", e.to_string()))?;
        let mut model = PumpModel {
            k1,
            k2,
            k3,
            efficiency: placeholder,
            eta_floor: 0.02,
            max_power: p.num("max_power_w")?,
            max_cmd: p.num("max_cmd")?,
            check_valve: p.flag("check_valve")?,
        };
        model.efficiency = match p.map("efficiency.map") {
            Some(g) => g.clone(),
            None => {
                let em = PumpEfficiencyModel {
                    q_bep: p.num("efficiency.bep_flow_lpm")?,
                    eta_hydraulic_max: p.num("efficiency.hydraulic_max")?,
                    x_width: p.num("efficiency.x_width")?,
                    eta_drive_max: p.num("efficiency.drive_max")?,
                    fixed_loss: p.num("efficiency.fixed_loss_w")?,
                    copper_loss: p.num("efficiency.copper_loss_per_w")?,
                };
                let (nq, ndp) = (61, 61);
                let qs: Vec<f64> = (0..nq).map(|i| q_free * i as f64 / (nq - 1) as f64).collect();
                let dps: Vec<f64> = (0..ndp).map(|j| k1 * j as f64 / (ndp - 1) as f64).collect();
                let z: Vec<f64> = qs
                    .iter()
                    .flat_map(|&q| dps.iter().map(|&dp| em.eta(&model, q, dp).max(model.eta_floor)).collect::<Vec<_>>())
                    .collect();
                Grid2::with_axis_names(qs, dps, z, "flow", "dp")
                    .map_err(|e| ParamError::new("efficiency", e.to_string()))?
            }
        };
        let controller = match p.num_opt("controller.kp") {
            Some(kp) => FlowController { kp, ki: p.num("controller.ki_per_s")?, kaw: p.num("controller.kaw_per_s")? },
            None => FlowController::default(),
        };
        let names = el.names("serves").ok_or_else(|| ParamError::new("serves", "is required"))?;
        if names.is_empty() {
            return Err(ParamError::new("serves", "lists no branch"));
        }
        let mut serves = Vec::with_capacity(names.len());
        for n in names {
            serves
                .push(ctx.branch(n).ok_or_else(|| ParamError::new("serves", format!("branch `{n}` does not exist")))?);
        }
        Ok(Box::new(Pump {
            model,
            controller,
            serves,
            serve_names: names.to_vec(),
            entry: ctx.entry.unwrap_or("?").to_string(),
            volume: p.num("volume_l")?,
            inertance: p.num("flow_length_m")? / p.num("flow_area_mm2")?,
        }))
    }
}

/// A pump element.
#[derive(Debug, Clone)]
pub struct Pump {
    model: PumpModel,
    controller: FlowController,
    serves: Vec<usize>,
    serve_names: Vec<String>,
    entry: String,
    volume: f64,
    inertance: f64,
}

impl Component for Pump {
    fn type_name(&self) -> &'static str {
        "pump"
    }
    fn flow(&self, kf: f64) -> FlowSpec {
        FlowSpec {
            element: HydraulicElement::Pump {
                model: Box::new(self.model.clone()),
                controller: self.controller,
                serves: self.serves.clone(),
            },
            volume: self.volume,
            inertance: self.inertance,
            compliance: self.volume / kf,
        }
    }
    fn pump_serves(&self) -> Option<&[usize]> {
        Some(&self.serves)
    }
    fn label(&self) -> String {
        format!("pump {} → {}", self.entry, self.serve_names.join(", "))
    }
    fn colors(&self) -> (&'static str, &'static str) {
        ("#d5f5d5", "#2ca02c")
    }
    fn clone_box(&self) -> Box<dyn Component> {
        Box::new(self.clone())
    }
}
