//! The vehicle and e-drive model against analytic solutions and conservation laws.

use evtms_core::cycle::DriveCycle;
use evtms_core::powertrain::drive_model::idx;
use evtms_core::powertrain::{CycleDrive, DriveCommand, N_WHEELS};
use evtms_core::units::kmh_to_ms;
use evtms_io::cycles::builtin_cycle;
use evtms_io::vehicle::VehicleConfig;
use evtms_solve::rosenbrock::{RosOptions, Rosenbrock};
use evtms_solve::sink::MemorySink;
use evtms_study::drive::{DriveOptions, run_drive};

#[test]
fn constant_speed_cruise_balances_the_analytic_road_load() {
    let cfg = VehicleConfig::builtin();
    let v = kmh_to_ms(80.0);
    let cycle = DriveCycle::new("cruise", vec![0.0, 300.0], vec![v, v], None).unwrap();
    let mut model = CycleDrive::new(cfg.drive_model(), cycle.clone());
    let mut x = model.initial_state();
    let mut s = Rosenbrock::new(&model, RosOptions::default());
    use evtms_core::system::Scheduled;
    let te = model.enter_interval(0.0);
    s.advance(&model, 0.0, &mut x, te, |_, _, _, _| {}).unwrap();
    let e = model.model.eval(300.0, &x);
    let p = &cfg.vehicle;
    let road = 0.5 * p.drag_coefficient * p.frontal_area_m2 * p.air_density_kg_per_m3 * v * v
        + p.mass_kg * p.gravity_m_per_s2 * (p.rolling_f0 + p.rolling_kv_s2_per_m2 * v * v);
    let torque: f64 = e.split.torque.iter().sum();
    assert!((torque / p.wheel_radius_m - road).abs() < 1e-6 * road, "{} vs {road}", torque / p.wheel_radius_m);
    assert!((e.v - v).abs() < 1e-9);
    // equal split
    for i in 1..N_WHEELS {
        assert!((e.split.torque[i] - e.split.torque[0]).abs() < 1e-9);
    }
}

/// Coast-down: m_eff v' = −(m g f0 + (½ C_x A ρ + m g k_v) v²), i.e. v' = −(a + b v²):
/// v(t) = √(a/b) tan(atan(v0 √(b/a)) − √(ab) t).
#[test]
fn coast_down_matches_the_closed_form_and_a_fine_rk4() {
    let cfg = VehicleConfig::builtin();
    let p = cfg.vehicle.clone();
    let m_eff = p.effective_mass();
    let a = p.mass_kg * p.gravity_m_per_s2 * p.rolling_f0 / m_eff;
    let b = (0.5 * p.drag_coefficient * p.frontal_area_m2 * p.air_density_kg_per_m3
        + p.mass_kg * p.gravity_m_per_s2 * p.rolling_kv_s2_per_m2)
        / m_eff;
    let v0 = kmh_to_ms(100.0);
    let exact = |t: f64| (a / b).sqrt() * ((v0 * (b / a).sqrt()).atan() - (a * b).sqrt() * t).tan();
    // independent fine-step RK4 of the same ODE
    let f = |v: f64| -(a + b * v * v);
    let rk4 = |t_end: f64| {
        let h = 1e-3;
        let mut v = v0;
        for _ in 0..(t_end / h).round() as usize {
            let k1 = f(v);
            let k2 = f(v + 0.5 * h * k1);
            let k3 = f(v + 0.5 * h * k2);
            let k4 = f(v + h * k3);
            v += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        v
    };
    let mut model = cfg.drive_model();
    model.command = DriveCommand::Torques { torque: [0.0; N_WHEELS], brake_force: 0.0 };
    let mut x = model.initial_state(v0);
    // tight tolerances: this checks the model's equations, not the default accuracy
    let mut s = Rosenbrock::new(&model, RosOptions { rtol: 1e-8, atol_scale: 1e-4, ..Default::default() });
    let mut t = 0.0;
    for t_check in [30.0, 60.0, 120.0, 240.0] {
        t = s.advance(&model, t, &mut x, t_check, |_, _, _, _| {}).unwrap();
        let (ve, vr) = (exact(t_check), rk4(t_check));
        assert!((ve - vr).abs() < 1e-9, "closed form {ve} vs RK4 {vr}");
        assert!((x[idx::SPEED] - ve).abs() < 1e-5, "t = {t_check}: model {} vs exact {ve}", x[idx::SPEED]);
    }
    // the speed fell a lot: the test exercises drag and rolling resistance
    assert!(x[idx::SPEED] < 0.5 * v0);
}

/// Heat of every motor and inverter over a run, from the drive's final state \[J\].
fn drive_heat(x: &[f64]) -> f64 {
    (0..N_WHEELS).map(|i| x[idx::E_MOTOR_HEAT + i] + x[idx::E_INVERTER_HEAT + i]).sum()
}

fn drive(cycle: &str, opts: &DriveOptions) -> (evtms_study::drive::DriveResult, MemorySink) {
    let cfg = VehicleConfig::builtin();
    let c = builtin_cycle(cycle).unwrap();
    let mut mem = MemorySink::default();
    let r = run_drive(&cfg, &c, opts, &mut mem).unwrap();
    (r, mem)
}

#[test]
fn battery_energy_is_wheel_energy_plus_drive_losses() {
    for cycle in ["wltc", "artemis"] {
        let (r, _) = drive(cycle, &DriveOptions::default());
        let x = &r.state;
        let heat = drive_heat(x);
        let battery = x[idx::E_BATTERY];
        let mech = x[idx::E_MECH];
        assert!(
            (battery - (mech + heat)).abs() < 1e-6 * battery.abs(),
            "{cycle}: battery {battery} vs mech {mech} + losses {heat}"
        );
        // regeneration happened and was counted
        assert!(r.summary.wheel_braking_energy_kwh < -1.0, "{cycle}");
        // the wheel energies split the motors' and brakes' work
        let wheel = x[idx::E_TRACTION] + x[idx::E_BRAKING];
        assert!((wheel - (mech + x[idx::E_FRICTION])).abs() < 1e-6 * x[idx::E_TRACTION]);
    }
}

#[test]
fn cycle_statistics_match_the_published_figures() {
    let w = builtin_cycle("wltc").unwrap().stats();
    assert!((w.duration_s - 1800.0).abs() < 1e-9);
    assert!((w.distance_m * 1e-3 - 23.266).abs() < 1e-3, "{}", w.distance_m);
    let a = builtin_cycle("artemis").unwrap().stats();
    assert!((a.duration_s - 2075.0).abs() < 1e-9);
    assert!((a.distance_m * 1e-3 - 22.142).abs() < 1e-3, "{}", a.distance_m);
    // the paper: ARTEMIS accelerations up to 2.9 m/s², decelerations up to 4 m/s²
    assert!((a.accel_max - 2.9).abs() < 0.05 && (a.decel_max + 4.08).abs() < 0.01);
}

#[test]
fn speed_tracking_error_is_below_1_kmh_where_the_envelope_does_not_saturate() {
    for cycle in ["wltc", "artemis"] {
        let (r, mem) = drive(cycle, &DriveOptions::default());
        let err = mem.series("speed_error_kmh").unwrap();
        let lim = mem.series("torque_limited").unwrap();
        let mut worst: f64 = 0.0;
        let mut since_limited = usize::MAX / 2;
        for (e, l) in err.iter().zip(&lim) {
            since_limited = if *l > 0.5 { 0 } else { since_limited + 1 };
            // 2 s of recovery after a saturation (20 samples at 10 Hz)
            if since_limited > 20 {
                worst = worst.max(e.abs());
            }
        }
        assert!(worst < 1.0, "{cycle}: {worst} km/h");
        assert!((r.summary.distance_km - r.summary.cycle_distance_km).abs() < 1e-3, "{cycle}");
    }
}

#[test]
fn energy_integrals_agree_with_a_tight_tolerance_run() {
    // Integrals are outside the error norm: their accuracy follows from the step sizes. For a
    // pure integral ROS2 is the trapezoidal rule, error −h³g''/12 per step; it concentrates
    // where heat power rises steeply from standstill. 1 % is far below the uncertainty of the
    // loss maps themselves (docs/solver.md).
    let (loose, _) = drive("artemis", &DriveOptions::default());
    let tight_opts = DriveOptions {
        ros: RosOptions { rtol: 1e-8, atol_scale: 1e-4, h_max: 0.05, ..Default::default() },
        ..Default::default()
    };
    let (tight, _) = drive("artemis", &tight_opts);
    for k in [idx::E_BATTERY, idx::E_TRACTION, idx::E_MOTOR_HEAT, idx::E_INVERTER_HEAT] {
        let (a, b) = (loose.state[k], tight.state[k]);
        assert!((a - b).abs() < 1e-2 * b.abs(), "state {k}: {a} vs {b}");
    }
    assert!(tight.summary.solver.steps > 10 * loose.summary.solver.steps);
}

#[test]
fn the_drive_heat_is_converged_in_the_efficiency_maps_grid() {
    // the built-in maps sample the loss models (docs/edrive.md, "Map resolution"): halving the
    // default grid's cells must not move the heat the drive gives the coolant over a cycle by
    // more than the 0.1 % every reported energy is held to (on the former 61 × 51 grid it
    // moved by 1.1 %)
    use evtms_core::powertrain::{MapGrid, generate_maps};
    let base = VehicleConfig::builtin();
    let (ml, il) = base.loss_models.clone().expect("built-in maps come from the loss models");
    let g = MapGrid::default();
    let fine = MapGrid { n_speed: 2 * g.n_speed - 1, n_torque: 2 * g.n_torque - 1, ..g };
    let mut finer = base.clone();
    (finer.edrive.motor, finer.edrive.inverter) = generate_maps(&base.edrive.envelope, &ml, &il, &fine).unwrap();
    let c = builtin_cycle("wltc").unwrap();
    let heat = |v: &VehicleConfig| {
        drive_heat(&run_drive(v, &c, &DriveOptions::default(), &mut evtms_solve::NullSink).unwrap().state)
    };
    let (a, b) = (heat(&base), heat(&finer));
    assert!((a - b).abs() < 1e-3 * b, "drive heat over WLTC {a:.0} J on the default grid, {b:.0} J on the finer");
}
