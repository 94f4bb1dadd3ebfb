//! The link cannot be hijacked: far-ahead sequence numbers, replays, spoofed datagrams
//! without the key or with a wrong tag are dropped and counted, and the real peer's values
//! keep coming through; non-finite input values are refused and counted.

use evtms_core::schema::{ambient_input, fan_input, heat_input, pump_cmd_input, speed_input};
use evtms_rt::auth::Key;
use evtms_rt::link::{Consume, Link, check_addresses, exposure_warning};
use evtms_rt::protocol::{Frame, MAX_DATAGRAM, Sender, decode_header, encode_frame, verify_tag};
use evtms_rt::signals::{InputMode, LinkConfig, Missing, SignalMap};
use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

const PEER: u32 = 7;

fn link(key: Option<Key>, inputs: Vec<Option<evtms_core::schema::InputSpec>>) -> (Link, UdpSocket) {
    let peer = UdpSocket::bind("127.0.0.1:0").unwrap();
    let map = SignalMap {
        link: LinkConfig { sender_id: 3, peer_id: PEER, timeout: 1.0, missing: Missing::Hold, send_every: 1, key },
        inputs,
        outputs: vec![],
        mode: InputMode::Heat,
    };
    let l = Link::new("127.0.0.1:0".parse().unwrap(), peer.local_addr().unwrap(), map, Consume::Latest).unwrap();
    (l, peer)
}

fn two_inputs(key: Option<Key>) -> (Link, UdpSocket) {
    link(key, vec![Some(ambient_input(45.0)), Some(fan_input())])
}

/// Polls until `n` datagrams in all have been received (or a second passes).
fn settle(l: &mut Link, n: u64) {
    let start = Instant::now();
    while l.report().rx.received + l.report().wrong_peer < n && start.elapsed() < Duration::from_secs(1) {
        l.poll();
        std::thread::sleep(Duration::from_millis(1));
    }
}

fn bytes(frame: Frame, values: &[f64], key: Option<&Key>) -> Vec<u8> {
    let mut b = vec![0u8; MAX_DATAGRAM];
    let n = encode_frame(&frame, values, key, &mut b).unwrap();
    b.truncate(n);
    b
}

/// The real peer: a sender with its own session, and the socket it sends from.
struct Peer {
    tx: Sender,
    socket: UdpSocket,
    to: SocketAddr,
}

impl Peer {
    fn send(&mut self, t: f64, values: &[f64]) -> Vec<u8> {
        let mut b = vec![0u8; MAX_DATAGRAM];
        let n = self.tx.encode(t, 0, values, &mut b).unwrap();
        b.truncate(n);
        self.socket.send_to(&b, self.to).unwrap();
        b
    }
}

#[test]
fn a_datagram_far_ahead_is_dropped_and_the_real_peer_goes_on() {
    let (mut l, socket) = two_inputs(None);
    let to = l.local_addr().unwrap();
    let mut p = Peer { tx: Sender::with_session(PEER, 50, None), socket, to };
    for k in 0..10 {
        p.send(k as f64, &[20.0, 0.5]);
    }
    settle(&mut l, 10);
    // an attacker (here from the peer's own socket: the source address is easy to forge)
    // pushes a sequence number a million ahead
    let forged = bytes(Frame { sender: PEER, session: 50, seq: 1_000_000, time: 10.0, flags: 0 }, &[99.0, 1.0], None);
    p.socket.send_to(&forged, to).unwrap();
    settle(&mut l, 11);
    // the real peer's next datagrams are still taken up, nothing is counted lost
    for k in 10..20 {
        p.send(k as f64, &[21.0, 0.5]);
    }
    settle(&mut l, 21);
    let r = l.report();
    assert_eq!(r.rx.too_far_ahead, 1, "{r:?}");
    assert_eq!(r.rx.accepted, 20);
    assert_eq!(r.rx.lost, 0);
    l.take_up(100.0);
    assert_eq!(l.value(0, 100.0), 21.0);
}

#[test]
fn replayed_datagrams_are_dropped() {
    let (mut l, socket) = two_inputs(None);
    let to = l.local_addr().unwrap();
    let mut p = Peer { tx: Sender::with_session(PEER, 50, None), socket, to };
    let captured: Vec<Vec<u8>> = (0..60).map(|k| p.send(k as f64, &[20.0 + k as f64, 0.5])).collect();
    settle(&mut l, 60);
    // the whole capture again, in order and backwards: nothing of it is accepted (the old
    // restart guess took 50 "old" datagrams as a restarted peer)
    for d in captured.iter().chain(captured.iter().rev()) {
        p.socket.send_to(d, to).unwrap();
    }
    settle(&mut l, 180);
    let r = l.report();
    assert_eq!(r.rx.accepted, 60, "{r:?}");
    assert_eq!(r.rx.duplicates + r.rx.out_of_order, 120);
    assert_eq!(r.peer_restarts, 0);
    l.take_up(100.0);
    assert_eq!(l.value(0, 100.0), 79.0, "the newest real value");
    // a replay of an earlier session of the peer, flagged as new: older session id, dropped
    let old = bytes(Frame { sender: PEER, session: 49, seq: 0, time: 0.0, flags: 2 }, &[5.0, 0.5], None);
    p.socket.send_to(&old, to).unwrap();
    settle(&mut l, 181);
    assert_eq!(l.report().rx.wrong_session, 1);
}

#[test]
fn with_a_key_spoofed_and_wrongly_tagged_datagrams_are_dropped_and_counted() {
    let key = Key::new(b"a shared secret of 32 bytes.....").unwrap();
    let (mut l, socket) = two_inputs(Some(key.clone()));
    let to = l.local_addr().unwrap();
    let mut p = Peer { tx: Sender::with_session(PEER, 50, Some(key.clone())), socket, to };
    for k in 0..5 {
        p.send(k as f64, &[20.0, 0.5]);
    }
    settle(&mut l, 5);
    // a spoofer without the key: untagged, and tagged with a key of its own
    let untagged = bytes(Frame { sender: PEER, session: 50, seq: 5, time: 5.0, flags: 0 }, &[99.0, 1.0], None);
    let other = Key::new(b"not the shared secret, a guess..").unwrap();
    let own_key = bytes(Frame { sender: PEER, session: 50, seq: 5, time: 5.0, flags: 0 }, &[99.0, 1.0], Some(&other));
    // a real datagram with one value changed in flight: the tag no longer matches
    let mut tampered =
        bytes(Frame { sender: PEER, session: 50, seq: 5, time: 5.0, flags: 0 }, &[21.0, 0.5], Some(&key));
    tampered[40] ^= 0x01;
    // a forged restart: newer session, flagged, but without the key
    let restart = bytes(Frame { sender: PEER, session: 51, seq: 0, time: 5.0, flags: 2 }, &[99.0, 1.0], Some(&other));
    for d in [&untagged, &own_key, &tampered, &restart] {
        p.socket.send_to(d, to).unwrap();
    }
    settle(&mut l, 9);
    for k in 5..10 {
        p.send(k as f64, &[22.0, 0.5]);
    }
    settle(&mut l, 14);
    let r = l.report();
    assert!(r.authenticated);
    assert_eq!(r.rx.auth_failed, 4, "{r:?}");
    assert_eq!(r.rx.accepted, 10);
    assert_eq!(r.rx.dropped(), 4);
    assert_eq!(r.peer_restarts, 0);
    l.take_up(100.0);
    assert_eq!(l.value(0, 100.0), 22.0);
    // and a replayed authentic datagram is still a replay
    let replay = p.send(10.0, &[23.0, 0.5]);
    p.socket.send_to(&replay, to).unwrap();
    settle(&mut l, 16);
    assert_eq!(l.report().rx.duplicates, 1);
}

#[test]
fn a_keyed_link_tags_what_it_sends_and_an_unkeyed_one_refuses_tags() {
    let key = Key::new(&[9u8; 16]).unwrap();
    let (mut keyed, peer_socket) = link(Some(key.clone()), vec![]);
    keyed.send(0.5, &[], false);
    let mut buf = [0u8; MAX_DATAGRAM];
    peer_socket.set_read_timeout(Some(Duration::from_secs(1))).unwrap();
    let (n, _) = peer_socket.recv_from(&mut buf).unwrap();
    let h = decode_header(&buf[..n]).unwrap();
    assert!(h.tagged() && h.new_session());
    assert!(verify_tag(&buf[..n], &h, &key));
    assert!(!verify_tag(&buf[..n], &h, &Key::new(&[8u8; 16]).unwrap()));
    // a link without a key takes a tagged datagram for a configuration mismatch: dropped
    let (mut plain, plain_peer) = link(None, vec![]);
    let tagged = bytes(Frame { sender: PEER, session: 1, seq: 0, time: 0.0, flags: 0 }, &[], Some(&key));
    plain_peer.send_to(&tagged, plain.local_addr().unwrap()).unwrap();
    settle(&mut plain, 1);
    assert_eq!(plain.report().rx.auth_failed, 1);
}

#[test]
fn non_finite_input_values_are_refused_and_counted() {
    let (mut l, socket) =
        link(None, vec![Some(heat_input("motor_FL_heat_w", 0)), Some(speed_input()), Some(pump_cmd_input("p", 0))]);
    let to = l.local_addr().unwrap();
    let mut p = Peer { tx: Sender::with_session(PEER, 1, None), socket, to };
    p.send(0.0, &[1000.0, 50.0, 0.5]);
    p.send(0.001, &[f64::NAN, f64::INFINITY, f64::NAN]);
    p.send(0.002, &[f64::NEG_INFINITY, 60.0, 0.7]);
    settle(&mut l, 3);
    let r = l.report();
    // NaN and ±inf heat and speed, a NaN pump command: 4 refused (the schema's one policy)
    assert_eq!(r.rejected_values, 4, "{r:?}");
    assert_eq!(r.rx.accepted, 3);
    l.take_up(1.0);
    assert_eq!((l.value(0, 1.0), l.value(1, 1.0), l.value(2, 1.0)), (1000.0, 60.0, 0.7));
}

#[test]
fn addresses_are_checked_and_exposure_is_warned_about() {
    let a = |s: &str| s.parse::<SocketAddr>().unwrap();
    assert!(check_addresses(a("127.0.0.1:0"), a("127.0.0.1:0")).unwrap_err().contains("port 0"));
    assert!(check_addresses(a("[::1]:0"), a("127.0.0.1:9")).unwrap_err().contains("IPv6"));
    assert!(check_addresses(a("127.0.0.1:0"), a("[::1]:9")).unwrap_err().contains("IPv4"));
    assert!(check_addresses(a("0.0.0.0:0"), a("0.0.0.0:9")).is_err());
    assert!(check_addresses(a("0.0.0.0:47000"), a("10.0.0.2:47000")).is_ok());
    assert!(check_addresses(a("10.0.0.1:47000"), a("10.0.0.2:47000")).is_ok());
    assert!(check_addresses(a("127.0.0.1:0"), a("10.0.0.2:47000")).unwrap_err().contains("loopback"));
    let w = exposure_warning(a("0.0.0.0:47000"), false).unwrap();
    assert!(w.contains("inject") && w.contains("key_file"), "{w}");
    assert!(exposure_warning(a("0.0.0.0:47000"), true).is_none());
    assert!(exposure_warning(a("127.0.0.1:47000"), false).is_none());
    assert!(exposure_warning(a("[::1]:47000"), false).is_none());
}
