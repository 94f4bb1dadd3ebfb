//! The open model core: layouts of any composition (two motors, two radiators, an extra heat
//! source, no motor at all) assemble and conserve energy; the assembler's Jacobian pattern,
//! derived from what the parts declare, covers every dependency of the right-hand side; the
//! cold plate's heat follows its declared source; validation is about topology and physics,
//! never counts of kinds.

use evtms_core::component::HeatSource;
use evtms_core::system::{Observed, OdeSystem};
use evtms_core::tms::coupled::{CoupledModel, Source};
use evtms_core::tms::{TmsInputs, TmsModel, integral};
use evtms_core::units::c_to_k;
use evtms_io::cycles::load_cycle;
use evtms_io::layouts::{BUILTIN_LAYOUTS, load_layout, parse_layout};
use evtms_io::vehicle::{VehicleConfig, load_vehicle};
use evtms_solve::rosenbrock::{RosOptions, Rosenbrock};
use evtms_solve::sink::NullSink;
use evtms_study::run::{RunConditions, RunSummary, build, run};
use std::path::{Path, PathBuf};

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../resources/examples").join(name)
}

fn builtin(name: &str) -> &'static str {
    BUILTIN_LAYOUTS.iter().find(|(n, _)| *n == name).unwrap().1
}

/// The energy audit of a summary closes, and the groups' heat adds up to the drive heat.
fn assert_audit(name: &str, s: &RunSummary) {
    assert!(s.energy_balance_error_pct.abs() < 0.2, "{name}: balance {} %", s.energy_balance_error_pct);
    let groups: f64 = s.groups.values().map(|g| g.heat_kj).sum();
    assert!(
        (groups - s.drive_heat_energy_kj).abs() <= 1e-9 * s.drive_heat_energy_kj,
        "{name}: groups {groups} kJ vs drive heat {} kJ",
        s.drive_heat_energy_kj
    );
}

#[test]
fn a_rear_drive_car_with_two_motors_and_one_pump_runs() {
    let layout = load_layout(example("rear-drive/layout.toml").to_str().unwrap(), None).unwrap().layout;
    let vehicle = load_vehicle(Some(&example("rear-drive/vehicle.toml"))).unwrap();
    let tms = TmsModel::from_layout(&layout, c_to_k(45.0));
    assert_eq!(
        tms.heat_input_names(),
        ["motor_RL_heat_w", "motor_RR_heat_w", "inverter_RL_heat_w", "inverter_RR_heat_w"]
    );
    assert_eq!(tms.net.pumps.len(), 1);
    let s =
        run(&layout, &vehicle, &load_cycle("wltc").unwrap(), &RunConditions::default(), &mut NullSink).unwrap().summary;
    assert!(s.feasible, "the one pump keeps both strings at 8 l/min");
    assert_eq!(s.groups["motor"].components, 2);
    assert!(s.groups["motor"].heat_kj > 0.0 && s.motor_temp_max_c > 45.0);
    assert_audit("rear-drive", &s);
}

#[test]
fn battery_cold_plate_heat_follows_the_battery_current_and_the_audit_closes() {
    let path = example("battery-cold-plate/layout.toml");
    let layout = load_layout(path.to_str().unwrap(), None).unwrap().layout;
    let vehicle = VehicleConfig::builtin();
    let cycle = load_cycle("wltc").unwrap();
    let c = RunConditions::default();
    let s = run(&layout, &vehicle, &cycle, &c, &mut NullSink).unwrap().summary;
    let bat = s.groups["battery"];
    assert!(bat.heat_kj > 100.0, "battery heat {} kJ", bat.heat_kj);
    assert!(bat.flow_min_lpm >= 0.99 * 6.0, "its pump keeps the plate's minimum flow: {}", bat.flow_min_lpm);
    assert_audit("battery", &s);
    // the heat input is R (P_battery / U)² at any instant of the drive model
    let (m, x) = build(&layout, &vehicle, &cycle, &c);
    let slot = m.tms.heat_slot_named("battery_heat_w").expect("a heat input for the plate");
    let HeatSource::Battery { resistance, voltage } = m.tms.heat_inputs[slot].source else { panic!("source") };
    let mut x = x.clone();
    x[0] = 15.0; // the car at 54 km/h, accelerating towards the cycle
    for t in [5.0, 20.0, 60.0] {
        let (e, u) = m.evaluate(t, &x);
        let p = e.unwrap().battery_power;
        let want = resistance * (p / voltage).powi(2);
        assert!((u.heat[slot] - want).abs() <= 1e-12 * want.max(1.0), "t {t}: {} W vs {want} W", u.heat[slot]);
    }
}

/// A TMS-only model of `layout` with inputs `u` held, and its integration over `secs`.
fn held_run(layout: &evtms_core::circuit::Layout, u: TmsInputs, secs: f64) -> (CoupledModel, Vec<f64>, Vec<f64>) {
    let c = RunConditions { ambient_c: 45.0, ..RunConditions::default() };
    let (mut m, x0) = evtms_study::run::build_with(layout, None, Source::Held, 0.0, &c);
    m.set_inputs(u);
    let mut x = x0.clone();
    let ros = RosOptions { rtol: 1e-8, atol_scale: 1e-4, ..c.ros };
    Rosenbrock::new(&m, ros).advance(&m, 0.0, &mut x, secs, |_, _, _, _| {}).unwrap();
    (m, x0, x)
}

#[test]
fn a_constant_heat_source_integrates_exactly_and_conserves_energy() {
    // a circuit with no motor and no inverter: a radiator, a pump and a 1 kW cold plate
    let comps = "[cold_plate.heater]\nheat = \"constant\"\nheat_w = 1000.0\nbody_heat_capacity_kj_per_k = 20.0\n\
                 kp1_kpa_per_lpm2 = 0.05\nkp2_kpa_per_lpm = 0.3\nvolume_l = 0.3\nflow_length_m = 1.0\n\
                 flow_area_mm2 = 50\nmin_flow_lpm = 6.0\n[cold_plate.heater.plate]\nchannels = 8\n\
                 channel_width_mm = 3\nchannel_height_mm = 3\nlength_mm = 400\nfin_thickness_mm = 1.5\n\
                 plate_conductivity_w_per_mk = 200\nseries_resistance_k_per_w = 0.01\n";
    let dir = std::env::temp_dir().join(format!("evtms-open-core-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("c.toml"), comps).unwrap();
    let text = "name = \"heater\"\ncomponents = \"c.toml\"\n[[node]]\nname = \"a\"\nvolume_l = 0.2\n\
                [[node]]\nname = \"b\"\nvolume_l = 0.2\n[[branch]]\nname = \"rad\"\nfrom = \"a\"\nto = \"b\"\n\
                elements = [{ kind = \"radiator\", name = \"radiator\" }]\n[[branch]]\nname = \"loop\"\n\
                from = \"b\"\nto = \"a\"\nelements = [\n  { kind = \"pump\", name = \"pump\", model = \"ecp65\", serves = [\"loop\"] },\n\
                { kind = \"pipe\", name = \"h\", length_m = 2.0, diameter_mm = 19 },\n\
                { kind = \"cold_plate\", name = \"heater\", model = \"heater\" },\n]\n";
    let layout = parse_layout("heater.toml", text, Some(&dir), None).unwrap();
    let tms = TmsModel::from_layout(&layout, c_to_k(45.0));
    assert_eq!(tms.groups, ["radiator", "cold_plate"]);
    let (m, x0, x) = held_run(&layout, TmsInputs { vehicle_speed: 10.0, ..TmsInputs::idle(c_to_k(45.0)) }, 600.0);
    let tms = &m.tms;
    let g = tms.group_index("cold_plate").unwrap();
    // a constant source whatever the inputs say: exactly 1 kW for 600 s
    assert!((x[tms.group_integral(g)] - 6e5).abs() < 1e-6 * 6e5, "{} J", x[tms.group_integral(g)]);
    let i0 = tms.integrals();
    let put_in = x[i0 + integral::DRIVE_HEAT] + x[i0 + integral::PUMP];
    let out = x[i0 + integral::RADIATOR] + x[i0 + integral::AMBIENT];
    let stored = tms.stored_heat(&x, &x0);
    assert!(((put_in - out - stored) / put_in).abs() < 1e-5, "in {put_in} J, out {out} J, stored {stored} J");
    // the plate's body is above its coolant, which is above ambient
    let c = (0..tms.comps.len()).find(|&c| tms.comp_name(c) == "heater").unwrap();
    let (tf, tb) = (x[tms.cell0() + tms.comps[c].cell], tms.own(&x, c)[0]);
    assert!(tb > tf && tf > c_to_k(45.0), "body {tb} K, coolant {tf} K");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn two_radiators_share_the_rejected_heat() {
    // A1 with a second radiator in its rear return
    let text = builtin("A1").replacen(
        "{ kind = \"pipe\", name = \"h_r_return\"",
        "{ kind = \"radiator\", name = \"radiator_rear\" },\n  { kind = \"pipe\", name = \"h_r_return\"",
        1,
    );
    assert_ne!(text, builtin("A1"), "the second radiator went in");
    let two = parse_layout("A1-two-radiators", &text, None, None).unwrap();
    let one = load_layout("A1", None).unwrap().layout;
    let (v, cycle, c) = (VehicleConfig::builtin(), load_cycle("wltc").unwrap(), RunConditions::default());
    let s2 = run(&two, &v, &cycle, &c, &mut NullSink).unwrap().summary;
    let s1 = run(&one, &v, &cycle, &c, &mut NullSink).unwrap().summary;
    assert_eq!(s2.groups["radiator"].components, 2);
    assert_audit("two radiators", &s2);
    // more radiator surface: cooler motors, more heat rejected to the radiators' air
    assert!(s2.motor_temp_max_c < s1.motor_temp_max_c, "{} vs {}", s2.motor_temp_max_c, s1.motor_temp_max_c);
    assert!(s2.radiator_heat_energy_kj > s1.radiator_heat_energy_kj);
}

#[test]
fn validation_is_about_topology_and_physics_not_counts() {
    // no radiator: the heated components cannot reject their heat
    let text = builtin("A1").replacen("{ kind = \"radiator\", name = \"radiator\" },", "", 1);
    let e = parse_layout("no-radiator", &text, None, None).unwrap_err();
    assert!(e.message.contains("no heat exchanger"), "{e}");
    // B1 without the pump of its front-left loop: that loop (and the front right one, which
    // it joins) still has a pump; but with every pump gone nothing drives any loop
    let mut text = builtin("B1").to_string();
    for w in ["FL", "FR", "RL", "RR"] {
        let line = format!("{{ kind = \"pump\", name = \"pump_{w}\", model = \"ecp65\", serves = [\"loop_{w}\"] }},");
        assert!(text.contains(&line), "{line}");
        text = text.replacen(&line, "", 1);
    }
    let e = parse_layout("no-pump", &text, None, None).unwrap_err();
    assert!(e.message.contains("has no pump"), "{e}");
    // an unknown type names the known ones
    let text = builtin("A1").replacen("kind = \"radiator\"", "kind = \"heat_pump\"", 1);
    let e = parse_layout("kind", &text, None, None).unwrap_err();
    assert!(e.message.contains("unknown kind `heat_pump`") && e.message.contains("cold_plate"), "{e}");
    // a hose that would need more cells than a hose may have
    let text = builtin("A1").replacen("length_m = 0.3,", "length_m = 900.0,", 1);
    let e = parse_layout("long", &text, None, None).unwrap_err();
    assert!(e.message.contains("thermal cells"), "{e}");
}

#[test]
fn the_derived_pattern_covers_every_dependency_of_the_right_hand_side() {
    // with a drive, derating on, a battery plate: every rhs row that changes when one state is
    // perturbed must be in the pattern the assembler derived
    let layout = load_layout(example("battery-cold-plate/layout.toml").to_str().unwrap(), None).unwrap().layout;
    let mut c = RunConditions::default();
    c.derating.enabled = true;
    let (m, x0) = build(&layout, &VehicleConfig::builtin(), &load_cycle("artemis").unwrap(), &c);
    let mut x = x0.clone();
    // an operating point away from symmetry: moving, warm, uneven
    x[0] = 20.0;
    let n = m.len();
    for (i, v) in x.iter_mut().enumerate().skip(2) {
        if m.states()[i].kind == evtms_core::system::StateKind::Temperature {
            *v += 5.0 + 0.37 * (i % 11) as f64;
        }
    }
    let pattern = m.pattern();
    let (mut f0, mut f1) = (vec![0.0; n], vec![0.0; n]);
    m.rhs(30.0, &x, &mut f0);
    let mut missing = Vec::new();
    for j in 0..n {
        let mut xp = x.clone();
        let h = 1e-6 * x[j].abs().max(1e-3);
        xp[j] += h;
        m.rhs(30.0, &xp, &mut f1);
        for i in 0..n {
            if f1[i] != f0[i] && !pattern.contains(i, j) {
                missing.push(format!("row {} reads {}", m.states()[i].name, m.states()[j].name));
            }
        }
    }
    assert!(missing.is_empty(), "undeclared dependencies:\n{}", missing.join("\n"));
}

#[test]
fn every_built_in_part_behind_the_open_interface_gives_the_same_model() {
    // the built-ins are held by value for speed (`component::Part`); a type from outside is
    // held behind `dyn ThermalPart`: both paths must be the same equations, bit for bit
    for name in ["B3", "A2"] {
        let layout = load_layout(name, None).unwrap().layout;
        let vehicle = VehicleConfig::builtin();
        let cycle = load_cycle("wltc").unwrap();
        let (fast, x0) = build(&layout, &vehicle, &cycle, &RunConditions::default());
        let mut open = fast.clone();
        for p in open.tms.parts.iter_mut() {
            *p = evtms_core::component::Part::Other(p.clone_box());
        }
        assert!(open.tms.parts.iter().all(|p| matches!(p, evtms_core::component::Part::Other(_))));
        // a state away from the start: warm bodies, flowing coolant
        let x: Vec<f64> = x0.iter().enumerate().map(|(i, v)| v * (1.0 + 1e-3 * (i % 7) as f64)).collect();
        let (mut a, mut b) = (vec![0.0; x.len()], vec![0.0; x.len()]);
        for t in [0.0, 100.0, 1000.0] {
            fast.rhs(t, &x, &mut a);
            open.rhs(t, &x, &mut b);
            assert_eq!(a, b, "{name}: right-hand side at t = {t} s");
        }
        let (mut oa, mut ob) = (vec![0.0; fast.output_names().len()], vec![0.0; open.output_names().len()]);
        fast.observe(10.0, &x, &mut oa);
        open.observe(10.0, &x, &mut ob);
        assert_eq!(oa, ob, "{name}: outputs");
    }
}
