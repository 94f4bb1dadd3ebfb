//! `evtms rt` and `evtms sil`: real-time runs, the split two-process model, bad input.

mod common;
use common::*;

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

#[test]
fn split_model_matches_the_monolithic_one_at_zero_latency() {
    let v = json(&evtms(&["sil", "--layout", "B3", "--cycle", "artemis-urban", "--duration-s", "40", "--json"]));
    let d = v["temp_diff_max_k"].as_f64().unwrap();
    assert!(d < 0.1, "largest temperature difference {d} K");
    assert_eq!(v["shim"]["dropped"], 0);
    for role in ["drive", "tms"] {
        assert_eq!(v[role]["link"]["rx"]["lost"], 0, "{role}");
        assert_eq!(v[role]["link"]["timeouts"], 0, "{role}");
    }
    assert!(v["pump_energy_diff_pct"].as_f64().unwrap().abs() < 0.1);
}

#[test]
fn split_model_with_latency_and_loss_completes_and_counts() {
    let v = json(&evtms(&[
        "sil",
        "--layout",
        "A1",
        "--cycle",
        "artemis-urban",
        "--duration-s",
        "30",
        "--latency-ms",
        "20",
        "--loss-pct",
        "5",
        "--json",
    ]));
    let sent = v["shim"]["from_drive"].as_u64().unwrap() + v["shim"]["from_tms"].as_u64().unwrap();
    let dropped = v["shim"]["dropped"].as_u64().unwrap();
    // about 5 % of what passed the shim
    assert!((dropped as f64) > 0.03 * sent as f64 && (dropped as f64) < 0.07 * sent as f64, "{dropped} of {sent}");
    for role in ["drive", "tms"] {
        assert!(v[role]["link"]["rx"]["lost"].as_u64().unwrap() > 0, "{role}");
    }
    assert!(v["temp_diff_max_k"].as_f64().unwrap().is_finite());
}

#[test]
fn rt_fast_reports_step_timing() {
    let v = json(&evtms(&["rt", "--layout", "B3", "--cycle", "wltc", "--duration-s", "5", "--pace", "fast", "--json"]));
    assert_eq!(v["steps"], 5000);
    assert_eq!(v["failed_steps"], 0);
    let t = &v["timing"];
    let (p50, p99, max) = (
        t["compute_p50_us"].as_f64().unwrap(),
        t["compute_p99_us"].as_f64().unwrap(),
        t["compute_max_us"].as_f64().unwrap(),
    );
    assert!(0.0 < p50 && p50 <= p99 && p99 <= max);
}

#[test]
fn bad_rt_and_sil_input_is_a_usage_error() {
    let d = tmp_dir("xil-bad");
    let unknown = write(&d, "unknown.toml", "inputs = [\"motor_FL_heat_w\", \"warp_drive\"]\n");
    let syntax = write(&d, "syntax.toml", "inputs = [\"ambient_c\"\n");
    let mixed = write(&d, "mixed.toml", "inputs = [\"motor_FL_heat_w\", \"torque_FL_nm\"]\n");
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (vec!["rt", "--layout", "B3", "--cycle", "wltc", "--step-ms", "0"], vec!["--step-ms"]),
        (vec!["rt", "--layout", "B3", "--cycle", "wltc", "--duration-s", "-1"], vec!["--duration-s"]),
        (vec!["rt", "--layout", "B3"], vec!["--cycle", "--peer"]),
        (vec!["rt", "--layout", "B3", "--peer", "127.0.0.1:9"], vec!["--signals"]),
        (vec!["rt", "--layout", "B3", "--peer", "127.0.0.1:9", "--signals", &unknown], vec![&unknown, "warp_drive"]),
        (vec!["rt", "--layout", "B3", "--peer", "127.0.0.1:9", "--signals", &syntax], vec![&syntax]),
        (vec!["rt", "--layout", "B3", "--peer", "127.0.0.1:9", "--signals", &mixed], vec![&mixed, "bench"]),
        (vec!["sil", "--layout", "B3", "--cycle", "wltc", "--latency-ms", "2.5"], vec!["--latency-ms", "multiple"]),
        (vec!["sil", "--layout", "B3", "--cycle", "wltc", "--loss-pct", "80"], vec!["--loss-pct"]),
        (vec!["sil", "--layout", "B3", "--cycle", "wltc", "--duration-s", "99999"], vec!["--duration-s"]),
    ];
    for (args, needles) in cases {
        assert_usage_error(&evtms(&args), &needles);
    }
}
