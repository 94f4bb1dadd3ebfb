//! `evtms drive`, `cycles`, `maps`: outputs people use.

mod common;
use common::*;

#[test]
fn every_subcommand_has_help_and_there_is_a_version() {
    for sub in ["drive", "cycles", "maps"] {
        let out = evtms(&[sub, "--help"]);
        assert!(out.status.success(), "{sub}");
        assert!(String::from_utf8_lossy(&out.stdout).contains("Usage"), "{sub}");
    }
    let out = evtms(&["--version"]);
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("evtms "));
}

#[test]
fn drive_json_has_the_documented_keys() {
    let out = evtms(&["drive", "--cycle", "wltc", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    for k in [
        "cycle",
        "duration_s",
        "distance_km",
        "v_max_kmh",
        "speed_error_max_kmh",
        "speed_error_rms_kmh",
        "wheel_traction_energy_kwh",
        "wheel_braking_energy_kwh",
        "battery_energy_kwh",
        "battery_wh_per_km",
        "max_wheel_power_kw",
        "motor_heat_energy_kj",
        "inverter_heat_energy_kj",
        "motor_heat_power_max_w",
        "inverter_heat_power_max_w",
    ] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    assert_eq!(v["motor_heat_energy_kj"].as_array().unwrap().len(), 4);
    assert!(v["wheel_braking_energy_kwh"].as_f64().unwrap() < 0.0);
    assert!((v["duration_s"].as_f64().unwrap() - 1800.0).abs() < 1e-9);
}

#[test]
fn drive_out_writes_timeseries_summary_and_plots() {
    let d = tmp_dir("drive-out");
    let out = evtms(&["drive", "--cycle", "artemis-urban", "--out", d.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for f in ["timeseries.csv", "summary.json", "drive.png", "drive.svg"] {
        assert!(d.join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(d.join("timeseries.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "time_s",
        "speed_ref_kmh",
        "speed_kmh",
        "accel_m_per_s2",
        "wheel_power_kw",
        "torque_FL_nm",
        "motor_speed_RR_rpm",
        "motor_RL_heat_w",
        "inverter_FR_heat_w",
        "battery_power_kw",
    ] {
        assert!(header.split(',').any(|c| c == col), "column {col} in {header}");
    }
    // 10 Hz over 993 s, both ends included
    assert_eq!(csv.lines().count(), 1 + 9931);
    assert!(!d.join("timeseries.csv.partial").exists());
}

#[test]
fn user_cycle_with_grade_climbs_harder() {
    let d = tmp_dir("grade");
    let flat = write(&d, "flat.csv", "time_s,speed_kmh\n0,50\n60,50\n");
    let hill = write(&d, "hill.csv", "# a 5 % climb at 50 km/h\ntime_s,speed_kmh,grade_pct\n0,50,5\n60,50,5\n");
    let e = |p: &str| {
        let out = evtms(&["drive", "--cycle", p, "--json"]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["wheel_traction_energy_kwh"].as_f64().unwrap()
    };
    let (ef, eh) = (e(&flat), e(&hill));
    // extra work = m g sin(atan 0.05) × distance
    let extra = 3130.0 * 9.81 * (0.05f64.atan()).sin() * (50.0 / 3.6 * 60.0) / 3.6e6;
    assert!(((eh - ef) - extra).abs() < 0.01 * extra, "{eh} - {ef} vs {extra}");
}

#[test]
fn cycles_lists_the_builtins() {
    let out = evtms(&["cycles", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let names: Vec<&str> = v.as_array().unwrap().iter().map(|r| r["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        ["wltc", "artemis", "artemis-urban", "artemis-rural", "artemis-motorway130", "artemis-motorway150"]
    );
}

#[test]
fn maps_writes_plots_and_csv_maps_that_load_back() {
    let d = tmp_dir("maps");
    let out = evtms(&["maps", "--out", d.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for n in ["motor", "inverter", "drive"] {
        for k in ["efficiency", "heat_power"] {
            for ext in ["png", "svg"] {
                assert!(d.join(format!("{n}_{k}.{ext}")).exists(), "{n}_{k}.{ext}");
            }
        }
    }
    // a vehicle using the exported maps gives the same drive as the loss models
    let v = write(
        &d,
        "v.toml",
        "[motor]\nefficiency_map = \"motor_map.csv\"\n[inverter]\nefficiency_map = \"inverter_map.csv\"\n",
    );
    let a = evtms(&["drive", "--cycle", "wltc", "--json"]);
    let b = evtms(&["drive", "--cycle", "wltc", "--json", "--vehicle", &v]);
    assert!(b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    let ja: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
    let jb: serde_json::Value = serde_json::from_slice(&b.stdout).unwrap();
    let (ea, eb) = (ja["battery_energy_kwh"].as_f64().unwrap(), jb["battery_energy_kwh"].as_f64().unwrap());
    assert!((ea - eb).abs() < 1e-3 * ea, "{ea} vs {eb}");
}
