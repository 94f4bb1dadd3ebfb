//! The UDP link: what it accepts, drops and counts, the missing-input policy, silence.

use evtms_core::schema::{ambient_input, fan_input};
use evtms_rt::link::{Consume, Link};
use evtms_rt::protocol::{MAX_DATAGRAM, Sender, encode};
use evtms_rt::signals::{InputMode, LinkConfig, Missing, SignalMap};
use std::net::UdpSocket;
use std::time::{Duration, Instant};

const PEER: u32 = 7;

fn link(missing: Missing, timeout: f64) -> (Link, UdpSocket) {
    let peer = UdpSocket::bind("127.0.0.1:0").unwrap();
    let map = SignalMap {
        link: LinkConfig { sender_id: 3, peer_id: PEER, timeout, missing, send_every: 1, key: None },
        inputs: vec![Some(ambient_input(45.0)), Some(fan_input())],
        outputs: vec![],
        mode: InputMode::Heat,
    };
    let l = Link::new("127.0.0.1:0".parse().unwrap(), peer.local_addr().unwrap(), map, Consume::Latest).unwrap();
    (l, peer)
}

fn datagram(sender: u32, seq: u64, t: f64, values: &[f64]) -> Vec<u8> {
    let mut b = vec![0u8; MAX_DATAGRAM];
    let n = encode(sender, seq, t, 0, values, &mut b).unwrap();
    b.truncate(n);
    b
}

/// Polls until `n` more datagrams have been received (or a second passes).
fn settle(l: &mut Link, received_before: u64, n: u64) {
    let start = Instant::now();
    while l.report().rx.received + l.report().wrong_peer < received_before + n
        && start.elapsed() < Duration::from_secs(1)
    {
        l.poll();
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn every_bad_datagram_is_dropped_and_counted() {
    let (mut l, peer) = link(Missing::Hold, 1.0);
    let to = l.local_addr().unwrap();
    let send = |b: &[u8]| {
        peer.send_to(b, to).unwrap();
    };
    send(&datagram(PEER, 0, 0.0, &[20.0, 0.5]));
    send(&datagram(PEER, 0, 0.0, &[21.0, 0.5])); // duplicate
    send(&datagram(PEER, 3, 0.3, &[23.0, 0.5])); // gap: 1 and 2 lost
    send(&datagram(PEER, 2, 0.2, &[22.0, 0.5])); // out of order
    send(&datagram(PEER + 1, 4, 0.4, &[24.0, 0.5])); // wrong sender
    send(&datagram(PEER, 5, 0.5, &[25.0])); // wrong count
    let mut v2 = datagram(PEER, 6, 0.6, &[26.0, 0.5]);
    v2[4] = 1; // EVTM v1
    send(&v2);
    send(&[0x45, 0x56, 0x54]); // short
    send(&vec![0u8; MAX_DATAGRAM + 100]); // oversized
    send(b"hello, this is not a datagram of ours, not even close");
    let stranger = UdpSocket::bind("127.0.0.1:0").unwrap();
    stranger.send_to(&datagram(PEER, 7, 0.7, &[27.0, 0.5]), to).unwrap(); // right content, wrong address
    settle(&mut l, 0, 11);
    let r = l.report();
    assert_eq!(r.rx.received, 10);
    assert_eq!(r.rx.accepted, 2);
    assert_eq!(r.rx.duplicates, 1);
    assert_eq!(r.rx.lost, 2);
    assert_eq!(r.rx.out_of_order, 1);
    assert_eq!(r.rx.wrong_sender, 1);
    assert_eq!(r.rx.wrong_count, 1);
    assert_eq!(r.rx.wrong_version, 1);
    assert_eq!(r.rx.oversized, 1);
    assert_eq!(r.rx.malformed, 2);
    assert_eq!(r.wrong_peer, 1);
    // the values are those of the newest accepted datagram
    l.take_up(1.0);
    assert_eq!(l.value(0, 1.0), 23.0);
}

#[test]
fn missing_inputs_hold_or_extrapolate() {
    for (missing, expected) in [(Missing::Hold, 12.0), (Missing::Extrapolate, 14.0)] {
        let (mut l, peer) = link(missing, 10.0);
        let to = l.local_addr().unwrap();
        peer.send_to(&datagram(PEER, 0, 1.0, &[10.0, 0.0]), to).unwrap();
        peer.send_to(&datagram(PEER, 1, 2.0, &[12.0, 0.0]), to).unwrap();
        settle(&mut l, 0, 2);
        assert!(l.take_up(2.0));
        // no datagram for t = 3: held at 12, or extrapolated along 10 → 12
        assert!(!l.take_up(3.0));
        assert_eq!(l.value(0, 3.0), expected, "{missing:?}");
        assert_eq!(l.report().missing_steps, 1);
    }
}

#[test]
fn a_silent_peer_is_noticed_after_the_timeout() {
    let (mut l, peer) = link(Missing::Hold, 0.05);
    let to = l.local_addr().unwrap();
    l.restart_clock();
    peer.send_to(&datagram(PEER, 0, 0.0, &[1.0, 0.0]), to).unwrap();
    settle(&mut l, 0, 1);
    assert!(!l.silent(Instant::now()));
    std::thread::sleep(Duration::from_millis(80));
    l.poll();
    assert!(l.silent(Instant::now()));
    peer.send_to(&datagram(PEER, 1, 0.1, &[1.0, 0.0]), to).unwrap();
    settle(&mut l, 1, 1);
    assert!(!l.silent(Instant::now()));
}

#[test]
fn a_restarted_peer_is_followed_when_it_says_so() {
    let (mut l, peer) = link(Missing::Hold, 1.0);
    let to = l.local_addr().unwrap();
    let mut buf = [0u8; MAX_DATAGRAM];
    let mut before = Sender::with_session(PEER, 10, None);
    for seq in 0..20u64 {
        let n = before.encode(seq as f64, 0, &[1.0, 0.0], &mut buf).unwrap();
        peer.send_to(&buf[..n], to).unwrap();
    }
    settle(&mut l, 0, 20);
    // the peer restarts: a fresh, larger session, numbers from 0, the new-session flag
    let mut after = Sender::with_session(PEER, 11, None);
    for seq in 0..5u64 {
        let n = after.encode(seq as f64, 0, &[2.0, 0.0], &mut buf).unwrap();
        peer.send_to(&buf[..n], to).unwrap();
    }
    settle(&mut l, 20, 5);
    let r = l.report();
    assert_eq!((r.peer_restarts, r.rx.accepted, r.rx.dropped()), (1, 25, 0), "{r:?}");
    l.take_up(1e9);
    assert_eq!(l.value(0, 1e9), 2.0);
}
