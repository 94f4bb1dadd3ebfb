//! Output folders: written whole or not at all, never mixed with another run's results,
//! one writer at a time, nothing partial after an error or a signal.

use super::*;

const MARKER: &str = ".evtms-output.json";

fn short_run(out: &Path, extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> =
        ["run", "--layout", "B3", "--cycle", "artemis-urban", "--out", &s(out)].iter().map(|s| s.to_string()).collect();
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

#[test]
fn a_folder_with_earlier_results_is_refused_and_force_replaces_the_whole_set() {
    let d = scratch("out-force");
    let out = d.join("res");
    run(&short_run(&out, &["--plot"])).timeout(120).go().ok();
    let first = names(&out);
    assert!(first.contains(&"figure6.png".to_string()) && first.contains(&MARKER.to_string()), "{first:?}");
    let summary = std::fs::read(out.join("summary.json")).unwrap();
    // a second run into the same folder: refused, the earlier results intact
    run(&short_run(&out, &[])).go().usage(&[&s(&out), "earlier run", "--force"]);
    assert_eq!(names(&out), first);
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), summary);
    // another command into it: refused too
    run(&["drive", "--cycle", "artemis-urban", "--out", &s(&out)]).go().usage(&["earlier run"]);
    run(&["maps", "--out", &s(&out)]).go().usage(&["earlier run"]);
    run(&["hydraulics", "--layout", "B3", "--out", &s(&out)]).go().usage(&["earlier run"]);
    run(&["compare", "--layouts", "B3", "--cycles", "artemis-urban", "--out", &s(&out)]).go().usage(&["earlier run"]);
    assert_eq!(names(&out), first);
    // --force without --plot: the whole set is replaced, no stale figure is left
    run(&short_run(&out, &["--force"])).timeout(120).go().ok();
    let second = names(&out);
    assert!(!second.iter().any(|n| n.starts_with("figure6") || n.starts_with("coolant")), "stale plots: {second:?}");
    assert!(second.contains(&"summary.json".to_string()));
    only(&d, &["res"]);
    // --force across commands: the drive set replaces the run set entirely
    run(&["drive", "--cycle", "artemis-urban", "--out", &s(&out), "--force"]).timeout(60).go().ok();
    let third = names(&out);
    assert!(third.contains(&"drive.png".to_string()) && !third.contains(&"tms_inputs.csv".to_string()), "{third:?}");
    only(&d, &["res"]);
}

#[test]
fn compare_into_a_used_folder_does_not_mix_runs() {
    let d = scratch("out-compare");
    let out = d.join("cmp");
    let args = |extra: &[&str]| {
        let mut v: Vec<String> = ["compare", "--layouts", "B3", "--cycles", "artemis-urban", "--out", &s(&out)]
            .iter()
            .map(|s| s.to_string())
            .collect();
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    run(&args(&[])).timeout(120).go().ok();
    assert!(out.join("runs").join("B3_artemis-urban.json").is_file());
    run(&args(&[])).go().usage(&["earlier run"]);
    // a run of other layouts with --force: no runs/*.json of the first stays beside it
    let mut other = args(&["--force"]);
    other[2] = "B1".into();
    run(&other).timeout(120).go().ok();
    assert_eq!(names(&out.join("runs")), ["B1_artemis-urban.json"]);
    only(&d, &["cmp"]);
}

#[test]
fn a_folder_of_other_files_is_never_replaced() {
    let d = scratch("out-foreign");
    let out = d.join("mine");
    std::fs::create_dir_all(&out).unwrap();
    put(&out, "thesis.tex", "precious");
    for extra in [&[][..], &["--force"][..]] {
        let mut a = vec!["drive", "--cycle", "artemis-urban", "--out", out.to_str().unwrap()];
        a.extend_from_slice(extra);
        run(&a).go().usage(&["not empty", "no evtms results"]);
        only(&out, &["thesis.tex"]);
    }
    // a file where the folder should be
    let f = put(&d, "file", "x");
    run(&["drive", "--cycle", "artemis-urban", "--out", &f]).go().usage(&["not a folder"]);
    assert_eq!(std::fs::read_to_string(&f).unwrap(), "x");
    // an empty folder is fine, and is filled
    let empty = d.join("empty");
    std::fs::create_dir(&empty).unwrap();
    run(&["hydraulics", "--layout", "B3", "--out", &s(&empty)]).go().ok();
    only(&empty, &[MARKER, "summary.json"]);
    only(&d, &["empty", "file", "mine"]);
}

#[test]
fn a_lock_keeps_a_second_writer_out_and_a_stale_lock_does_not() {
    let d = scratch("out-lock");
    let out = d.join("o");
    let lock = d.join(".o.evtms-lock");
    // a live writer: this test process
    std::fs::write(&lock, format!("{}\n", std::process::id())).unwrap();
    run(&["hydraulics", "--layout", "B3", "--out", &s(&out)]).go().usage(&["another evtms", "lock"]);
    assert!(!out.exists());
    assert!(lock.exists(), "another writer's lock is left alone");
    // a writer that is gone: its lock is taken over, and removed after
    std::fs::write(&lock, "999999999\n").unwrap();
    run(&["hydraulics", "--layout", "B3", "--out", &s(&out)]).go().ok();
    only(&d, &["o"]);
    // two writers at once: one set in the end, never a mix, no temporaries
    let both: Vec<_> = (0..2)
        .map(|_| run(&["hydraulics", "--layout", "B3", "--transient-s", "2", "--out", &s(&d.join("two"))]).spawn())
        .collect();
    let start = Instant::now();
    let codes: Vec<Option<i32>> = both.into_iter().map(|c| wait_bounded(c, 60, "hydraulics", start).code).collect();
    assert!(codes.contains(&Some(0)) && codes.contains(&Some(2)), "one writes, one is refused: {codes:?}");
    only(&d.join("two"), &[MARKER, "summary.json", "transient.csv", "transient.png", "transient.svg"]);
    only(&d, &["o", "two"]);
}

#[test]
fn nothing_partial_after_an_error() {
    let d = scratch("out-error");
    // the input is refused after the output folder is planned: no folder, no temporaries
    let bad = put(&d, "bad.csv", "time_s,speed_kmh\n0,0\n1,-1\n");
    for cmd in [
        vec!["drive", "--cycle", &bad],
        vec!["run", "--layout", "B3", "--cycle", &bad],
        vec!["run", "--layout", "nosuch", "--cycle", "wltc"],
        vec!["compare", "--layouts", "B3", "--cycles", &bad],
        vec!["hydraulics", "--layout", "nosuch"],
        vec!["maps", "--vehicle", "/nonexistent.toml"],
    ] {
        let mut a = cmd.clone();
        let o = s(&d.join("o"));
        a.extend(["--out", &o]);
        let r = run(&a).go();
        assert_eq!(r.code, Some(2), "{a:?}: {}", r.stderr);
        only(&d, &["bad.csv"]);
    }
    // a folder that cannot be made: the path and the reason, exit code 2
    run(&["drive", "--cycle", "wltc", "--out", "/sys/evtms-no"]).go().usage(&["/sys/evtms-no", "cannot create"]);
    run(&["maps", "--out", "/proc/self/evtms/x"]).go().usage(&["/proc/self/evtms/x", "cannot create"]);
    run(&["run", "--layout", "B3", "--cycle", "wltc", "--out", "/"]).go().usage(&["--out /", "by name"]);
}

fn interrupted(sig: i32, code: i32, tag: &str, earlier: bool) {
    let d = scratch(tag);
    let out = d.join("o");
    if earlier {
        run(&["hydraulics", "--layout", "B3", "--out", &s(&out)]).go().ok();
    }
    let before = names(&out);
    let mut a = vec!["compare".to_string(), "--out".into(), s(&out)];
    if earlier {
        a.push("--force".into());
    }
    let child = run(&a).spawn();
    // wait until it has begun writing (its temporary folder exists), then signal
    let start = Instant::now();
    let tmp = d.join(format!(".o.evtms-tmp-{}", child.id()));
    while !tmp.exists() && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(tmp.exists(), "compare began its output set");
    unsafe { libc::kill(child.id() as i32, sig) };
    let r = wait_bounded(child, 60, "compare", start);
    assert_eq!(r.code, Some(code), "exit code, not death by signal: {}", r.stderr);
    assert!(r.stderr.contains("interrupted"), "{}", r.stderr);
    if earlier {
        only(&d, &["o"]);
        assert_eq!(names(&out), before, "the earlier results are intact");
    } else {
        only(&d, &[]);
    }
}

#[test]
fn sigint_before_the_writes_leaves_nothing() {
    interrupted(libc::SIGINT, 130, "out-sigint", false);
}

#[test]
fn sigint_while_the_time_series_streams_leaves_nothing_partial() {
    let d = scratch("out-sigint-csv");
    let out = d.join("o");
    let child = run(&["run", "--layout", "B3", "--cycle", "wltc", "--sample-hz", "50", "--out", &s(&out)]).spawn();
    let start = Instant::now();
    let partial = d.join(format!(".o.evtms-tmp-{}", child.id())).join("timeseries.csv.partial");
    while std::fs::metadata(&partial).map_or(true, |m| m.len() < 100_000) && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(1));
    }
    assert!(partial.exists(), "the run was writing its time series");
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let r = wait_bounded(child, 60, "run", start);
    assert_eq!(r.code, Some(130), "{}", r.stderr);
    assert!(r.stderr.contains("interrupted (SIGINT)") && r.stderr.contains("removed"), "{}", r.stderr);
    only(&d, &[]);
}

#[test]
fn sigterm_during_writes_keeps_the_earlier_results() {
    interrupted(libc::SIGTERM, 143, "out-sigterm", true);
}

#[test]
fn layouts_show_writes_its_diagram_whole() {
    let d = scratch("out-svg");
    let svg = d.join("b3.svg");
    run(&["layouts", "show", "B3", "--svg", &s(&svg)]).go().ok();
    only(&d, &["b3.svg"]);
    run(&["layouts", "show", "nosuch", "--svg", &s(&d.join("x.svg"))]).go().usage(&["nosuch"]);
    only(&d, &["b3.svg"]);
}

#[test]
fn a_full_disk_is_an_error_naming_the_final_path_and_leaves_nothing() {
    // a file-size limit makes every write past it fail, as a full disk does
    let d = scratch("out-full");
    let out = d.join("o");
    let r = run(&["run", "--layout", "B3", "--cycle", "wltc", "--sample-hz", "10", "--out", &s(&out)])
        .file_limit(200)
        .timeout(60)
        .go();
    r.fails(1, &[&s(&out.join("timeseries.csv")), "File too large"]);
    assert!(!r.stderr.contains("evtms-tmp"), "the final path, not the temporary one: {}", r.stderr);
    only(&d, &[]);
    // an earlier set survives a replacement that fails
    run(&["hydraulics", "--layout", "B3", "--out", &s(&out)]).go().ok();
    let before = names(&out);
    let r = run(&["drive", "--cycle", "wltc", "--out", &s(&out), "--force"]).file_limit(200).timeout(60).go();
    r.fails(1, &["File too large"]);
    assert_eq!(names(&out), before);
    only(&d, &["o"]);
    // an FMU that does not fit
    let fmu = d.join("x.fmu");
    let r = run(&["fmu", "--layout", "B3", "-o", &s(&fmu)]).file_limit(200).timeout(60).go();
    r.fails(1, &[&s(&fmu), "File too large"]);
    only(&d, &["o"]);
}
