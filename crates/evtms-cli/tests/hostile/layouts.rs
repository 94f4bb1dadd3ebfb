//! Layout files: hoses whose length or diameter would build a model without bound or outside
//! its correlations, unknown kinds, keys and names, circuits that cannot reject their heat,
//! files without end; and layouts that are unusual but valid, which run.

use super::components::layout_file;
use super::*;

/// B3's layout text.
fn b3() -> String {
    std::fs::read_to_string(layout_file("B3")).unwrap()
}

/// B3 with its first occurrence of `from` replaced by `to` (which must exist).
fn b3_with(from: &str, to: &str) -> String {
    let t = b3();
    assert!(t.contains(from), "B3 holds `{from}`");
    t.replacen(from, to, 1)
}

const RAD_HOSE: &str = "name = \"h_rad_in\", length_m = 0.3, diameter_mm = 45";

#[test]
fn hose_lengths_and_diameters_out_of_range_are_refused_before_memory_is_spent() {
    let d = scratch("lay-hose");
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        // a 1e5 m and a 1e300 m pipe grew past 4–12 GB before the fix
        (
            "long.toml",
            b3_with(RAD_HOSE, "name = \"h_rad_in\", length_m = 1e5, diameter_mm = 45"),
            vec!["h_rad_in", "length_m", "1000"],
        ),
        (
            "huge.toml",
            b3_with(RAD_HOSE, "name = \"h_rad_in\", length_m = 1e300, diameter_mm = 45"),
            vec!["h_rad_in", "length_m"],
        ),
        // in range, but 500 cells of the library's 1 m segments
        (
            "cells.toml",
            b3_with(RAD_HOSE, "name = \"h_rad_in\", length_m = 500, diameter_mm = 45"),
            vec!["h_rad_in", "thermal cells", "200"],
        ),
        (
            "zero.toml",
            b3_with(RAD_HOSE, "name = \"h_rad_in\", length_m = 0, diameter_mm = 45"),
            vec!["h_rad_in", "length_m"],
        ),
        (
            "nan.toml",
            b3_with(RAD_HOSE, "name = \"h_rad_in\", length_m = nan, diameter_mm = 45"),
            vec!["h_rad_in", "length_m"],
        ),
        // 1e-300 m, given in mm: every flow was NaN with exit code 0
        (
            "thin.toml",
            b3_with(RAD_HOSE, "name = \"h_rad_in\", length_m = 0.3, diameter_mm = 1e-297"),
            vec!["h_rad_in", "diameter_mm", "2"],
        ),
        // 0.5 mm: exit code 1 after 100 iterations
        (
            "half_mm.toml",
            b3_with(RAD_HOSE, "name = \"h_rad_in\", length_m = 0.3, diameter_mm = 0.5"),
            vec!["h_rad_in", "`diameter_mm`", "= 0.5 must be ≥ 2"],
        ),
        (
            "d_zero.toml",
            b3_with(RAD_HOSE, "name = \"h_rad_in\", length_m = 0.3, diameter_mm = 0"),
            vec!["h_rad_in", "diameter_mm"],
        ),
        (
            "d_neg.toml",
            b3_with(RAD_HOSE, "name = \"h_rad_in\", length_m = 0.3, diameter_mm = -45"),
            vec!["h_rad_in", "diameter_mm"],
        ),
        (
            "d_big.toml",
            b3_with(RAD_HOSE, "name = \"h_rad_in\", length_m = 0.3, diameter_mm = 600"),
            vec!["h_rad_in", "diameter_mm", "500"],
        ),
        (
            "d_inf.toml",
            b3_with(RAD_HOSE, "name = \"h_rad_in\", length_m = 0.3, diameter_mm = inf"),
            vec!["h_rad_in", "diameter_mm"],
        ),
        (
            "loss.toml",
            b3_with("diameter_mm = 45, minor_loss = 1.5", "diameter_mm = 45, minor_loss = 1e9"),
            vec!["h_rad_in", "minor_loss"],
        ),
        ("volume.toml", b3_with("volume_l = 0.3", "volume_l = 1e9"), vec!["rad_in", "volume_l", "1000"]),
    ];
    for (name, text, words) in &cases {
        let p = put(&d, name, text);
        let mut w = vec![p.as_str()];
        w.extend_from_slice(words);
        let r = run(&["hydraulics", "--layout", &p]).go();
        r.usage(&w);
        assert!(r.wall < Duration::from_secs(5), "refused before the model is built: {:?}", r.wall);
    }
    // the same through the commands that integrate, with an output folder: nothing written
    let p = s(&d.join("long.toml"));
    let out = d.join("o");
    run(&["run", "--layout", &p, "--cycle", "wltc", "--out", &s(&out)]).go().usage(&[&p, "length_m"]);
    let p = s(&d.join("thin.toml"));
    run(&["rt", "--layout", &p, "--cycle", "wltc", "--pace", "fast", "--out", &s(&out)])
        .go()
        .usage(&[&p, "diameter_mm"]);
    run(&["fmu", "--layout", &p, "-o", &s(&d.join("x.fmu"))]).go().usage(&[&p, "diameter_mm"]);
    assert!(!out.exists() && !d.join("x.fmu").exists(), "nothing written after a refused layout");
}

#[test]
fn unknown_kinds_keys_models_and_names_are_named() {
    let d = scratch("lay-names");
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "kind.toml",
            b3_with("{ kind = \"radiator\", name = \"radiator\" }", "{ kind = \"turbine\", name = \"radiator\" }"),
            vec!["unknown kind `turbine`"],
        ),
        (
            "no_kind.toml",
            b3_with("{ kind = \"radiator\", name = \"radiator\" }", "{ name = \"radiator\" }"),
            vec!["radiator", "needs `kind`"],
        ),
        (
            "key.toml",
            b3_with(RAD_HOSE, "name = \"h_rad_in\", length_m = 0.3, diameter_mm = 45, colour = \"red\""),
            vec!["h_rad_in", "`colour`", "does not apply"],
        ),
        (
            "type.toml",
            b3_with(RAD_HOSE, "name = \"h_rad_in\", length_m = \"long\", diameter_mm = 45"),
            vec!["h_rad_in", "length_m"],
        ),
        (
            "missing.toml",
            b3_with(RAD_HOSE, "name = \"h_rad_in\", length_m = 0.3"),
            vec!["h_rad_in", "needs `diameter_mm`"],
        ),
        ("model.toml", b3_with("model = \"ecp65\"", "model = \"ecp99\""), vec!["pump_front_motor", "ecp99"]),
        ("no_model.toml", b3_with(", model = \"ecp65\"", ""), vec!["pump_front_motor", "needs `model`"]),
        (
            "serves.toml",
            b3_with("serves = [\"motor_FL\", \"motor_FR\"]", "serves = [\"motor_FL\", \"motor_XX\"]"),
            vec!["motor_XX"],
        ),
        ("node.toml", b3_with("from = \"rad_in\"", "from = \"nowhere\""), vec!["radiator", "`nowhere` does not exist"]),
        ("dup_node.toml", b3_with("name = \"rad_out\"", "name = \"rad_in\""), vec!["duplicate node name `rad_in`"]),
        (
            "dup_branch.toml",
            b3_with("name = \"front_supply\"", "name = \"radiator\""),
            vec!["duplicate branch name `radiator`"],
        ),
        (
            "dup_element.toml",
            b3_with("name = \"h_rad_out\"", "name = \"h_rad_in\""),
            vec!["duplicate element name `h_rad_in`"],
        ),
        ("top_key.toml", format!("colour = \"red\"\n{}", b3()), vec![":1:", "colour"]),
        ("syntax.toml", b3_with("[[branch]]", "[[branch"), vec![":15:", "expected"]),
        ("empty.toml", String::new(), vec![]),
    ];
    for (name, text, words) in &cases {
        let p = put(&d, name, text);
        let mut w = vec![p.as_str()];
        w.extend_from_slice(words);
        run(&["hydraulics", "--layout", &p]).go().usage(&w);
    }
}

#[test]
fn a_circuit_that_cannot_reject_its_heat_is_refused() {
    let d = scratch("lay-norad");
    // the radiator replaced by a plain hose: the heated components have no heat exchanger
    let text = b3_with(
        "{ kind = \"radiator\", name = \"radiator\" }",
        "{ kind = \"pipe\", name = \"h_bypass\", length_m = 0.5, diameter_mm = 45 }",
    );
    let p = put(&d, "norad.toml", &text);
    run(&["hydraulics", "--layout", &p]).go().usage(&[&p, "no heat exchanger", "radiator"]);
    run(&["run", "--layout", &p, "--cycle", "wltc"]).go().usage(&[&p, "no heat exchanger"]);
    // a pump that serves nothing of its own loop's consumers is caught too
    only(&d, &["norad.toml"]);
}

#[test]
fn layout_files_are_bounded_in_size() {
    let d = scratch("lay-size");
    run(&["hydraulics", "--layout", "/dev/zero"]).go().usage(&["/dev/zero", "limit of 4194304 bytes"]);
    // 10 MB of a layout (a valid start, then comment lines)
    let mut text = b3();
    let line = format!("# {}\n", "x".repeat(98));
    while text.len() < 10_000_000 {
        text.push_str(&line);
    }
    let p = put(&d, "big.toml", &text);
    run(&["hydraulics", "--layout", &p]).go().usage(&["big.toml", "limit of 4194304 bytes"]);
    run(&["layouts", "show", &p]).go().usage(&["big.toml", "limit of 4194304 bytes"]);
    run(&["hydraulics", "--layout", d.to_str().unwrap()]).go().usage(&["directory"]);
    run(&["hydraulics", "--layout", "/nonexistent/l.toml"]).go().usage(&["/nonexistent/l.toml"]);
}

/// A 30 s cycle, so that the valid layouts run quickly.
fn short_cycle(d: &Path) -> String {
    put(d, "short.csv", "time_s,speed_kmh\n0,0\n10,30\n20,30\n30,0\n")
}

#[test]
fn unusual_but_valid_layouts_run() {
    let d = scratch("lay-valid");
    let cycle = short_cycle(&d);
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../resources/examples");
    let cold_plate = s(&examples.join("battery-cold-plate/layout.toml"));
    let rear = s(&examples.join("rear-drive/layout.toml"));
    let rear_vehicle = s(&examples.join("rear-drive/vehicle.toml"));
    let out = d.join("cold");
    run(&["run", "--layout", &cold_plate, "--cycle", &cycle, "--out", &s(&out)]).timeout(60).go().ok();
    assert!(out.join("summary.json").is_file());
    let r = run(&["run", "--layout", &rear, "--vehicle", &rear_vehicle, "--cycle", &cycle, "--json"]).timeout(60).go();
    r.ok();
    assert!(r.stdout.contains("\"layout\": \"rear-drive\""), "{}", r.stdout);
    assert!(r.stdout.contains("\"components\": 2"), "two motors, two inverters: {}", r.stdout);
    // two radiators in series in the radiator branch
    let two = b3_with(
        "{ kind = \"radiator\", name = \"radiator\" },",
        "{ kind = \"radiator\", name = \"radiator\" },\n  { kind = \"radiator\", name = \"radiator_2\" },",
    );
    let p = put(&d, "two_rad.toml", &two);
    run(&["hydraulics", "--layout", &p]).go().ok();
    run(&["run", "--layout", &p, "--cycle", &cycle, "--json"]).timeout(60).go().ok();
    run(&["layouts", "show", &p]).go().ok();
}

/// A layout of `pumps` parallel branches, each a pump serving its own branch and `motors`
/// motors, closed by a radiator.
fn parallel_layout(pumps: usize, motors: usize) -> String {
    let mut t = String::from("name = \"many\"\ndescription = \"parallel strings\"\n");
    t.push_str("[[node]]\nname = \"a\"\nvolume_l = 0.3\n[[node]]\nname = \"b\"\nvolume_l = 0.3\n");
    t.push_str("[[branch]]\nname = \"radiator\"\nfrom = \"b\"\nto = \"a\"\nelements = [{ kind = \"radiator\", name = \"radiator\" }]\n");
    let mut k = 0;
    for i in 0..pumps {
        let mut els =
            vec![format!("{{ kind = \"pump\", name = \"pump_{i}\", model = \"ecp65\", serves = [\"s_{i}\"] }}")];
        for _ in 0..motors {
            let wheel = ["FL", "FR", "RL", "RR"][k % 4];
            els.push(format!("{{ kind = \"motor\", name = \"motor_{k}\", wheel = \"{wheel}\" }}"));
            k += 1;
        }
        t.push_str(&format!(
            "[[branch]]\nname = \"s_{i}\"\nfrom = \"a\"\nto = \"b\"\nelements = [{}]\n",
            els.join(", ")
        ));
    }
    t
}

#[test]
fn pumps_and_heated_components_are_bounded() {
    let d = scratch("lay-counts");
    let cycle = short_cycle(&d);
    // at both limits (16 pumps, 32 heated components): a valid model, which runs
    let p = put(&d, "limit.toml", &parallel_layout(16, 2));
    run(&["hydraulics", "--layout", &p]).go().ok();
    let r = run(&["run", "--layout", &p, "--cycle", &cycle, "--json"]).timeout(60).go();
    r.ok();
    assert!(r.stdout.contains("\"components\": 32"), "32 motors: {}", r.stdout);
    // one past: refused in one line before the model is built
    let p = put(&d, "pumps.toml", &parallel_layout(17, 1));
    run(&["hydraulics", "--layout", &p]).go().usage(&[&p, "17 pumps", "at most 16"]);
    let p = put(&d, "heated.toml", &parallel_layout(4, 9));
    run(&["run", "--layout", &p, "--cycle", &cycle]).go().usage(&[&p, "36 heated components", "at most 32"]);
}
