//! The hydraulics study: a layout's coolant network at a uniform coolant temperature, its
//! start-up transient, and its steady operating point under flow control.

use crate::drive::SolverSummary;
use evtms_core::circuit::Layout;
use evtms_core::hydraulic::{FlowKind, Network};
use evtms_core::system::{Observed, OdeSystem, OutputSpec, Pattern, Scheduled, StateInfo};
use evtms_core::units::{m3s_to_lpm, pa_to_kpa};

use evtms_solve::rosenbrock::RosOptions;
use serde::Serialize;
use std::time::Instant;

/// The network of a layout at one coolant temperature.
#[derive(Debug, Clone)]
pub struct HydraulicSystem {
    /// the network
    pub net: Network,
    /// coolant temperature everywhere \[K\]
    pub temp_k: f64,
}

impl OdeSystem for HydraulicSystem {
    fn len(&self) -> usize {
        self.net.len()
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        let t = self.temp_k;
        self.net.rhs_into(x, |_| t, dx)
    }
    fn pattern(&self) -> Pattern {
        let mut p = Pattern::new(self.net.len());
        self.net.pattern_into(&mut p, 0, |_| Vec::new());
        p
    }
    fn states(&self) -> Vec<StateInfo> {
        self.net.state_infos()
    }
}

impl Scheduled for HydraulicSystem {
    fn enter_interval(&mut self, _t: f64) -> f64 {
        f64::INFINITY
    }
}

impl Observed for HydraulicSystem {
    fn outputs(&self) -> Vec<OutputSpec> {
        fn o(name: impl Into<String>, unit: &'static str) -> OutputSpec {
            OutputSpec::new(name, unit)
        }
        let mut v = vec![o("time_s", "s")];
        v.extend(self.net.branches.iter().map(|b| o(format!("flow_{}_lpm", b.name), "l/min")));
        v.extend(self.net.nodes.iter().map(|n| o(format!("pressure_{}_kpa", n.name), "kPa")));
        for p in &self.net.pumps {
            v.push(o(format!("cmd_{}", p.name), "1"));
            v.push(o(format!("power_{}_w", p.name), "W"));
        }
        v
    }
    fn observe(&self, t: f64, x: &[f64], out: &mut [f64]) {
        let n = &self.net;
        out[0] = t;
        let mut k = 1;
        for b in 0..n.branches.len() {
            out[k] = m3s_to_lpm(x[n.q_index(b)]);
            k += 1;
        }
        for i in 0..n.nodes.len() {
            out[k] = pa_to_kpa(x[n.p_index(i)]);
            k += 1;
        }
        for p in 0..n.pumps.len() {
            let s = n.pump_state(p, x);
            out[k] = s.cmd;
            out[k + 1] = s.power;
            k += 2;
        }
    }
}

/// One pump at the operating point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PumpPoint {
    /// pump name
    pub name: String,
    /// command (PWM duty) \[-\]
    pub cmd: f64,
    /// flow \[l/min\]
    pub flow_lpm: f64,
    /// pressure rise \[kPa\]
    pub dp_kpa: f64,
    /// efficiency \[-\]
    pub efficiency: f64,
    /// electric power \[W\]
    pub electric_power_w: f64,
    /// hydraulic power Δp·Q \[W\]
    pub hydraulic_power_w: f64,
    /// at its command or power limit
    pub saturated: bool,
}

/// One component (or hose) at the operating point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComponentPoint {
    /// element name
    pub name: String,
    /// `motor`, `inverter`, `radiator`, `pipe` or `pump`
    pub kind: String,
    /// flow \[l/min\]
    pub flow_lpm: f64,
    /// pressure drop along the flow (negative for a pump) \[kPa\]
    pub dp_kpa: f64,
}

/// One branch at the operating point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BranchPoint {
    /// branch name
    pub name: String,
    /// flow \[l/min\]
    pub flow_lpm: f64,
    /// required minimum \[l/min\] (0: none)
    pub min_flow_lpm: f64,
    /// flow meets the minimum
    pub ok: bool,
}

/// Steady operating point (`evtms hydraulics --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HydraulicsSummary {
    /// layout name
    pub layout: String,
    /// coolant temperature \[°C\]
    pub coolant_temp_c: f64,
    /// every branch meets its minimum flow
    pub feasible: bool,
    /// electric power of all pumps \[W\]
    pub total_pump_power_w: f64,
    /// hydraulic power of all pumps \[W\]
    pub total_hydraulic_power_w: f64,
    /// pumps
    pub pumps: Vec<PumpPoint>,
    /// components and hoses
    pub components: Vec<ComponentPoint>,
    /// branches
    pub branches: Vec<BranchPoint>,
    /// branches below their minimum flow
    pub short_branches: Vec<String>,
    /// largest node imbalance |ΣQ| relative to the node's throughput \[-\]
    pub node_balance_max: f64,
    /// |hydraulic power − Σ dissipation| / hydraulic power \[-\]
    pub power_balance_error: f64,
    /// wall-clock time of the solution \[s\]
    pub wall_time_s: f64,
    /// integrator counters
    pub solver: SolverSummary,
}

/// Integrator settings for transients (`--transient-s`).
pub fn transient_options() -> RosOptions {
    RosOptions {
        rtol: 1e-4,
        atol_scale: 1.0,
        h_init: 1e-4,
        h_max: 0.05,
        h_min: 1e-12,
        jacobian_max_age: 10,
        ..Default::default()
    }
}

pub use evtms_model::steady::{CMD0, SteadyError, solve_steady};

/// Largest |Σ Q| at a node relative to the flow through it \[-\].
pub fn balance(net: &Network, x: &[f64]) -> f64 {
    let nn = net.nodes.len();
    let mut sum = vec![0.0; nn];
    let mut thru = vec![0.0; nn];
    for (b, br) in net.branches.iter().enumerate() {
        let q = x[net.q_index(b)];
        sum[br.from] -= q;
        sum[br.to] += q;
        thru[br.from] += q.abs();
        thru[br.to] += q.abs();
    }
    (0..nn).map(|n| sum[n].abs() / thru[n].max(1e-12)).fold(0.0, f64::max)
}

fn kind_name(layout: &Layout, name: &str) -> &'static str {
    layout.elements().find(|e| e.name == name).map(|e| e.component.type_name()).unwrap_or("pipe")
}

/// Summarises the operating point `x` of `sys` (built from `layout`).
pub fn summarize(layout: &Layout, sys: &HydraulicSystem, x: &[f64]) -> HydraulicsSummary {
    let net = &sys.net;
    let t = sys.temp_k;
    let pumps: Vec<PumpPoint> = (0..net.pumps.len())
        .map(|p| {
            let s = net.pump_state(p, x);
            PumpPoint {
                name: net.pumps[p].name.clone(),
                cmd: s.cmd,
                flow_lpm: m3s_to_lpm(s.flow),
                dp_kpa: pa_to_kpa(s.dp),
                efficiency: s.eta,
                electric_power_w: s.power,
                hydraulic_power_w: s.dp * s.flow,
                saturated: s.saturated,
            }
        })
        .collect();
    let mut dissipation = 0.0;
    let components: Vec<ComponentPoint> = net
        .elements
        .iter()
        .enumerate()
        .map(|(e, el)| {
            let q = x[net.q_index(net.element_branch[e])];
            let dp = net.element_dp(e, q, t, x);
            if !matches!(el.kind, FlowKind::Pump(_)) {
                dissipation += dp * q;
            }
            ComponentPoint {
                name: el.name.clone(),
                kind: kind_name(layout, &el.name).into(),
                flow_lpm: m3s_to_lpm(q),
                dp_kpa: pa_to_kpa(dp),
            }
        })
        .collect();
    let branches: Vec<BranchPoint> = net
        .branches
        .iter()
        .enumerate()
        .map(|(b, br)| {
            let q = x[net.q_index(b)];
            BranchPoint {
                name: br.name.clone(),
                flow_lpm: m3s_to_lpm(q),
                min_flow_lpm: m3s_to_lpm(br.min_flow),
                ok: q >= br.min_flow * (1.0 - 1e-6),
            }
        })
        .collect();
    let short: Vec<String> = branches.iter().filter(|b| !b.ok).map(|b| b.name.clone()).collect();
    let hyd: f64 = pumps.iter().map(|p| p.hydraulic_power_w).sum();
    HydraulicsSummary {
        layout: layout.name.clone(),
        coolant_temp_c: evtms_core::units::k_to_c(t),
        feasible: short.is_empty(),
        total_pump_power_w: pumps.iter().map(|p| p.electric_power_w).sum(),
        total_hydraulic_power_w: hyd,
        pumps,
        components,
        branches,
        short_branches: short,
        node_balance_max: balance(net, x),
        power_balance_error: ((hyd - dissipation) / hyd.max(1e-12)).abs(),
        wall_time_s: 0.0,
        solver: SolverSummary { steps: 0, rejected: 0, rhs_evals: 0, jacobians: 0, factorizations: 0 },
    }
}

/// Builds the network of `layout` at `temp_k`, solves the steady operating point, summarises.
pub fn operating_point(layout: &Layout, temp_k: f64) -> Result<(HydraulicsSummary, Vec<f64>), SteadyError> {
    let start = Instant::now();
    let sys = HydraulicSystem { net: layout.network(), temp_k };
    let (x, rep) = solve_steady(&sys.net, vec![temp_k; sys.net.elements.len()])?;
    let mut s = summarize(layout, &sys, &x);
    s.wall_time_s = start.elapsed().as_secs_f64();
    s.solver = SolverSummary {
        steps: rep.iterations,
        rejected: 0,
        rhs_evals: rep.evals,
        jacobians: rep.iterations,
        factorizations: rep.iterations,
    };
    Ok((s, x))
}
