//! Derating: reported against the coolant inlet limits, and (optionally) applied to the
//! motor torque of a wheel station whose motor or inverter inlet runs above its limit.

use evtms_io::cycles::load_cycle;
use evtms_io::layouts::load_layout;
use evtms_io::vehicle::VehicleConfig;
use evtms_solve::NullSink;
use evtms_study::run::{RunConditions, RunSummary, run};

fn artemis_b3(c: &RunConditions) -> RunSummary {
    let layout = load_layout("B3", None).unwrap().layout;
    let cycle = load_cycle("artemis").unwrap();
    run(&layout, &VehicleConfig::builtin(), &cycle, c, &mut NullSink).unwrap().summary
}

#[test]
fn limits_change_only_the_report_when_derating_is_off() {
    let base = artemis_b3(&RunConditions::default());
    let low = RunConditions { motor_max_inlet_c: Some(50.0), inverter_max_inlet_c: Some(50.0), ..Default::default() };
    let s = artemis_b3(&low);
    // the same physics: same heat, same temperatures, up to the noise of a different step
    // sequence (the time above the limit is an integral under error control, so it moves the
    // steps): a hundredth of the accuracy asked of energies (0.1 %) and temperatures (0.05 K);
    // measured 1.9e-6 and 7e-5 K with the energy integrals held to 10 rtol
    let dq = (s.drive_heat_energy_kj - base.drive_heat_energy_kj).abs() / base.drive_heat_energy_kj;
    assert!(dq < 1e-5, "drive heat differs by {dq:e} relative");
    let dt = (s.motor_inlet_temp_max_c - base.motor_inlet_temp_max_c).abs();
    assert!(dt < 5e-4, "warmest motor inlet differs by {dt} K");
    // the paper's conditions stay below the default 65 °C limits; 50 °C is crossed
    assert_eq!(base.time_above_derating_s, 0.0);
    assert!(base.derating_margin_min_k > 0.0);
    assert!(s.time_above_derating_s > 60.0, "{} s above 50 °C", s.time_above_derating_s);
    let expected_margin = 50.0 - base.motor_inlet_temp_max_c.max(base.inverter_inlet_temp_max_c);
    assert!(
        (s.derating_margin_min_k - expected_margin).abs() < 0.05,
        "{} vs {expected_margin}",
        s.derating_margin_min_k
    );
}

#[test]
fn derating_cuts_torque_and_heat_above_the_limit() {
    let limit = 50.0;
    let mut c =
        RunConditions { motor_max_inlet_c: Some(limit), inverter_max_inlet_c: Some(limit), ..Default::default() };
    let free = artemis_b3(&c);
    c.derating.enabled = true;
    let derated = artemis_b3(&c);
    // less torque, less loss: the drives heat the coolant less (by more than the 0.1 % every
    // energy is accurate to; 9.7 kJ of 6832 kJ here, the inlets running up to 3.8 K into the
    // 10 K band) and it stays cooler
    let cut = free.drive_heat_energy_kj - derated.drive_heat_energy_kj;
    assert!(cut > 1e-3 * free.drive_heat_energy_kj, "derating cuts the drive heat by {cut} kJ");
    assert!(derated.motor_inlet_temp_max_c < free.motor_inlet_temp_max_c);
    // the torque limit reaches zero one band above the limit: the inlet cannot go far past it
    assert!(derated.motor_inlet_temp_max_c < limit + c.derating.band);
    assert!(derated.energy_balance_error_pct.abs() < 0.5);
}
