//! The fixed-step integrator of real time and co-simulation against the adaptive one.

use evtms_core::tms::integral;
use evtms_io::cycles::load_cycle;
use evtms_io::layouts::load_layout;
use evtms_io::vehicle::VehicleConfig;
use evtms_model::{FixedDriver, run_fixed};
use evtms_solve::{FixedOptions, NullSink};
use evtms_study::run::{RunConditions, build, run};
use evtms_study::stats_sink::ExtremaSink;

#[test]
fn fixed_1ms_steps_agree_with_the_adaptive_run_over_wltc() {
    let layout = load_layout("B3", None).unwrap().layout;
    let vehicle = VehicleConfig::builtin();
    let cycle = load_cycle("wltc").unwrap();
    let cond = RunConditions::default();
    let adaptive = run(&layout, &vehicle, &cycle, &cond, &mut NullSink).unwrap().summary;
    let (m, x) = build(&layout, &vehicle, &cycle, &cond);
    let mut ext = ExtremaSink::default();
    let opts = FixedOptions { step: 1e-3, ..FixedOptions::default() };
    // the one fixed-step driver, with no inputs from outside (the cycle drives the model)
    let mut d = FixedDriver::new(m, x, cycle.t_start(), opts, Vec::new()).unwrap();
    let rep = run_fixed(&mut d, cycle.t_end(), Some(1.0), &mut ext).unwrap();
    let (m, x) = (&d.model, &d.x);
    assert_eq!(rep.failed, 0);
    assert_eq!(rep.steps, 1_800_000);
    for (col, a) in [
        ("motor_body_max_c", adaptive.motor_temp_max_c),
        ("inverter_body_max_c", adaptive.inverter_temp_max_c),
        ("motor_inlet_max_c", adaptive.motor_inlet_temp_max_c),
        ("inverter_inlet_max_c", adaptive.inverter_inlet_temp_max_c),
    ] {
        let f = ext.max_of(col);
        assert!((f - a).abs() < 0.2, "{col}: fixed {f} vs adaptive {a}");
    }
    let i0 = m.tms0() + m.tms.integrals();
    let pump_kj = x[i0 + integral::PUMP] * 1e-3;
    assert!(
        (pump_kj / adaptive.pump_energy_kj - 1.0).abs() < 0.01,
        "pump energy {pump_kj} vs {}",
        adaptive.pump_energy_kj
    );
    let heat_kj = x[i0 + integral::DRIVE_HEAT] * 1e-3;
    assert!(
        (heat_kj / adaptive.drive_heat_energy_kj - 1.0).abs() < 0.01,
        "drive heat {heat_kj} vs {}",
        adaptive.drive_heat_energy_kj
    );
}

#[test]
fn fixed_10ms_steps_stay_stable_and_close() {
    // the stiff hydraulic modes (milliseconds) are far faster than 10 ms: the linearly
    // implicit stages must damp them, not oscillate
    let layout = load_layout("A1", None).unwrap().layout;
    let vehicle = VehicleConfig::builtin();
    let cycle = load_cycle("artemis-urban").unwrap();
    let cond = RunConditions::default();
    let adaptive = run(&layout, &vehicle, &cycle, &cond, &mut NullSink).unwrap().summary;
    let (m, x) = build(&layout, &vehicle, &cycle, &cond);
    let mut ext = ExtremaSink::default();
    let opts = FixedOptions { step: 1e-2, ..FixedOptions::default() };
    let mut d = FixedDriver::new(m, x, cycle.t_start(), opts, Vec::new()).unwrap();
    let rep = run_fixed(&mut d, cycle.t_end(), Some(1.0), &mut ext).unwrap();
    assert_eq!(rep.failed, 0);
    assert!((ext.max_of("motor_body_max_c") - adaptive.motor_temp_max_c).abs() < 0.2);
    assert!((ext.min_of("motor_flow_min_lpm") - adaptive.flow_min_lpm.motor).abs() < 0.1);
}
