//! `pipe`: a hose or pipe from its geometry — Darcy–Weisbach friction and minor losses, an
//! inertance ρL/A, a compliant wall — split into coolant cells no longer than the library's
//! segment length (transport delay), optionally losing heat to ambient. Library section
//! `[hose]` holds the defaults every hose shares.

use super::params::{ParamKind, ParamSet, ParamSpec, Unit};
use super::{BuildContext, CellSpec, Component, ComponentType, Entries, FlowSpec, HydraulicElement, ParamError};
use crate::hydraulic::{Pipe, PipeLoss};
use std::f64::consts::PI;

/// Most coolant cells one hose may be split into (bounds the model's size) \[-\].
pub const MAX_CELLS_PER_HOSE: usize = 200;

/// Smallest inner diameter of a hose \[m\].
pub const MIN_DIAMETER: f64 = 2e-3;

/// The type.
pub struct HoseType;

const LIBRARY: [ParamSpec; 4] = [
    ParamSpec::number(
        "wall_compliance_per_mpa",
        ParamKind::non_negative(Unit::PER_MPA),
        "(1/V) dV/dp of the hose wall",
    ),
    ParamSpec::number(
        "segment_length_m",
        ParamKind::Number { unit: Unit::SI, lo: 0.01, lo_open: false, hi: 100.0 },
        "longest thermal cell: longer hoses are split (transport delay)",
    ),
    ParamSpec::number(
        "ambient_htc_w_per_m2k",
        ParamKind::non_negative(Unit::SI),
        "heat-transfer coefficient from the hose's outer surface to ambient (0: none)",
    ),
    ParamSpec::number("wall_thickness_mm", ParamKind::non_negative(Unit::MM), "wall thickness"),
];

const ELEMENT: [ParamSpec; 4] = [
    ParamSpec::number("length_m", ParamKind::Number { unit: Unit::SI, lo: 0.0, lo_open: true, hi: 1000.0 }, "length"),
    ParamSpec::number(
        "diameter_mm",
        ParamKind::Number { unit: Unit::MM, lo: 0.0, lo_open: true, hi: 500.0 },
        "inner diameter",
    ),
    ParamSpec::number_or(
        "minor_loss",
        ParamKind::Number { unit: Unit::SI, lo: 0.0, lo_open: false, hi: 1e4 },
        0.0,
        "sum of minor-loss coefficients ΣK (bends, tees, couplings)",
    ),
    ParamSpec::optional(
        "wall_compliance_per_mpa",
        ParamKind::non_negative(Unit::PER_MPA),
        "wall compliance of this hose (absent: the library's)",
    ),
];

impl ComponentType for HoseType {
    fn name(&self) -> &'static str {
        "pipe"
    }
    fn section(&self) -> &'static str {
        "hose"
    }
    fn summary(&self) -> &'static str {
        "hose or pipe from its geometry: friction, minor losses, inertance, compliant wall, transport delay"
    }
    fn entries(&self) -> Entries {
        Entries::Single
    }
    fn library_params(&self) -> &'static [ParamSpec] {
        &LIBRARY
    }
    fn element_params(&self) -> &'static [ParamSpec] {
        &ELEMENT
    }
    fn build(&self, lib: &ParamSet, el: &ParamSet, _: &BuildContext) -> Result<Box<dyn Component>, ParamError> {
        let pipe = Pipe {
            length: el.num("length_m")?,
            diameter: el.num("diameter_mm")?,
            minor_loss: el.num("minor_loss")?,
            wall_compliance: match el.num_opt("wall_compliance_per_mpa") {
                Some(w) => w,
                None => lib.num("wall_compliance_per_mpa")?,
            },
        };
        if pipe.diameter < MIN_DIAMETER {
            return Err(ParamError::new(
                "diameter_mm",
                format!(
                    "= {} must be ≥ {} (thinner passages are outside the friction and heat-transfer correlations)",
                    pipe.diameter * 1e3,
                    MIN_DIAMETER * 1e3
                ),
            ));
        }
        let segment = lib.num("segment_length_m")?;
        let n = (pipe.length / segment).ceil().max(1.0);
        if n > MAX_CELLS_PER_HOSE as f64 {
            return Err(ParamError::new(
                "length_m",
                format!(
                    "= {}: {n} thermal cells of at most [hose] segment_length_m = {segment} m; a hose may have at most \
                     {MAX_CELLS_PER_HOSE} (raise segment_length_m)",
                    pipe.length
                ),
            ));
        }
        Ok(Box::new(Hose {
            pipe,
            cells: n as usize,
            ambient_htc: lib.num("ambient_htc_w_per_m2k")?,
            wall_thickness: lib.num("wall_thickness_mm")?,
        }))
    }
}

/// A hose element.
#[derive(Debug, Clone)]
pub struct Hose {
    /// geometry
    pub pipe: Pipe,
    cells: usize,
    ambient_htc: f64,
    wall_thickness: f64,
}

impl Component for Hose {
    fn type_name(&self) -> &'static str {
        "pipe"
    }
    fn flow(&self, kf: f64) -> FlowSpec {
        let p = &self.pipe;
        FlowSpec {
            element: HydraulicElement::Pipe(PipeLoss::new(p)),
            volume: p.volume(),
            inertance: p.inertance(),
            compliance: p.volume() * (p.wall_compliance + 1.0 / kf),
        }
    }
    fn cells(&self) -> Vec<CellSpec> {
        let p = &self.pipe;
        let n = self.cells as f64;
        let outer = PI * (p.diameter + 2.0 * self.wall_thickness) * p.length;
        vec![CellSpec { divisor: n, ua_ambient: self.ambient_htc * outer / n }; self.cells]
    }
    fn label(&self) -> String {
        format!("{:.2} m Ø{:.0}", self.pipe.length, self.pipe.diameter * 1e3)
    }
    fn clone_box(&self) -> Box<dyn Component> {
        Box::new(self.clone())
    }
}
