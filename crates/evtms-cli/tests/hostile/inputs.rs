//! Other input files and arguments: TMS input tables, vehicles, efficiency maps, measured
//! points for `fit-curve`, and numbers on the command line (negative ones included).

use super::*;

const TMS_HEADER: &str = "time_s,motor_FL_heat_w,motor_FR_heat_w,motor_RL_heat_w,motor_RR_heat_w,\
inverter_FL_heat_w,inverter_FR_heat_w,inverter_RL_heat_w,inverter_RR_heat_w,speed_kmh";

#[test]
fn tms_input_tables_are_bounded_and_checked() {
    let d = scratch("tms-tables");
    let row = |t: &str, q: &str, v: &str| format!("{t},{q},{q},{q},{q},{q},{q},{q},{q},{v}\n");
    let cases: Vec<(String, String, Vec<&str>)> = vec![
        (
            "long.csv".into(),
            format!("{TMS_HEADER}\n{}{}", row("0", "0", "0"), row("1e308", "0", "0")),
            vec![":3:", "time_s = 1e308"],
        ),
        (
            "heat.csv".into(),
            format!("{TMS_HEADER}\n{}{}", row("0", "0", "0"), row("1", "1e308", "0")),
            vec![":3:", "motor_FL_heat_w"],
        ),
        (
            "speed.csv".into(),
            format!("{TMS_HEADER}\n{}{}", row("0", "0", "0"), row("1", "0", "1e308")),
            vec![":3:", "speed_kmh"],
        ),
        ("nan.csv".into(), format!("{TMS_HEADER}\n{}{}", row("0", "NaN", "0"), row("1", "0", "0")), vec![":2:", "NaN"]),
        (
            "time.csv".into(),
            format!("{TMS_HEADER}\n{}{}", row("1", "0", "0"), row("0", "0", "0")),
            vec![":3:", "not after"],
        ),
        ("short.csv".into(), format!("{TMS_HEADER}\n{}", row("0", "0", "0")), vec!["at least 2 data rows"]),
        ("header.csv".into(), "time_s,speed_kmh\n0,0\n1,0\n".into(), vec![":1:", "missing column"]),
        ("extra.csv".into(), format!("{TMS_HEADER},battery_w\n"), vec![":1:", "unknown column `battery_w`"]),
    ];
    for (name, text, words) in &cases {
        let p = put(&d, name, text);
        let out = d.join(format!("out-{name}"));
        let mut w = vec![p.as_str()];
        w.extend_from_slice(words);
        run(&["run", "--layout", "B3", "--inputs", &p, "--out", &s(&out)]).go().usage(&w);
        assert!(!out.exists(), "no output folder after a refused input");
    }
    run(&["run", "--layout", "B3", "--inputs", "/dev/zero"]).go().usage(&["/dev/zero", "64 MiB"]);
    let names_left = names(&d);
    assert!(names_left.iter().all(|n| n.ends_with(".csv")), "only the inputs: {names_left:?}");
}

#[test]
fn vehicle_files_are_bounded_and_checked() {
    let d = scratch("vehicles");
    let big = d.join("big.toml");
    std::fs::File::create(&big).unwrap().set_len(5 << 20).unwrap();
    run(&["drive", "--cycle", "wltc", "--vehicle", &s(&big)]).go().usage(&["big.toml", "4 MiB"]);
    run(&["drive", "--cycle", "wltc", "--vehicle", "/dev/zero"]).go().usage(&["/dev/zero", "4 MiB"]);
    run(&["drive", "--cycle", "wltc", "--vehicle", d.to_str().unwrap()]).go().usage(&["directory"]);
    let cases: &[(&str, &str, &[&str])] = &[
        ("mass_huge.toml", "[vehicle]\nmass_kg = 1e308\n", &["mass_kg"]),
        ("mass_nan.toml", "[vehicle]\nmass_kg = nan\n", &["mass_kg"]),
        ("mass_inf.toml", "[vehicle]\nmass_kg = inf\n", &["mass_kg"]),
        ("radius_neg.toml", "[vehicle]\nwheel_radius_m = -0.3\n", &["wheel_radius_m"]),
        ("nested.toml", "[vehicle]\nmass_kg = { a = 1 }\n", &[":2:"]),
        ("array.toml", "[vehicle]\nmass_kg = [1, 2]\n", &[":2:"]),
        ("dup.toml", "[vehicle]\nmass_kg = 1\nmass_kg = 2\n", &[":3:"]),
        ("binary.toml", "\u{1}\u{2}\u{3}", &[":1:"]),
        ("map_dir.toml", "[motor]\nefficiency_map = \"/\"\n", &["efficiency_map"]),
        ("map_ext.toml", "[motor]\nefficiency_map = \"map.txt\"\n", &["efficiency_map"]),
    ];
    for (name, text, words) in cases {
        let p = put(&d, name, text);
        let mut w = vec![p.as_str()];
        w.extend_from_slice(words);
        run(&["drive", "--cycle", "wltc", "--vehicle", &p]).go().usage(&w);
    }
}

#[test]
fn efficiency_maps_name_the_axis_in_rpm_and_are_bounded() {
    let d = scratch("maps-in");
    let map = |name: &str, rows: &str| {
        put(&d, name, &format!("speed_rpm,torque_nm,motoring,generating\n{rows}"));
        put(&d, &format!("{name}.toml"), &format!("[motor]\nefficiency_map = \"{name}\"\n"))
    };
    // a TOML map with a speed axis out of order: reported in rpm, the file's unit
    put(
        &d,
        "order.toml",
        "speed_rpm = [0, 3000, 2000]\ntorque_nm = [0, 100]\nmotoring = [[0.9, 0.9], [0.9, 0.9], [0.9, 0.9]]\n\
         generating = [[0.9, 0.9], [0.9, 0.9], [0.9, 0.9]]\n",
    );
    let v = put(&d, "v_order.toml", "[motor]\nefficiency_map = \"order.toml\"\n");
    let r = run(&["drive", "--cycle", "wltc", "--vehicle", &v]).go();
    r.usage(&["speed_rpm", "2000 after 3000"]);
    assert!(!r.stderr.contains("314."), "no rad/s: {}", r.stderr);
    let v = map("eta.csv", "0,0,0.5,0.5\n0,10,1.5,0.5\n100,0,0.5,0.5\n100,10,0.5,0.5\n");
    run(&["drive", "--cycle", "wltc", "--vehicle", &v]).go().usage(&["eta.csv", "1.5", "η"]);
    let v = map("hole.csv", "0,0,0.5,0.5\n0,10,0.5,0.5\n100,0,0.5,0.5\n");
    run(&["drive", "--cycle", "wltc", "--vehicle", &v]).go().usage(&["hole.csv", "missing"]);
    let v = map("twice.csv", "0,0,0.5,0.5\n0,0,0.5,0.5\n");
    run(&["drive", "--cycle", "wltc", "--vehicle", &v]).go().usage(&["twice.csv", "appears twice"]);
    let v = map("inf.csv", "0,0,0.5,0.5\ninf,0,0.5,0.5\n");
    run(&["drive", "--cycle", "wltc", "--vehicle", &v]).go().usage(&["inf.csv", "finite"]);
    // a map that never ends
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.csv")).unwrap();
    let v = put(&d, "v_zero.toml", "[motor]\nefficiency_map = \"zero.csv\"\n");
    run(&["drive", "--cycle", "wltc", "--vehicle", &v]).go().usage(&["zero.csv", "64 MiB"]);
}

#[test]
fn fit_curve_refuses_huge_or_unreadable_points_without_panic() {
    let d = scratch("fit");
    let cases: &[(&str, &str, &str, &[&str])] = &[
        ("resistance", "huge.csv", "flow_lpm,dp_kpa\n1,1\n2,4\n1e200,1e200\n", &[":4:", "flow_lpm = 1e200", "1e9"]),
        ("resistance", "huge_dp.csv", "flow_lpm,dp_kpa\n1,1\n2,4\n3,1e200\n", &[":4:", "dp_kpa"]),
        (
            "pump",
            "huge_pump.csv",
            "cmd,flow_lpm,dp_kpa\n0.5,1,1\n0.6,2,4\n0.7,3,5\n0.8,1e200,1\n",
            &[":5:", "flow_lpm"],
        ),
        ("resistance", "nan.csv", "flow_lpm,dp_kpa\n1,1\n2,NaN\n3,9\n", &[":3:", "finite"]),
        ("resistance", "few.csv", "flow_lpm,dp_kpa\n1,1\n2,4\n", &["2 point(s)", "at least 3"]),
        ("resistance", "same.csv", "flow_lpm,dp_kpa\n0,0\n0,0\n0,0\n", &["do not determine"]),
        ("pump", "cmd.csv", "cmd,flow_lpm,dp_kpa\n2,1,1\n0.6,2,4\n0.7,3,5\n0.8,1,1\n", &["cmd 2", "0…1"]),
        ("resistance", "empty.csv", "", &["empty"]),
        ("resistance", "cols.csv", "q,dp\n1,1\n", &[":1:", "missing column `flow_lpm`"]),
    ];
    for (kind, name, text, words) in cases {
        let p = put(&d, name, text);
        let mut w = vec![p.as_str()];
        w.extend_from_slice(words);
        run(&["fit-curve", kind, &p]).go().usage(&w);
    }
    run(&["fit-curve", "resistance", "/dev/zero"]).go().usage(&["/dev/zero", "64 MiB"]);
    // values large but in range still fit
    let p = put(&d, "big_ok.csv", "flow_lpm,dp_kpa\n1e4,1e8\n2e4,4e8\n3e4,9e8\n");
    let r = run(&["fit-curve", "resistance", &p, "--json"]).go();
    r.ok();
    assert!(r.stdout.contains("kp1_kpa_per_lpm2"), "{}", r.stdout);
}

#[test]
fn negative_numbers_reach_our_validation() {
    let cases: &[(&[&str], &[&str])] = &[
        (&["run", "--layout", "B3", "--cycle", "wltc", "--rtol", "-1"], &["--rtol -1", "1e-8"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--sample-hz", "-1"], &["--sample-hz -1"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--sample-hz", "-0"], &["--sample-hz"]),
        (&["drive", "--cycle", "wltc", "--sample-hz", "-1"], &["--sample-hz -1"]),
        (&["compare", "--layouts", "B3", "--cycles", "wltc", "--rtol", "-1e-4"], &["--rtol"]),
        (&["hydraulics", "--layout", "B3", "--transient-s", "-1", "--out", "x"], &["--transient-s -1"]),
        (&["hydraulics", "--layout", "B3", "--coolant-temp-c", "-100"], &["--coolant-temp-c -100"]),
        (&["fmu", "--layout", "B3", "--rtol", "-1", "-o", "x.fmu"], &["--rtol -1"]),
        (&["fmu", "--layout", "B3", "--step-ms", "-1", "-o", "x.fmu"], &["--step-ms -1"]),
        (&["fmu", "--layout", "B3", "--stop-time-s", "-5", "-o", "x.fmu"], &["--stop-time-s -5"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--ambient-c", "-1000"], &["--ambient-c -1000"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--fan", "-0.5"], &["--fan -0.5"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--motor-min-flow-lpm", "-8"], &["--motor-min-flow-lpm -8"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--initial-temp-c", "1e308"], &["--initial-temp-c"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--rtol", "NaN"], &["--rtol NaN"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--sample-hz", "inf"], &["--sample-hz inf"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--sample-hz", "1000"], &["--sample-hz 1000"]),
        (&["drive", "--cycle", "wltc", "--sample-hz", "1e9"], &["--sample-hz"]),
    ];
    for (args, words) in cases {
        let r = run(args).go();
        r.usage(words);
        assert!(!r.stderr.contains("unexpected argument"), "{}", r.stderr);
    }
}

#[test]
fn output_rows_are_bounded_before_the_run() {
    let d = scratch("rows-out");
    // 28 h of cycle at 100 Hz: 1e7 rows would be written
    let p = put(&d, "day.csv", "time_s,speed_kmh\n0,0\n100800,0\n");
    let out = d.join("o");
    let r = run(&["run", "--layout", "B3", "--cycle", &p, "--sample-hz", "100", "--out", &s(&out)]).go();
    r.usage(&["--sample-hz 100", "rows", "limit"]);
    assert!(r.wall < Duration::from_secs(5), "refused before the run: {:?}", r.wall);
    let r = run(&["drive", "--cycle", &p, "--sample-hz", "1000", "--out", &s(&out)]).go();
    r.usage(&["--sample-hz 1000", "rows"]);
    only(&d, &["day.csv"]);
}

#[test]
fn bad_arguments_of_every_command_are_one_line_usage_errors() {
    let d = scratch("args");
    let file = put(&d, "file", "x");
    let under_file = format!("{file}/sub");
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.toml")).unwrap();
    let zero_toml = s(&d.join("zero.toml"));
    let v_zero_map = put(&d, "v.toml", "[inverter]\nefficiency_map = \"zero.toml\"\n");
    let cases: &[(&[&str], &[&str])] = &[
        (&["compare", "--layouts", "B3,B3", "--cycles", "wltc"], &["--layouts", "B3 is given twice"]),
        (&["compare", "--layouts", "B3", "--cycles", "wltc,wltc"], &["--cycles", "wltc is given twice"]),
        (&["compare", "--layouts", ",", "--cycles", "wltc"], &["--layouts", "at least one"]),
        (&["compare", "--layouts", "B3", "--cycles", " "], &["--cycles", "at least one"]),
        (&["compare", "--layouts", "B3", "--cycles", "wltc,/dev/zero"], &["/dev/zero", "64 MiB"]),
        (&["compare", "--layouts", "nosuch", "--cycles", "wltc"], &["nosuch"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--plot"], &["--plot needs --out"]),
        (&["run", "--layout", "B3", "--inputs", "/nonexistent/t.csv"], &["/nonexistent/t.csv", "cannot read"]),
        (&["run", "--layout", "B3", "--inputs", d.to_str().unwrap()], &["directory"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--out", "."], &["by name"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--out", ".."], &["by name"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--out", &under_file], &["cannot create output directory"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--initial-temp-c", "-1e3"], &["--initial-temp-c"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--motor-max-inlet-c", "1e9"], &["--motor-max-inlet-c"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--inverter-max-inlet-c", "-1"], &["--inverter-max-inlet-c"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--inverter-min-flow-lpm", "0"], &["--inverter-min-flow-lpm"]),
        (&["run", "--layout", "B3", "--cycle", "wltc", "--vehicle", &v_zero_map], &["zero.toml", "4 MiB"]),
        (&["drive", "--cycle", "wltc", "--vehicle", &zero_toml], &["zero.toml", "4 MiB"]),
        (&["hydraulics", "--layout", "B3", "--transient-s", "0", "--out", "x"], &["--transient-s 0"]),
        (&["hydraulics", "--layout", "B3", "--transient-s", "1e308", "--out", "x"], &["--transient-s"]),
        (&["hydraulics", "--layout", "B3", "--transient-s", "NaN", "--out", "x"], &["--transient-s NaN"]),
        (&["hydraulics", "--layout", "B3", "--transient-s", "5"], &["needs --out"]),
        (&["hydraulics", "--layout", "B3", "--coolant-temp-c", "1e308"], &["--coolant-temp-c"]),
        (&["hydraulics", "--layout", "B3", "--coolant-temp-c", "NaN"], &["--coolant-temp-c"]),
        (&["fit-curve", "pump", "/nonexistent.csv"], &["/nonexistent.csv", "cannot read"]),
        (&["fit-curve", "pump", &file], &["missing column `cmd`"]),
        (&["fit-curve", "resistance", d.to_str().unwrap()], &["directory"]),
        (&["fmu", "--layout", "B3", "--fmi", "4", "-o", "x.fmu"], &["--fmi 4", "2 or 3"]),
        (&["fmu", "--layout", "B3", "--fmi", "0", "-o", "x.fmu"], &["--fmi 0"]),
        (&["fmu", "--layout", "B3", "--step-ms", "0.01", "-o", "x.fmu"], &["--step-ms 0.01"]),
        (&["fmu", "--layout", "B3", "--step-ms", "NaN", "-o", "x.fmu"], &["--step-ms NaN"]),
        (&["fmu", "--layout", "B3", "--stop-time-s", "inf", "-o", "x.fmu"], &["--stop-time-s inf"]),
        (&["fmu", "--layout", "B3", "--part", "tms", "--drive-input", "torque", "-o", "x.fmu"], &["part tms"]),
        (&["fmu", "--layout", "B3", "--part", "full", "--vehicle", &zero_toml, "-o", "x.fmu"], &["zero.toml", "4 MiB"]),
        (&["layouts", "show", "nosuch"], &["nosuch"]),
        (&["cycles", "--cycle", "nosuch"], &["nosuch", "no built-in cycle"]),
        (&["cycles", "--cycle", "/dev/full"], &["/dev/full", "64 MiB"]),
    ];
    for (args, words) in cases {
        let r = run(args).go();
        r.usage(words);
    }
    only(&d, &["file", "v.toml", "zero.toml"]);
}

#[test]
fn argument_parser_errors_exit_2_without_panic() {
    for args in [
        &["run", "--layout", "B3", "--cycle", "wltc", "--inputs", "t.csv"][..],
        &["run", "--layout", "B3"],
        &["maps"],
        &["fmu", "--layout", "B3"],
        &["fit-curve", "spline", "p.csv"],
        &["run", "--layout", "B3", "--cycle", "wltc", "--rtol", "abc"],
        &["drive", "--cycle", "wltc", "--sample-hz", "--json"],
        &["nosuchcommand"],
    ] {
        let r = run(args).go();
        assert_eq!(r.code, Some(2), "{args:?}: {}", r.stderr);
        assert!(r.stderr.starts_with("error: ") && !r.stderr.contains("panicked"), "{}", r.stderr);
    }
}
