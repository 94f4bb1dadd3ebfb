//! `evtms rt --out` and `evtms sil --out`: the same output sets as the other commands (a
//! temporary folder renamed into place whole, a lock, a refusal of an earlier run's results
//! without `--force`), and a checked stdout.

use super::*;

const MARKER: &str = ".evtms-output.json";

fn rt(out: &Path, extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = [
        "rt",
        "--layout",
        "B3",
        "--cycle",
        "artemis-urban",
        "--duration-s",
        "2",
        "--pace",
        "fast",
        "--no-host-baseline",
        "--out",
        &s(out),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn sil(out: &Path, extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> =
        ["sil", "--layout", "B3", "--cycle", "artemis-urban", "--duration-s", "2", "--step-ms", "10", "--out", &s(out)]
            .iter()
            .map(|s| s.to_string())
            .collect();
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

/// The number of running `evtms sil-node` processes writing below `dir`.
fn nodes_of(dir: &Path) -> usize {
    let want = s(dir);
    std::fs::read_dir("/proc")
        .map(|r| {
            r.flatten()
                .filter(|e| {
                    let cmd = std::fs::read(e.path().join("cmdline")).unwrap_or_default();
                    let cmd = String::from_utf8_lossy(&cmd);
                    cmd.contains("sil-node") && cmd.contains(&want)
                })
                .count()
        })
        .unwrap_or(0)
}

/// Sends `sig` to `child` `after_ms` after `path` appears (within 30 s, or fails).
fn signal_when(path: &Path, after_ms: u64, child: &std::process::Child, sig: i32) {
    let start = Instant::now();
    while !path.exists() && start.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(path.exists(), "{} appeared: the run began writing", path.display());
    std::thread::sleep(Duration::from_millis(after_ms));
    // SAFETY: a signal to the child we started.
    unsafe { libc::kill(child.id() as i32, sig) };
}

#[test]
fn rt_out_is_an_output_set() {
    let d = scratch("rt-out");
    let out = d.join("o");
    run(&rt(&out, &[])).timeout(60).go().ok();
    only(&out, &[MARKER, "report.json", "timeseries.csv"]);
    let report = std::fs::read(out.join("report.json")).unwrap();
    // a second run into it: refused, the first intact
    run(&rt(&out, &[])).go().usage(&[&s(&out), "earlier run", "--force"]);
    assert_eq!(std::fs::read(out.join("report.json")).unwrap(), report);
    // another command's set is refused the same way, and rt refuses a folder of other files
    let foreign = d.join("mine");
    std::fs::create_dir(&foreign).unwrap();
    put(&foreign, "notes.txt", "precious");
    run(&rt(&foreign, &["--force"])).go().usage(&["not empty", "no evtms results"]);
    only(&foreign, &["notes.txt"]);
    // a live writer's lock keeps it out
    let lock = d.join(".o.evtms-lock");
    std::fs::write(&lock, format!("{}\n", std::process::id())).unwrap();
    run(&rt(&out, &["--force"])).go().usage(&["another evtms", "lock"]);
    std::fs::remove_file(&lock).unwrap();
    // --force replaces the whole set
    run(&rt(&out, &["--force"])).timeout(60).go().ok();
    only(&out, &[MARKER, "report.json", "timeseries.csv"]);
    let marker = std::fs::read_to_string(out.join(MARKER)).unwrap();
    assert!(marker.contains("\"rt\""), "{marker}");
    only(&d, &["mine", "o"]);
}

#[test]
fn rt_out_stopped_by_a_signal_puts_what_was_measured_in_place_whole() {
    let d = scratch("rt-out-sig");
    let out = d.join("o");
    let mut a = rt(&out, &[]);
    // paced, long: stopped by SIGTERM while it runs
    a[6] = "60".into();
    a[8] = "realtime".into();
    let child = run(&a).spawn();
    let start = Instant::now();
    signal_when(&d.join(format!(".o.evtms-tmp-{}", child.id())), 1500, &child, libc::SIGTERM);
    let r = wait_bounded(child, 30, "rt", start);
    assert_eq!(r.code, Some(143), "{}", r.stderr);
    assert!(r.stderr.contains("stopped by signal") && r.stderr.contains(&s(&out)), "{}", r.stderr);
    assert!(!r.stderr.contains("evtms-tmp"), "the final folder is named: {}", r.stderr);
    only(&out, &[MARKER, "report.json", "timeseries.csv"]);
    only(&d, &["o"]);
}

#[test]
fn sil_out_is_an_output_set() {
    let d = scratch("sil-out");
    let out = d.join("o");
    run(&sil(&out, &[])).timeout(120).go().ok();
    let first = names(&out);
    assert!(first.contains(&MARKER.to_string()) && first.contains(&"comparison.json".to_string()), "{first:?}");
    let cmp = std::fs::read(out.join("comparison.json")).unwrap();
    run(&sil(&out, &[])).go().usage(&[&s(&out), "earlier run", "--force"]);
    assert_eq!(std::fs::read(out.join("comparison.json")).unwrap(), cmp);
    assert_eq!(names(&out), first);
    // an rt set there is replaced whole by --force: no report.json of rt's beside it
    run(&rt(&out, &["--force"])).timeout(60).go().ok();
    run(&sil(&out, &["--force"])).timeout(120).go().ok();
    assert_eq!(names(&out), first);
    only(&d, &["o"]);
    // a bad argument: no folder, no temporaries
    let o2 = d.join("o2");
    run(&sil(&o2, &["--loss-pct", "90"])).go().usage(&["--loss-pct 90"]);
    only(&d, &["o"]);
}

fn full() -> Stdio {
    Stdio::from(std::fs::OpenOptions::new().write(true).open("/dev/full").expect("/dev/full"))
}

#[test]
fn rt_and_sil_name_a_full_stdout_and_keep_their_results() {
    let d = scratch("xil-stdout");
    let quick = [
        "rt",
        "--layout",
        "B3",
        "--cycle",
        "artemis-urban",
        "--duration-s",
        "1",
        "--pace",
        "fast",
        "--no-host-baseline",
    ];
    run(&quick).stdout(full()).timeout(60).go().fails(1, &["stdout", "No space left on device"]);
    let mut json = quick.to_vec();
    json.push("--json");
    run(&json).stdout(full()).timeout(60).go().fails(1, &["stdout", "No space left on device"]);
    run(&["rt", "--check-host", "--check-host-s", "0.2"]).stdout(full()).timeout(30).go().fails(1, &["stdout"]);
    let out = d.join("o");
    run(&rt(&out, &[])).stdout(full()).timeout(60).go().fails(1, &["stdout"]);
    only(&out, &[MARKER, "report.json", "timeseries.csv"]);
    let out = d.join("s");
    run(&sil(&out, &[])).stdout(full()).timeout(120).go().fails(1, &["stdout"]);
    assert!(out.join("comparison.json").is_file());
}

#[test]
fn sil_out_interrupted_leaves_nothing_and_keeps_the_earlier_set() {
    let d = scratch("sil-out-sig");
    let out = d.join("o");
    run(&rt(&out, &[])).timeout(60).go().ok();
    let before = std::fs::read(out.join("report.json")).unwrap();
    let mut a = sil(&out, &["--force"]);
    a[6] = "60".into();
    let child = run(&a).spawn();
    let start = Instant::now();
    // signalled once both nodes have begun writing into the temporary folder
    signal_when(&d.join(format!(".o.evtms-tmp-{}", child.id())).join("tms"), 100, &child, libc::SIGINT);
    let r = wait_bounded(child, 10, "sil", start);
    assert_eq!(r.code, Some(130), "{}", r.stderr);
    assert!(r.stderr.contains("interrupted (SIGINT)") && r.stderr.contains("removed"), "{}", r.stderr);
    // the nodes are stopped with it: none is left running, nothing is written back
    let t = Instant::now();
    while nodes_of(&d) > 0 && t.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(nodes_of(&d), 0, "sil-node processes left running");
    only(&d, &["o"]);
    assert_eq!(std::fs::read(out.join("report.json")).unwrap(), before, "the earlier set is intact");
}
