//! The exchange part of a period never allocates, with a key too: tagging, verifying,
//! accepting, and the link's send, poll and take-up. Counted with a global allocator.

use evtms_core::schema::{heat_input, speed_input};
use evtms_rt::auth::Key;
use evtms_rt::link::{Consume, Link};
use evtms_rt::protocol::{MAX_DATAGRAM, Receiver, Sender};
use evtms_rt::signals::{InputMode, LinkConfig, Missing, SignalMap};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::net::UdpSocket;

struct Counting;

thread_local! {
    // per thread: the tests of this file run in parallel
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: forwarding to the system allocator with the caller's layout.
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        // SAFETY: forwarding to the system allocator that made this allocation.
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static A: Counting = Counting;

fn count<F: FnMut(u64)>(mut f: F) -> usize {
    let before = ALLOCS.with(|c| c.get());
    for k in 0..200 {
        f(k);
    }
    ALLOCS.with(|c| c.get()) - before
}

#[test]
fn tagging_and_verifying_do_not_allocate() {
    let key = Key::new(b"a pre-shared key of the two labs").unwrap();
    let mut tx = Sender::with_session(2, 1, Some(key.clone()));
    let mut rx = Receiver::with_key(2, 29, Some(key));
    let values = [42.0; 29];
    let mut out = [0.0; 29];
    let mut buf = [0u8; MAX_DATAGRAM];
    let n = count(|k| {
        let len = tx.encode(k as f64, 0, &values, &mut buf).unwrap();
        assert!(rx.accept(&buf[..len], &mut out).is_ok());
        // a forged copy, dropped
        buf[40] ^= 1;
        assert!(rx.accept(&buf[..len], &mut out).is_err());
    });
    assert_eq!(n, 0, "allocations in the keyed exchange");
}

#[test]
fn a_keyed_link_exchanges_without_allocating() {
    let key = Key::new(&[7u8; 32]).unwrap();
    let peer = UdpSocket::bind("127.0.0.1:0").unwrap();
    peer.set_nonblocking(true).unwrap();
    let map = SignalMap {
        link: LinkConfig {
            sender_id: 1,
            peer_id: 2,
            timeout: 1.0,
            missing: Missing::Extrapolate,
            send_every: 1,
            key: Some(key.clone()),
        },
        inputs: vec![Some(heat_input("motor_FL_heat_w", 0)), Some(speed_input())],
        outputs: vec![0, 1],
        mode: InputMode::Heat,
    };
    let mut link = Link::new("127.0.0.1:0".parse().unwrap(), peer.local_addr().unwrap(), map, Consume::Latest).unwrap();
    let to = link.local_addr().unwrap();
    let mut tx = Sender::with_session(2, 1, Some(key));
    let mut buf = [0u8; MAX_DATAGRAM];
    let mut back = [0u8; MAX_DATAGRAM];
    let row = [1.0, 2.0, 3.0];
    let n = count(|k| {
        let t = k as f64 * 1e-3;
        let len = tx.encode(t, 0, &[if k % 7 == 0 { f64::NAN } else { 500.0 }, 30.0], &mut buf).unwrap();
        peer.send_to(&buf[..len], to).unwrap();
        link.poll();
        link.take_up(t);
        std::hint::black_box(link.value(0, t));
        link.send(t, &row, false);
        let _ = peer.recv_from(&mut back);
    });
    assert_eq!(n, 0, "allocations in the link's exchange");
    let r = link.report();
    assert!(r.rx.accepted > 150 && r.rejected_values > 10, "{r:?}");
}
