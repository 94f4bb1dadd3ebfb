//! What the paper's three-mass components (motor, inverter, radiator) share: the hydraulic
//! curve of their ducts (measured, or from their geometry), the three-mass equations ([`ThreeMassPart`]) and their
//! parameters. Each type supplies only its conductances ([`Exchange`]).

use super::params::{ParamKind, ParamSet, ParamSpec, Unit};
use super::{
    Component, FlowSpec, HeatSource, HydraulicElement, Local, LocalPattern, ParamError, Part, PartFlows,
    PartObservation, ThermalPart, ThermalView,
};
use crate::fluid::Coolant;
use crate::hydraulic::{DuctLoss, Ducts, PolyResistance};
use crate::interp::AxisPos;
use crate::thermal::models::SurfaceConvection;
use crate::thermal::tables::SpeedPos;
use crate::thermal::three_mass::{AirStream, ThreeMass, ThreeMassFlows};
use crate::units::k_to_c;

/// Parameters of a component's hydraulic curve: a measured Δp = kp1 Q|Q| + kp2 Q when both
/// coefficients are given, otherwise derived from the channel geometry of the component
/// ([`Ducts`], `docs/components.md`); volume and inertance of the ducts.
pub const FITTED_PARAMS: [ParamSpec; 7] = [
    ParamSpec::optional(
        "kp1_kpa_per_lpm2",
        ParamKind::non_negative(Unit::KPA_PER_LPM2),
        "measured curve: quadratic coefficient of the pressure drop, Q in l/min (with kp2; absent: from geometry)",
    ),
    ParamSpec::optional(
        "kp2_kpa_per_lpm",
        ParamKind::non_negative(Unit::KPA_PER_LPM),
        "measured curve: linear (viscous) coefficient of the pressure drop, Q in l/min (with kp1)",
    ),
    ParamSpec::optional(
        "reference_temp_c",
        ParamKind::between(Unit::CELSIUS, -40.0, 130.0),
        "temperature of a measured curve: kp2 scales with μ(T)/μ(T_ref) (absent: no scaling)",
    ),
    ParamSpec::number("volume_l", ParamKind::positive(Unit::LITRE), "coolant volume of the ducts"),
    ParamSpec::number("flow_length_m", ParamKind::positive(Unit::SI), "length of the flow path (inertance)"),
    ParamSpec::number("flow_area_mm2", ParamKind::positive(Unit::MM2), "flow area (inertance)"),
    ParamSpec::number_or(
        "min_flow_lpm",
        ParamKind::non_negative(Unit::LPM),
        0.0,
        "minimum coolant flow the manufacturer requires (0: none)",
    ),
];

/// Port and minor-loss parameters of a component's channels, under a geometry `prefix`
/// (`jacket.`, `cold_plate.`, `plate.`, `core.`): needed when the curve is derived.
macro_rules! port_params {
    ($p:literal) => {
        [
            $crate::component::params::ParamSpec::optional(
                concat!($p, "port_diameter_mm"),
                $crate::component::params::ParamKind::between($crate::component::params::Unit::MM, 1.0, 200.0),
                "inner diameter of the inlet and outlet ports (pressure drop from geometry)",
            ),
            $crate::component::params::ParamSpec::optional(
                concat!($p, "port_loss_coefficient"),
                $crate::component::params::ParamKind::between($crate::component::params::Unit::SI, 0.0, 100.0),
                "ΣK of ports, manifolds and tanks on the port velocity (pressure drop from geometry)",
            ),
            $crate::component::params::ParamSpec::optional(
                concat!($p, "channel_loss_coefficient"),
                $crate::component::params::ParamKind::between($crate::component::params::Unit::SI, 0.0, 100.0),
                "ΣK of the channel entries and exits on the channel velocity (pressure drop from geometry)",
            ),
        ]
    };
}
pub(crate) use port_params;

/// The ports of a derived curve under `prefix`: (port diameter \[m\], port ΣK, channel ΣK).
pub fn read_ports(p: &ParamSet, prefix: &str) -> Result<(f64, f64, f64), ParamError> {
    let need = |k: &str| {
        let key = format!("{prefix}{k}");
        p.num(&key).map_err(|_| {
            ParamError::new(&key, "is required to derive the pressure drop from the geometry (or give kp1 and kp2)")
        })
    };
    Ok((need("port_diameter_mm")?, need("port_loss_coefficient")?, need("channel_loss_coefficient")?))
}

/// Where a component's pressure drop comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Curve {
    /// a measured curve given in the file (wins over the geometry)
    Measured(PolyResistance),
    /// derived from the channel geometry
    Geometry(DuctLoss),
}

/// The hydraulic curve, volume and inertance of an entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fitted {
    /// the curve
    pub curve: Curve,
    /// coolant volume \[m³\]
    pub volume: f64,
    /// geometric inertance L/A \[1/m\]
    pub inertance: f64,
    /// minimum flow (0: none) \[m³/s\]
    pub min_flow: f64,
}

impl Fitted {
    /// Reads the [`FITTED_PARAMS`] of an entry; `ducts` gives the channel geometry when no
    /// measured curve is given.
    pub fn read(p: &ParamSet, ducts: impl FnOnce() -> Result<Ducts, ParamError>) -> Result<Self, ParamError> {
        Self::check(p)?;
        let curve = match (p.num_opt("kp1_kpa_per_lpm2"), p.num_opt("kp2_kpa_per_lpm")) {
            (Some(kp1), Some(kp2)) => {
                let mu_ref = p.num_opt("reference_temp_c").map(|t| Coolant.viscosity(t));
                Curve::Measured(PolyResistance { kp1, kp2, mu_ref })
            }
            _ => Curve::Geometry(DuctLoss::new(&ducts()?)),
        };
        Ok(Self {
            curve,
            volume: p.num("volume_l")?,
            inertance: p.num("flow_length_m")? / p.num("flow_area_mm2")?,
            min_flow: p.num("min_flow_lpm")?,
        })
    }
    /// A measured curve needs both coefficients, not both zero; `reference_temp_c` belongs to
    /// a measured curve.
    pub fn check(p: &ParamSet) -> Result<(), ParamError> {
        match (p.num_opt("kp1_kpa_per_lpm2"), p.num_opt("kp2_kpa_per_lpm")) {
            (Some(a), Some(b)) if a + b <= 0.0 => {
                Err(ParamError::new("kp1_kpa_per_lpm2", "= 0 with kp2 = 0: kp1 and kp2 cannot both be zero"))
            }
            (Some(_), None) => Err(ParamError::new(
                "kp1_kpa_per_lpm2",
                "is given without kp2_kpa_per_lpm: give both (a measured curve) or neither (from the geometry)",
            )),
            (None, Some(_)) => Err(ParamError::new(
                "kp2_kpa_per_lpm",
                "is given without kp1_kpa_per_lpm2: give both (a measured curve) or neither (from the geometry)",
            )),
            (None, None) if p.has("reference_temp_c") => Err(ParamError::new(
                "reference_temp_c",
                "belongs to a measured curve (kp1, kp2); a curve from the geometry uses μ(T) directly",
            )),
            _ => Ok(()),
        }
    }
    /// Pressure loss along the flow \[Pa\] at flow `q` \[m³/s\], coolant density `rho`
    /// \[kg/m³\] and viscosity `mu` \[Pa·s\].
    pub fn pressure_loss(&self, q: f64, rho: f64, mu: f64) -> f64 {
        match self.curve {
            Curve::Measured(r) => r.pressure_loss(q, mu),
            Curve::Geometry(d) => d.pressure_loss(q, rho, mu),
        }
    }
    /// Its contribution to the branch.
    pub fn flow(&self, kf: f64) -> FlowSpec {
        FlowSpec {
            element: match self.curve {
                Curve::Measured(r) => HydraulicElement::Resistance(r),
                Curve::Geometry(d) => HydraulicElement::Duct(d),
            },
            volume: self.volume,
            inertance: self.inertance,
            compliance: self.volume / kf,
        }
    }
}

/// Parameters of the three-mass data of motors and inverters, under `thermal.`.
pub const THREE_MASS_PARAMS: [ParamSpec; 9] = [
    ParamSpec::number(
        "thermal.body_heat_capacity_kj_per_k",
        ParamKind::positive(Unit::KJ_PER_K),
        "heat capacity of the body",
    ),
    ParamSpec::number("thermal.k_heat_fluid", ParamKind::FRACTION, "share of the losses released in the coolant"),
    ParamSpec::number("thermal.air_volume_l", ParamKind::positive(Unit::LITRE), "air mass around the component"),
    ParamSpec::number(
        "thermal.surface_area_m2",
        ParamKind::between(Unit::SI, 1e-3, 10.0),
        "body surface exposed to the air",
    ),
    ParamSpec::number(
        "thermal.surface_length_m",
        ParamKind::between(Unit::SI, 0.01, 5.0),
        "length of that surface along the flow",
    ),
    ParamSpec::number(
        "thermal.air_speed_factor",
        ParamKind::between(Unit::SI, 0.0, 2.0),
        "local air speed over vehicle speed",
    ),
    ParamSpec::number(
        "thermal.air_flow_area_m2",
        ParamKind::positive(Unit::SI),
        "cross-section of the air stream renewing the air mass",
    ),
    ParamSpec::number(
        "thermal.natural_air_speed_m_per_s",
        ParamKind::positive(Unit::SI),
        "air speed through that cross-section at standstill",
    ),
    ParamSpec::number(
        "thermal.max_inlet_temp_c",
        ParamKind::between(Unit::CELSIUS, -40.0, 130.0),
        "largest coolant inlet temperature before derating",
    ),
];

/// The three-mass data of a motor or an inverter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThreeMassData {
    /// heat capacity of the body \[J/K\]
    pub body_capacity: f64,
    /// volume of the air mass around the component \[m³\]
    pub air_volume: f64,
    /// share of the heat power generated in the fluid, k_heat,fluid \[-\]
    pub k_heat_fluid: f64,
    /// body-to-air convection
    pub surface: SurfaceConvection,
    /// cross-section of the air stream that renews the air mass \[m²\]
    pub air_flow_area: f64,
    /// air speed through that cross-section at standstill \[m/s\]
    pub natural_air_speed: f64,
    /// largest coolant inlet temperature before derating \[K\]
    pub max_inlet_temp: f64,
}

impl ThreeMassData {
    /// Reads the [`THREE_MASS_PARAMS`] of an entry.
    pub fn read(p: &ParamSet) -> Result<Self, ParamError> {
        Ok(Self {
            body_capacity: p.num("thermal.body_heat_capacity_kj_per_k")?,
            air_volume: p.num("thermal.air_volume_l")?,
            k_heat_fluid: p.num("thermal.k_heat_fluid")?,
            surface: SurfaceConvection {
                area: p.num("thermal.surface_area_m2")?,
                length: p.num("thermal.surface_length_m")?,
                speed_factor: p.num("thermal.air_speed_factor")?,
            },
            air_flow_area: p.num("thermal.air_flow_area_m2")?,
            natural_air_speed: p.num("thermal.natural_air_speed_m_per_s")?,
            max_inlet_temp: p.num("thermal.max_inlet_temp_c")?,
        })
    }

    /// Mass flow of the air renewing the air mass at vehicle speed `v` and ambient air
    /// density `rho_a` ([`ThermalView::air_density`]) \[kg/s\].
    #[inline]
    pub fn air_flow(&self, rho_a: f64, v: f64) -> f64 {
        rho_a * self.air_flow_area * (self.surface.speed_factor * v.abs() + self.natural_air_speed)
    }
}

/// The conductances of a three-mass component: what distinguishes one type from another.
pub trait Exchange: Send + Sync + std::fmt::Debug + Clone + 'static {
    /// Samples the tables for ambient `ambient` \[K\].
    fn prepare(&mut self, ambient: f64);
    /// How its air stream meets the body (the air mass is quasi-static, see
    /// [`ThreeMass::quasi_static`]).
    const AIR_STREAM: AirStream = AirStream::Mixed;
    /// Whether the body's temperature follows the coolant's along its path (a radiator's
    /// tubes and fins, which lie between coolant and air at every point of the core) rather
    /// than being one temperature (a motor's housing, an inverter's plate: the default). The
    /// coolant's mean temperature along a cell ([`ThermalView::channel_mean`]) is then taken on
    /// the exponential profile of its conductance to the air (the coolant side in series with
    /// the air stream's ε ṁ c_p) instead of to the body, which makes the steady state exact
    /// for any number of cells.
    const BODY_ALONG_PATH: bool = false;
    /// (fluid–body conductance \[W/K\], body–air conductance \[W/K\], mass flow of the air
    /// renewing the air mass \[kg/s\]) at one instant, with the air at `t_air` \[K\] (the
    /// conductance's property and natural-convection dependence).
    fn exchange(&self, v: &ThermalView, t_air: f64) -> (f64, f64, f64);
    /// (body–air conductance \[W/K\], mass flow of the air renewing the air mass \[kg/s\])
    /// with the air at `t_air` \[K\]: the air side of [`Exchange::exchange`] alone, without
    /// the coolant-side table (the fixed-point step of [`ThreeMassPart`] needs the air side
    /// twice and the coolant side once). The default takes it from `exchange`; a type whose
    /// coolant side costs a table look-up overrides it (and its `exchange` then calls this,
    /// so that the two cannot differ).
    #[inline(always)]
    fn air_side(&self, v: &ThermalView, t_air: f64) -> (f64, f64) {
        let (_, ua, m) = self.exchange(v, t_air);
        (ua, m)
    }
    /// What the look-ups of all its cells share at one instant, located once per call of the
    /// part (the radiator: its face velocity on its air table's axis); by default nothing
    /// (the vehicle speed of the surface tables is located once for all parts,
    /// [`ThermalView::speed`]).
    #[inline(always)]
    fn locate(&self, _v: &ThermalView) -> Located {
        Located::default()
    }
    /// [`Exchange::exchange`] with `at` = [`Exchange::locate`] of the same instant: bit for bit
    /// the same, without locating it again.
    #[inline(always)]
    fn exchange_at(&self, v: &ThermalView, _at: Located, t_air: f64) -> (f64, f64, f64) {
        self.exchange(v, t_air)
    }
    /// [`Exchange::air_side`] with `at` = [`Exchange::locate`] of the same instant.
    #[inline(always)]
    fn air_side_at(&self, v: &ThermalView, _at: Located, t_air: f64) -> (f64, f64) {
        self.air_side(v, t_air)
    }
    /// The part as a model holds it ([`ThermalPart::to_part`]): behind the interface by
    /// default; the built-in exchanges hold it by value.
    fn to_part(part: &ThreeMassPart<Self>) -> Part {
        Part::Other(Box::new(part.clone()))
    }
}

/// A value shared by the look-ups of every cell of a part at one instant and where it falls
/// on a table axis ([`Exchange::locate`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Located {
    /// the value (the radiator: face velocity \[m/s\])
    pub value: f64,
    /// its position on the axis of the table it is looked up in
    pub at: AxisPos,
}

/// The paper's three-mass component: coolant cell, body and air, with the heat split between
/// coolant and body (`ThreeMass` in `thermal::three_mass` holds the equations).
#[derive(Debug, Clone)]
pub struct ThreeMassPart<E> {
    /// the type's conductances
    pub exchange: E,
    /// k_heat,fluid \[-\]
    pub k_heat_fluid: f64,
    /// body heat capacity \[J/K\]
    pub body_capacity: f64,
    /// air mass volume (its time constant is milliseconds: treated quasi-statically, it
    /// stores no heat) \[m³\]
    pub air_volume: f64,
    /// derating limit of the coolant inlet (∞: none) \[K\]
    pub max_inlet_temp: f64,
    /// heat source
    pub heat: HeatSource,
    /// report group and its place
    pub group: (u8, &'static str),
    /// wheel station it derates
    pub station: Option<usize>,
    /// its air stream is the radiator's (heat rejected, not lost)
    pub rejects_heat: bool,
    /// cells along the coolant path, each a coolant cell and a body cell with 1/N of the
    /// conductances, capacity and heat, its air crossing 1/N of the face (1: the paper's
    /// one perfectly mixed cell; at most [`MAX_CELLS`]) \[-\]
    pub cells: usize,
}

/// Most cells a three-mass heat exchanger may be divided into.
pub const MAX_CELLS: usize = 64;

/// State names of the body cells: `body` (the only one, or the first), `body_1`, `body_2`, …
static BODY_STATES: std::sync::LazyLock<Vec<&'static str>> = std::sync::LazyLock::new(|| {
    (0..MAX_CELLS).map(|i| if i == 0 { "body" } else { &*Box::leak(format!("body_{i}").into_boxed_str()) }).collect()
});

/// Output columns of a three-mass component.
pub const THREE_MASS_OUTPUTS: [(&str, &str); 6] = [
    ("inlet_c", "degC"),
    ("fluid_c", "degC"),
    ("body_c", "degC"),
    ("air_c", "degC"),
    ("ua_fluid_body_w_per_k", "W/K"),
    ("ua_body_air_w_per_k", "W/K"),
];

impl<E: Exchange> ThermalPart for ThreeMassPart<E> {
    fn states(&self) -> &'static [&'static str] {
        &BODY_STATES[..self.cells]
    }
    fn fluid_cells(&self) -> usize {
        self.cells
    }
    fn heat_source(&self) -> HeatSource {
        self.heat
    }
    fn group(&self) -> (u8, &str) {
        self.group
    }
    #[inline]
    fn station(&self) -> Option<usize> {
        self.station
    }
    #[inline]
    fn max_inlet_temp(&self) -> f64 {
        self.max_inlet_temp
    }
    fn set_max_inlet_temp(&mut self, t: f64) {
        self.max_inlet_temp = t;
    }
    #[inline]
    fn rejects_heat(&self) -> bool {
        self.rejects_heat
    }
    fn prepare(&mut self, ambient: f64) {
        self.exchange.prepare(ambient);
    }
    fn pattern(&self, p: &mut LocalPattern) {
        // cell i: its coolant and its body, and the cell's inlet (its upwind neighbour in
        // either direction: the coolant's mean temperature along the cell reads it)
        let n = self.cells;
        for i in 0..n {
            let (f, b) = (if i == 0 { Local::Fluid } else { Local::Cell(i) }, Local::Own(i));
            let upwind = [
                if i == 0 { Local::Inlet } else { Local::Cell(i - 1) },
                if i + 1 == n { Local::Inlet } else { Local::Cell(i + 1) },
            ];
            p.add(f, b);
            p.add(b, f);
            p.add(f, Local::Flow);
            p.add(b, Local::Flow);
            for row in [f, b] {
                p.add(row, Local::Inputs);
                for u in upwind {
                    p.add(row, u);
                }
            }
            p.air_out.push(b);
        }
    }
    #[inline(always)]
    fn rhs_cells(&self, v: &ThermalView, heat: f64, dx_own: &mut [f64], dx_cells: &mut [f64]) -> f64 {
        if self.cells == 1 {
            let h = self.rhs(v, heat, dx_own);
            dx_cells[0] += h.fluid;
            return h.air_out;
        }
        // each cell is the whole component at the cell's temperatures scaled by 1/N:
        // conductances, air stream and heat; its body's capacity is C_b/N, so its rate is
        // the whole component's
        let inv = 1.0 / self.cells as f64;
        let mut air_out = 0.0;
        let at = self.exchange.locate(v);
        for i in 0..self.cells {
            let (_, h, _) = self.flows(&self.cell_view(v, i), at, heat);
            dx_own[i] = h.body / self.body_capacity;
            dx_cells[i] += h.fluid * inv;
            air_out += h.air_out * inv;
        }
        air_out
    }
    #[inline(always)]
    fn rhs(&self, v: &ThermalView, heat: f64, dx: &mut [f64]) -> PartFlows {
        let (_, h, _) = self.flows(v, self.exchange.locate(v), heat);
        dx[0] = h.body / self.body_capacity;
        PartFlows { fluid: h.fluid, air_out: h.air_out }
    }
    fn heat_rate(&self, dp: f64, ft: &mut [f64]) -> f64 {
        // every body cell takes 1/N of the heat on 1/N of the capacity
        for f in &mut ft[..self.cells] {
            *f = (1.0 - self.k_heat_fluid) * dp / self.body_capacity;
        }
        self.k_heat_fluid * dp
    }
    fn stored_heat(&self, own: &[f64], own0: &[f64], e: &mut f64) {
        if self.cells == 1 {
            *e += self.body_capacity * (own[0] - own0[0]);
            return;
        }
        let c = self.body_capacity / self.cells as f64;
        for (t, t0) in own.iter().zip(own0) {
            *e += c * (t - t0);
        }
    }
    #[inline]
    fn outputs(&self) -> &'static [(&'static str, &'static str)] {
        &THREE_MASS_OUTPUTS
    }
    #[inline(always)]
    fn observe(&self, v: &ThermalView, out: &mut [f64]) -> PartObservation {
        // the heat power changes no conductance nor the air stream
        if self.cells == 1 {
            let (tm, h, ta) = self.flows(v, self.exchange.locate(v), 0.0);
            let tb = v.own[0];
            out[0] = k_to_c(v.inlet);
            out[1] = k_to_c(v.fluid);
            out[2] = k_to_c(tb);
            out[3] = k_to_c(ta);
            out[4] = tm.ua_fluid_body;
            out[5] = tm.ua_body_air;
            return PartObservation { body: tb, inlet: v.inlet, air_out: h.air_out };
        }
        // several cells: the coolant at the outlet (the last cell along the flow), the body's
        // mean, the mixed air leaving the whole face, the conductances summed
        let s = self.cell_sums(v);
        let outlet = if v.flow >= 0.0 { v.cells[self.cells - 1] } else { v.cells[0] };
        out[0] = k_to_c(v.inlet);
        out[1] = k_to_c(outlet);
        out[2] = k_to_c(s.body);
        out[3] = k_to_c(s.air);
        out[4] = s.ua_fluid_body;
        out[5] = s.ua_body_air;
        PartObservation { body: s.body, inlet: v.inlet, air_out: s.air_out }
    }
    fn conductances(&self, v: &ThermalView) -> (f64, f64) {
        if self.cells == 1 {
            let (tm, _, _) = self.flows(v, self.exchange.locate(v), 0.0);
            return (tm.ua_fluid_body, tm.ua_body_air);
        }
        let s = self.cell_sums(v);
        (s.ua_fluid_body, s.ua_body_air)
    }
    fn clone_box(&self) -> Box<dyn ThermalPart> {
        Box::new(self.clone())
    }
    fn to_part(&self) -> Part {
        E::to_part(self)
    }
}

/// What the cells of a component divided into cells add up to (for reports).
struct CellSums {
    body: f64,
    air: f64,
    air_out: f64,
    ua_fluid_body: f64,
    ua_body_air: f64,
}

impl<E: Exchange> ThreeMassPart<E> {
    /// What cell `i` sees: its coolant and its body, the rest as the component's.
    #[inline(always)]
    fn cell_view<'a>(&self, v: &ThermalView<'a>, i: usize) -> ThermalView<'a> {
        // the cell's inlet: its upwind neighbour along the flow (the component's inlet for the
        // first cell along it)
        let inlet = if v.flow >= 0.0 {
            if i == 0 { v.inlet } else { v.cells[i - 1] }
        } else if i + 1 == self.cells {
            v.inlet
        } else {
            v.cells[i + 1]
        };
        ThermalView { fluid: v.cells[i], inlet, own: &v.own[i..i + 1], ..*v }
    }

    /// Mean body temperature \[K\], mixed air outlet \[K\] (the air streams of equal
    /// capacity of all cells), heat to the air \[W\] and conductances \[W/K\] of the cells.
    fn cell_sums(&self, v: &ThermalView) -> CellSums {
        let inv = 1.0 / self.cells as f64;
        let mut s = CellSums { body: 0.0, air: 0.0, air_out: 0.0, ua_fluid_body: 0.0, ua_body_air: 0.0 };
        let at = self.exchange.locate(v);
        for i in 0..self.cells {
            let (tm, h, ta) = self.flows(&self.cell_view(v, i), at, 0.0);
            s.body += v.own[i] * inv;
            s.air += ta * inv;
            s.air_out += h.air_out * inv;
            s.ua_fluid_body += tm.ua_fluid_body * inv;
            s.ua_body_air += tm.ua_body_air * inv;
        }
        s
    }

    /// Conductances, heat flows for heat power `heat` \[W\] and air outlet temperature \[K\]
    /// at one instant. The conductance depends weakly on the air temperature (properties,
    /// natural convection): it is taken at the outlet of a first estimate with the air midway
    /// between body and ambient, one fixed-point step (no iteration count depends on state,
    /// so the right-hand side stays smooth). `at` is the exchange's [`Exchange::locate`] at
    /// this instant.
    #[inline(always)]
    fn flows(&self, v: &ThermalView, at: Located, heat: f64) -> (ThreeMass, ThreeMassFlows, f64) {
        let (tb, t_in) = (v.own[0], v.inputs.ambient);
        let (ua0, air_flow) = self.exchange.air_side_at(v, at, 0.5 * (tb + t_in));
        let c = v.air_cp * air_flow;
        let eps0 = E::AIR_STREAM.effectiveness_of(ua0, c);
        let (ua_fb, ua_ba, _) = self.exchange.exchange_at(v, at, t_in + eps0 * (tb - t_in));
        // the coolant exchanges at its mean temperature along the cell: on the profile of a
        // channel at the body's temperature, or (a body along the path) of the coolant's
        // conductance through the body to the air stream; exact in the steady state
        let eps = E::AIR_STREAM.effectiveness_of(ua_ba, c);
        let g = if E::BODY_ALONG_PATH {
            let sink = eps * c;
            if ua_fb + sink > 0.0 { ua_fb * sink / (ua_fb + sink) } else { 0.0 }
        } else {
            ua_fb
        };
        let t_f = v.channel_mean(g, self.cells);
        let tm = ThreeMass {
            k_heat_fluid: self.k_heat_fluid,
            ua_fluid_body: ua_fb,
            ua_body_air: ua_ba,
            air_capacity_flow: c,
        };
        let (h, ta) = tm.quasi_static_at(eps, t_f, tb, heat, t_in);
        (tm, h, ta)
    }
}

/// The tables of a component with a coolant-side conductance table and a surface table
/// (motor, inverter), sampled once per model.
pub type SurfaceTables = (crate::thermal::tables::CoolantUa, crate::thermal::tables::SurfaceTable);

/// [`Exchange::air_side`] of a component with [`SurfaceTables`]: (body–air conductance \[W/K\],
/// mass flow of the air renewing the air mass \[kg/s\]).
#[inline(always)]
pub fn tabled_air_side(t: Option<&SurfaceTables>, data: &ThreeMassData, v: &ThermalView, t_air: f64) -> (f64, f64) {
    let t = t.expect("tables are sampled when the model is built");
    (surface_ua(&t.1, v.speed, v.own[0] - t_air), data.air_flow(v.air_density, v.inputs.vehicle_speed))
}

/// [`Exchange::exchange`] of a component with [`SurfaceTables`].
#[inline(always)]
pub fn tabled_exchange(
    t: Option<&SurfaceTables>,
    data: &ThreeMassData,
    v: &ThermalView,
    t_air: f64,
) -> (f64, f64, f64) {
    let (ua_air, air_flow) = tabled_air_side(t, data, v, t_air);
    let t = t.expect("tables are sampled when the model is built");
    (t.0.eval(v.coolant, v.viscosity.eval(v.fluid), v.flow, v.fluid), ua_air, air_flow)
}

/// Body-to-air conductance from a surface table's heat flow at ΔT = `dt` (at ΔT → 0 the limit
/// of the table's first cells), at the located vehicle speed `speed` \[W/K\].
#[inline]
pub fn surface_ua(s: &crate::thermal::tables::SurfaceTable, speed: SpeedPos, dt: f64) -> f64 {
    let d = if dt.abs() < 1e-3 { 1e-3 } else { dt };
    s.heat_at(speed, d) / d
}

/// Wheel station names a `wheel` key may take.
pub const WHEELS: &[&str] = &crate::powertrain::WHEEL_NAMES;

/// The wheel station of an element's `wheel` key.
pub fn wheel_of(p: &ParamSet) -> Result<usize, ParamError> {
    let w = p.text("wheel").ok_or_else(|| ParamError::new("wheel", "is required"))?;
    WHEELS
        .iter()
        .position(|x| *x == w)
        .ok_or_else(|| ParamError::new("wheel", format!("`{w}` is not one of FL, FR, RL, RR")))
}

/// An element whose ducts follow a fitted curve and whose masses are a thermal part: what the
/// motor, inverter, radiator and cold plate share as [`Component`]s.
#[derive(Debug, Clone)]
pub struct FittedElement<P> {
    /// its type's name
    pub type_name: &'static str,
    /// the ducts' curve, volume, inertance, minimum flow
    pub fitted: Fitted,
    /// its masses
    pub part: P,
    /// label in diagrams
    pub label: String,
    /// fill and stroke colours in diagrams
    pub colors: (&'static str, &'static str),
}

impl<P: ThermalPart + Clone + 'static> Component for FittedElement<P> {
    fn type_name(&self) -> &'static str {
        self.type_name
    }
    fn flow(&self, kf: f64) -> FlowSpec {
        self.fitted.flow(kf)
    }
    fn min_flow(&self) -> f64 {
        self.fitted.min_flow
    }
    fn set_min_flow(&mut self, q: f64) {
        self.fitted.min_flow = q;
    }
    fn cells(&self) -> Vec<super::CellSpec> {
        let n = self.part.fluid_cells();
        vec![super::CellSpec { divisor: n as f64, ua_ambient: 0.0 }; n]
    }
    fn thermal(&self) -> Option<&dyn ThermalPart> {
        Some(&self.part)
    }
    fn thermal_mut(&mut self) -> Option<&mut dyn ThermalPart> {
        Some(&mut self.part)
    }
    fn label(&self) -> String {
        self.label.clone()
    }
    fn colors(&self) -> (&'static str, &'static str) {
        self.colors
    }
    fn clone_box(&self) -> Box<dyn Component> {
        Box::new(self.clone())
    }
}
