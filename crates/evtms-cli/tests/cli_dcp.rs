//! `evtms dcp`: the slave description written whole, argument checks before anything runs,
//! the bound address, an answer on the control port, and a graceful stop with the summary.

mod common;
use common::*;
use std::io::{BufRead, BufReader, Read};
use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::time::Duration;

fn uuid_in(path: &std::path::Path) -> String {
    let x = std::fs::read_to_string(path).unwrap();
    let at = x.find("uuid=\"").unwrap() + 6;
    x[at..at + 36].to_string()
}

#[test]
fn describe_writes_the_same_uuid_for_the_same_slave() {
    let d = tmp_dir("dcp-describe");
    let (a, b, c) = (d.join("a.dcpx"), d.join("b.dcpx"), d.join("c.dcpx"));
    for (p, part) in [(&a, "tms"), (&b, "tms"), (&c, "full")] {
        let out = evtms(&["dcp", "describe", "--layout", "B3", "--part", part, "-o", p.to_str().unwrap()]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    assert_eq!(uuid_in(&a), uuid_in(&b));
    assert_ne!(uuid_in(&a), uuid_in(&c));
    let x = std::fs::read_to_string(&a).unwrap();
    assert!(x.starts_with("<?xml") && x.trim_end().ends_with("</dcpSlaveDescription>"));
    assert!(std::fs::read_dir(&d).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().contains("partial")));
}

#[test]
fn bad_arguments_are_one_line_and_exit_code_2() {
    let d = tmp_dir("dcp-args");
    let sig = write(&d, "s.toml", "inputs = [\"speed_kmh\"]\noutputs = [\"no_such_output\"]\n");
    let keyed = write(&d, "k.toml", "inputs = [\"speed_kmh\"]\n[link]\nkey_file = \"k.key\"\n");
    write(&d, "k.key", "0123456789abcdef0123456789abcdef");
    let busy = UdpSocket::bind("127.0.0.1:0").unwrap();
    let busy_addr = busy.local_addr().unwrap().to_string();
    for (args, needles) in [
        (vec!["dcp", "serve", "--layout", "B3", "--input-timeout-s", "0"], vec!["--input-timeout-s 0"]),
        (vec!["dcp", "serve", "--layout", "B3", "--step-ms", "0"], vec!["--step-ms"]),
        (vec!["dcp", "serve", "--layout", "B3", "--signals", &sig], vec!["s.toml", "no_such_output"]),
        (vec!["dcp", "serve", "--layout", "B3", "--signals", &keyed], vec!["k.toml", "no authentication"]),
        (vec!["dcp", "serve", "--layout", "B3", "--bind", &busy_addr], vec!["cannot bind", &busy_addr]),
        (vec!["dcp", "describe", "--layout", "nope", "-o", "x.dcpx"], vec!["nope"]),
    ] {
        assert_usage_error(&evtms(&args), &needles);
    }
}

#[test]
fn serve_prints_its_address_answers_and_stops_on_sigterm_with_its_summary() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_evtms"))
        .args(["dcp", "serve", "--layout", "B3", "--bind", "127.0.0.1:0", "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    let addr = line.split("bound to ").nth(1).and_then(|r| r.split_whitespace().next()).expect(&line).to_string();
    // INF_state in ALIVE: RSP_state_ack with state ALIVE
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s.send_to(&[0x80, 5, 0, 1], &addr).unwrap();
    let mut b = [0u8; 16];
    let (n, _) = s.recv_from(&mut b).unwrap();
    assert_eq!(&b[..n], &[0xB2, 5, 0, 0, 0x00]);
    s.send_to(&[0x99, 1, 2, 3], &addr).unwrap();
    std::thread::sleep(Duration::from_millis(200));
    // SAFETY: signalling our own child process.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let status = child.wait().unwrap();
    let mut out = String::new();
    child.stdout.take().unwrap().read_to_string(&mut out).unwrap();
    assert_eq!(status.code(), Some(143), "128 + SIGTERM");
    let j: serde_json::Value = serde_json::from_str(&out).expect(&out);
    assert_eq!(j["bound"], addr.as_str());
    assert_eq!(j["protocol"]["received"], 2);
    assert_eq!(j["protocol"]["malformed"], 1);
    assert_eq!(j["final_state"], "ALIVE");
}
