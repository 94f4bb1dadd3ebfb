//! The coolant network's steady operating point under flow control, solved directly: the
//! start of every run and the answer of `evtms hydraulics`.

use evtms_core::hydraulic::{Network, PumpMode, SteadyProblem};
use evtms_solve::newton::{NewtonError, NewtonOptions, NewtonReport, newton};

/// Initial controller command when starting from rest.
pub const CMD0: f64 = 0.5;

/// Why no operating point was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SteadyError {
    /// Newton failed.
    #[error("steady state: {0}")]
    Newton(#[from] NewtonError),
    /// The choice of binding branches and limits did not settle.
    #[error("steady state: pump modes did not settle in {0} passes")]
    Modes(usize),
}

fn most_demanding(net: &Network, p: usize, q: &[f64]) -> (usize, f64) {
    let mut best = (net.pumps[p].serves[0], f64::NEG_INFINITY);
    for &b in &net.pumps[p].serves {
        let qmin = net.branches[b].min_flow;
        if qmin > 0.0 {
            let e = (qmin - q[b]) / qmin;
            if e > best.1 {
                best = (b, e);
            }
        }
    }
    best
}

/// Solves the steady operating point directly: Newton on the algebraic equations of
/// [`SteadyProblem`], inside an active-set loop that makes each pump serve its most
/// demanding branch, or sit at its command or power limit when that branch cannot be served.
/// Returns the dynamic state at that point (pressure level: Σ C_n P_n = 0, gauge) and the
/// Newton counters.
pub fn solve_steady(net: &Network, temps: Vec<f64>) -> Result<(Vec<f64>, NewtonReport), SteadyError> {
    let modes = (0..net.pumps.len())
        .map(|p| {
            let b = net.pumps[p]
                .serves
                .iter()
                .copied()
                .max_by(|&a, &b| net.branches[a].min_flow.total_cmp(&net.branches[b].min_flow))
                .expect("serves");
            PumpMode::Binding(b)
        })
        .collect();
    let mut prob = SteadyProblem { net, temps, modes };
    let mut u = prob.guess();
    let scale = prob.scales();
    let mut total = NewtonReport::default();
    let nq = net.branches.len() + net.nodes.len();
    for _pass in 0..4 * (net.pumps.len() + 2) {
        let rep = newton(|u, r| prob.residual(u, r), &mut u, &scale, NewtonOptions::default())?;
        total.iterations += rep.iterations;
        total.evals += rep.evals;
        total.residual = rep.residual;
        let mut changed = false;
        for p in 0..net.pumps.len() {
            let q = u[net.pumps[p].branch];
            let cmd = u[nq + p];
            let lim = net.pumps[p].model.power_limited_cmd(q);
            let (worst, e) = most_demanding(net, p, &u);
            let new = match prob.modes[p] {
                PumpMode::Binding(_) if cmd > lim + 1e-9 => PumpMode::Limited,
                PumpMode::Binding(_) if cmd < -1e-9 => PumpMode::Fixed(0.0),
                PumpMode::Binding(b) if e > 1e-9 && worst != b => PumpMode::Binding(worst),
                PumpMode::Limited if e < -1e-9 => PumpMode::Binding(worst),
                PumpMode::Fixed(c) if c == 0.0 && e > 1e-9 => PumpMode::Binding(worst),
                m => m,
            };
            if new != prob.modes[p] {
                prob.modes[p] = new;
                changed = true;
            }
        }
        if !changed {
            return Ok((prob.dynamic_state(&u, 0.0), total));
        }
    }
    Err(SteadyError::Modes(4 * (net.pumps.len() + 2)))
}
