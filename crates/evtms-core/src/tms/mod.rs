//! The thermal management system: the coolant network of a layout with its thermal network
//! on top — coolant cells advected along the branches (upwind by flow direction, enthalpy
//! form), perfectly mixed nodes, hoses discretised into cells (transport delay), the paper's
//! three-mass components (motors, inverters, radiator) with heat-transfer coefficients from
//! geometry, and running integrals for the energy balance.
//!
//! State layout of a [`TmsModel`] (its own slice of a larger state vector):
//! `[hydraulic network] [coolant cells] [node temperatures] [body, air of each component]
//! [integrals]`. Temperatures in kelvin.

pub mod build;
pub mod coupled;
pub mod observe;

use crate::component::{HeatSource, Local, LocalPattern, Part, ThermalView};
use crate::fluid::Air;
use crate::hydraulic::Network;
use crate::system::{Pattern, StateInfo, StateKind};
use crate::thermal::tables::SpeedPos;

/// Most heat inputs (heated components) a model may have (inputs are kept in a fixed array,
/// so that they can be copied without allocation).
pub const MAX_HEAT_INPUTS: usize = 32;

/// Parts with up to this many states are counted by [`TmsModel::heat_content`] without
/// allocation (larger ones through a temporary vector).
pub const MAX_PART_STATES: usize = 16;

/// A component with masses of its own, placed in the network.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comp {
    /// its element
    pub element: usize,
    /// its branch
    pub branch: usize,
    /// its (first) coolant cell
    pub cell: usize,
    /// number of its coolant cells (contiguous from `cell`, in branch order)
    pub n_cells: usize,
    /// the states (in the model's own numbering) upwind of its cells: for flow ≥ 0 (of its
    /// first cell) and for flow < 0 (of its last cell) (see [`TmsModel::upwind_states`])
    pub upwind: [usize; 2],
    /// offset of its own states after [`TmsModel::comp0`]
    pub state: usize,
    /// number of its own states
    pub n_states: usize,
    /// its heat input (index into [`TmsInputs::heat`]; `None`: no heat)
    pub heat: Option<usize>,
    /// its report group (index into [`TmsModel::groups`])
    pub group: usize,
    /// its coolant inlet limit, copied from its part (read in every right-hand side) \[K\]
    pub max_inlet_temp: f64,
    /// its air stream is a heat exchanger's (copied from its part)
    pub rejects_heat: bool,
}

impl Comp {
    /// Its coolant inlet temperature (upwind of its cell) in the model's states `x` for its
    /// branch's flow `q` \[K\].
    #[inline]
    pub fn inlet(&self, x: &[f64], q: f64) -> f64 {
        x[if q >= 0.0 { self.upwind[0] } else { self.upwind[1] }]
    }
}

/// A coolant cell (perfectly mixed volume).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// coolant mass \[kg\]
    pub mass: f64,
    /// conductance to ambient (hoses; 0: none) \[W/K\]
    pub ua_ambient: f64,
    /// pump whose electric power heats this cell
    pub pump: Option<usize>,
}

/// One heat input of the model: a heated component's heat power.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatInput {
    /// input name, `ELEMENT_heat_w`
    pub name: String,
    /// the component it heats
    pub comp: usize,
    /// where the power comes from when a drive model runs
    pub source: HeatSource,
}

/// Inputs of the TMS, held (or linear) over a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TmsInputs {
    /// heat power of each heated component, by heat input (see [`TmsModel::heat_inputs`]) \[W\]
    pub heat: [f64; MAX_HEAT_INPUTS],
    /// vehicle speed (ram air, body-to-air convection) \[m/s\]
    pub vehicle_speed: f64,
    /// ambient temperature \[K\]
    pub ambient: f64,
    /// radiator fan command in 0…1 (0: off, as in the paper)
    pub fan: f64,
}

impl TmsInputs {
    /// No heat, standstill, fan off, at ambient `ambient` \[K\].
    pub fn idle(ambient: f64) -> Self {
        Self { heat: [0.0; MAX_HEAT_INPUTS], vehicle_speed: 0.0, ambient, fan: 0.0 }
    }
}

/// Index of each integral (after the offset [`TmsModel::integrals`]); one more per report
/// group follows them: the heat of that group's components.
pub mod integral {
    /// heat put into the coolant circuit by every heated component \[J\]
    pub const DRIVE_HEAT: usize = 0;
    /// electric energy of all pumps, which ends up as heat in the coolant \[J\]
    pub const PUMP: usize = 1;
    /// heat rejected by the radiators to their air streams \[J\]
    pub const RADIATOR: usize = 2;
    /// heat lost to ambient by components and hoses \[J\]
    pub const AMBIENT: usize = 3;
    /// time with any coolant inlet above its derating limit \[s\]
    pub const ABOVE_DERATING: usize = 4;
    /// number of integrals before the groups'
    pub const LEN: usize = 5;
}

/// The TMS model.
#[derive(Debug, Clone)]
pub struct TmsModel {
    /// the coolant network
    pub net: Network,
    /// coolant cells
    pub cells: Vec<Cell>,
    /// cells of each branch, in flow order (contiguous)
    pub branch_cells: Vec<std::ops::Range<usize>>,
    /// cells of each element
    pub element_cells: Vec<std::ops::Range<usize>>,
    /// coolant mass of each node's own volume \[kg\]
    pub node_mass: Vec<f64>,
    /// components with masses of their own
    pub comps: Vec<Comp>,
    /// their thermal parts (same order)
    pub parts: Vec<Part>,
    /// heat inputs: those fed from outside first (drive, tables, FMU, real-time inputs), then
    /// the constant ones
    pub heat_inputs: Vec<HeatInput>,
    /// how many heat inputs are fed from outside (the first ones)
    pub n_external_heat: usize,
    /// report groups (`motor`, `inverter`, …)
    pub groups: Vec<String>,
    /// the groups with heated components: those the aggregate outputs report
    pub heated_groups: Vec<usize>,
    /// number of component states
    pub n_comp_states: usize,
    /// density used for coolant masses and mass flows (incompressible thermal model) \[kg/m³\]
    pub rho: f64,
    /// reference temperature of the time-series column `stored_heat_kj`: the ambient the
    /// model was built at, so that the column holds a few hundred kJ that six significant
    /// digits resolve \[K\]
    pub heat_reference: f64,
    /// inputs for the current step
    pub inputs: TmsInputs,
}

/// Heat-transfer state of one component at one instant (for reports).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CompFlows {
    /// fluid–body conductance \[W/K\]
    pub ua_fluid_body: f64,
    /// body–air conductance \[W/K\]
    pub ua_body_air: f64,
    /// coolant inlet temperature (upwind neighbour) \[K\]
    pub inlet: f64,
}

impl TmsModel {
    /// Offset of the coolant cells.
    #[inline]
    pub fn cell0(&self) -> usize {
        self.net.len()
    }
    /// Offset of the node temperatures.
    #[inline]
    pub fn node0(&self) -> usize {
        self.net.len() + self.cells.len()
    }
    /// Offset of the components' own states (those of comp c at comp0 + comps\[c\].state).
    #[inline]
    pub fn comp0(&self) -> usize {
        self.node0() + self.net.nodes.len()
    }
    /// Offset of the integrals.
    #[inline]
    pub fn integrals(&self) -> usize {
        self.comp0() + self.n_comp_states
    }
    /// Offset of the heat integral of report group `g`.
    #[inline]
    pub fn group_integral(&self, g: usize) -> usize {
        self.integrals() + integral::LEN + g
    }
    /// Number of states.
    pub fn len(&self) -> usize {
        self.integrals() + integral::LEN + self.groups.len()
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The own states of component `c` in state `x`.
    #[inline]
    pub fn own<'a>(&self, x: &'a [f64], c: usize) -> &'a [f64] {
        let cp = &self.comps[c];
        let k = self.comp0() + cp.state;
        &x[k..k + cp.n_states]
    }
    /// Index of the report group `name`.
    pub fn group_index(&self, name: &str) -> Option<usize> {
        self.groups.iter().position(|g| g == name)
    }
    /// Name of component `c`'s element.
    pub fn comp_name(&self, c: usize) -> &str {
        &self.net.elements[self.comps[c].element].name
    }

    /// Mean coolant temperature of element `e` in state `x` \[K\].
    #[inline]
    pub fn element_temp(&self, x: &[f64], e: usize) -> f64 {
        let r = &self.element_cells[e];
        let c0 = self.cell0();
        let mut s = 0.0;
        for i in r.clone() {
            s += x[c0 + i];
        }
        s / r.len() as f64
    }

    /// The states (in this model's own numbering) upwind of cell `i` of branch `b`: for flow
    /// ≥ 0 (the previous cell, or the branch's `from` node) and for flow < 0 (the next cell, or
    /// its `to` node).
    #[inline]
    pub fn upwind_states(&self, b: usize, i: usize) -> [usize; 2] {
        let r = &self.branch_cells[b];
        let (c0, n0) = (self.cell0(), self.node0());
        let br = &self.net.branches[b];
        [if i == r.start { n0 + br.from } else { c0 + i - 1 }, if i + 1 == r.end { n0 + br.to } else { c0 + i + 1 }]
    }

    /// Temperature upwind of cell `i` of branch `b` for flow `q` \[K\].
    #[inline]
    pub fn upwind(&self, x: &[f64], b: usize, i: usize, q: f64) -> f64 {
        let r = &self.branch_cells[b];
        let c0 = self.cell0();
        let br = &self.net.branches[b];
        if q >= 0.0 {
            if i == r.start { x[self.node0() + br.from] } else { x[c0 + i - 1] }
        } else if i + 1 == r.end {
            x[self.node0() + br.to]
        } else {
            x[c0 + i + 1]
        }
    }

    /// What component `c`'s part sees in state `x` for inputs `u`.
    #[inline]
    pub fn view<'a>(&'a self, x: &'a [f64], c: usize, u: &'a TmsInputs) -> ThermalView<'a> {
        let cp = &self.comps[c];
        let q = x[self.net.q_index(cp.branch)];
        let first = self.cell0() + cp.cell;
        ThermalView {
            fluid: x[first],
            cells: &x[first..first + cp.n_cells],
            flow: q,
            mass_flow: self.rho * q.abs(),
            inlet: cp.inlet(x, q),
            own: self.own(x, c),
            coolant: &self.net.coolant,
            viscosity: &self.net.viscosity,
            inputs: u,
            speed: SpeedPos::of(u.vehicle_speed),
            air_density: Air.density(u.ambient),
            air_cp: Air.cp(u.ambient),
            air_volumetric_capacity: Self::air_volumetric_capacity(),
        }
    }

    /// Heat-transfer state of component `c` (for reports).
    pub fn comp_flows(&self, x: &[f64], c: usize, u: &TmsInputs) -> CompFlows {
        let v = self.view(x, c, u);
        let (ua_fluid_body, ua_body_air) = self.parts[c].conductances(&v);
        CompFlows { ua_fluid_body, ua_body_air, inlet: v.inlet }
    }

    /// Heat power of component `c` for the inputs \[W\].
    #[inline]
    pub fn comp_heat(&self, c: usize, u: &TmsInputs) -> f64 {
        match self.comps[c].heat {
            Some(s) => u.heat[s],
            None => 0.0,
        }
    }

    /// Right-hand side of this model's states `x` into `dx` for inputs `u`.
    pub fn rhs_into(&self, x: &[f64], u: &TmsInputs, dx: &mut [f64]) {
        let net = &self.net;
        let nh = net.len();
        let c0 = self.cell0();
        let n0 = self.node0();
        let k0 = self.comp0();
        let i0 = self.integrals();
        let cool = &net.coolant;
        // hydraulics, with each element at its cells' mean temperature
        let ps = net.pump_states(&x[..nh]);
        net.rhs_with(&x[..nh], &ps, |e| self.element_temp(x, e), &mut dx[..nh]);
        // advection: heat rates accumulate in dx, divided by the capacities at the end
        for v in &mut dx[c0..k0] {
            *v = 0.0;
        }
        for (b, br) in net.branches.iter().enumerate() {
            let q = x[net.q_index(b)];
            let m = self.rho * q.abs();
            let r = self.branch_cells[b].clone();
            // along the flow, each cell receives the enthalpy of its upwind neighbour (see
            // `upwind`), the first one its inflow node's
            let forward = q >= 0.0;
            let (inflow, outflow) = if forward { (br.from, br.to) } else { (br.to, br.from) };
            let mut h_up = cool.enthalpy(x[n0 + inflow]);
            for k in 0..r.len() {
                let i = if forward { r.start + k } else { r.end - 1 - k };
                let h = cool.enthalpy(x[c0 + i]);
                dx[c0 + i] += m * (h_up - h);
                h_up = h;
            }
            // the branch's outflow (its last cell along the flow) mixes into its downstream node
            dx[n0 + outflow] += m * (h_up - cool.enthalpy(x[n0 + outflow]));
        }
        // sources in cells: hoses to ambient, pumps' electric power
        let mut ambient_loss = 0.0;
        let mut pump_power = 0.0;
        for (i, cell) in self.cells.iter().enumerate() {
            let t = x[c0 + i];
            if cell.ua_ambient > 0.0 {
                let q = cell.ua_ambient * (t - u.ambient);
                dx[c0 + i] -= q;
                ambient_loss += q;
            }
            if let Some(p) = cell.pump {
                dx[c0 + i] += ps[p].power;
                pump_power += ps[p].power;
            }
        }
        // components with masses of their own
        let g0 = i0 + integral::LEN;
        for v in &mut dx[g0..g0 + self.groups.len()] {
            *v = 0.0;
        }
        let mut drive_heat = 0.0;
        let mut radiator_heat = 0.0;
        let mut above = false;
        let (air_density, air_cp, air_cap) =
            (Air.density(u.ambient), Air.cp(u.ambient), Self::air_volumetric_capacity());
        let speed = SpeedPos::of(u.vehicle_speed);
        for (cp, part) in self.comps.iter().zip(&self.parts) {
            let q = x[net.q_index(cp.branch)];
            let v = ThermalView {
                fluid: x[c0 + cp.cell],
                cells: &x[c0 + cp.cell..c0 + cp.cell + cp.n_cells],
                flow: q,
                mass_flow: self.rho * q.abs(),
                inlet: cp.inlet(x, q),
                own: &x[k0 + cp.state..k0 + cp.state + cp.n_states],
                coolant: cool,
                viscosity: &net.viscosity,
                inputs: u,
                speed,
                air_density,
                air_cp,
                air_volumetric_capacity: air_cap,
            };
            let p = match cp.heat {
                Some(s) => u.heat[s],
                None => 0.0,
            };
            drive_heat += p;
            above |= v.inlet > cp.max_inlet_temp;
            // cells come before the components' own states
            let (dx_cells, dx_own) = dx.split_at_mut(k0);
            let air_out = part.rhs_cells(
                &v,
                p,
                &mut dx_own[cp.state..cp.state + cp.n_states],
                &mut dx_cells[c0 + cp.cell..c0 + cp.cell + cp.n_cells],
            );
            if cp.rejects_heat {
                radiator_heat += air_out;
            } else {
                ambient_loss += air_out;
            }
            dx[g0 + cp.group] += p;
        }
        // capacities
        for (i, cell) in self.cells.iter().enumerate() {
            dx[c0 + i] /= cell.mass * cool.cp(x[c0 + i]);
        }
        for (n, m) in self.node_mass.iter().enumerate() {
            dx[n0 + n] /= m * cool.cp(x[n0 + n]);
        }
        dx[i0 + integral::DRIVE_HEAT] = drive_heat;
        dx[i0 + integral::PUMP] = pump_power;
        dx[i0 + integral::RADIATOR] = radiator_heat;
        dx[i0 + integral::AMBIENT] = ambient_loss;
        dx[i0 + integral::ABOVE_DERATING] = if above { 1.0 } else { 0.0 };
    }

    /// Heat capacity per volume of the components' air masses, ρ c_p at the reference
    /// temperature of the coolant masses (the air mass is a fixed, open volume; its storage
    /// is a few tens of J/K, so a constant capacity keeps the energy balance exact)
    /// \[J/(m³·K)\].
    #[inline]
    pub fn air_volumetric_capacity() -> f64 {
        let t = crate::units::c_to_k(build::RHO_REF_C);
        Air.density(t) * Air.cp(t)
    }

    /// Heat stored in the model's masses relative to every mass at `t_ref` \[K\] \[J\]
    /// (the time-series column `stored_heat_kj` is this at [`TmsModel::heat_reference`]).
    pub fn heat_content(&self, x: &[f64], t_ref: f64) -> f64 {
        let cool = &self.net.coolant;
        let (c0, n0) = (self.cell0(), self.node0());
        let h_ref = cool.enthalpy(t_ref);
        let mut e = 0.0;
        for (i, cell) in self.cells.iter().enumerate() {
            e += cell.mass * (cool.enthalpy(x[c0 + i]) - h_ref);
        }
        for (n, m) in self.node_mass.iter().enumerate() {
            e += m * (cool.enthalpy(x[n0 + n]) - h_ref);
        }
        let refs = [t_ref; MAX_PART_STATES];
        for c in 0..self.comps.len() {
            let own = self.own(x, c);
            if own.len() <= MAX_PART_STATES {
                self.parts[c].stored_heat(own, &refs[..own.len()], &mut e);
            } else {
                self.parts[c].stored_heat(own, &vec![t_ref; own.len()], &mut e);
            }
        }
        e
    }

    /// Heat stored in the model's masses relative to `x0` \[J\].
    pub fn stored_heat(&self, x: &[f64], x0: &[f64]) -> f64 {
        let cool = &self.net.coolant;
        let (c0, n0) = (self.cell0(), self.node0());
        let mut e = 0.0;
        for (i, cell) in self.cells.iter().enumerate() {
            e += cell.mass * (cool.enthalpy(x[c0 + i]) - cool.enthalpy(x0[c0 + i]));
        }
        for (n, m) in self.node_mass.iter().enumerate() {
            e += m * (cool.enthalpy(x[n0 + n]) - cool.enthalpy(x0[n0 + n]));
        }
        for c in 0..self.comps.len() {
            self.parts[c].stored_heat(self.own(x, c), self.own(x0, c), &mut e);
        }
        e
    }

    /// Jacobian pattern of this model (offset `off` in the full state); `input_states` are
    /// states of the caller the inputs depend on (drive speed, integrator: they set heat
    /// powers and vehicle speed), read by the component and integral rows.
    pub fn pattern_into(&self, pat: &mut Pattern, off: usize, input_states: &[usize]) {
        self.pattern_with(pat, off, input_states, true);
    }

    /// The entries the implicit stages keep ([`crate::system::OdeSystem::jacobian_pattern`]):
    /// the hydraulic block and the thermal block, without the couplings between them (the
    /// flows' dependence on coolant temperature through viscosity, the temperatures'
    /// dependence on flows through advection, conductances and pump heat) and without input
    /// states. The couplings are not stiff, and the eigenvalues of a block-triangular matrix
    /// are those of its diagonal blocks: the stiff modes are all kept.
    pub fn jacobian_pattern_into(&self, pat: &mut Pattern, off: usize) {
        self.pattern_with(pat, off, &[], false);
    }

    /// The state index (in the caller's numbering) of a part's local state.
    fn local_index(&self, off: usize, c: usize, l: Local) -> Option<usize> {
        let cp = &self.comps[c];
        match l {
            Local::Fluid => Some(off + self.cell0() + cp.cell),
            Local::Cell(i) if i < cp.n_cells => Some(off + self.cell0() + cp.cell + i),
            Local::Cell(_) => None,
            Local::Own(i) if i < cp.n_states => Some(off + self.comp0() + cp.state + i),
            Local::Own(_) => None,
            Local::Flow => Some(off + self.net.q_index(cp.branch)),
            // two states (one per flow direction): `pattern_with` adds both
            Local::Inlet | Local::Inputs => None,
        }
    }

    fn pattern_with(&self, pat: &mut Pattern, off: usize, input_states: &[usize], coupling: bool) {
        let viscosity = coupling;
        let net = &self.net;
        let (c0, n0, i0) = (self.cell0(), self.node0(), self.integrals());
        net.pattern_into(pat, off, |e| {
            if viscosity { self.element_cells[e].clone().map(|i| off + c0 + i).collect() } else { Vec::new() }
        });
        let pump_deps = |p: usize| -> Vec<usize> {
            let pump = &net.pumps[p];
            let mut d: Vec<usize> = pump.serves.iter().map(|&b| off + net.q_index(b)).collect();
            d.push(off + net.q_index(pump.branch));
            d.push(off + net.z_index(p));
            d
        };
        for (b, br) in net.branches.iter().enumerate() {
            let r = self.branch_cells[b].clone();
            let q = off + net.q_index(b);
            for i in r.clone() {
                let row = off + c0 + i;
                if coupling {
                    pat.add(row, q);
                }
                if i > r.start {
                    pat.add(row, row - 1)
                } else {
                    pat.add(row, off + n0 + br.from)
                }
                if i + 1 < r.end {
                    pat.add(row, row + 1)
                } else {
                    pat.add(row, off + n0 + br.to)
                }
                if let Some(p) = self.cells[i].pump
                    && coupling
                {
                    pat.add_all(row, pump_deps(p));
                }
            }
            for (node, cell) in [(br.to, r.end - 1), (br.from, r.start)] {
                let row = off + n0 + node;
                if coupling {
                    pat.add(row, q);
                }
                pat.add(row, off + c0 + cell);
            }
        }
        let ii = |k: usize| off + i0 + k;
        for (c, cp) in self.comps.iter().enumerate() {
            let mut lp = LocalPattern::default();
            self.parts[c].pattern(&mut lp);
            for &(row, col) in &lp.entries {
                let Some(r) = self.local_index(off, c, row).filter(|_| !matches!(row, Local::Flow | Local::Inputs))
                else {
                    continue;
                };
                match col {
                    Local::Inputs => pat.add_all(r, input_states.iter().copied()),
                    Local::Inlet => pat.add_all(r, cp.upwind.iter().map(|&k| off + k)),
                    Local::Flow if !coupling => {}
                    _ => {
                        if let Some(k) = self.local_index(off, c, col) {
                            pat.add(r, k);
                        }
                    }
                }
            }
            for &col in &lp.air_out {
                if let Some(k) = self.local_index(off, c, col) {
                    pat.add(ii(integral::RADIATOR), k);
                    pat.add(ii(integral::AMBIENT), k);
                }
            }
            // the air streams depend on the vehicle speed (integral rows are left out of the
            // colouring: this changes no Jacobian)
            pat.add_all(ii(integral::RADIATOR), input_states.iter().copied());
            pat.add_all(ii(integral::AMBIENT), input_states.iter().copied());
            let [up, down] = cp.upwind;
            pat.add_all(ii(integral::ABOVE_DERATING), [off + up, off + down, off + net.q_index(cp.branch)]);
        }
        for (i, cell) in self.cells.iter().enumerate() {
            if cell.ua_ambient > 0.0 {
                pat.add(ii(integral::AMBIENT), off + c0 + i);
            }
        }
        for p in 0..net.pumps.len() {
            pat.add_all(ii(integral::PUMP), pump_deps(p));
        }
        pat.add_all(ii(integral::DRIVE_HEAT), input_states.iter().copied());
        for g in 0..self.groups.len() {
            pat.add_all(ii(integral::LEN + g), input_states.iter().copied());
        }
    }

    /// State descriptions.
    pub fn state_infos(&self) -> Vec<StateInfo> {
        let mut s = self.net.state_infos();
        for (e, r) in self.element_cells.iter().enumerate() {
            for (k, _) in r.clone().enumerate() {
                s.push(StateInfo::new(format!("temp.{}.{k}", self.net.elements[e].name), StateKind::Temperature));
            }
        }
        for n in &self.net.nodes {
            s.push(StateInfo::new(format!("temp.node.{}", n.name), StateKind::Temperature));
        }
        for (c, part) in self.parts.iter().enumerate() {
            let name = self.comp_name(c);
            for st in part.states() {
                s.push(StateInfo::new(format!("temp.{name}.{st}"), StateKind::Temperature));
            }
        }
        for n in ["drive_heat", "pump_energy", "radiator_heat", "ambient_loss", "time_above_derating"] {
            s.push(StateInfo::new(format!("integral.{n}"), StateKind::Integral));
        }
        for g in &self.groups {
            s.push(StateInfo::new(format!("integral.heat.{g}"), StateKind::Integral));
        }
        s
    }
}
