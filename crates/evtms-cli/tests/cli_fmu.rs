//! `evtms fmu` and `evtms run --inputs`: the FMU file, the TMS-input table, bad input.

mod common;
use common::*;
use std::io::Read;

#[test]
fn fmu_is_a_zip_with_description_binary_and_resources() {
    let d = tmp_dir("fmu-zip");
    for (fmi, plat, tag) in [("2", "linux64", "guid=\""), ("3", "x86_64-linux", "instantiationToken=\"")] {
        let path = d.join(format!("B3_{fmi}.fmu"));
        let out = evtms(&["fmu", "--layout", "B3", "--fmi", fmi, "-o", path.to_str().unwrap()]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let mut z = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
        let names: Vec<String> = z.file_names().map(|n| n.unwrap().to_string()).collect();
        for want in [
            "modelDescription.xml".to_string(),
            format!("binaries/{plat}/evtms_B3_tms.so"),
            "resources/evtms-fmu.toml".into(),
            "resources/layout.toml".into(),
            "resources/components.toml".into(),
        ] {
            assert!(names.contains(&want), "{want} not in {names:?}");
        }
        let mut xml = String::new();
        z.by_name("modelDescription.xml").unwrap().read_to_string(&mut xml).unwrap();
        assert!(xml.contains(&format!("fmiVersion=\"{fmi}.0\"")));
        // the token in the description is the one the resources carry
        let token = xml.split(tag).nth(1).unwrap().split('"').next().unwrap().to_string();
        let mut cfg = String::new();
        z.by_name("resources/evtms-fmu.toml").unwrap().read_to_string(&mut cfg).unwrap();
        assert!(cfg.contains(&token), "{token} not in {cfg}");
        assert!(xml.contains("name=\"motor_FL_body_c\""));
        assert!(xml.contains("name=\"pump_energy_kj\""));
    }
}

#[test]
fn fmu_bad_input_is_a_usage_error_and_writes_nothing() {
    let d = tmp_dir("fmu-bad");
    let o = d.join("x.fmu");
    let os = o.to_str().unwrap();
    assert_usage_error(&evtms(&["fmu", "--layout", "B3", "--fmi", "4", "-o", os]), &["--fmi 4", "2 or 3"]);
    assert_usage_error(&evtms(&["fmu", "--layout", "nosuch", "-o", os]), &["nosuch"]);
    assert_usage_error(&evtms(&["fmu", "--layout", "B3", "-o", d.join("x.zip").to_str().unwrap()]), &[".fmu"]);
    assert_usage_error(
        &evtms(&["fmu", "--layout", "B3", "--lib", "/nonexistent.so", "-o", os]),
        &["--lib", "no such file"],
    );
    assert_usage_error(&evtms(&["fmu", "--layout", "B3", "--step-ms", "0", "-o", os]), &["--step-ms"]);
    assert_usage_error(
        &evtms(&["fmu", "--layout", "B3", "--part", "tms", "--vehicle", "v.toml", "-o", os]),
        &["part tms"],
    );
    assert!(std::fs::read_dir(&d).unwrap().next().is_none(), "nothing written");
}

#[test]
fn a_cycle_run_writes_tms_inputs_that_drive_the_tms_alone_to_the_same_result() {
    let d = tmp_dir("tms-inputs");
    let full = d.join("full");
    let out = evtms(&[
        "run",
        "--layout",
        "B1",
        "--cycle",
        "artemis-urban",
        "--sample-hz",
        "10",
        "--out",
        full.to_str().unwrap(),
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let a: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let inputs = full.join("tms_inputs.csv");
    let out = evtms(&["run", "--layout", "B1", "--inputs", inputs.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let b: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // the table samples the drive's heat at 10 Hz: the same physics, a sampled input
    for k in ["motor_temp_max_c", "inverter_temp_max_c"] {
        let (x, y) = (a[k].as_f64().unwrap(), b[k].as_f64().unwrap());
        assert!((x - y).abs() < 0.3, "{k}: {x} vs {y}");
    }
    let (x, y) = (a["drive_heat_energy_kj"].as_f64().unwrap(), b["drive_heat_energy_kj"].as_f64().unwrap());
    assert!((x / y - 1.0).abs() < 0.02, "drive heat {x} vs {y}");
    assert!(b["energy_balance_error_pct"].as_f64().unwrap().abs() < 0.1);
}

#[test]
fn bad_tms_input_tables_name_the_file_and_line() {
    let d = tmp_dir("tms-inputs-bad");
    let f = write(&d, "in.csv", "time_s,speed_kmh\n0,1\n1,2\n");
    assert_usage_error(
        &evtms(&["run", "--layout", "B3", "--inputs", &f]),
        &["in.csv:1", "missing column `motor_FL_heat_w`"],
    );
    // clap's own usage message (several lines), exit code 2
    let out = evtms(&["run", "--layout", "B3"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--cycle"));
}

#[test]
fn fmu_of_a_user_layout_embeds_its_own_component_library() {
    let d = tmp_dir("fmu-user");
    // B3 with a component library of its own, named relative to the layout file, whose motor
    // minimum flow differs from the built-in one
    let layout =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../resources/layouts/B3.toml")).unwrap();
    let lib = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../resources/components.toml")).unwrap();
    let lib = lib.replacen("min_flow_lpm = 8", "min_flow_lpm = 9", 1);
    assert!(lib.contains("min_flow_lpm = 9"), "the library names the motor minimum flow");
    write(&d, "lib.toml", &lib);
    let l = write(&d, "mine.toml", &format!("components = \"lib.toml\"\n{layout}"));
    let o = d.join("mine.fmu");
    let out = evtms(&["fmu", "--layout", &l, "-o", o.to_str().unwrap(), "--list"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let list = String::from_utf8_lossy(&out.stdout);
    let row = list.lines().find(|r| r.contains("motor_min_flow_lpm")).unwrap();
    assert!(row.contains("(start 9)"), "the FMU uses the layout's library: {row}");
    let out = evtms(&["fmu", "--layout", &l, "-o", o.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut z = zip::ZipArchive::new(std::fs::File::open(&o).unwrap()).unwrap();
    let mut text = String::new();
    z.by_name("resources/components.toml").unwrap().read_to_string(&mut text).unwrap();
    assert!(text.contains("min_flow_lpm = 9"));
}
