//! Dotted-key overrides: the key grammar, the refusals (naming the key and the rule, an
//! unknown key listing what is known), and that an override changes the physics the
//! expected way.

use evtms_model::RunConditions;
use evtms_model::overrides::{ScenarioFiles, Value};
use evtms_study::run::run_scenario;
use std::path::PathBuf;

/// A 240 s cycle file (WLTC's first minutes, enough to load the pumps and heat the motors).
fn short_cycle() -> PathBuf {
    static PATH: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    PATH.get_or_init(write_cycle).clone()
}

fn write_cycle() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("evtms-sweep-ov-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("short.csv");
    let mut s = String::from("time_s,speed_kmh\n");
    for t in 0..=240 {
        let v = if t < 20 { 0.0 } else { 80.0 * (std::f64::consts::PI * (t - 20) as f64 / 220.0).sin().abs() };
        s += &format!("{t},{v}\n");
    }
    std::fs::write(&p, s).unwrap();
    p
}

fn base() -> ScenarioFiles {
    let c = short_cycle();
    ScenarioFiles::load("B3", c.to_str().unwrap(), None, None, RunConditions::default()).unwrap()
}

fn n(v: f64) -> Value {
    Value::Number(v)
}

#[test]
fn every_kind_of_key_is_set() {
    let mut s = base();
    s.set("components.pump.ecp65.max_power_w", &n(80.0)).unwrap();
    let lib = &s.scenario.layout.library;
    assert_eq!(lib.entry("pump", "ecp65").unwrap().file_value("max_power_w"), Some(80.0));
    s.set("components.hose.segment_length_m", &n(0.5)).unwrap();
    assert_eq!(s.scenario.layout.library.entry("pipe", "").unwrap().num("segment_length_m").unwrap(), 0.5);
    s.set("components.motor.thermal.k_heat_fluid", &n(0.3)).unwrap();
    s.set("components.pump.ecp65.efficiency.fixed_loss_w", &n(2.0)).unwrap();
    s.set("layout.h_f_supply.diameter_mm", &n(40.0)).unwrap();
    let e = s.scenario.layout.elements().find(|e| e.name == "h_f_supply").unwrap();
    assert!((e.params.num("diameter_mm").unwrap() - 0.04).abs() < 1e-15);
    s.set("vehicle.vehicle.mass_kg", &n(2500.0)).unwrap();
    assert_eq!(s.scenario.vehicle.as_ref().unwrap().vehicle.mass_kg, 2500.0);
    s.set("vehicle.vehicle.drag_coefficient", &n(0.3)).unwrap();
    // the earlier vehicle override is kept
    assert_eq!(s.scenario.vehicle.as_ref().unwrap().vehicle.mass_kg, 2500.0);
    s.set("conditions.ambient_c", &n(30.0)).unwrap();
    s.set("conditions.derating", &Value::Bool(true)).unwrap();
    s.set("conditions.rtol", &n(1e-5)).unwrap();
    assert_eq!(s.scenario.conditions.ambient_c, 30.0);
    assert!(s.scenario.conditions.derating.enabled);
    assert_eq!(s.scenario.conditions.ros.rtol, 1e-5);
    s.set("layout", &Value::Text("A1".into())).unwrap();
    assert_eq!(s.scenario.layout.name, "A1");
    s.set("cycle", &Value::Text("artemis-urban".into())).unwrap();
    assert_eq!(s.scenario.name, "artemis-urban");
}

fn refused(key: &str, v: Value) -> String {
    let mut s = base();
    let e = s.set(key, &v).expect_err(key);
    assert_eq!(e.key, key);
    e.to_string()
}

#[test]
fn refusals_name_the_key_and_the_rule() {
    let m = refused("components.pump.ecp65.max_power_w", n(-5.0));
    assert!(m.contains("must be > 0"), "{m}");
    let m = refused("components.pump.ecp65.max_pwr_w", n(5.0));
    assert!(m.contains("unknown parameter `max_pwr_w`") && m.contains("max_power_w"), "{m}");
    let m = refused("components.pump.nope.max_power_w", n(5.0));
    assert!(m.contains("unknown entry `nope`") && m.contains("ecp65"), "{m}");
    let m = refused("components.pumps.ecp65.max_power_w", n(5.0));
    assert!(m.contains("unknown component section") && m.contains("hose"), "{m}");
    let m = refused("layout.h_nowhere.diameter_mm", n(30.0));
    assert!(m.contains("unknown element") && m.contains("h_f_supply"), "{m}");
    let m = refused("layout.h_f_supply.diameter_mm", n(0.0));
    assert!(m.contains("diameter_mm"), "{m}");
    let m = refused("conditions.ambient_c", n(99.0));
    assert!(m.contains("must lie in -40…60 °C"), "{m}");
    let m = refused("conditions.ambient", n(20.0));
    assert!(m.contains("unknown condition") && m.contains("ambient_c"), "{m}");
    let m = refused("vehicle.vehicle.mass_kg", n(-1.0));
    assert!(m.contains("mass_kg"), "{m}");
    let m = refused("vehicle.vehicle.mass", n(1.0));
    assert!(m.contains("mass_kg"), "unknown vehicle key lists the known ones: {m}");
    let m = refused("weather.ambient_c", n(1.0));
    assert!(m.contains("unknown key") && m.contains("conditions"), "{m}");
    let m = refused("layout", Value::Text("Z9".into()));
    assert!(m.contains("B3"), "{m}");
    let m = refused("components.pump.ecp65.max_power_w", Value::Text("lots".into()));
    assert!(m.contains("must be a number"), "{m}");
}

#[test]
fn a_refused_override_leaves_the_scenario_unchanged() {
    let mut s = base();
    let before = s.scenario.layout.library.entry("pump", "ecp65").unwrap().clone();
    assert!(s.set("components.pump.ecp65.max_power_w", &n(-1.0)).is_err());
    assert_eq!(s.scenario.layout.library.entry("pump", "ecp65").unwrap(), &before);
    assert!(s.set("conditions.fan", &n(3.0)).is_err());
    assert_eq!(s.scenario.conditions.fan, 0.0);
}

fn summary(sets: &[(&str, Value)]) -> evtms_study::run::RunSummary {
    let mut s = base();
    s.set_all(sets.iter().map(|(k, v)| (*k, v))).unwrap();
    run_scenario(&s.scenario, &mut evtms_solve::NullSink).unwrap().summary
}

#[test]
fn more_pump_power_gives_no_less_flow() {
    // 4 W cannot push the minimum motor flow through B3's motor branch; 65 W can
    let weak = summary(&[("components.pump.ecp65.max_power_w", n(4.0))]);
    let strong = summary(&[("components.pump.ecp65.max_power_w", n(65.0))]);
    assert!(weak.flow_min_lpm.motor < 0.99 * 8.0, "4 W pumps reach {} l/min", weak.flow_min_lpm.motor);
    assert!(!weak.feasible && strong.feasible);
    assert!(strong.flow_min_lpm.motor > weak.flow_min_lpm.motor);
    assert!(strong.flow_min_lpm.inverter >= weak.flow_min_lpm.inverter);
}

#[test]
fn wider_hoses_need_less_pump_power() {
    let keys = ["h_f_supply", "h_f_return", "h_rad_in", "h_rad_out"];
    let narrow: Vec<(String, Value)> = keys.iter().map(|h| (format!("layout.{h}.diameter_mm"), n(20.0))).collect();
    let wide: Vec<(String, Value)> = keys.iter().map(|h| (format!("layout.{h}.diameter_mm"), n(45.0))).collect();
    let to = |v: &[(String, Value)]| summary(&v.iter().map(|(k, x)| (k.as_str(), x.clone())).collect::<Vec<_>>());
    let (a, b) = (to(&narrow), to(&wide));
    assert!(a.feasible && b.feasible);
    // the same flows through a smaller pressure drop
    assert!(b.pump_power_mean_w < a.pump_power_mean_w, "{} W vs {} W", b.pump_power_mean_w, a.pump_power_mean_w);
}

#[test]
fn a_library_entry_no_element_is_built_from_is_reported_unused() {
    // the battery example's library adds a cold plate that B3 has no element of
    let comps = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../resources/examples/battery-cold-plate/components.toml"
    ));
    let c = short_cycle();
    let s = ScenarioFiles::load("B3", c.to_str().unwrap(), Some(&comps), None, RunConditions::default()).unwrap();
    let unused = "components.cold_plate.battery.volume_l";
    // it can be set (the entry exists) but reaches nothing
    let mut set = s.clone();
    set.set(unused, &n(2.0)).unwrap();
    assert!(!s.scenario.uses(unused).unwrap());
    for used in ["components.pump.ecp65.max_power_w", "components.motor.thermal.k_heat_fluid", "conditions.ambient_c"] {
        assert!(s.scenario.uses(used).unwrap(), "{used}");
    }
    let e = s.scenario.check_used([unused]).unwrap_err().to_string();
    assert!(e.contains(unused) && e.contains("layout B3") && e.contains("change nothing"), "{e}");
    assert!(s.scenario.check_used(["components.pump.ecp65.max_power_w"]).is_ok());
    // with the battery layout the same key is used
    let lay = concat!(env!("CARGO_MANIFEST_DIR"), "/../../resources/examples/battery-cold-plate/layout.toml");
    let b = ScenarioFiles::load(lay, c.to_str().unwrap(), Some(&comps), None, RunConditions::default()).unwrap();
    assert!(b.scenario.uses(unused).unwrap());
}

/// The values a sweep run sets (pump entry, hose elements, a condition, the vehicle).
fn run_values() -> Vec<(&'static str, Value)> {
    vec![
        ("components.pump.ecp65.max_power_w", n(50.0)),
        ("layout.h_f_supply.diameter_mm", n(28.0)),
        ("components.pump.ecp65.efficiency.fixed_loss_w", n(1.5)),
        ("conditions.ambient_c", n(35.0)),
        ("layout.h_f_return.diameter_mm", n(30.0)),
        ("vehicle.vehicle.mass_kg", n(2100.0)),
        ("layout.h_f_supply.diameter_mm", n(26.0)),
    ]
}

#[test]
fn setting_all_at_once_gives_the_scenario_of_one_key_after_the_other() {
    let values = run_values();
    let mut together = base();
    together.set_all(values.iter().map(|(k, v)| (*k, v))).unwrap();
    let mut apart = base();
    for (k, v) in &values {
        apart.set(k, v).unwrap();
    }
    // Debug prints every parameter and built component (floats round-trip exactly)
    assert_eq!(format!("{:?}", together.scenario), format!("{:?}", apart.scenario));
    let e = together.scenario.layout.elements().find(|e| e.name == "h_f_supply").unwrap();
    assert!((e.params.num("diameter_mm").unwrap() - 0.026).abs() < 1e-15, "the last value of a key wins");
    assert_eq!(together.scenario.conditions.ambient_c, 35.0);
    assert_eq!(together.scenario.vehicle.as_ref().unwrap().vehicle.mass_kg, 2100.0);
}

#[test]
fn a_refusal_among_all_is_the_one_key_after_the_other_gives() {
    let mut values = run_values();
    values.insert(3, ("layout.h_f_supply.diameter_mm", n(0.0)));
    let mut together = base();
    let e1 = together.set_all(values.iter().map(|(k, v)| (*k, v))).expect_err("a zero diameter");
    let mut apart = base();
    let e2 = values.iter().find_map(|(k, v)| apart.set(k, v).err()).unwrap();
    assert_eq!(e1, e2);
    assert_eq!(e1.key, "layout.h_f_supply.diameter_mm");
    let unknown = [("components.pump.ecp65.max_power_w", n(50.0)), ("layout.h_nowhere.diameter_mm", n(30.0))];
    let e = base().set_all(unknown.iter().map(|(k, v)| (*k, v))).expect_err("unknown element");
    assert!(e.rule.contains("unknown element `h_nowhere`") && e.rule.contains("h_f_supply"), "{e}");
}
