//! A full stdout (`/dev/full`): one line naming stdout, exit code 1, no panic; results
//! written with `--out` before the printing are whole.

use super::*;

fn full() -> Stdio {
    Stdio::from(std::fs::OpenOptions::new().write(true).open("/dev/full").expect("/dev/full"))
}

#[test]
fn a_full_stdout_is_an_error_naming_stdout_for_every_command() {
    let d = scratch("stdout-full");
    let points = put(&d, "p.csv", "flow_lpm,dp_kpa\n1,1\n2,4\n3,9\n4,16\n");
    let cases: Vec<Vec<String>> = [
        &["cycles"][..],
        &["cycles", "--json"],
        &["cycles", "--cycle", "wltc"],
        &["layouts"],
        &["drive", "--cycle", "artemis-urban"],
        &["drive", "--cycle", "artemis-urban", "--json"],
        &["run", "--layout", "B3", "--cycle", "artemis-urban"],
        &["run", "--layout", "B3", "--cycle", "artemis-urban", "--json"],
        &["hydraulics", "--layout", "B3"],
        &["hydraulics", "--layout", "B3", "--json"],
        &["fit-curve", "resistance", &points],
        &["fit-curve", "resistance", &points, "--json"],
        &["fmu", "--layout", "B3", "--list"],
        &["compare", "--layouts", "B3", "--cycles", "artemis-urban"],
        &["--help"],
    ]
    .iter()
    .map(|a| a.iter().map(|s| s.to_string()).collect())
    .collect();
    for args in &cases {
        let r = run(args).stdout(full()).timeout(120).go();
        if args[0] == "--help" {
            // clap prints the help itself: it must not panic either
            assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
            continue;
        }
        r.fails(1, &["stdout", "No space left on device"]);
    }
    // with --out, the results are in place before the summary is printed
    let out = d.join("o");
    run(&["hydraulics", "--layout", "B3", "--out", &s(&out)]).stdout(full()).go().fails(1, &["stdout"]);
    only(&out, &[".evtms-output.json", "summary.json"]);
}
