//! The FMU instance in Rust: the state machine and its errors, and agreement with `evtms run`
//! on the same inputs.

use evtms_core::tms::coupled::InputTable;
use evtms_fmu::config::Part;
use evtms_fmu::testing::stage;
use evtms_fmu::{FmuError, Instance, Mode, Setup};
use evtms_io::cycles::load_cycle;
use evtms_io::layouts::load_layout;
use evtms_io::tms_inputs::parse_tms_inputs;
use evtms_io::vehicle::VehicleConfig;
use evtms_solve::sink::{MemorySink, Select};
use evtms_study::run::{RunConditions, run, run_table};
use evtms_study::stats_sink::ExtremaSink;

fn instance(part: Part, tag: &str) -> Instance {
    let (res, token) = stage("B3", part, 1e-3, tag);
    Instance::new(Setup::load(&res).unwrap(), &token).unwrap()
}

fn vr(inst: &Instance, name: &str) -> u32 {
    inst.vars.list.iter().find(|v| v.name == name).unwrap_or_else(|| panic!("no variable {name}")).vr
}

/// The TMS inputs of the drive model over the first `secs` of WLTC at 10 Hz, as a table.
fn wltc_inputs(secs: f64) -> InputTable {
    let layout = load_layout("B3", None).unwrap().layout;
    let cycle = load_cycle("wltc").unwrap();
    let cond = RunConditions { sample_hz: 10.0, ..RunConditions::default() };
    let mut csv = MemorySink::default();
    {
        let mut sel = Select::new(evtms_io::tms_inputs::columns(&evtms_io::tms_inputs::paper_heat_inputs()), &mut csv);
        run(&layout, &VehicleConfig::builtin(), &cycle, &cond, &mut sel).unwrap();
    }
    let mut text = csv.columns.join(",") + "\n";
    for r in csv.rows.iter().filter(|r| r[0] <= secs + 1e-9) {
        text += &r.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(",");
        text += "\n";
    }
    parse_tms_inputs("wltc", &text, 45.0, &evtms_io::tms_inputs::paper_heat_inputs()).unwrap()
}

#[test]
fn tms_fmu_agrees_with_evtms_run_on_the_same_inputs() {
    let table = wltc_inputs(600.0);
    let layout = load_layout("B3", None).unwrap().layout;
    let mut ext_ref = ExtremaSink::default();
    let reference = run_table(&layout, &table, "wltc", &RunConditions::default(), &mut ext_ref).unwrap().summary;
    let mut inst = instance(Part::Tms, "agree");
    let heat_vr: Vec<u32> =
        ["motor_FL", "motor_FR", "motor_RL", "motor_RR", "inverter_FL", "inverter_FR", "inverter_RL", "inverter_RR"]
            .iter()
            .map(|n| vr(&inst, &format!("{n}_heat_w")))
            .collect();
    let speed = vr(&inst, "speed_kmh");
    let (motor_max, inv_max, energy) =
        (vr(&inst, "motor_body_max_c"), vr(&inst, "inverter_body_max_c"), vr(&inst, "pump_energy_kj"));
    inst.setup_experiment(0.0).unwrap();
    inst.enter_initialization().unwrap();
    inst.exit_initialization().unwrap();
    let hc = 0.1;
    let (mut t, mut k) = (0.0, 0usize);
    let (mut m_max, mut i_max) = (f64::MIN, f64::MIN);
    while t < 600.0 - 1e-9 {
        // the table's rows are at the communication points: inputs as an importer sets them
        while k + 1 < table.time.len() && table.time[k + 1] <= t + 1e-9 {
            k += 1;
        }
        let u = &table.rows[k];
        for (k, &h) in heat_vr.iter().enumerate() {
            inst.set_real(h, u.heat[k]).unwrap();
        }
        inst.set_real(speed, u.vehicle_speed * 3.6).unwrap();
        inst.do_step(t, hc).unwrap();
        t = inst.time();
        m_max = m_max.max(inst.get_real(motor_max).unwrap());
        i_max = i_max.max(inst.get_real(inv_max).unwrap());
    }
    assert!((m_max - reference.motor_temp_max_c).abs() < 0.2, "motor {m_max} vs {}", reference.motor_temp_max_c);
    assert!(
        (i_max - reference.inverter_temp_max_c).abs() < 0.2,
        "inverter {i_max} vs {}",
        reference.inverter_temp_max_c
    );
    let e = inst.get_real(energy).unwrap();
    assert!((e / reference.pump_energy_kj - 1.0).abs() < 0.01, "pump energy {e} vs {}", reference.pump_energy_kj);
    assert!(reference.motor_temp_max_c > 46.0, "the inputs heat the motors");
}

#[test]
fn wrong_calls_are_errors_and_an_error_needs_a_reset() {
    let mut inst = instance(Part::Tms, "errors");
    let out = vr(&inst, "motor_FL_body_c");
    let heat = vr(&inst, "motor_FL_heat_w");
    let fixed = vr(&inst, "initial_temp_c");
    let n = inst.vars.list.len() as u32;
    assert!(matches!(inst.do_step(0.0, 0.1), Err(FmuError::State { .. })), "doStep before initialisation");
    assert!(matches!(inst.get_real(n), Err(FmuError::ValueReference(_))));
    assert!(matches!(inst.set_real(n + 7, 1.0), Err(FmuError::ValueReference(_))));
    assert!(matches!(inst.set_real(out, 1.0), Err(FmuError::NotSettable { .. })), "outputs are not settable");
    assert!(matches!(inst.set_real(0, 1.0), Err(FmuError::NotSettable { .. })), "time is not settable");
    assert!(matches!(inst.set_real(heat, f64::NAN), Err(FmuError::Value { .. })));
    assert!(matches!(inst.set_real(heat, -5.0), Err(FmuError::Value { .. })));
    inst.set_real(fixed, 30.0).unwrap();
    assert!(matches!(inst.exit_initialization(), Err(FmuError::State { .. })), "exit before enter");
    inst.enter_initialization().unwrap();
    inst.exit_initialization().unwrap();
    assert!((inst.get_real(out).unwrap() - 30.0).abs() < 1e-9, "the initial temperature took effect");
    assert!(matches!(inst.set_real(fixed, 40.0), Err(FmuError::NotSettable { .. })), "fixed after initialisation");
    assert!(matches!(inst.do_step(5.0, 0.1), Err(FmuError::Time { .. })), "doStep at a wrong time");
    assert!(matches!(inst.do_step(0.0, -1.0), Err(FmuError::Value { .. })));
    inst.do_step(0.0, 0.5).unwrap();
    assert_eq!(inst.mode(), Mode::Step);
    assert!((inst.time() - 0.5).abs() < 1e-12);
    // a failed step puts the instance in the error state
    inst.terminate().unwrap();
    assert!(matches!(inst.do_step(0.5, 0.1), Err(FmuError::State { .. })), "doStep after terminate");
    inst.reset();
    assert_eq!(inst.mode(), Mode::Instantiated);
    assert_eq!(inst.get_real(fixed).unwrap(), 45.0, "reset restores the start values");
    inst.enter_initialization().unwrap();
    inst.exit_initialization().unwrap();
    inst.do_step(0.0, 0.1).unwrap();
}

#[test]
fn a_wrong_token_or_missing_resources_fail_to_instantiate() {
    let (res, _) = stage("B3", Part::Tms, 1e-3, "token");
    assert!(matches!(Instance::new(Setup::load(&res).unwrap(), "{wrong}"), Err(FmuError::Token { .. })));
    assert!(matches!(Setup::load(&res.join("nowhere")), Err(FmuError::Resources(_))));
}

#[test]
fn tunable_flow_targets_change_the_flows_during_the_run() {
    let mut inst = instance(Part::Tms, "tunable");
    let target = vr(&inst, "motor_min_flow_lpm");
    let flow = vr(&inst, "motor_flow_min_lpm");
    inst.enter_initialization().unwrap();
    inst.exit_initialization().unwrap();
    let mut t = 0.0;
    for _ in 0..100 {
        inst.do_step(t, 0.1).unwrap();
        t = inst.time();
    }
    let q8 = inst.get_real(flow).unwrap();
    inst.set_real(target, 10.0).unwrap();
    for _ in 0..200 {
        inst.do_step(t, 0.1).unwrap();
        t = inst.time();
    }
    let q10 = inst.get_real(flow).unwrap();
    assert!((q8 - 8.0).abs() < 0.1, "{q8}");
    assert!((q10 - 10.0).abs() < 0.1, "{q10}");
}

#[test]
fn full_fmu_follows_a_speed_set_point() {
    let mut inst = instance(Part::Full, "full");
    let sp = vr(&inst, "speed_setpoint_kmh");
    let v = vr(&inst, "speed_kmh");
    inst.enter_initialization().unwrap();
    inst.exit_initialization().unwrap();
    let mut t: f64 = 0.0;
    // a ramp 0 → 50 km/h over 10 s, then hold
    while t < 20.0 - 1e-9 {
        inst.set_real(sp, (5.0 * t).min(50.0)).unwrap();
        inst.do_step(t, 0.1).unwrap();
        t = inst.time();
    }
    assert!((inst.get_real(v).unwrap() - 50.0).abs() < 0.5, "{}", inst.get_real(v).unwrap());
}

#[test]
fn full_fmu_driven_by_road_load_torques_cruises_and_heats_by_the_maps() {
    use evtms_fmu::config::DriveInput;
    let (res, token) = evtms_fmu::testing::stage_with("B3", Part::Full, DriveInput::Torque, 1e-3, "torque");
    let mut inst = Instance::new(Setup::load(&res).unwrap(), &token).unwrap();
    let vehicle = VehicleConfig::builtin();
    let v = 50.0 / 3.6;
    let r = vehicle.vehicle.wheel_radius_m;
    // the torque that balances the analytic road load at 50 km/h, on four motors
    let tau = vehicle.vehicle.road_load(v, 0.0) * r / 4.0;
    inst.set_real(vr(&inst, "initial_speed_kmh"), 50.0).unwrap();
    inst.enter_initialization().unwrap();
    for w in ["FL", "FR", "RL", "RR"] {
        inst.set_real(vr(&inst, &format!("torque_{w}_nm")), tau).unwrap();
    }
    inst.exit_initialization().unwrap();
    let mut t = 0.0;
    for _ in 0..300 {
        inst.do_step(t, 0.1).unwrap();
        t = inst.time();
    }
    let speed = inst.get_real(vr(&inst, "speed_kmh")).unwrap();
    assert!((speed - 50.0).abs() < 0.05, "cruise at 50 km/h, got {speed}");
    let expected = vehicle.edrive.power(tau, v / r);
    let heat = inst.get_real(vr(&inst, "motor_FL_heat_w")).unwrap();
    assert!((heat / expected.motor_heat - 1.0).abs() < 0.01, "motor heat {heat} vs the maps' {}", expected.motor_heat);
    // the brake decelerates the car
    inst.set_real(vr(&inst, "brake_force_n"), 3000.0).unwrap();
    for _ in 0..10 {
        inst.do_step(t, 0.1).unwrap();
        t = inst.time();
    }
    assert!(inst.get_real(vr(&inst, "speed_kmh")).unwrap() < 49.0);
}

#[test]
fn every_variable_has_a_declared_unit_defined_in_the_description() {
    // units come from the schema and the models' output declarations, never from names; each
    // one must be a unit the model description defines (with its SI base)
    for (part, tag) in [(Part::Tms, "units-tms"), (Part::Full, "units-full")] {
        let inst = instance(part, tag);
        for v in &inst.vars.list {
            assert!(
                evtms_fmu::description::UNITS.iter().any(|(u, _)| *u == v.unit),
                "{part:?}: {} has unit {:?}, not defined",
                v.name,
                v.unit
            );
        }
        let unit = |n: &str| inst.vars.list.iter().find(|v| v.name == n).map(|v| v.unit);
        assert_eq!(unit("motor_FL_body_c"), Some("degC"));
        assert_eq!(unit("flow_motor_FL_lpm"), Some("l/min"));
        assert_eq!(unit("pump_power_w"), Some("W"));
        assert_eq!(unit("radiator_ua_fluid_body_w_per_k"), Some("W/K"));
        if part == Part::Full {
            assert_eq!(unit("speed_setpoint_kmh"), Some("km/h"));
            assert_eq!(unit("ambient_c"), Some("degC"), "a parameter of the full part");
        }
    }
}
