//! `evtms rt` with a peer: argument checks before anything runs, the bound address, keyed
//! links, refused input values, persistent step failures, a graceful stop on SIGINT/SIGTERM,
//! and the host check.

mod common;
use common::*;
use evtms_rt::auth::Key;
use evtms_rt::protocol::{Frame, MAX_DATAGRAM, Sender, encode_frame};
use std::io::{BufRead, BufReader, Read};
use std::net::{SocketAddr, UdpSocket};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const HEAT_INPUTS: &str = r#"inputs = ["motor_FL_heat_w", "motor_FR_heat_w", "motor_RL_heat_w", "motor_RR_heat_w",
  "inverter_FL_heat_w", "inverter_FR_heat_w", "inverter_RL_heat_w", "inverter_RR_heat_w", "speed_kmh"]
outputs = ["motor_body_max_c", "pump_power_w"]
"#;

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_evtms"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start evtms")
}

/// Reads the "link bound to ADDR" line from the child's stderr; returns the address and the
/// reader (for the rest of stderr).
fn bound(child: &mut Child) -> (SocketAddr, BufReader<std::process::ChildStderr>) {
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    let addr = line
        .split("link bound to ")
        .nth(1)
        .and_then(|r| r.split(',').next())
        .unwrap_or_else(|| panic!("no bound address in: {line}"));
    (addr.parse().unwrap(), err)
}

fn finish(mut child: Child, mut err: BufReader<std::process::ChildStderr>) -> (Option<i32>, serde_json::Value, String) {
    let mut out = String::new();
    child.stdout.take().unwrap().read_to_string(&mut out).unwrap();
    let mut rest = String::new();
    err.read_to_string(&mut rest).unwrap();
    let status = child.wait().unwrap();
    assert!(!rest.contains("panicked"), "{rest}");
    let v = serde_json::from_str(&out).unwrap_or(serde_json::Value::Null);
    (status.code(), v, rest)
}

/// `evtms rt --layout B3 --peer P --signals FILE --duration-s S --json --no-host-baseline`
/// and `extra`, with a socket of the test as the peer P; returns it, the child, the address
/// the child bound and its stderr.
fn rt_with_peer(
    signals: &str,
    duration_s: &str,
    extra: &[&str],
) -> (UdpSocket, Child, SocketAddr, BufReader<std::process::ChildStderr>) {
    let peer = UdpSocket::bind("127.0.0.1:0").unwrap();
    let p = peer.local_addr().unwrap().to_string();
    let mut args = vec!["rt", "--layout", "B3", "--peer", &p, "--signals", signals, "--duration-s", duration_s];
    args.extend(["--json", "--no-host-baseline"]);
    args.extend(extra);
    let mut child = spawn(&args);
    let (to, err) = bound(&mut child);
    (peer, child, to, err)
}

/// Sends `n` datagrams of `values` from `socket` to `to`, one a millisecond.
fn stream(socket: &UdpSocket, tx: &mut Sender, to: SocketAddr, n: usize, values: &[f64]) {
    let mut buf = [0u8; MAX_DATAGRAM];
    for k in 0..n {
        let len = tx.encode(k as f64 * 1e-3, 0, values, &mut buf).unwrap();
        // the run may have ended already (the failing-model case): a send may then fail
        let _ = socket.send_to(&buf[..len], to);
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn rt_link_arguments_are_checked_before_anything_runs() {
    let d = tmp_dir("rt-link-args");
    let empty = write(&d, "empty.toml", "");
    let heat = write(&d, "heat.toml", HEAT_INPUTS);
    let short_key = write(&d, "short.toml", &format!("{HEAT_INPUTS}[link]\nkey_file = \"short.key\"\n"));
    std::fs::write(d.join("short.key"), b"0123456789").unwrap();
    let no_key = write(&d, "nokey.toml", &format!("{HEAT_INPUTS}[link]\nkey_file = \"absent.key\"\n"));
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (vec!["rt", "--layout", "B3", "--cycle", "wltc", "--bind", "127.0.0.1:47000"], vec!["--bind", "--peer"]),
        (vec!["rt", "--layout", "B3", "--peer", "127.0.0.1:47000", "--signals", &empty], vec![&empty, "no inputs"]),
        (vec!["rt", "--layout", "B3", "--peer", "127.0.0.1:0", "--signals", &heat], vec!["--peer", "port 0"]),
        (
            vec!["rt", "--layout", "B3", "--bind", "[::1]:0", "--peer", "127.0.0.1:47000", "--signals", &heat],
            vec!["--bind", "IPv6", "IPv4"],
        ),
        (
            vec!["rt", "--layout", "B3", "--bind", "127.0.0.1:0", "--peer", "[::1]:47000", "--signals", &heat],
            vec!["--bind", "IPv4", "IPv6"],
        ),
        (
            vec!["rt", "--layout", "B3", "--peer", "127.0.0.1:47000", "--signals", &short_key],
            vec![&short_key, ":5", "key_file", "at least 16 bytes"],
        ),
        (
            vec!["rt", "--layout", "B3", "--peer", "127.0.0.1:47000", "--signals", &no_key],
            vec![&no_key, "key_file", "absent.key"],
        ),
        // the default bind is loopback: it cannot reach a peer on another host
        (vec!["rt", "--layout", "B3", "--peer", "192.0.2.7:47000", "--signals", &heat], vec!["--bind", "loopback"]),
        (vec!["rt", "--check-host", "--check-host-s", "-1"], vec!["--check-host-s"]),
        (vec!["rt", "--check-host", "--check-host-s", "1e9"], vec!["--check-host-s"]),
    ];
    for (args, needles) in cases {
        let t = Instant::now();
        assert_usage_error(&evtms(&args), &needles);
        assert!(t.elapsed() < Duration::from_secs(5), "{args:?} ran instead of failing");
    }
}

#[test]
fn the_bound_address_is_printed_and_in_the_json() {
    let d = tmp_dir("rt-link-bound");
    let heat = write(&d, "heat.toml", HEAT_INPUTS);
    let (peer, child, addr, err) = rt_with_peer(&heat, "0.2", &[]);
    assert!(addr.ip().is_loopback() && addr.port() != 0, "{addr}");
    let (code, v, rest) = finish(child, err);
    assert_eq!(code, Some(0), "{rest}");
    assert_eq!(v["link"]["bound"], addr.to_string());
    assert_eq!(v["link"]["peer"], peer.local_addr().unwrap().to_string());
    assert_eq!(v["link"]["authenticated"], false);
    assert!(v["host_baseline"].is_null());
    // loopback without a key: no warning
    assert!(!rest.contains("warning"), "{rest}");
}

#[test]
fn binding_beyond_loopback_without_a_key_warns_of_the_risk() {
    let d = tmp_dir("rt-link-exposed");
    let heat = write(&d, "heat.toml", HEAT_INPUTS);
    let out = evtms(&[
        "rt",
        "--layout",
        "B3",
        "--bind",
        "0.0.0.0:0",
        "--peer",
        "127.0.0.1:9",
        "--signals",
        &heat,
        "--duration-s",
        "0.05",
        "--pace",
        "fast",
        "--no-host-baseline",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    let w = err.lines().find(|l| l.contains("warning")).unwrap_or_else(|| panic!("no warning in: {err}"));
    for k in ["0.0.0.0", "no key", "inject", "key_file"] {
        assert!(w.contains(k), "`{k}` not in: {w}");
    }
}

#[test]
fn a_keyed_link_takes_the_peer_and_drops_a_spoofer() {
    let d = tmp_dir("rt-link-keyed");
    let key_bytes = b"a pre-shared key of the two labs";
    std::fs::write(d.join("link.key"), key_bytes).unwrap();
    let sig = write(&d, "keyed.toml", &format!("{HEAT_INPUTS}[link]\npeer_id = 2\nkey_file = \"link.key\"\n"));
    let (peer, child, to, err) = rt_with_peer(&sig, "1.5", &[]);
    let key = Key::new(key_bytes).unwrap();
    let mut tx = Sender::with_session(2, 10, Some(key));
    let heat = [800.0, 800.0, 800.0, 800.0, 200.0, 200.0, 200.0, 200.0, 50.0];
    stream(&peer, &mut tx, to, 100, &heat);
    // a spoofer on the peer's address without the key: untagged, then with a guessed key
    let guess = Key::new(b"guessed key, sixteen bytes or so").unwrap();
    let mut buf = [0u8; MAX_DATAGRAM];
    for (i, k) in [None, Some(&guess)].into_iter().enumerate() {
        for seq in 0..10u64 {
            let f = Frame { sender: 2, session: 10, seq: 100 + seq + 10 * i as u64, time: 0.1, flags: 0 };
            let n = encode_frame(&f, &[1e6; 9], k, &mut buf).unwrap();
            peer.send_to(&buf[..n], to).unwrap();
        }
    }
    stream(&peer, &mut tx, to, 100, &heat);
    let (code, v, rest) = finish(child, err);
    assert_eq!(code, Some(0), "{rest}");
    let l = &v["link"];
    assert_eq!(l["authenticated"], true);
    assert_eq!(l["rx"]["auth_failed"], 20, "{l}");
    assert_eq!(l["rx"]["accepted"], 200, "{l}");
    assert!(v["motor_body_max_c"].as_f64().unwrap() < 100.0, "the spoofed 1 MW never reached the model");
}

#[test]
fn a_peer_sending_nan_or_out_of_range_values_is_counted_and_the_model_runs_on() {
    let d = tmp_dir("rt-link-values");
    let heat = write(&d, "heat.toml", &format!("{HEAT_INPUTS}[link]\npeer_id = 2\n"));
    // NaN and infinite heat and speed: refused and counted, the model runs on
    let (peer, child, to, err) = rt_with_peer(&heat, "1", &[]);
    let mut tx = Sender::with_session(2, 1, None);
    let mut v = [f64::NAN; 9];
    v[8] = f64::INFINITY;
    stream(&peer, &mut tx, to, 50, &v);
    let (code, rep, rest) = finish(child, err);
    assert_eq!(code, Some(0), "{rest}");
    let accepted = rep["link"]["rx"]["accepted"].as_u64().unwrap();
    assert!(accepted > 0);
    assert_eq!(rep["link"]["rejected_values"].as_u64().unwrap(), 9 * accepted);
    assert_eq!(rep["failed_steps"], 0);
    // heat of 1e308 W, finite but outside the schema's range: refused and counted like NaN
    // (the common policy), the model runs on; the rows carry the failed-steps flag (all 0)
    let out = d.join("huge");
    let (peer, child, to, err) = rt_with_peer(&heat, "2", &["--out", out.to_str().unwrap()]);
    let mut tx = Sender::with_session(2, 2, None);
    stream(&peer, &mut tx, to, 300, &[1e308; 9]);
    let (code, rep, rest) = finish(child, err);
    assert_eq!(code, Some(0), "{rest}");
    let accepted = rep["link"]["rx"]["accepted"].as_u64().unwrap();
    assert!(accepted > 0);
    assert_eq!(rep["link"]["rejected_values"].as_u64().unwrap(), 9 * accepted);
    assert_eq!(rep["failed_steps"], 0);
    assert!(rep["motor_body_max_c"].as_f64().unwrap() < 100.0, "the 1e308 W never reached the model");
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|c| *c == "failed_steps").expect("failed_steps column");
    let flagged: f64 = csv.lines().skip(1).map(|l| l.split(',').nth(col).unwrap().parse::<f64>().unwrap()).sum();
    assert_eq!(flagged, 0.0);
}

#[cfg(unix)]
#[test]
fn sigint_and_sigterm_stop_the_loop_and_keep_what_was_measured() {
    for (sig, code) in [(libc::SIGINT, 130), (libc::SIGTERM, 143)] {
        let d = tmp_dir(&format!("rt-stop-{sig}"));
        let out = d.join("out");
        let child = spawn(&[
            "rt",
            "--layout",
            "B3",
            "--cycle",
            "wltc",
            "--duration-s",
            "60",
            "--out",
            out.to_str().unwrap(),
            "--json",
            "--no-host-baseline",
        ]);
        // the loop writes its samples only at the end: wait for the run to be under way
        std::thread::sleep(Duration::from_millis(2500));
        // SAFETY: a signal to the child we started.
        assert_eq!(unsafe { libc::kill(child.id() as i32, sig) }, 0);
        let t = Instant::now();
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(t.elapsed() < Duration::from_secs(5), "stopped promptly");
        assert_eq!(o.status.code(), Some(code), "{err}");
        assert!(err.contains("stopped by signal"), "{err}");
        let rep: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(rep["stopped_by_signal"], true);
        assert_eq!(rep["signal"], sig);
        let simulated = rep["simulated_s"].as_f64().unwrap();
        assert!(simulated > 0.5 && simulated < 60.0, "{simulated}");
        let file: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
        assert_eq!(file["stopped_by_signal"], true);
        let rows = std::fs::read_to_string(out.join("timeseries.csv")).unwrap().lines().count() - 1;
        // 1 Hz samples from t = 1 s, and the state at the stop
        assert!((rows as f64 - simulated).abs() <= 1.0 + 1e-9, "{rows} rows for {simulated} s");
        let partial: Vec<_> = std::fs::read_dir(&out)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().contains("partial"))
            .collect();
        assert!(partial.is_empty(), "{partial:?}");
    }
}

#[test]
fn check_host_reports_kernel_cores_governor_steal_and_wakeup_latency() {
    let out = evtms(&["rt", "--check-host", "--check-host-s", "0.3", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in ["kernel", "isolated_cpus", "nohz_full", "governors", "wakeup", "verdict"] {
        assert!(v.get(k).is_some(), "{k} in {v}");
    }
    let w = &v["wakeup"];
    let samples = w["samples"].as_u64().unwrap();
    assert!((100..=300).contains(&samples), "{samples} wake-ups of a 1 ms loop in 0.3 s");
    let (p50, p99, max) = (w["p50_us"].as_f64().unwrap(), w["p99_us"].as_f64().unwrap(), w["max_us"].as_f64().unwrap());
    assert!(0.0 <= p50 && p50 <= p99 && p99 <= max, "{w}");
    assert!(v["kernel"]["preemption"].is_string());
    let text = evtms(&["rt", "--check-host", "--check-host-s", "0.3"]);
    let t = String::from_utf8_lossy(&text.stdout);
    for k in ["preemption", "isolated cores", "governor", "steal time", "wake-up latency", "p99"] {
        assert!(t.contains(k), "`{k}` not in: {t}");
    }
}

#[test]
fn rt_json_has_a_host_baseline_beside_the_step_timing() {
    let out = evtms(&["rt", "--layout", "A1", "--cycle", "wltc", "--duration-s", "1", "--pace", "fast", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let b = &v["host_baseline"];
    assert!(b["wakeup"]["samples"].as_u64().unwrap() > 500, "{b}");
    assert!(b["preemption"].is_string());
    assert!(v["timing"]["compute_p99_us"].as_f64().is_some());
    assert_eq!(v["stopped_by_signal"], false);
}

#[test]
fn any_layouts_heat_inputs_are_signals_and_listed_from_the_schema() {
    // the battery example's cold plate takes its heat over the link like a motor does
    let layout = concat!(env!("CARGO_MANIFEST_DIR"), "/../../resources/examples/battery-cold-plate/layout.toml");
    let listed = evtms(&["rt", "--layout", layout, "--list-signals", "--json"]);
    assert_eq!(listed.status.code(), Some(0), "{}", String::from_utf8_lossy(&listed.stderr));
    let v: serde_json::Value = serde_json::from_slice(&listed.stdout).unwrap();
    let input = v["inputs"].as_array().unwrap().iter().find(|i| i["name"] == "battery_heat_w").expect("listed");
    assert_eq!(
        (input["unit"].as_str(), input["min"].as_f64(), input["max"].as_f64()),
        (Some("W"), Some(0.0), Some(1e6))
    );
    let out = v["outputs"].as_array().unwrap().iter().find(|o| o["name"] == "battery_body_c").expect("listed");
    assert_eq!(out["unit"], "degC");

    let d = tmp_dir("rt-link-battery");
    let sig = write(
        &d,
        "battery.toml",
        "inputs = [\"battery_heat_w\", \"speed_kmh\"]\noutputs = [\"battery_body_c\"]\n[link]\npeer_id = 2\n",
    );
    let peer = UdpSocket::bind("127.0.0.1:0").unwrap();
    let p = peer.local_addr().unwrap().to_string();
    let out_dir = d.join("out");
    let o = out_dir.display().to_string();
    let mut child = spawn(&[
        "rt",
        "--layout",
        layout,
        "--peer",
        &p,
        "--signals",
        &sig,
        "--duration-s",
        "1",
        "--json",
        "--no-host-baseline",
        "--out",
        &o,
    ]);
    let (to, err) = bound(&mut child);
    let mut tx = Sender::with_session(2, 1, None);
    stream(&peer, &mut tx, to, 900, &[5000.0, 0.0]);
    let (code, v, rest) = finish(child, err);
    assert_eq!(code, Some(0), "{rest}");
    assert!(v["link"]["rx"]["accepted"].as_u64().unwrap() > 100, "{}", v["link"]);
    assert_eq!(v["rejected_inputs"], 0);
    // the 5 kW reached the plate: its body (a pack of large heat capacity) warms above the 45 °C start
    let csv = std::fs::read_to_string(out_dir.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let col = lines.next().unwrap().split(',').position(|c| c == "battery_body_c").unwrap();
    let last: f64 = lines.last().unwrap().split(',').nth(col).unwrap().parse().unwrap();
    assert!(last > 45.005, "battery body {last} °C");
}
