//! `radiator`: the tube-fin cross-flow radiator — pressure drop of tubes and tanks (from the
//! core geometry, or a measured curve),
//! coolant-side conductance of the flat tubes and air-side conductance of the louvered fins
//! from the core geometry, and the paper's three masses; its air stream is the heat the
//! circuit rejects.

use super::ThermalView;
use super::params::{ParamKind, ParamSet, ParamSpec, Unit};
use super::registry::{TableCache, cached};
use super::three_mass::{
    Exchange, FITTED_PARAMS, Fitted, FittedElement, Located, MAX_CELLS, ThreeMassPart, port_params, read_ports,
};
use super::{BuildContext, Component, ComponentType, Entries, HeatSource, ParamError, Part};
use crate::hydraulic::Ducts;
use crate::interp::Grid2;
use crate::thermal::models::{RadiatorCore, RadiatorGeometry};
use crate::thermal::tables::{CoolantUa, radiator_air_table};
use crate::thermal::three_mass::AirStream;
use std::sync::{Arc, LazyLock};

/// The type.
pub struct RadiatorType;

static LIBRARY: LazyLock<Vec<ParamSpec>> = LazyLock::new(|| {
    // geometry of automotive cores: outside these the fin and tube correlations do not apply
    let mm = |k, lo, hi, d| ParamSpec::number(k, ParamKind::between(Unit::MM, lo, hi), d);
    let own = [
        ParamSpec::number(
            "thermal.body_heat_capacity_kj_per_k",
            ParamKind::positive(Unit::KJ_PER_K),
            "heat capacity of tubes, fins and tanks",
        ),
        ParamSpec::number_or(
            "thermal.cells",
            ParamKind::between(Unit::SI, 1.0, MAX_CELLS as f64),
            1.0,
            "cells along the coolant path (tube length), each a coolant and a body cell with its share of the face (1: one perfectly mixed cell, the paper's)",
        ),
        mm("core.width_mm", 50.0, 3000.0, "core width (tube length)"),
        mm("core.height_mm", 50.0, 3000.0, "core height"),
        mm("core.depth_mm", 5.0, 500.0, "core depth (air flow length)"),
        ParamSpec::number("core.tubes", ParamKind::between(Unit::SI, 1.0, 1000.0), "flat tubes"),
        mm("core.tube_pitch_mm", 1.0, 100.0, "tube pitch"),
        mm("core.tube_thickness_mm", 0.5, 50.0, "outer tube thickness"),
        mm("core.tube_wall_mm", 0.05, 5.0, "tube wall"),
        mm("core.fin_pitch_mm", 0.3, 20.0, "fin pitch"),
        mm("core.fin_thickness_mm", 0.01, 2.0, "fin thickness"),
        mm("core.louver_pitch_mm", 0.2, 20.0, "louver pitch"),
        mm("core.louver_length_mm", 0.5, 100.0, "louver length"),
        ParamSpec::number("core.louver_angle_deg", ParamKind::between(Unit::SI, 5.0, 60.0), "louver angle"),
        ParamSpec::number(
            "core.fin_conductivity_w_per_mk",
            ParamKind::between(Unit::SI, 1.0, 1000.0),
            "fin conductivity",
        ),
        ParamSpec::number("core.ram_air_ratio", ParamKind::non_negative(Unit::SI), "face velocity over vehicle speed"),
        ParamSpec::number(
            "core.natural_face_velocity_m_per_s",
            ParamKind::positive(Unit::SI),
            "face velocity at standstill, fan off",
        ),
        ParamSpec::number(
            "core.fan_face_velocity_m_per_s",
            ParamKind::non_negative(Unit::SI),
            "face velocity the fan adds at full command",
        ),
    ];
    [&FITTED_PARAMS[..], &own[..], &port_params!("core.")[..]].concat()
});

fn read_core(p: &ParamSet) -> Result<RadiatorCore, ParamError> {
    let n = |k: &str| p.num(&format!("core.{k}"));
    Ok(RadiatorCore {
        width: n("width_mm")?,
        height: n("height_mm")?,
        depth: n("depth_mm")?,
        tubes: n("tubes")?,
        tube_pitch: n("tube_pitch_mm")?,
        tube_thickness: n("tube_thickness_mm")?,
        tube_wall: n("tube_wall_mm")?,
        fin_pitch: n("fin_pitch_mm")?,
        fin_thickness: n("fin_thickness_mm")?,
        louver_pitch: n("louver_pitch_mm")?,
        louver_length: n("louver_length_mm")?,
        louver_angle_deg: n("louver_angle_deg")?,
        k_fin: n("fin_conductivity_w_per_mk")?,
        ram_air_ratio: n("ram_air_ratio")?,
        natural_face_velocity: n("natural_face_velocity_m_per_s")?,
        fan_face_velocity: n("fan_face_velocity_m_per_s")?,
    })
}

/// `thermal.cells`: a whole number in 1…[`MAX_CELLS`] (the range is checked with the key).
fn read_cells(p: &ParamSet) -> Result<usize, ParamError> {
    let n = p.num("thermal.cells")?;
    if n.fract() != 0.0 {
        return Err(ParamError::new("thermal.cells", format!("= {n} is not a whole number of cells")));
    }
    Ok(n as usize)
}

impl ComponentType for RadiatorType {
    fn name(&self) -> &'static str {
        "radiator"
    }
    fn summary(&self) -> &'static str {
        "tube-fin cross-flow radiator: flat tubes, louvered fins, three masses; rejects heat to its air stream"
    }
    fn entries(&self) -> Entries {
        Entries::Single
    }
    fn library_params(&self) -> &'static [ParamSpec] {
        &LIBRARY
    }
    fn element_params(&self) -> &'static [ParamSpec] {
        &[]
    }
    fn check_entry(&self, p: &ParamSet) -> Result<(), ParamError> {
        Fitted::check(p)?;
        let core = read_core(p)?;
        read_cells(p)?;
        let bad = |key: &str, why: &str| {
            let k = format!("core.{key}");
            ParamError::new(&k, format!("= {} {why}", p.file_value(&k).unwrap_or(f64::NAN)))
        };
        if core.tube_thickness <= 2.0 * core.tube_wall
            || core.tube_pitch <= core.tube_thickness
            || core.fin_pitch <= core.fin_thickness
        {
            return Err(bad("tube_thickness_mm", "makes an inconsistent core (tube walls, pitches)"));
        }
        if core.tubes * core.tube_pitch > core.height * 1.05 {
            return Err(bad("tubes", "is too many: tubes × tube pitch exceed the core height"));
        }
        Ok(())
    }
    fn build(&self, p: &ParamSet, _: &ParamSet, _: &BuildContext) -> Result<Box<dyn Component>, ParamError> {
        let core = read_core(p)?;
        let geom = core.geometry();
        Ok(Box::new(FittedElement {
            type_name: "radiator",
            fitted: Fitted::read(p, || {
                let (port_diameter, port_loss, channel_loss) = read_ports(p, "core.")?;
                let (ch_h, ch_w) = core.channel();
                Ok(Ducts {
                    channels: core.tubes,
                    width: ch_w,
                    height: ch_h,
                    length: core.width,
                    coil_diameter: 0.0,
                    channel_loss,
                    port_diameter,
                    port_loss,
                })
            })?,
            label: "radiator".into(),
            colors: ("#cfe6ff", "#1f77b4"),
            part: ThreeMassPart {
                exchange: CoreExchange { core, geom, tables: None },
                k_heat_fluid: 0.0,
                body_capacity: p.num("thermal.body_heat_capacity_kj_per_k")?,
                air_volume: geom.air_volume,
                max_inlet_temp: f64::INFINITY,
                heat: HeatSource::None,
                group: (2, "radiator"),
                station: None,
                rejects_heat: true,
                cells: read_cells(p)?,
            },
        }))
    }
}

/// Tube and fin conductances of the core, and its air stream.
#[derive(Debug, Clone)]
pub struct CoreExchange {
    core: RadiatorCore,
    geom: RadiatorGeometry,
    tables: Option<Arc<(CoolantUa, Grid2)>>,
}

static TABLES: TableCache<RadiatorCore, (CoolantUa, Grid2)> = TableCache::new();

impl Exchange for CoreExchange {
    const BODY_ALONG_PATH: bool = true;
    fn prepare(&mut self, _ambient: f64) {
        let (core, geom) = (self.core, self.geom);
        self.tables =
            Some(cached(&TABLES, core, || (CoolantUa::radiator(&core, &geom), radiator_air_table(&core, &geom))));
    }
    #[inline(always)]
    fn exchange(&self, v: &ThermalView, t_air: f64) -> (f64, f64, f64) {
        self.exchange_at(v, self.locate(v), t_air)
    }
    #[inline(always)]
    fn air_side(&self, v: &ThermalView, t_air: f64) -> (f64, f64) {
        self.air_side_at(v, self.locate(v), t_air)
    }
    /// The face velocity on the air table's axis: the same in every cell.
    #[inline(always)]
    fn locate(&self, v: &ThermalView) -> Located {
        let t = self.tables.as_deref().expect("tables are sampled when the model is built");
        let u = v.inputs;
        let v_face = self.core.face_velocity(u.vehicle_speed, u.fan);
        Located { value: v_face, at: t.1.x_axis().position(v_face) }
    }
    #[inline(always)]
    fn exchange_at(&self, v: &ThermalView, at: Located, t_air: f64) -> (f64, f64, f64) {
        let t = self.tables.as_deref().expect("tables are sampled when the model is built");
        let mu = v.viscosity.eval(v.fluid);
        let (ua_air, air_flow) = self.air_side_at(v, at, t_air);
        (t.0.eval(v.coolant, mu, v.flow, v.fluid), ua_air, air_flow)
    }
    #[inline(always)]
    fn air_side_at(&self, v: &ThermalView, at: Located, t_air: f64) -> (f64, f64) {
        let t = self.tables.as_deref().expect("tables are sampled when the model is built");
        // the air enters at ambient
        (t.1.eval_at(at.at, t_air), v.air_density * at.value * self.geom.a_face)
    }
    // the air crosses the core once, over fins at the core's temperature
    const AIR_STREAM: AirStream = AirStream::Crossing;
    fn to_part(part: &ThreeMassPart<Self>) -> Part {
        Part::Radiator(part.clone())
    }
}
