//! A three-mass heat exchanger divided into N cells along its coolant path
//! (`ThreeMassPart::cells`): its steady state against the analytic cross-flow solution, its
//! energy balance, and the second law (no cell below the air inlet).
//!
//! With constant conductances the continuous limit is analytic. Locally the coolant gives
//! q' = (T_f − T_amb) U' to the air through the body, 1/U = 1/UA_fb + 1/(ε_a C_a),
//! ε_a = 1 − exp(−UA_ba/C_a) (the air crosses each cell once, unmixed); along the tube
//! C_c dT_f/dx = −U' (T_f − T_amb), so Q = C_c (1 − exp(−U/C_c)) ΔT_in. For UA_fb → ∞ this is
//! the ε-NTU cross-flow effectiveness with the coolant mixed and the air unmixed. Each cell
//! exchanges at the coolant's mean temperature on that exponential profile
//! (`ThermalView::channel_mean`, the radiator's body along the path), so every N has the
//! exact steady state; mixed cells (exchanging at their outlet) had (1 + NTU/N)^−N in place of
//! exp(−NTU), an error falling like 1/N.

use evtms_core::component::three_mass::{Exchange, ThreeMassPart};
use evtms_core::component::{HeatSource, ThermalPart, ThermalView};
use evtms_core::fluid::Coolant;
use evtms_core::thermal::tables::viscosity_table;
use evtms_core::thermal::three_mass::AirStream;
use evtms_core::tms::TmsInputs;

/// Constant conductances: (UA_fb, UA_ba, air mass flow) \[W/K, W/K, kg/s\].
#[derive(Debug, Clone)]
struct Constant(f64, f64, f64);

impl Exchange for Constant {
    fn prepare(&mut self, _ambient: f64) {}
    const AIR_STREAM: AirStream = AirStream::Crossing;
    // a radiator's core: its temperature follows the coolant's along the tubes
    const BODY_ALONG_PATH: bool = true;
    fn exchange(&self, _v: &ThermalView, _t_air: f64) -> (f64, f64, f64) {
        (self.0, self.1, self.2)
    }
}

const AMBIENT: f64 = 318.15;
const INLET: f64 = 363.15;
const AIR_CP: f64 = 1007.0;

fn part(ex: Constant, cells: usize, k_heat_fluid: f64) -> ThreeMassPart<Constant> {
    ThreeMassPart {
        exchange: ex,
        k_heat_fluid,
        body_capacity: 5000.0,
        air_volume: 0.0146,
        max_inlet_temp: f64::INFINITY,
        heat: HeatSource::None,
        group: (2, "radiator"),
        station: None,
        rejects_heat: true,
        cells,
    }
}

/// The coolant flow of the tests but one \[m³/s\] (about 960 W/K of capacity rate).
const FLOW: f64 = 2.5e-4;

/// The coolant's reference density, with which the network makes a mass flow of a volume flow
/// \[kg/m³\].
fn rho_ref() -> f64 {
    Coolant.density(evtms_core::units::c_to_k(evtms_core::tms::build::RHO_REF_C))
}

/// Capacity rate of the coolant at `t` \[K\] and flow `q` \[m³/s\], as the part takes it \[W/K\].
fn capacity(t: f64, q: f64) -> f64 {
    rho_ref() * q.abs() * Coolant.cp(t)
}

/// `f(view)` with coolant cells `tf` and bodies `tb` at the flow [`FLOW`].
fn with_view<R>(tf: &[f64], tb: &[f64], f: impl FnOnce(&ThermalView) -> R) -> R {
    with_flow(tf, tb, FLOW, f)
}

/// `f(view)` with coolant cells `tf`, bodies `tb` and flow `q` \[m³/s\].
fn with_flow<R>(tf: &[f64], tb: &[f64], q: f64, f: impl FnOnce(&ThermalView) -> R) -> R {
    let (mu, u) = (viscosity_table(&Coolant), TmsInputs::idle(AMBIENT));
    let v = ThermalView {
        fluid: tf[0],
        cells: tf,
        flow: q,
        mass_flow: rho_ref() * q.abs(),
        inlet: INLET,
        own: tb,
        coolant: &Coolant,
        viscosity: &mu,
        inputs: &u,
        speed: evtms_core::thermal::tables::SpeedPos::of(u.vehicle_speed),
        air_density: 1.11,
        air_cp: AIR_CP,
        air_volumetric_capacity: 1150.0,
    };
    f(&v)
}

/// Residuals of cell `i`: coolant (advection from `t_up` at the capacity rate of flow `q` at
/// the cell's temperature, plus the exchange) \[W\] and body rate \[K/s\].
fn residual(p: &ThreeMassPart<Constant>, tf: &[f64], tb: &[f64], i: usize, t_up: f64, q: f64) -> [f64; 2] {
    let n = p.cells;
    let (mut dx_own, mut dx_cells) = (vec![0.0; n], vec![0.0; n]);
    with_flow(tf, tb, q, |v| p.rhs_cells(v, 0.0, &mut dx_own, &mut dx_cells));
    [capacity(tf[i], q) * (t_up - tf[i]) + dx_cells[i], dx_own[i]]
}

/// Steady state at coolant flow `q` \[m³/s\], cell by cell along the flow (Newton on each
/// cell's two equations, finite-difference Jacobian of the part's own right-hand side):
/// (coolant cells, bodies) \[K\].
fn steady(p: &ThreeMassPart<Constant>, q: f64) -> (Vec<f64>, Vec<f64>) {
    let n = p.cells;
    let (mut tf, mut tb) = (vec![INLET; n], vec![INLET; n]);
    let mut t_up = INLET;
    for i in 0..n {
        for _ in 0..4 {
            let r = residual(p, &tf, &tb, i, t_up, q);
            let h = 1e-3;
            let mut j = [[0.0; 2]; 2];
            for (k, col) in j.iter_mut().enumerate() {
                let (mut f2, mut b2) = (tf.clone(), tb.clone());
                if k == 0 {
                    f2[i] += h
                } else {
                    b2[i] += h
                }
                let r2 = residual(p, &f2, &b2, i, t_up, q);
                *col = [(r2[0] - r[0]) / h, (r2[1] - r[1]) / h];
            }
            // j[k] is column k: solve J d = −r
            let det = j[0][0] * j[1][1] - j[1][0] * j[0][1];
            let d0 = (-r[0] * j[1][1] + r[1] * j[1][0]) / det;
            let d1 = (-r[1] * j[0][0] + r[0] * j[0][1]) / det;
            tf[i] += d0;
            tb[i] += d1;
        }
        t_up = tf[i];
    }
    (tf, tb)
}

/// Heat the exchanger passes from coolant to air in steady state at flow `q` \[W\]: what the
/// cells' coolant loses along the flow.
fn duty(p: &ThreeMassPart<Constant>, q: f64) -> f64 {
    coolant_loss(&steady(p, q).0, q)
}

/// Heat the coolant loses through cells at `tf` \[K\] along the flow `q` from [`INLET`] \[W\].
fn coolant_loss(tf: &[f64], q: f64) -> f64 {
    let mut t_up = INLET;
    let mut lost = 0.0;
    for &t in tf {
        lost += capacity(t, q) * (t_up - t);
        t_up = t;
    }
    lost
}

/// The same exchanger in closed form, cell by cell: each cell's coolant outlet on the
/// exponential profile toward the air inlet, T_i − T_amb = (T_{i−1} − T_amb) e^(−U/(N C_i)),
/// C_i the capacity rate at T_i (solved by fixed point), and the heat its coolant loses \[W\].
fn duty_exact(u: f64, n: usize, q: f64) -> f64 {
    let (mut t_up, mut lost) = (INLET, 0.0);
    for _ in 0..n {
        let mut t = t_up;
        for _ in 0..60 {
            t = AMBIENT + (t_up - AMBIENT) * (-u / (n as f64 * capacity(t, q))).exp();
        }
        lost += capacity(t, q) * (t_up - t);
        t_up = t;
    }
    lost
}

/// ε-NTU of a cross-flow exchanger, coolant mixed, air unmixed: ε relative to C_min.
fn eps_cross_coolant_mixed(ua: f64, cc: f64, ca: f64) -> f64 {
    if cc <= ca {
        let (cr, ntu) = (cc / ca, ua / cc);
        1.0 - (-(1.0 - (-cr * ntu).exp()) / cr).exp()
    } else {
        let (cr, ntu) = (ca / cc, ua / ca);
        (1.0 - (-cr * (1.0 - (-ntu).exp())).exp()) / cr
    }
}

#[test]
fn every_cell_count_has_the_exact_steady_duty_of_the_cross_flow_exchanger() {
    // the radiator at the ARTEMIS peak: UA_ba 3530 W/K, C_air 2900 W/K; coolant about 960 W/K
    // (16 l/min) and, for the other order of capacities, about 3600 W/K (60 l/min)
    let ca = 2900.0;
    for q in [FLOW, FLOW * 3600.0 / 960.0] {
        // the body as good as the coolant (UA_fb → ∞): the textbook case
        let ex = Constant(1e9, 3530.0, ca / AIR_CP);
        let u = 1.0 / (1e-9 + 1.0 / (ca * (1.0 - (-3530.0f64 / ca).exp())));
        for n in [1, 2, 4, 8, 16, 32, 64] {
            let p = part(ex.clone(), n, 0.0);
            let got = duty(&p, q);
            let exact = duty_exact(u, n, q);
            assert!((got - exact).abs() < 1e-6 * exact, "q {q} n {n}: {got} against {exact}");
            // the textbook takes one capacity rate; the coolant's c_p falls by a few per cent
            // along the core, and a cell takes it at its outlet, so compare where the cells
            // resolve that: the textbook at the coolant's mean temperature
            if n >= 16 {
                let (tf, _) = steady(&p, q);
                let cc = capacity(0.5 * (INLET + tf[n - 1]), q);
                let textbook = eps_cross_coolant_mixed(3530.0, cc, ca) * cc.min(ca) * (INLET - AMBIENT);
                assert!(
                    (got - textbook).abs() < 5e-3 * textbook,
                    "q {q} n {n}: {got} against the textbook's {textbook}"
                );
            }
        }
    }
    // a finite coolant-side conductance in series: Q = C_c (1 − exp(−U/C_c)) ΔT at every N,
    // where mixed cells had C_c (1 − (1 + U/(N C_c))^−N) ΔT (10 % low at N = 1 here)
    let (ua_fb, ua_ba) = (1500.0, 3530.0);
    let u = 1.0 / (1.0 / ua_fb + 1.0 / (ca * (1.0 - (-ua_ba / ca).exp())));
    let cc = capacity(INLET, FLOW);
    let mixed_one = cc * (1.0 - 1.0 / (1.0 + u / cc)) * (INLET - AMBIENT);
    for n in [1, 4, 16, 64] {
        let got = duty(&part(Constant(ua_fb, ua_ba, ca / AIR_CP), n, 0.0), FLOW);
        let exact = duty_exact(u, n, FLOW);
        assert!((got - exact).abs() < 1e-6 * exact, "n {n}: {got} against {exact}");
        assert!(got > 1.05 * mixed_one, "n {n}: {got} against the mixed cell's {mixed_one}");
    }
}

#[test]
fn the_mean_along_a_channel_gives_its_exact_heat_and_lies_between_inlet_and_outlet() {
    // a channel at one wall temperature: the outlet on the exponential profile; UA (T̄ − T_w)
    // must be the heat the coolant loses, C (T_in − T_out), at any NTU
    let t_wall = 330.0;
    for q in [1e-7, 1e-5, FLOW, 1e-2] {
        for ua in [0.1, 10.0, 600.0, 1e5] {
            let c = capacity(INLET, q);
            // the capacity is taken at the outlet: iterate the outlet to it
            let mut t_out = INLET;
            for _ in 0..60 {
                t_out = t_wall + (INLET - t_wall) * (-ua / capacity(t_out, q)).exp();
            }
            let mean = with_flow(&[t_out], &[t_wall], q, |v| v.channel_mean(ua, 1));
            let heat = capacity(t_out, q) * (INLET - t_out);
            assert!((ua * (mean - t_wall) - heat).abs() <= 1e-9 * heat.max(1e-9 * c), "q {q} ua {ua}");
            assert!(mean >= t_out && mean <= INLET, "q {q} ua {ua}: {mean}");
        }
    }
    // no flow: the cell exchanges at its own temperature (a mixed volume); no conductance and
    // no flow: no NaN
    assert_eq!(with_flow(&[340.0], &[t_wall], 0.0, |v| v.channel_mean(600.0, 1)), 340.0);
    assert_eq!(with_flow(&[340.0], &[t_wall], 0.0, |v| v.channel_mean(0.0, 1)), 340.0);
}

#[test]
fn the_inlet_weight_falls_smoothly_from_a_half_to_zero() {
    use evtms_core::thermal::three_mass::upwind_weight;
    assert_eq!(upwind_weight(0.0), 0.5);
    assert_eq!(upwind_weight(f64::INFINITY), 0.0);
    assert_eq!(upwind_weight(f64::NAN), 0.0);
    // continuous where the series and the closed form meet, and where 1/N takes over
    for at in [0.25, 700.0] {
        let (a, b) = (upwind_weight(at * (1.0 - 1e-12)), upwind_weight(at * (1.0 + 1e-12)));
        assert!((a - b).abs() < 1e-12, "{at}: {a} {b}");
    }
    // decreasing; against an independent evaluation (expm1) across the range
    let mut last = 0.5;
    for k in 0..400 {
        let n = 10f64.powf(-6.0 + k as f64 * 0.025);
        let w = upwind_weight(n);
        assert!(w < last || (w - last).abs() < 1e-15, "{n}");
        assert!((w - (1.0 / n - 1.0 / n.exp_m1())).abs() < 1e-9, "{n}: {w}");
        last = w;
    }
}

#[test]
fn the_cells_conserve_energy_and_none_falls_below_the_air_inlet() {
    let ex = Constant(1500.0, 3530.0, 2900.0 / AIR_CP);
    for n in [1, 3, 8, 64] {
        // an arbitrary state with heat: what the cells gain plus what the air takes is the heat
        let p = part(ex.clone(), n, 0.3);
        let x = |i: usize| i as f64 / n as f64;
        let tf: Vec<f64> = (0..n).map(|i| 360.0 - 20.0 * x(i)).collect();
        let tb: Vec<f64> = (0..n).map(|i| 350.0 - 15.0 * x(i) + 3.0 * (i % 2) as f64).collect();
        let (mut dx_own, mut dx_cells) = (vec![0.0; n], vec![0.0; n]);
        let air = with_view(&tf, &tb, |v| p.rhs_cells(v, 800.0, &mut dx_own, &mut dx_cells));
        let stored: f64 = dx_cells.iter().sum::<f64>() + dx_own.iter().sum::<f64>() * p.body_capacity / n as f64;
        assert!((stored + air - 800.0).abs() < 1e-9 * 800.0, "n {n}: {stored} + {air}");
        assert!(air > 0.0);
        // the stored heat counts every body cell at C_b/N
        let mut e = 0.0;
        p.stored_heat(&tb, &vec![AMBIENT; n], &mut e);
        let expect: f64 = tb.iter().map(|t| (t - AMBIENT) * p.body_capacity / n as f64).sum();
        assert!((e - expect).abs() < 1e-9 * expect);
        // steady state: every coolant and body cell between the air inlet and the coolant
        // inlet, falling along the flow; what the coolant loses leaves with the air
        let p = part(ex.clone(), n, 0.0);
        let (tf, tb) = steady(&p, FLOW);
        for i in 0..n {
            assert!(tf[i] > AMBIENT && tb[i] > AMBIENT && tf[i] < INLET && tb[i] < tf[i], "n {n} cell {i}");
            if i > 0 {
                assert!(tf[i] < tf[i - 1] && tb[i] < tb[i - 1]);
            }
        }
        let mut out = [0.0; 6];
        let o = with_view(&tf, &tb, |v| p.observe(v, &mut out));
        let lost = coolant_loss(&tf, FLOW);
        assert!((o.air_out - lost).abs() < 1e-6 * lost, "n {n}: {} {lost}", o.air_out);
        // the mixed air outlet lies between the air inlet and the warmest body
        assert!(out[3] + 273.15 > AMBIENT && out[3] + 273.15 < tb[0]);
        // reported: the coolant outlet, the mean body, conductances summed over the cells
        assert!((out[1] + 273.15 - tf[n - 1]).abs() < 1e-9);
        assert!((out[4] - 1500.0).abs() < 1e-9 && (out[5] - 3530.0).abs() < 1e-9);
    }
}

#[test]
fn one_cell_is_the_single_cell_equations_exactly() {
    let p = part(Constant(1500.0, 3530.0, 2.8), 1, 0.3);
    let (tf, tb) = ([355.0], [349.0]);
    let (mut a, mut b, mut c) = ([0.0], [0.0], [0.0]);
    let air = with_view(&tf, &tb, |v| p.rhs_cells(v, 500.0, &mut a, &mut c));
    let h = with_view(&tf, &tb, |v| p.rhs(v, 500.0, &mut b));
    assert_eq!((a[0], c[0], air), (b[0], h.fluid, h.air_out));
    assert_eq!(p.states(), &["body"]);
    assert_eq!(part(Constant(1.0, 1.0, 1.0), 3, 0.0).states(), &["body", "body_1", "body_2"]);
}

#[test]
fn reversed_flow_runs_through_the_cells_the_other_way() {
    // the same exchanger and state with the flow reversed and the cells mirrored: every cell's
    // rates are the mirrored ones, the heat to the air is the same, and each cell's mean reads
    // its upwind neighbour along the flow (the component's inlet for the last cell)
    let n = 4;
    let p = part(Constant(1500.0, 3530.0, 2900.0 / AIR_CP), n, 0.0);
    let tf = [352.0, 347.0, 343.5, 340.0];
    let tb = [349.0, 345.0, 341.0, 338.5];
    let (rf, rb): (Vec<f64>, Vec<f64>) = (tf.iter().rev().copied().collect(), tb.iter().rev().copied().collect());
    let (mut own_f, mut cells_f) = (vec![0.0; n], vec![0.0; n]);
    let (mut own_r, mut cells_r) = (vec![0.0; n], vec![0.0; n]);
    let air_f = with_flow(&tf, &tb, FLOW, |v| p.rhs_cells(v, 0.0, &mut own_f, &mut cells_f));
    let air_r = with_flow(&rf, &rb, -FLOW, |v| p.rhs_cells(v, 0.0, &mut own_r, &mut cells_r));
    assert!((air_f - air_r).abs() < 1e-9 * air_f, "{air_f} {air_r}");
    for i in 0..n {
        let j = n - 1 - i;
        assert!((own_f[i] - own_r[j]).abs() < 1e-12 && (cells_f[i] - cells_r[j]).abs() < 1e-9 * cells_f[i].abs());
    }
    // the inlet reaches the first cell along the flow only: the last in branch order when reversed
    let (mut own_hot, mut cells_hot) = (vec![0.0; n], vec![0.0; n]);
    with_flow(&rf, &rb, -FLOW, |v| {
        let hot = ThermalView { inlet: v.inlet + 5.0, ..*v };
        p.rhs_cells(&hot, 0.0, &mut own_hot, &mut cells_hot)
    });
    for i in 0..n - 1 {
        assert_eq!((own_hot[i], cells_hot[i]), (own_r[i], cells_r[i]), "cell {i}");
    }
    assert!(cells_hot[n - 1] < cells_r[n - 1] && own_hot[n - 1] > own_r[n - 1]);
}
