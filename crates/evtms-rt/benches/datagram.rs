//! Cost of one datagram on each side of the link, without and with the HMAC-SHA256 key:
//! encoding (and tagging) the 29 outputs of `resources/signals/bench-B3.toml`, and accepting
//! (verifying) the 9 bench inputs. This is the exchange part of a period, beside the model
//! step (5 µs for B3).

use criterion::{Criterion, criterion_group, criterion_main};
use evtms_rt::auth::Key;
use evtms_rt::protocol::{MAX_DATAGRAM, Receiver, Sender};
use std::hint::black_box;

fn datagram(c: &mut Criterion) {
    let key = Key::new(b"a pre-shared key of the two labs").unwrap();
    let outputs: Vec<f64> = (0..29).map(|i| 40.0 + i as f64 * 0.25).collect();
    let inputs: Vec<f64> = (0..9).map(|i| 100.0 * i as f64).collect();
    let mut g = c.benchmark_group("datagram");
    for (name, k) in [("plain", None), ("hmac", Some(key))] {
        let mut buf = vec![0u8; MAX_DATAGRAM];
        let mut tx = Sender::with_session(1, 1, k.clone());
        g.bench_function(format!("encode_29_{name}"), |b| {
            b.iter(|| black_box(tx.encode(black_box(1.0), 0, black_box(&outputs), &mut buf).unwrap()))
        });
        // a stream of 9-value datagrams, accepted in order
        let mut peer = Sender::with_session(2, 1, k.clone());
        let stream: Vec<Vec<u8>> = (0..4096)
            .map(|i| {
                let n = peer.encode(i as f64 * 1e-3, 0, &inputs, &mut buf).unwrap();
                buf[..n].to_vec()
            })
            .collect();
        let mut out = vec![0.0; 9];
        g.bench_function(format!("accept_9_{name}"), |b| {
            let mut rx = Receiver::with_key(2, 9, k.clone());
            let mut i = 0;
            b.iter(|| {
                if i == stream.len() {
                    rx.reset();
                    i = 0;
                }
                let r = rx.accept(black_box(&stream[i]), &mut out);
                i += 1;
                black_box(r.is_ok())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, datagram);
criterion_main!(benches);
