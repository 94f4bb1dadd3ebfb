//! The real-time loop with a peer: inputs applied, bench torques turned into heat, the safe
//! state when the peer falls silent.

use evtms_core::tms::coupled::Source;
use evtms_io::layouts::load_layout;
use evtms_io::vehicle::VehicleConfig;
use evtms_rt::link::{Consume, Link};
use evtms_rt::pace::Pace;
use evtms_rt::protocol::{MAX_DATAGRAM, encode};
use evtms_rt::runner::{RtOptions, rt_driver, run_rt};
use evtms_rt::signals::{LinkConfig, Missing, SignalConfig, SignalMap, WHEELS};
use evtms_solve::MemorySink;
use evtms_study::run::Bench;
use evtms_study::run::{RunConditions, build_with};
use std::net::UdpSocket;
use std::time::Duration;

fn send(peer: &UdpSocket, to: std::net::SocketAddr, seq: u64, t: f64, values: &[f64]) {
    let mut b = vec![0u8; MAX_DATAGRAM];
    let n = encode(9, seq, t, 0, values, &mut b).unwrap();
    peer.send_to(&b[..n], to).unwrap();
}

fn setup(inputs: Vec<String>, timeout: f64) -> (evtms_core::tms::coupled::CoupledModel, Vec<f64>, Link, UdpSocket) {
    let layout = load_layout("B3", None).unwrap().layout;
    let (m, x) = build_with(&layout, None, Source::Held, 0.0, &RunConditions::default());
    let cols = evtms_core::system::Observed::output_names(&m);
    let available = evtms_core::schema::all_inputs(&m.tms, 45.0);
    let cfg = SignalConfig {
        link: LinkConfig { sender_id: 1, peer_id: 9, timeout, missing: Missing::Hold, send_every: 10, key: None },
        inputs,
        outputs: vec!["motor_FL_body_c".into()],
    };
    let map = SignalMap::resolve(&cfg, &available, &cols, false).unwrap();
    let peer = UdpSocket::bind("127.0.0.1:0").unwrap();
    let link = Link::new("127.0.0.1:0".parse().unwrap(), peer.local_addr().unwrap(), map, Consume::Latest).unwrap();
    (m, x, link, peer)
}

#[test]
fn bench_torque_and_speed_become_the_maps_heat() {
    let names: Vec<String> =
        WHEELS.iter().flat_map(|w| [format!("torque_{w}_nm"), format!("motor_speed_{w}_rpm")]).collect();
    let (m, x, mut link, peer) = setup(names, 60.0);
    let values: Vec<f64> = (0..4).flat_map(|_| [400.0, 500.0]).collect();
    send(&peer, link.local_addr().unwrap(), 0, 0.0, &values);
    std::thread::sleep(Duration::from_millis(20));
    let vehicle = VehicleConfig::builtin();
    let opts = RtOptions { duration: 2.0, pace: Pace::Fast, ..RtOptions::default() };
    let mut mem = MemorySink::default();
    let r = vehicle.vehicle.wheel_radius_m;
    let bench = Bench { edrive: vehicle.edrive.clone(), wheel_radius: r };
    let mut d = rt_driver(m, x, 0.0, &opts, Some(&link.map), Some(bench)).unwrap();
    let rep = run_rt(&mut d, Some(&mut link), &opts, &mut mem).unwrap();
    let expected = vehicle.edrive.power(400.0, 500.0 * std::f64::consts::PI / 30.0);
    let last = mem.rows.last().unwrap();
    let col = |n: &str| last[mem.col(n).unwrap()];
    assert!((col("motor_FL_heat_w") - expected.motor_heat).abs() < 1e-9 * expected.motor_heat.max(1.0));
    assert!((col("inverter_RR_heat_w") - expected.inverter_heat).abs() < 1e-9 * expected.inverter_heat.max(1.0));
    // vehicle speed from the wheel speed: 500 rpm on a 0.365 m wheel
    assert!((col("speed_kmh") - 500.0 * std::f64::consts::PI / 30.0 * r * 3.6).abs() < 1e-9);
    assert!(col("motor_FL_body_c") > 45.0, "the heat warms the motor");
    assert_eq!(rep.link.unwrap().rx.accepted, 1);
}

#[test]
fn a_silent_peer_puts_the_pumps_at_full_command() {
    let (m, x, mut link, peer) = setup(vec!["motor_FL_heat_w".into(), "ambient_c".into()], 0.05);
    send(&peer, link.local_addr().unwrap(), 0, 0.0, &[1500.0, 40.0]);
    std::thread::sleep(Duration::from_millis(10));
    let mut mem = MemorySink::default();
    // silence is a wall-clock matter: 0.3 s paced at 1 ms, the peer silent after its first
    // datagram, the timeout 50 ms
    let opts = RtOptions { duration: 0.3, pace: Pace::Realtime, sample_dt: Some(0.01), ..RtOptions::default() };
    let p0 = m.tms.net.pumps.iter().any(|p| p.cmd_override.is_some());
    assert!(!p0);
    let mut d = rt_driver(m, x, 0.0, &opts, Some(&link.map), None).unwrap();
    let rep = run_rt(&mut d, Some(&mut link), &opts, &mut mem).unwrap();
    let l = rep.link.unwrap();
    assert_eq!(l.timeouts, 1, "{l:?}");
    assert!(l.safe_state_s > 0.1 && l.safe_state_s < 0.3, "{}", l.safe_state_s);
    // the ambient from the peer was applied before it fell silent
    let last = mem.rows.last().unwrap();
    assert_eq!(last[mem.col("ambient_c").unwrap()], 40.0);
    for p in &d.model.tms.net.pumps {
        assert_eq!(p.cmd_override, Some(p.model.max_cmd), "{}", p.name);
        let cmd = last[mem.col(&format!("cmd_{}", p.name)).unwrap()];
        // full command, or less where the power limit binds
        assert!(cmd > 0.9 || last[mem.col(&format!("power_{}_w", p.name)).unwrap()] > 0.99 * p.model.max_power);
    }
}

#[test]
fn shipped_signals_files_resolve_against_b3() {
    let layout = load_layout("B3", None).unwrap().layout;
    let (m, _) = build_with(&layout, None, Source::Held, 0.0, &RunConditions::default());
    let cols = evtms_core::system::Observed::output_names(&m);
    let available = evtms_core::schema::all_inputs(&m.tms, 45.0);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../resources/signals");
    for (file, cycle, mode) in [
        ("bench-B3.toml", false, evtms_rt::signals::InputMode::Bench),
        ("cycle-B3.toml", true, evtms_rt::signals::InputMode::Cycle),
    ] {
        let cfg = evtms_rt::signals_file::load_signals(&dir.join(file)).unwrap();
        let map = SignalMap::resolve(&cfg, &available, &cols, cycle).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(map.mode, mode, "{file}");
        assert_eq!(map.outputs.len(), cfg.outputs.len());
    }
}

#[test]
fn nan_bench_inputs_keep_the_model_finite() {
    // a bench that sends NaN (no measurement) for torque and speed: the inputs keep their last
    // valid values (none yet: zero), never NaN heat powers
    let names: Vec<String> =
        WHEELS.iter().flat_map(|w| [format!("torque_{w}_nm"), format!("motor_speed_{w}_rpm")]).collect();
    let (m, x, mut link, peer) = setup(names, 60.0);
    send(&peer, link.local_addr().unwrap(), 0, 0.0, &[f64::NAN; 8]);
    std::thread::sleep(Duration::from_millis(20));
    let vehicle = VehicleConfig::builtin();
    let opts = RtOptions { duration: 0.5, pace: Pace::Fast, sample_dt: Some(0.1), ..RtOptions::default() };
    let mut mem = MemorySink::default();
    let r = vehicle.vehicle.wheel_radius_m;
    let bench = Bench { edrive: vehicle.edrive.clone(), wheel_radius: r };
    let mut d = rt_driver(m, x, 0.0, &opts, Some(&link.map), Some(bench)).unwrap();
    let rep = run_rt(&mut d, Some(&mut link), &opts, &mut mem).unwrap();
    assert_eq!(rep.failed_steps, 0);
    assert_eq!(rep.link.unwrap().rx.accepted, 1);
    assert!(d.x.iter().all(|v| v.is_finite()));
    let last = mem.rows.last().unwrap();
    for (i, v) in last.iter().enumerate() {
        assert!(v.is_finite(), "{} = {v}", mem.columns[i]);
    }
}
