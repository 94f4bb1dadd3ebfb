//! `cold_plate`: a body on a coolant cold plate — a battery pack, a charger, a DC/DC
//! converter. Two masses: the coolant in the plate's mini-channels (pressure drop and
//! conductance from the channel geometry, or a measured curve) and the body, which may lose heat to ambient through
//! a constant conductance. Its heat is a constant, a model input (a column of an input table,
//! an FMU or real-time input), or a battery's Joule heat R_internal (P_battery / U_nominal)²
//! while a drive model runs. Named library entries `[cold_plate.NAME]`.
//!
//! ```text
//!   m_f c_f dT_f/dt = ṁ c_f (T_in − T_f) − UA_fb (T̄_f − T_b)
//!   C_b     dT_b/dt = UA_fb (T̄_f − T_b) + P − UA_amb (T_b − T_amb)
//! ```
//!
//! T_f is the coolant's outlet, T̄_f its mean along the plate
//! ([`super::ThermalView::channel_mean`]).

use super::inverter::{plate_ducts, plate_params, read_plate};
use super::params::{ParamKind, ParamSet, ParamSpec, Unit};
use super::registry::{TableCache, cached};
use super::three_mass::{FITTED_PARAMS, Fitted, FittedElement, port_params};
use super::{
    BuildContext, Component, ComponentType, Entries, HeatSource, Local, LocalPattern, ParamError, Part, PartFlows,
    PartObservation, ThermalPart, ThermalView,
};
use crate::thermal::models::ColdPlate;
use crate::thermal::tables::CoolantUa;
use crate::units::k_to_c;
use std::sync::{Arc, LazyLock};

/// The type.
pub struct ColdPlateType;

static LIBRARY: LazyLock<Vec<ParamSpec>> = LazyLock::new(|| {
    let own = [
        ParamSpec::optional("group", ParamKind::Name, "group it is reported in (default `cold_plate`)"),
        ParamSpec::number(
            "body_heat_capacity_kj_per_k",
            ParamKind::positive(Unit::KJ_PER_K),
            "heat capacity of the body",
        ),
        ParamSpec::number_or(
            "ua_ambient_w_per_k",
            ParamKind::non_negative(Unit::SI),
            0.0,
            "conductance from the body to ambient (0: insulated)",
        ),
        ParamSpec::optional(
            "max_inlet_temp_c",
            ParamKind::between(Unit::CELSIUS, -40.0, 130.0),
            "largest coolant inlet temperature (reported as a margin; absent: none)",
        ),
        ParamSpec::required("heat", ParamKind::Choice(&["constant", "input", "battery"]), "where the heat comes from"),
        ParamSpec::optional("heat_w", ParamKind::non_negative(Unit::SI), "heat power, with heat = \"constant\""),
        ParamSpec::optional(
            "internal_resistance_ohm",
            ParamKind::positive(Unit::SI),
            "battery internal resistance, with heat = \"battery\"",
        ),
        ParamSpec::optional(
            "nominal_voltage_v",
            ParamKind::positive(Unit::SI),
            "battery nominal voltage, with heat = \"battery\"",
        ),
    ];
    let resistance = [ParamSpec::number(
        "plate.series_resistance_k_per_w",
        ParamKind::non_negative(Unit::SI),
        "body-to-plate resistance (interface, spreading)",
    )];
    [&FITTED_PARAMS[..], &own[..], &plate_params!("plate.")[..], &resistance[..], &port_params!("plate.")[..]].concat()
});

fn heat_source(p: &ParamSet) -> Result<HeatSource, ParamError> {
    let need =
        |k: &str, what: &str| p.num(k).map_err(|_| ParamError::new(k, format!("is required with heat = \"{what}\"")));
    Ok(match p.text("heat") {
        Some("constant") => HeatSource::Constant(need("heat_w", "constant")?),
        Some("battery") => HeatSource::Battery {
            resistance: need("internal_resistance_ohm", "battery")?,
            voltage: need("nominal_voltage_v", "battery")?,
        },
        Some("input") => HeatSource::Input,
        other => {
            return Err(ParamError::new(
                "heat",
                format!("`{}` is not one of constant, input, battery", other.unwrap_or("")),
            ));
        }
    })
}

impl ComponentType for ColdPlateType {
    fn name(&self) -> &'static str {
        "cold_plate"
    }
    fn summary(&self) -> &'static str {
        "a body (battery, charger) on a coolant cold plate: constant, input or battery Joule heat"
    }
    fn entries(&self) -> Entries {
        Entries::Named
    }
    fn library_params(&self) -> &'static [ParamSpec] {
        &LIBRARY
    }
    fn element_params(&self) -> &'static [ParamSpec] {
        &[]
    }
    fn check_entry(&self, p: &ParamSet) -> Result<(), ParamError> {
        Fitted::check(p)?;
        heat_source(p).map(|_| ())
    }
    fn build(&self, p: &ParamSet, _: &ParamSet, ctx: &BuildContext) -> Result<Box<dyn Component>, ParamError> {
        Ok(Box::new(FittedElement {
            type_name: "cold_plate",
            fitted: Fitted::read(p, || plate_ducts(p, "plate."))?,
            label: format!("cold plate {}", ctx.entry.unwrap_or("?")),
            colors: ("#fff3b0", "#b08800"),
            part: ColdPlatePart {
                plate: read_plate(p, "plate.")?,
                group: p.text("group").unwrap_or("cold_plate").to_string(),
                body_capacity: p.num("body_heat_capacity_kj_per_k")?,
                ua_ambient: p.num("ua_ambient_w_per_k")?,
                max_inlet_temp: p.num_opt("max_inlet_temp_c").unwrap_or(f64::INFINITY),
                heat: heat_source(p)?,
                table: None,
            },
        }))
    }
}

/// Coolant and body of a cold plate.
#[derive(Debug, Clone)]
pub struct ColdPlatePart {
    plate: ColdPlate,
    group: String,
    body_capacity: f64,
    ua_ambient: f64,
    max_inlet_temp: f64,
    heat: HeatSource,
    table: Option<Arc<CoolantUa>>,
}

static TABLES: TableCache<ColdPlate, CoolantUa> = TableCache::new();

impl ColdPlatePart {
    #[inline]
    fn ua(&self, v: &ThermalView) -> f64 {
        let t = self.table.as_deref().expect("tables are sampled when the model is built");
        t.eval(v.coolant, v.viscosity.eval(v.fluid), v.flow, v.fluid)
    }
}

impl ThermalPart for ColdPlatePart {
    fn states(&self) -> &'static [&'static str] {
        &["body"]
    }
    fn heat_source(&self) -> HeatSource {
        self.heat
    }
    fn group(&self) -> (u8, &str) {
        (3, &self.group)
    }
    #[inline]
    fn max_inlet_temp(&self) -> f64 {
        self.max_inlet_temp
    }
    fn set_max_inlet_temp(&mut self, t: f64) {
        self.max_inlet_temp = t;
    }
    fn prepare(&mut self, _ambient: f64) {
        let pl = self.plate;
        self.table = Some(cached(&TABLES, pl, || CoolantUa::plate(&pl)));
    }
    fn pattern(&self, p: &mut LocalPattern) {
        let (f, b) = (Local::Fluid, Local::Own(0));
        p.add(f, b);
        p.add(b, f);
        p.add(f, Local::Flow);
        p.add(b, Local::Flow);
        p.add(f, Local::Inputs);
        p.add(b, Local::Inputs);
        p.add(f, Local::Inlet);
        p.add(b, Local::Inlet);
        p.air_out.push(b);
    }
    #[inline(always)]
    fn rhs(&self, v: &ThermalView, heat: f64, dx: &mut [f64]) -> PartFlows {
        let tb = v.own[0];
        let ua = self.ua(v);
        let q_fb = ua * (v.channel_mean(ua, 1) - tb);
        let q_amb = self.ua_ambient * (tb - v.inputs.ambient);
        dx[0] = (q_fb + heat - q_amb) / self.body_capacity;
        PartFlows { fluid: -q_fb, air_out: q_amb }
    }
    fn heat_rate(&self, dp: f64, ft: &mut [f64]) -> f64 {
        ft[0] = dp / self.body_capacity;
        0.0
    }
    fn stored_heat(&self, own: &[f64], own0: &[f64], e: &mut f64) {
        *e += self.body_capacity * (own[0] - own0[0]);
    }
    #[inline]
    fn outputs(&self) -> &'static [(&'static str, &'static str)] {
        &[("inlet_c", "degC"), ("fluid_c", "degC"), ("body_c", "degC"), ("ua_fluid_body_w_per_k", "W/K")]
    }
    #[inline(always)]
    fn observe(&self, v: &ThermalView, out: &mut [f64]) -> PartObservation {
        let tb = v.own[0];
        out[0] = k_to_c(v.inlet);
        out[1] = k_to_c(v.fluid);
        out[2] = k_to_c(tb);
        out[3] = self.ua(v);
        PartObservation { body: tb, inlet: v.inlet, air_out: self.ua_ambient * (tb - v.inputs.ambient) }
    }
    fn conductances(&self, v: &ThermalView) -> (f64, f64) {
        (self.ua(v), self.ua_ambient)
    }
    fn clone_box(&self) -> Box<dyn ThermalPart> {
        Box::new(self.clone())
    }
    fn to_part(&self) -> Part {
        Part::ColdPlate(self.clone())
    }
}
