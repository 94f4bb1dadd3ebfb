//! `evtms sweep`: the table equals `evtms run --json` run by run, a killed sweep resumes to
//! the uninterrupted table, shards merge to the unsharded table byte for byte, another plan
//! is refused in the same folder, plan problems exit with code 2 naming the line, plots.

mod common;
use common::{assert_usage_error, evtms, tmp_dir, write};
use std::path::Path;
use std::process::Command;

/// A 300 s cycle: enough to load the pumps and heat the motors, quick to run.
fn cycle_csv(dir: &Path) -> String {
    let mut s = String::from("time_s,speed_kmh\n");
    for t in 0..=300 {
        let v = if t < 10 { 0.0 } else { 90.0 * (std::f64::consts::PI * (t - 10) as f64 / 145.0).sin().abs() };
        s += &format!("{t},{v}\n");
    }
    write(dir, "short.csv", &s)
}

/// A grid of `n_power × 3` runs over pump power and ambient.
fn plan(dir: &Path, powers: &str) -> String {
    cycle_csv(dir);
    write(
        dir,
        "plan.toml",
        &format!(
            "[base]\nlayout = \"B3\"\ncycle = \"short.csv\"\n[base.conditions]\nfan = 0.5\n\
             [[vary]]\nkey = \"components.pump.ecp65.max_power_w\"\nvalues = [{powers}]\n\
             [[vary]]\nkey = \"conditions.ambient_c\"\nvalues = [25, 35, 45]\n"
        ),
    )
}

fn ok(out: &std::process::Output) -> String {
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn each_row_equals_evtms_run_json() {
    let d = tmp_dir("sweep-json");
    let plan = plan(&d, "50, 65");
    let out = d.join("out");
    ok(&evtms(&["sweep", &plan, "--out", out.to_str().unwrap(), "--jobs", "2"]));
    let mut r = csv_rows(&out.join("results.csv"));
    let header = r.remove(0);
    assert_eq!(r.len(), 6);
    // the library file `evtms run` reads: the built-in one with the pump's power changed
    let lib = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../resources/components.toml")).unwrap();
    for row in &r {
        let get = |k: &str| &row[header.iter().position(|h| h == k).unwrap()];
        assert_eq!(get("status"), "ok", "{row:?}");
        let power = get("components.pump.ecp65.max_power_w");
        let comp = write(
            &d,
            &format!("lib{power}.toml"),
            &lib.replace("max_power_w = 65.0", &format!("max_power_w = {power}")),
        );
        let cycle = d.join("short.csv");
        let json = ok(&evtms(&[
            "run",
            "--layout",
            "B3",
            "--cycle",
            cycle.to_str().unwrap(),
            "--components",
            &comp,
            "--fan",
            "0.5",
            "--ambient-c",
            get("conditions.ambient_c"),
            "--json",
        ]));
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        let mut flat = Vec::new();
        flatten("", &v, &mut flat);
        let mut compared = 0;
        for (k, x) in flat {
            if k == "wall_time_s" || k == "realtime_factor" {
                assert!(!header.contains(&k), "timing figures are not in the table");
                continue;
            }
            let cell = get(&k);
            match x {
                serde_json::Value::Number(n) => {
                    // both texts through the same parser (serde_json's is not exact to the last
                    // bit, but the same text gives the same bits)
                    let a = n.as_f64().unwrap();
                    let b: f64 = serde_json::from_str(cell).unwrap_or_else(|_| panic!("{k} = `{cell}`"));
                    assert_eq!(a.to_bits(), b.to_bits(), "{k}: run --json {a}, sweep {b}");
                }
                serde_json::Value::Null => assert_eq!(cell, "", "{k}"),
                serde_json::Value::Bool(b) => assert_eq!(cell, &b.to_string(), "{k}"),
                serde_json::Value::String(s) => assert_eq!(cell, &s, "{k}"),
                _ => unreachable!(),
            }
            compared += 1;
        }
        assert!(compared > 30, "only {compared} figures");
    }
}

fn flatten(prefix: &str, v: &serde_json::Value, out: &mut Vec<(String, serde_json::Value)>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                flatten(&if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") }, x, out)
            }
        }
        other => out.push((prefix.to_string(), other.clone())),
    }
}

fn csv_rows(p: &Path) -> Vec<Vec<String>> {
    let mut r = csv::ReaderBuilder::new().has_headers(false).from_path(p).unwrap();
    r.records().map(|x| x.unwrap().iter().map(str::to_string).collect()).collect()
}

#[test]
fn a_killed_sweep_resumes_to_the_uninterrupted_table() {
    let d = tmp_dir("sweep-kill");
    // 30 runs, one thread: long enough to be killed midway
    let plan = plan(&d, "30, 35, 40, 45, 50, 55, 60, 65, 70, 75");
    let whole = d.join("whole");
    ok(&evtms(&["sweep", &plan, "--out", whole.to_str().unwrap(), "--jobs", "2"]));
    let cut = d.join("cut");
    let mut child = Command::new(env!("CARGO_BIN_EXE_evtms"))
        .args(["sweep", &plan, "--out", cut.to_str().unwrap(), "--jobs", "1"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let journal = cut.join("results.csv");
    let t0 = std::time::Instant::now();
    loop {
        let rows = std::fs::read_to_string(&journal).map(|s| s.lines().count()).unwrap_or(0);
        if rows >= 4 || t0.elapsed().as_secs() > 60 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let before = std::fs::read_to_string(&journal).unwrap();
    let done = before.lines().count() - 1;
    assert!(done < 30, "killed after the end: make the runs longer");
    assert!(!cut.join("results.parquet").exists());
    // a torn last row, as a kill during a write leaves it
    let mut torn = before.clone();
    torn.push_str("29,75,45,B3,short,45,tr");
    std::fs::write(&journal, torn).unwrap();
    let msg = ok(&evtms(&["sweep", &plan, "--out", cut.to_str().unwrap(), "--jobs", "2"]));
    assert!(msg.contains(&format!("{done} done before")), "{msg}");
    assert_eq!(read(&cut.join("results.csv")), read(&whole.join("results.csv")));
    assert_eq!(read(&cut.join("results.parquet")), read(&whole.join("results.parquet")));
    // once complete, the same command again runs nothing and changes nothing
    let msg = ok(&evtms(&["sweep", &plan, "--out", cut.to_str().unwrap()]));
    assert!(msg.contains("30 done before, 0 now"), "{msg}");
    assert_eq!(read(&cut.join("results.parquet")), read(&whole.join("results.parquet")));
}

#[test]
fn shards_merge_to_the_unsharded_table_and_other_plans_are_refused() {
    let d = tmp_dir("sweep-shard");
    let plan = plan(&d, "40, 65");
    let whole = d.join("whole");
    ok(&evtms(&["sweep", &plan, "--out", whole.to_str().unwrap()]));
    let mut shards = Vec::new();
    for i in 1..=4 {
        let s = d.join(format!("shard-{i}"));
        ok(&evtms(&["sweep", &plan, "--out", s.to_str().unwrap(), "--shard", &format!("{i}/4"), "--jobs", "1"]));
        shards.push(s.display().to_string());
    }
    let merged = d.join("merged");
    let mut args = vec!["sweep", "merge"];
    args.extend(shards.iter().map(String::as_str));
    args.extend(["--out", merged.to_str().unwrap()]);
    ok(&evtms(&args));
    assert_eq!(read(&merged.join("results.csv")), read(&whole.join("results.csv")));
    assert_eq!(read(&merged.join("results.parquet")), read(&whole.join("results.parquet")));
    // a missing shard, another plan in the same folder
    let out = evtms(&["sweep", "merge", &shards[0], &shards[1], "--out", d.join("m2").to_str().unwrap()]);
    assert_usage_error(&out, &["missing shards: 3/4, 4/4"]);
    let other = plan_text_changed(&d);
    let out = evtms(&["sweep", &other, "--out", whole.to_str().unwrap()]);
    assert_usage_error(&out, &["another plan"]);
    let out = evtms(&["sweep", &plan, "--out", shards[0].as_str(), "--shard", "2/4"]);
    assert_usage_error(&out, &["holds shard 1/4"]);
}

fn plan_text_changed(d: &Path) -> String {
    let text = std::fs::read_to_string(d.join("plan.toml")).unwrap().replace("[25, 35, 45]", "[25, 35]");
    write(d, "other.toml", &text)
}

#[test]
fn plan_problems_exit_2_naming_the_line_before_anything_runs() {
    let d = tmp_dir("sweep-bad");
    cycle_csv(&d);
    let p = write(
        &d,
        "bad.toml",
        "[base]\nlayout = \"B3\"\ncycle = \"short.csv\"\n\n[[vary]]\nkey = \"components.pump.ecp65.max_power_w\"\nvalues = [50, -3]\n",
    );
    let out_dir = d.join("o");
    let out = evtms(&["sweep", &p, "--out", out_dir.to_str().unwrap()]);
    assert_usage_error(&out, &["bad.toml:", "max_power_w", "-3", "must be > 0"]);
    assert!(!out_dir.exists(), "nothing written for a refused plan");
    let out = evtms(&["sweep", &p, "--out", out_dir.to_str().unwrap(), "--shard", "5/4"]);
    assert_usage_error(&out, &["--shard 5/4"]);
}

#[test]
fn dry_run_slurm_scripts_and_plots() {
    let d = tmp_dir("sweep-misc");
    let plan = plan(&d, "40, 65");
    let msg = ok(&evtms(&["sweep", &plan, "--dry-run"]));
    assert!(msg.contains("6 runs") && msg.contains(" s on "), "{msg}");
    let s = d.join("slurm");
    let msg =
        ok(&evtms(&["sweep", "slurm", &plan, "--out", s.to_str().unwrap(), "--tasks", "3", "--time", "00:10:00"]));
    assert!(msg.contains("submit.sh"), "{msg}");
    let array = std::fs::read_to_string(s.join("sweep.sbatch")).unwrap();
    assert!(array.contains("#SBATCH --array=1-3") && array.contains("--shard \"$SLURM_ARRAY_TASK_ID\"/3"), "{array}");
    assert!(array.contains("#SBATCH --time=00:10:00"));
    let submit = std::fs::read_to_string(s.join("submit.sh")).unwrap();
    assert!(submit.contains("--dependency=afterok:"), "{submit}");
    let out = d.join("out");
    let msg = ok(&evtms(&["sweep", &plan, "--out", out.to_str().unwrap(), "--plot"]));
    assert!(msg.contains("pareto.png"), "{msg}");
    for f in [
        "pareto.png",
        "pareto.svg",
        "response_components_pump_ecp65_max_power_w.png",
        "response_conditions_ambient_c.svg",
    ] {
        assert!(out.join(f).metadata().map(|m| m.len() > 1000).unwrap_or(false), "{f}");
    }
    // one response curve per varied key, none for the figures
    let responses = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with("response_"));
    assert_eq!(responses.count(), 4);
    let bad = evtms(&["sweep", "plot", out.to_str().unwrap(), "--x", "nothing_w"]);
    assert_usage_error(&bad, &["no column `nothing_w`"]);
}

#[test]
fn rank_gives_the_recommendation_its_confidence_and_what_flips_it() {
    let d = tmp_dir("sweep-rank");
    cycle_csv(&d);
    let plan = write(
        &d,
        "unc.toml",
        "mode = \"sample\"\nsamples = 12\nseed = 5\n[base]\nlayout = \"B3\"\ncycle = \"short.csv\"\n\
         [[vary]]\nkey = \"layout\"\nvalues = [\"A1\", \"B3\"]\ncross = true\n\
         [[vary]]\nkey = \"components.pump.ecp65.efficiency.fixed_loss_w\"\ndistribution = \"uniform\"\nlow = 0.3\nhigh = 6.0\n\
         [[vary]]\nkey = \"conditions.ambient_c\"\nrange = [40.0, 41.0]\n",
    );
    let out = d.join("out");
    ok(&evtms(&["sweep", &plan, "--out", out.to_str().unwrap()]));
    let msg = ok(&evtms(&["sweep", "rank", out.to_str().unwrap()]));
    assert!(msg.contains("over 12 samples"), "{msg}");
    let u: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("uncertainty.json")).unwrap()).unwrap();
    let opts = u["options"].as_array().unwrap();
    let p: f64 = opts.iter().map(|o| o["p_best"].as_f64().unwrap()).sum();
    assert!((p - 1.0).abs() < 1e-12, "every sample has one best option: {p}");
    for o in opts {
        let r: f64 = o["rank_p"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).sum();
        assert!((r - 1.0).abs() < 1e-12);
    }
    let conf = u["confidence"].as_f64().unwrap();
    assert!((0.5..=1.0).contains(&conf), "{conf}");
    // B3 runs four pumps, A1 two: a pump's fixed loss moves the answer, the 1 K of ambient hardly
    let f = &u["flipped_by"][0];
    assert_eq!(f["key"], "components.pump.ecp65.efficiency.fixed_loss_w", "{u}");
    let (lo, hi) = (f["p_win_low"].as_f64().unwrap(), f["p_win_high"].as_f64().unwrap());
    if u["recommendation"] == "A1" {
        assert!(hi >= lo, "A1 wins more often with lossier pumps: {lo} vs {hi}");
    } else {
        assert!(lo >= hi, "B3 wins more often with less lossy pumps: {lo} vs {hi}");
    }
    for f in ["rank_probability.png", "rank_probability.svg", "tornado.png", "tornado.svg"] {
        assert!(out.join(f).exists(), "{f}");
    }
}

#[test]
fn a_failing_run_is_a_row_with_its_error_and_time_series_are_kept_on_request() {
    let d = tmp_dir("sweep-fail");
    cycle_csv(&d);
    // each value fits the core alone; 60 tubes at 10.5 mm pitch exceed its height
    let plan = write(
        &d,
        "p.toml",
        "[base]\nlayout = \"B3\"\ncycle = \"short.csv\"\n\
         [[vary]]\nkey = \"components.radiator.core.tubes\"\nvalues = [58, 60]\n\
         [[vary]]\nkey = \"components.radiator.core.tube_pitch_mm\"\nvalues = [10.0, 10.5]\n",
    );
    let out = d.join("out");
    let msg = ok(&evtms(&["sweep", &plan, "--out", out.to_str().unwrap(), "--keep-timeseries"]));
    assert!(msg.contains("1 failed"), "{msg}");
    let rows = csv_rows(&out.join("results.csv"));
    let h = &rows[0];
    let (st, er) = (h.iter().position(|c| c == "status").unwrap(), h.iter().position(|c| c == "error").unwrap());
    let failed: Vec<&Vec<String>> = rows[1..].iter().filter(|r| r[st] == "failed").collect();
    assert_eq!(failed.len(), 1);
    assert_eq!(failed[0][0], "3", "the last combination fails");
    assert!(failed[0][er].contains("tubes"), "{}", failed[0][er]);
    assert!(rows[1..].iter().filter(|r| r[st] == "ok").all(|r| r[er].is_empty()));
    for id in 0..3 {
        let ts = std::fs::read_to_string(out.join(format!("timeseries/run_{id:06}.csv"))).unwrap();
        assert!(ts.starts_with("time_s,") && ts.lines().count() > 300, "run {id}");
    }
}
