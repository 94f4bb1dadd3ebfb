//! Component types behind one interface.
//!
//! A component *type* ([`ComponentType`]) declares its parameters (library entry and layout
//! element, with units and valid ranges) and builds *elements* ([`Component`]) from checked
//! parameters. An element says what it contributes, in bond-graph terms:
//!
//! - hydraulically, one element of its branch's chain ([`HydraulicElement`]: a resistance,
//!   a hose, or a pump with its flow controller), with its volume, inertance and compliance;
//! - thermally, its coolant cells and, for components with masses of their own, a
//!   [`ThermalPart`]: its states (body, air, …), heat source, conductances and outputs.
//!
//! The assembler (`tms::build`) places every element's states, derives the Jacobian pattern
//! from what the parts declare ([`LocalPattern`]) and never asks which type an element is.
//! A new type is one file here and one line in [`registry`].

pub mod cold_plate;
pub mod hose;
pub mod inverter;
pub mod motor;
pub mod params;
pub mod part;
pub mod pump;
pub mod radiator;
pub mod registry;
pub mod three_mass;

pub use params::{Default as ParamDefault, ParamError, ParamKind, ParamSet, ParamSpec, ParamValue, Unit};
pub use part::Part;
pub use registry::{Registry, builtin_registry};

use crate::fluid::Coolant;
use crate::hydraulic::{DuctLoss, FlowController, PipeLoss, PolyResistance, PumpModel};
use crate::interp::Table1;
use crate::thermal::tables::SpeedPos;
use crate::tms::TmsInputs;

/// How a type's library entries are organised in a component file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Entries {
    /// one section `[type]` (sub-tables `[type.thermal]` are parameter groups)
    Single,
    /// named sections `[type.NAME]`, chosen by an element's `model = "NAME"`
    Named,
}

/// What an element needs to know of its surroundings when it is built.
#[derive(Debug, Clone, Copy)]
pub struct BuildContext<'a> {
    /// the element's name
    pub element: &'a str,
    /// the library entry it uses (types with named entries: `ecp65`)
    pub entry: Option<&'a str>,
    /// every branch of the layout, by index
    pub branches: &'a [String],
}

impl BuildContext<'_> {
    /// Index of a branch by name.
    pub fn branch(&self, name: &str) -> Option<usize> {
        self.branches.iter().position(|b| b == name)
    }
}

/// A component type: its parameters and how it builds an element.
pub trait ComponentType: Send + Sync {
    /// The `kind` of layout elements of this type (`motor`).
    fn name(&self) -> &'static str;
    /// The section of the component file holding its library data (default: the name).
    fn section(&self) -> &'static str {
        self.name()
    }
    /// One line on what it is.
    fn summary(&self) -> &'static str;
    /// One library section, or named ones.
    fn entries(&self) -> Entries;
    /// Parameters of a library entry.
    fn library_params(&self) -> &'static [ParamSpec];
    /// Parameters of a layout element (besides `kind`, `name` and, for named entries,
    /// `model`).
    fn element_params(&self) -> &'static [ParamSpec];
    /// Checks a library entry beyond each parameter's own range (consistent dimensions).
    fn check_entry(&self, entry: &ParamSet) -> Result<(), ParamError> {
        let _ = entry;
        Ok(())
    }
    /// Builds an element from its library entry and its own parameters (both checked and
    /// completed with defaults).
    fn build(&self, entry: &ParamSet, element: &ParamSet, ctx: &BuildContext)
    -> Result<Box<dyn Component>, ParamError>;
}

/// The hydraulic behaviour of an element: one of the network's primitives.
#[derive(Debug, Clone, PartialEq)]
pub enum HydraulicElement {
    /// a hose from geometry
    Pipe(PipeLoss),
    /// a measured resistance Δp = kp1 Q|Q| + kp2 Q
    Resistance(PolyResistance),
    /// a component's channels and ports, from their geometry
    Duct(DuctLoss),
    /// an electric pump with its flow controller, guaranteeing the minimum flows of `serves`
    Pump {
        /// curve, efficiency, limits
        model: Box<PumpModel>,
        /// PI flow controller
        controller: FlowController,
        /// branches (by index) whose minimum flow it guarantees
        serves: Vec<usize>,
    },
}

/// An element's contribution to its branch.
#[derive(Debug, Clone, PartialEq)]
pub struct FlowSpec {
    /// pressure behaviour
    pub element: HydraulicElement,
    /// coolant volume \[m³\]
    pub volume: f64,
    /// geometric inertance L/A \[1/m\]
    pub inertance: f64,
    /// compliance V/K_eff for coolant bulk modulus `kf` \[m³/Pa\]
    pub compliance: f64,
}

/// One coolant cell of an element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellSpec {
    /// the element's coolant volume is divided by this for the cell (cells of equal size) \[-\]
    pub divisor: f64,
    /// conductance to ambient (0: none) \[W/K\]
    pub ua_ambient: f64,
}

/// An element of a layout.
pub trait Component: Send + Sync + std::fmt::Debug {
    /// Its type's name.
    fn type_name(&self) -> &'static str;
    /// Its hydraulic contribution, for coolant bulk modulus `kf` \[Pa\].
    fn flow(&self, kf: f64) -> FlowSpec;
    /// The minimum flow its branch must carry (0: none) \[m³/s\].
    fn min_flow(&self) -> f64 {
        0.0
    }
    /// For a pump: the branches whose minimum flows it guarantees (by index); `None`: not a
    /// pump. Cheap (topology checks call it; `flow` builds the whole hydraulic element).
    fn pump_serves(&self) -> Option<&[usize]> {
        None
    }
    /// Its coolant cells (one perfectly mixed cell by default).
    fn cells(&self) -> Vec<CellSpec> {
        vec![CellSpec { divisor: 1.0, ua_ambient: 0.0 }]
    }
    /// Its masses beyond the coolant, if any.
    fn thermal(&self) -> Option<&dyn ThermalPart> {
        None
    }
    /// The same, to apply run conditions (derating limits, minimum flows).
    fn thermal_mut(&mut self) -> Option<&mut dyn ThermalPart> {
        None
    }
    /// Sets the minimum flow (a run condition) \[m³/s\]; elements without one ignore it.
    fn set_min_flow(&mut self, q: f64) {
        let _ = q;
    }
    /// A short label for diagrams and reports (`motor FL`, `1.25 m Ø19`).
    fn label(&self) -> String;
    /// Fill and stroke colours in diagrams.
    fn colors(&self) -> (&'static str, &'static str) {
        ("#eeeeee", "#999")
    }
    /// A copy.
    fn clone_box(&self) -> Box<dyn Component>;
}

impl Clone for Box<dyn Component> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// Where a component's heat power comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeatSource {
    /// no heat of its own (a radiator)
    None,
    /// a model input `NAME_heat_w` (a table column, an FMU or real-time input)
    Input,
    /// the motor losses of wheel station `w` when a drive model runs; an input otherwise
    DriveMotor(usize),
    /// the inverter losses of wheel station `w` when a drive model runs; an input otherwise
    DriveInverter(usize),
    /// a constant heat power \[W\]
    Constant(f64),
    /// Joule heat of a battery, R_internal (P_battery / U_nominal)², when a drive model runs;
    /// an input otherwise
    Battery {
        /// internal resistance \[Ω\]
        resistance: f64,
        /// nominal voltage \[V\]
        voltage: f64,
    },
}

/// A state (or cell) a part's equations read, relative to the part.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Local {
    /// its coolant cell's temperature (its first cell when it has several)
    Fluid,
    /// its coolant cell `i` (in branch order, [`ThermalPart::fluid_cells`] of them)
    Cell(usize),
    /// its own state `i` (in the order of [`ThermalPart::states`])
    Own(usize),
    /// its coolant inlet, the state upwind of it along the flow in either direction (the
    /// hose cell or node before its first cell, or after its last when the flow reverses)
    Inlet,
    /// its branch's flow (a coupling: kept out of the iteration matrix)
    Flow,
    /// the model's inputs (heat powers, vehicle speed: the drive's states; a coupling)
    Inputs,
}

/// What a part's equations read: (row, column) pairs in [`Local`] terms, and the states its
/// heat to ambient (or to the radiator air) reads.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LocalPattern {
    /// (equation, state read)
    pub entries: Vec<(Local, Local)>,
    /// states the heat carried away by its air stream reads
    pub air_out: Vec<Local>,
}

impl LocalPattern {
    /// Declares that equation `row` reads `col`.
    pub fn add(&mut self, row: Local, col: Local) {
        self.entries.push((row, col));
    }
}

/// What a part sees at one instant.
#[derive(Debug, Clone, Copy)]
pub struct ThermalView<'a> {
    /// coolant cell temperature (of its first cell when it has several) \[K\]
    pub fluid: f64,
    /// temperatures of all its coolant cells, in branch order (one for most parts) \[K\]
    pub cells: &'a [f64],
    /// flow of its branch \[m³/s\]
    pub flow: f64,
    /// coolant mass flow of its branch, ρ_ref |flow| (as the network's advection takes it)
    /// \[kg/s\]
    pub mass_flow: f64,
    /// coolant inlet temperature (upwind neighbour) \[K\]
    pub inlet: f64,
    /// its own states
    pub own: &'a [f64],
    /// the coolant
    pub coolant: &'a Coolant,
    /// coolant viscosity table
    pub viscosity: &'a Table1,
    /// the model inputs of the step
    pub inputs: &'a TmsInputs,
    /// where `inputs.vehicle_speed` falls on the surface tables' speed axis
    /// ([`SpeedPos::of`]), located once for every part
    pub speed: SpeedPos,
    /// density of air at the ambient temperature \[kg/m³\]
    pub air_density: f64,
    /// heat capacity of air at the ambient temperature \[J/(kg·K)\]
    pub air_cp: f64,
    /// heat capacity per volume of the air masses \[J/(m³·K)\]
    pub air_volumetric_capacity: f64,
}

impl ThermalView<'_> {
    /// The coolant's mean temperature along a channel cell whose state `fluid` is its outlet
    /// and `inlet` its inlet, for the conductance `ua` to a wall at one temperature over
    /// 1/`cells` of the flow path: T̄ = T_out + w (T_in − T_out), w the exponential profile's
    /// ([`crate::thermal::three_mass::upwind_weight`] at N = ua / (cells ṁ c_p), ṁ =
    /// [`ThermalView::mass_flow`], c_p at the cell's temperature: the advection's mean c_p
    /// between inlet and outlet differs from it by well under 0.1 %), so that `ua` (T̄ −
    /// T_wall) / `cells` is the channel's exact steady heat \[K\].
    #[inline]
    pub fn channel_mean(&self, ua: f64, cells: usize) -> f64 {
        let c = self.mass_flow * self.coolant.cp(self.fluid);
        let w = crate::thermal::three_mass::upwind_weight(ua / (cells as f64 * c));
        self.fluid + w * (self.inlet - self.fluid)
    }
}

/// The heat a part exchanges with the rest at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PartFlows {
    /// into its coolant cell, advection excluded \[W\]
    pub fluid: f64,
    /// carried away by its air stream \[W\]
    pub air_out: f64,
}

/// What the aggregate outputs and the summary read of a part at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PartObservation {
    /// the temperature that matters for the component's limits (its body) \[K\]
    pub body: f64,
    /// coolant inlet \[K\]
    pub inlet: f64,
    /// heat carried away by its air stream \[W\]
    pub air_out: f64,
}

/// The masses of a component beyond its coolant cell, and their equations.
pub trait ThermalPart: Send + Sync + std::fmt::Debug {
    /// Its states (temperatures, K), by suffix (`body`, `air`).
    fn states(&self) -> &'static [&'static str];
    /// Where its heat comes from.
    fn heat_source(&self) -> HeatSource;
    /// The group it is reported in (`motor`, `inverter`, `radiator`, `battery`) and the
    /// group's place in reports (smaller first).
    fn group(&self) -> (u8, &str);
    /// The wheel station whose torque it derates, if any.
    fn station(&self) -> Option<usize> {
        None
    }
    /// Largest coolant inlet temperature before derating (∞: none) \[K\].
    fn max_inlet_temp(&self) -> f64 {
        f64::INFINITY
    }
    /// Sets that limit (a run condition) \[K\].
    fn set_max_inlet_temp(&mut self, t: f64) {
        let _ = t;
    }
    /// The heat its air stream carries away is heat rejected by a heat exchanger (the
    /// radiator), not a loss to ambient.
    fn rejects_heat(&self) -> bool {
        false
    }
    /// Samples what it interpolates for ambient `ambient` \[K\] (once, when a model is built).
    fn prepare(&mut self, ambient: f64);
    /// What its equations read.
    fn pattern(&self, p: &mut LocalPattern);
    /// Its right-hand side: `dx_own` (one entry per state) and the heat into its coolant cell,
    /// for heat power `heat` \[W\] (a part with several cells: of its first cell only; the
    /// model calls [`ThermalPart::rhs_cells`]). No allocation.
    fn rhs(&self, v: &ThermalView, heat: f64, dx_own: &mut [f64]) -> PartFlows;
    /// The rate of its rows per rate of its heat power: fills `ft_own` with ∂(dx_own)/∂t for
    /// dP/dt = `dp` \[W/s\] and returns the part entering its coolant cell \[W/s\].
    fn heat_rate(&self, dp: f64, ft_own: &mut [f64]) -> f64;
    /// How many coolant cells it has along its flow path (one perfectly mixed cell by
    /// default); the element's [`Component::cells`] declares as many.
    fn fluid_cells(&self) -> usize {
        1
    }
    /// Its right-hand side over all its coolant cells: `dx_own` as [`ThermalPart::rhs`], the
    /// heat into each coolant cell (advection excluded) added to `dx_cells` \[W\] (one entry
    /// per [`ThermalPart::fluid_cells`]); returns the heat its air stream carries away \[W\].
    /// The default is [`ThermalPart::rhs`] on one cell: a part with several cells overrides
    /// it (and a part wrapping another forwards it, with [`ThermalPart::fluid_cells`]). No
    /// allocation.
    #[inline(always)]
    fn rhs_cells(&self, v: &ThermalView, heat: f64, dx_own: &mut [f64], dx_cells: &mut [f64]) -> f64 {
        debug_assert_eq!(dx_cells.len(), 1, "a part with several cells implements rhs_cells");
        let h = self.rhs(v, heat, dx_own);
        dx_cells[0] += h.fluid;
        h.air_out
    }
    /// Adds the heat stored in its masses relative to `own0` to `e` \[J\].
    fn stored_heat(&self, own: &[f64], own0: &[f64], e: &mut f64);
    /// Its output columns: (suffix after the element's name, unit last; FMI unit).
    fn outputs(&self) -> &'static [(&'static str, &'static str)];
    /// Fills its output columns and returns what the aggregates read. No allocation.
    fn observe(&self, v: &ThermalView, out: &mut [f64]) -> PartObservation;
    /// Heat-transfer conductances for reports: (fluid–body, body–air) \[W/K\].
    fn conductances(&self, v: &ThermalView) -> (f64, f64);
    /// A copy.
    fn clone_box(&self) -> Box<dyn ThermalPart>;
    /// A copy as a model holds it: behind the interface by default; the built-in parts
    /// override this to be held by value ([`Part`]), which spares the right-hand side a
    /// virtual call per component.
    fn to_part(&self) -> Part {
        Part::Other(self.clone_box())
    }
}

impl Clone for Box<dyn ThermalPart> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}
