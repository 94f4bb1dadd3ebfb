//! Tests of the X-in-the-loop datagram (EVTM v2): round trips, the byte layout, every
//! malformed case, the receive-side filter, and fuzzing of decode and accept (with and
//! without a key) with random and mutated bytes.

use evtms_rt::auth::Key;
use evtms_rt::protocol::{
    Counters, DecodeError, Drop, EncodeError, FLAG_NEW_SESSION, FLAG_SAFE_STATE, FLAG_TAGGED, Frame, HEADER_LEN,
    Header, MAGIC, MAX_DATAGRAM, MAX_SIGNALS, Receiver, SEQ_WINDOW, Sender, VERSION, decode_header, decode_values,
    encode, encode_frame,
};
use proptest::prelude::*;

/// Encode into a fresh buffer of exactly the datagram length.
fn datagram(sender: u32, seq: u64, time: f64, flags: u16, values: &[f64]) -> Vec<u8> {
    let mut buf = vec![0u8; MAX_DATAGRAM];
    let n = encode(sender, seq, time, flags, values, &mut buf).expect("encodable");
    buf.truncate(n);
    buf
}

fn decode_all(buf: &[u8]) -> Result<(Header, Vec<f64>), DecodeError> {
    let h = decode_header(buf)?;
    let mut out = vec![0.0; usize::from(h.count)];
    decode_values(buf, &h, &mut out)?;
    Ok((h, out))
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn assert_balanced(c: &Counters) {
    assert_eq!(c.received, c.accepted + c.dropped(), "{c:?}");
}

// ---------------------------------------------------------------- round trip and layout

#[test]
fn round_trip_preserves_header_and_value_bits() {
    let values = [
        0.0,
        -0.0,
        1.0,
        -1.5e300,
        f64::MIN_POSITIVE,
        f64::from_bits(1),                      // smallest subnormal
        -f64::from_bits(0x000f_ffff_ffff_ffff), // largest subnormal, negative
        f64::MAX,
        f64::EPSILON,
        std::f64::consts::PI,
    ];
    let buf = datagram(0xdead_beef, u64::MAX - 1, 1234.5678, FLAG_SAFE_STATE, &values);
    assert_eq!(buf.len(), HEADER_LEN + 8 * values.len());
    let (h, out) = decode_all(&buf).unwrap();
    assert_eq!(
        h,
        Header {
            version: VERSION,
            flags: FLAG_SAFE_STATE,
            sender: 0xdead_beef,
            count: values.len() as u16,
            session: 0,
            seq: u64::MAX - 1,
            time: 1234.5678
        }
    );
    assert!(h.safe_state());
    assert_eq!(h.datagram_len(), buf.len());
    assert_eq!(bits(&out), bits(&values));
    assert!(out[1].is_sign_negative());
}

#[test]
fn non_finite_values_are_carried_not_rejected() {
    let nan_with_payload = f64::from_bits(0x7ff8_0000_dead_beef);
    let values = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, nan_with_payload, -f64::NAN];
    let (_, out) = decode_all(&datagram(1, 0, 0.0, 0, &values)).unwrap();
    assert!(out[0].is_nan());
    assert_eq!(out[1], f64::INFINITY);
    assert_eq!(out[2], f64::NEG_INFINITY);
    // the bytes are copied, not computed on: quiet NaN payloads survive
    assert_eq!(bits(&out), bits(&values));
}

#[test]
fn round_trip_without_values_and_at_the_maximum() {
    let buf = datagram(3, 0, -5.0, 0, &[]);
    assert_eq!(buf.len(), HEADER_LEN);
    let (h, out) = decode_all(&buf).unwrap();
    assert_eq!((h.count, h.time, out.len()), (0, -5.0, 0));

    let values: Vec<f64> = (0..MAX_SIGNALS).map(|i| i as f64 * 0.5 - 7.0).collect();
    let buf = datagram(3, 1, 0.001, 0, &values);
    assert_eq!(buf.len(), MAX_DATAGRAM - evtms_rt::auth::TAG_LEN);
    let (h, out) = decode_all(&buf).unwrap();
    assert_eq!(usize::from(h.count), MAX_SIGNALS);
    assert_eq!(bits(&out), bits(&values));
}

#[test]
fn header_fields_sit_at_the_documented_offsets() {
    let frame = Frame {
        sender: 0x0403_0201,
        session: 0x1817_1615_1413_1211,
        seq: 0x0807_0605_0403_0201,
        time: 2.0,
        flags: 0xa001,
    };
    let mut buf = vec![0u8; MAX_DATAGRAM];
    let n = encode_frame(&frame, &[-2.0], None, &mut buf).unwrap();
    assert_eq!(n, 48);
    assert_eq!(&buf[0..4], &MAGIC);
    assert_eq!(&buf[0..4], b"EVTM");
    assert_eq!(&buf[4..6], &[2, 0]);
    assert_eq!(&buf[6..8], &[0x01, 0xa0]);
    assert_eq!(&buf[8..12], &[1, 2, 3, 4]);
    assert_eq!(&buf[12..14], &[1, 0]);
    assert_eq!(&buf[14..16], &[0, 0]);
    assert_eq!(&buf[16..24], &[0x11, 0x12, 0x13, 0x14, 0x15, 0x16, 0x17, 0x18]);
    assert_eq!(&buf[24..32], &[1, 2, 3, 4, 5, 6, 7, 8]);
    assert_eq!(&buf[32..40], &2.0f64.to_le_bytes());
    assert_eq!(&buf[40..48], &(-2.0f64).to_le_bytes());
}

fn hex(doc: &str) -> Vec<u8> {
    doc.split_whitespace().map(|b| u8::from_str_radix(b, 16).unwrap()).collect()
}

/// The hex dumps in docs/xil-protocol.md, byte for byte: untagged, and tagged with the key
/// `0123456789abcdef` (the tag computed independently with Python's `hmac` module).
#[test]
fn hex_dumps_in_the_docs_match() {
    let body = "45 56 54 4d 02 00 00 00 02 00 00 00 02 00 00 00
                01 00 00 00 00 00 00 00 7d 00 00 00 00 00 00 00
                00 00 00 00 00 00 c0 3f 00 00 00 00 00 a8 72 40
                00 00 00 00 00 10 5e c0";
    let frame = Frame { sender: 2, session: 1, seq: 125, time: 0.125, flags: 0 };
    let mut buf = vec![0u8; MAX_DATAGRAM];
    let n = encode_frame(&frame, &[298.5, -120.25], None, &mut buf).unwrap();
    assert_eq!(&buf[..n], hex(body));
    let tagged = "45 56 54 4d 02 00 04 00 02 00 00 00 02 00 00 00
                  01 00 00 00 00 00 00 00 7d 00 00 00 00 00 00 00
                  00 00 00 00 00 00 c0 3f 00 00 00 00 00 a8 72 40
                  00 00 00 00 00 10 5e c0 0a ba 5f 9d cf ee 40 c6
                  3b b1 ff 4d 52 06 14 07 53 96 db 3e 37 c1 8b 85
                  33 64 fc df e0 ab bb d4";
    let key = Key::new(b"0123456789abcdef").unwrap();
    let n = encode_frame(&frame, &[298.5, -120.25], Some(&key), &mut buf).unwrap();
    assert_eq!(&buf[..n], hex(tagged));
    let h = decode_header(&buf[..n]).unwrap();
    assert!(h.tagged() && h.flags & FLAG_TAGGED != 0);
    assert!(evtms_rt::protocol::verify_tag(&buf[..n], &h, &key));
}

#[test]
fn encode_checks_count_time_and_buffer() {
    let mut buf = [0u8; MAX_DATAGRAM + 8];
    let too_many = [0.0; MAX_SIGNALS + 1];
    assert_eq!(encode(1, 0, 0.0, 0, &too_many, &mut buf), Err(EncodeError::TooManySignals { count: MAX_SIGNALS + 1 }));
    for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(encode(1, 0, t, 0, &[1.0], &mut buf), Err(EncodeError::NonFiniteTime));
    }
    let mut small = [0xffu8; 55];
    assert_eq!(
        encode(1, 0, 0.0, 0, &[1.0, 2.0], &mut small),
        Err(EncodeError::BufferTooSmall { needed: 56, available: 55 })
    );
    assert!(small.iter().all(|&b| b == 0xff), "nothing written on error");
}

#[test]
fn encode_leaves_the_rest_of_the_buffer_alone() {
    let mut buf = [0xaau8; 64];
    assert_eq!(encode(1, 0, 0.0, 0, &[1.0], &mut buf), Ok(48));
    assert!(buf[48..].iter().all(|&b| b == 0xaa));
}

// ---------------------------------------------------------------- malformed datagrams

fn valid() -> Vec<u8> {
    datagram(7, 10, 1.0, 0, &[1.0, 2.0, 3.0])
}

#[test]
fn empty_and_shorter_than_header_are_short() {
    assert_eq!(decode_header(&[]), Err(DecodeError::Short { len: 0 }));
    let buf = valid();
    for len in [1, 4, 8, 16, HEADER_LEN - 1] {
        assert_eq!(decode_header(&buf[..len]), Err(DecodeError::Short { len }));
    }
}

#[test]
fn fewer_values_than_declared_is_a_length_mismatch() {
    let buf = valid();
    for len in [HEADER_LEN, HEADER_LEN + 8, buf.len() - 1] {
        assert_eq!(decode_header(&buf[..len]), Err(DecodeError::LengthMismatch { declared: buf.len(), len }));
    }
}

#[test]
fn more_bytes_than_declared_is_a_length_mismatch() {
    let mut buf = valid();
    let declared = buf.len();
    buf.push(0);
    assert_eq!(decode_header(&buf), Err(DecodeError::LengthMismatch { declared, len: declared + 1 }));
    buf.extend_from_slice(&[0; 7]);
    assert_eq!(decode_header(&buf), Err(DecodeError::LengthMismatch { declared, len: declared + 8 }));
}

#[test]
fn longer_than_max_datagram_is_oversized() {
    let key = Key::new(&[3; 16]).unwrap();
    let mut buf = vec![0u8; MAX_DATAGRAM];
    let n = encode_frame(
        &Frame { sender: 7, session: 0, seq: 0, time: 0.0, flags: 0 },
        &[0.0; MAX_SIGNALS],
        Some(&key),
        &mut buf,
    )
    .unwrap();
    assert_eq!(n, MAX_DATAGRAM);
    assert!(decode_header(&buf).is_ok());
    buf.push(0);
    assert_eq!(decode_header(&buf), Err(DecodeError::Oversized { len: MAX_DATAGRAM + 1 }));
    // oversized is checked before anything else, even for foreign traffic
    assert_eq!(decode_header(&[0u8; 9000]), Err(DecodeError::Oversized { len: 9000 }));
}

#[test]
fn bad_magic_is_rejected() {
    for i in 0..4 {
        let mut buf = valid();
        buf[i] ^= 0x20; // "evtm" in another case is still foreign
        assert_eq!(decode_header(&buf), Err(DecodeError::BadMagic));
    }
}

#[test]
fn other_versions_are_rejected() {
    for found in [0u16, 1, 3, 0x0200, u16::MAX] {
        let mut buf = valid();
        buf[4..6].copy_from_slice(&found.to_le_bytes());
        assert_eq!(decode_header(&buf), Err(DecodeError::BadVersion { found }));
    }
}

#[test]
fn count_above_max_signals_is_rejected() {
    for count in [MAX_SIGNALS as u16 + 1, 1000, u16::MAX] {
        let mut buf = valid();
        buf[12..14].copy_from_slice(&count.to_le_bytes());
        assert_eq!(decode_header(&buf), Err(DecodeError::TooManySignals { count: usize::from(count) }));
    }
}

#[test]
fn non_finite_time_is_rejected() {
    for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, f64::from_bits(0x7ff0_0000_0000_0001)] {
        let mut buf = valid();
        buf[32..40].copy_from_slice(&t.to_le_bytes());
        assert_eq!(decode_header(&buf), Err(DecodeError::NonFiniteTime));
    }
}

#[test]
fn undefined_flags_and_reserved_are_ignored() {
    // every bit but the safe state and the tag (which changes the length)
    let mut buf = datagram(7, 0, 0.0, 0xfffa, &[1.0]);
    buf[14..16].copy_from_slice(&0xbeefu16.to_le_bytes());
    let h = decode_header(&buf).unwrap();
    assert_eq!(h.flags, 0xfffa);
    assert!(!h.safe_state());
}

#[test]
fn decode_values_checks_lengths_instead_of_panicking() {
    let buf = valid();
    let h = decode_header(&buf).unwrap();
    let mut out = [9.0; 2];
    assert_eq!(decode_values(&buf, &h, &mut out), Err(DecodeError::OutputLength { expected: 3, found: 2 }));
    assert_eq!(out, [9.0; 2]);
    let mut out = [0.0; 3];
    // a header that does not belong to the buffer
    let forged = Header { count: 200, ..h };
    assert_eq!(
        decode_values(&buf, &forged, &mut out),
        Err(DecodeError::LengthMismatch { declared: HEADER_LEN + 1600, len: buf.len() })
    );
    let forged = Header { count: u16::MAX, ..h };
    assert_eq!(
        decode_values(&buf, &forged, &mut out),
        Err(DecodeError::TooManySignals { count: usize::from(u16::MAX) })
    );
    assert_eq!(decode_values(&buf[..HEADER_LEN], &h, &mut out).map_err(|_| ()), Err(()));
    assert_eq!(decode_values(&buf, &h, &mut out), Ok(()));
    assert_eq!(out, [1.0, 2.0, 3.0]);
}

// ---------------------------------------------------------------- receiver

#[test]
fn receiver_accepts_an_in_order_stream() {
    let mut rx = Receiver::new(7, 2);
    let mut out = [0.0; 2];
    assert_eq!(rx.last_seq(), None);
    for seq in 0..5 {
        let h = rx.accept(&datagram(7, seq, seq as f64 * 1e-3, 0, &[seq as f64, -1.0]), &mut out).unwrap();
        assert_eq!(h.seq, seq);
        assert_eq!(out, [seq as f64, -1.0]);
    }
    assert_eq!(rx.last_seq(), Some(4));
    assert_eq!(*rx.counters(), Counters { received: 5, accepted: 5, ..Counters::default() });
}

#[test]
fn receiver_drops_wrong_sender() {
    let mut rx = Receiver::new(7, 1);
    let mut out = [5.0];
    assert_eq!(rx.accept(&datagram(8, 0, 0.0, 0, &[1.0]), &mut out), Err(Drop::WrongSender));
    assert_eq!(out, [5.0], "out untouched on drop");
    assert_eq!(rx.last_seq(), None, "a foreign datagram does not advance the sequence");
    assert_eq!(*rx.counters(), Counters { received: 1, wrong_sender: 1, ..Counters::default() });
}

#[test]
fn receiver_drops_wrong_count() {
    let mut rx = Receiver::new(7, 2);
    let mut out = [0.0; 2];
    assert_eq!(rx.accept(&datagram(7, 0, 0.0, 0, &[1.0]), &mut out), Err(Drop::WrongCount));
    assert_eq!(rx.accept(&datagram(7, 1, 0.0, 0, &[1.0, 2.0, 3.0]), &mut out), Err(Drop::WrongCount));
    assert_eq!(*rx.counters(), Counters { received: 2, wrong_count: 2, ..Counters::default() });
}

#[test]
fn receiver_sorts_decode_errors_into_counters() {
    let mut rx = Receiver::new(7, 3);
    let mut out = [0.0; 3];
    let good = valid();
    let mut bad_version = good.clone();
    bad_version[4] = 1; // EVTM v1
    let mut bad_time = good.clone();
    bad_time[32..40].copy_from_slice(&f64::NAN.to_le_bytes());
    assert_eq!(rx.accept(&[], &mut out), Err(Drop::Malformed));
    assert_eq!(rx.accept(&good[..20], &mut out), Err(Drop::Malformed));
    assert_eq!(rx.accept(&good[..good.len() - 8], &mut out), Err(Drop::Malformed));
    assert_eq!(rx.accept(b"GET / HTTP/1.1\r\nHost: rig\r\n\r\n....", &mut out), Err(Drop::Malformed));
    assert_eq!(rx.accept(&bad_time, &mut out), Err(Drop::Malformed));
    assert_eq!(rx.accept(&bad_version, &mut out), Err(Drop::WrongVersion));
    assert_eq!(rx.accept(&[0u8; MAX_DATAGRAM + 1], &mut out), Err(Drop::Oversized));
    assert_eq!(
        *rx.counters(),
        Counters { received: 7, malformed: 5, wrong_version: 1, oversized: 1, ..Counters::default() }
    );
    assert!(rx.accept(&good, &mut out).is_ok());
}

#[test]
fn receiver_drops_duplicates_and_out_of_order() {
    let mut rx = Receiver::new(7, 1);
    let mut out = [0.0];
    assert!(rx.accept(&datagram(7, 10, 0.0, 0, &[1.0]), &mut out).is_ok());
    assert_eq!(rx.accept(&datagram(7, 10, 0.0, 0, &[2.0]), &mut out), Err(Drop::Duplicate));
    assert_eq!(rx.accept(&datagram(7, 9, 0.0, 0, &[3.0]), &mut out), Err(Drop::OutOfOrder));
    assert_eq!(rx.accept(&datagram(7, 0, 0.0, 0, &[4.0]), &mut out), Err(Drop::OutOfOrder));
    assert_eq!(out, [1.0]);
    assert!(rx.accept(&datagram(7, 11, 0.0, 0, &[5.0]), &mut out).is_ok());
    assert_eq!(out, [5.0]);
    assert_eq!(
        *rx.counters(),
        Counters { received: 5, accepted: 2, duplicates: 1, out_of_order: 2, ..Counters::default() }
    );
}

#[test]
fn receiver_accepts_a_gap_within_the_window_and_counts_the_lost() {
    let mut rx = Receiver::new(7, 1);
    let mut out = [0.0];
    // the first datagram may have any sequence number: the peer may have started before us
    assert!(rx.accept(&datagram(7, 100, 0.0, 0, &[1.0]), &mut out).is_ok());
    assert_eq!(rx.counters().lost, 0);
    assert!(rx.accept(&datagram(7, 101, 0.0, 0, &[1.0]), &mut out).is_ok());
    assert!(rx.accept(&datagram(7, 105, 0.0, 0, &[1.0]), &mut out).is_ok());
    assert_eq!(rx.counters().lost, 3);
    // a late one of the gap is out of order (and stays counted as lost)
    assert_eq!(rx.accept(&datagram(7, 103, 0.0, 0, &[1.0]), &mut out), Err(Drop::OutOfOrder));
    // the edge of the window is accepted, one beyond it is not
    assert!(rx.accept(&datagram(7, 105 + SEQ_WINDOW, 0.0, 0, &[1.0]), &mut out).is_ok());
    assert_eq!(rx.counters().lost, 3 + SEQ_WINDOW - 1);
    let last = 105 + SEQ_WINDOW;
    assert_eq!(rx.accept(&datagram(7, last + SEQ_WINDOW + 1, 0.0, 0, &[1.0]), &mut out), Err(Drop::TooFarAhead));
    assert_eq!(rx.accept(&datagram(7, u64::MAX, 0.0, 0, &[1.0]), &mut out), Err(Drop::TooFarAhead));
    assert_eq!(rx.last_seq(), Some(last));
    assert_eq!(rx.counters().too_far_ahead, 2);
    assert_balanced(rx.counters());
}

#[test]
fn a_long_outage_is_followed_after_a_run_of_consecutive_numbers() {
    let mut rx = Receiver::new(7, 1);
    let mut out = [0.0];
    assert!(rx.accept(&datagram(7, 0, 0.0, 0, &[1.0]), &mut out).is_ok());
    // the peer was cut off for longer than the window: its numbers are far ahead, consecutive
    let far = 10 * SEQ_WINDOW;
    for i in 0..u64::from(evtms_rt::protocol::RESYNC_RUN) - 1 {
        assert_eq!(rx.accept(&datagram(7, far + i, 0.0, 0, &[2.0]), &mut out), Err(Drop::TooFarAhead));
    }
    let h = rx.accept(&datagram(7, far + u64::from(evtms_rt::protocol::RESYNC_RUN) - 1, 0.0, 0, &[2.0]), &mut out);
    assert!(h.is_ok(), "{h:?}");
    assert_eq!((out[0], rx.counters().resyncs), (2.0, 1));
    assert_balanced(rx.counters());
}

#[test]
fn a_restart_needs_the_flag_and_a_newer_session() {
    let mut rx = Receiver::new(7, 1);
    let mut out = [0.0];
    let mut buf = [0u8; MAX_DATAGRAM];
    let mut old = Sender::with_session(7, 1000, None);
    for _ in 0..3 {
        let n = old.encode(0.0, 0, &[1.0], &mut buf).unwrap();
        assert!(rx.accept(&buf[..n], &mut out).is_ok());
    }
    // an older session, even flagged as new (a replay of an earlier run): dropped
    let mut older = Sender::with_session(7, 999, None);
    let n = older.encode(0.0, 0, &[9.0], &mut buf).unwrap();
    assert_eq!(rx.accept(&buf[..n], &mut out), Err(Drop::WrongSession));
    // a newer session without the flag (a guess would follow it): dropped
    let frame = Frame { sender: 7, session: 2000, seq: 0, time: 0.0, flags: 0 };
    let n = encode_frame(&frame, &[9.0], None, &mut buf).unwrap();
    assert_eq!(rx.accept(&buf[..n], &mut out), Err(Drop::WrongSession));
    assert_eq!(out, [1.0]);
    // the restarted peer: a fresh, larger session with the flag
    let mut restarted = Sender::with_session(7, 2000, None);
    let n = restarted.encode(0.0, 0, &[2.0], &mut buf).unwrap();
    assert_eq!(decode_header(&buf[..n]).unwrap().flags & FLAG_NEW_SESSION, FLAG_NEW_SESSION);
    assert_eq!(rx.accept(&buf[..n], &mut out).map(|h| (h.session, h.seq)), Ok((2000, 0)));
    assert_eq!(out, [2.0]);
    assert_eq!(rx.counters().restarts, 1);
    // the old session's next datagram is now stale
    let n = old.encode(0.0, 0, &[1.0], &mut buf).unwrap();
    assert_eq!(rx.accept(&buf[..n], &mut out), Err(Drop::WrongSession));
    assert_balanced(rx.counters());
}

#[test]
fn a_replayed_recording_taken_at_start_gives_way_to_the_live_peer() {
    let key = Key::new(&[5u8; 24]).unwrap();
    let mut rx = Receiver::with_key(7, 1, Some(key.clone()));
    let mut out = [0.0];
    let at = |session, seq, v: f64| {
        let mut b = vec![0u8; MAX_DATAGRAM];
        let n =
            encode_frame(&Frame { sender: 7, session, seq, time: 0.0, flags: 0 }, &[v], Some(&key), &mut b).unwrap();
        b.truncate(n);
        b
    };
    // we start while an attacker replays a recording of the peer's run of yesterday (session
    // 5, under way): nothing tells it from the live peer yet
    assert!(rx.accept(&at(5, 9000, 1.0), &mut out).is_ok());
    assert!(rx.accept(&at(5, 9001, 1.0), &mut out).is_ok());
    // the live peer (session 9, under way, no new-session flag any more): a newer session than
    // any recording can hold, so it takes over
    assert!(rx.accept(&at(9, 70_000, 2.0), &mut out).is_ok());
    assert_eq!(out, [2.0]);
    // the recording goes on: dropped, while the live peer's stream continues
    assert_eq!(rx.accept(&at(5, 9002, 1.0), &mut out), Err(Drop::WrongSession));
    assert!(rx.accept(&at(9, 70_001, 2.0), &mut out).is_ok());
    assert_eq!(rx.counters().restarts, 1);
    assert_balanced(rx.counters());
}

#[test]
fn reset_forgets_the_session_and_keeps_the_counters() {
    let mut rx = Receiver::new(7, 1);
    let mut out = [0.0];
    let mut buf = [0u8; MAX_DATAGRAM];
    let mut tx = Sender::with_session(7, 5, None);
    for _ in 0..3 {
        let n = tx.encode(0.0, 0, &[1.0], &mut buf).unwrap();
        assert!(rx.accept(&buf[..n], &mut out).is_ok());
    }
    let mut other = Sender::with_session(7, 4, None);
    let n = other.encode(0.0, 0, &[2.0], &mut buf).unwrap();
    assert_eq!(rx.accept(&buf[..n], &mut out), Err(Drop::WrongSession));
    let before = *rx.counters();
    rx.reset();
    assert_eq!((rx.last_seq(), rx.session()), (None, None));
    assert_eq!(*rx.counters(), before);
    assert_eq!(rx.accept(&buf[..n], &mut out).map(|h| h.seq), Ok(0));
    assert_eq!(out, [2.0]);
    assert_eq!(*rx.counters(), Counters { received: 5, accepted: 4, wrong_session: 1, ..Counters::default() });
}

#[test]
fn counters_serialize_with_their_field_names() {
    fn assert_serialize<T: serde::Serialize>(_: &T) {}
    let rx = Receiver::new(1, 0);
    assert_serialize(rx.counters());
    assert_eq!((rx.expected_sender(), rx.expected_count()), (1, 0));
}

#[test]
#[should_panic(expected = "output slice length")]
fn accept_with_a_wrong_output_length_panics_before_reading() {
    let mut rx = Receiver::new(7, 2);
    let _ = rx.accept(&[], &mut [0.0; 3]);
}

// ---------------------------------------------------------------- fuzzing

/// A valid datagram from one of a few senders with a few value counts.
fn arb_valid() -> impl Strategy<Value = Vec<u8>> {
    (
        0u32..3,
        0u64..3,
        prop_oneof![0u64..40, Just(SEQ_WINDOW * 3), Just(u64::MAX)],
        -1e3f64..1e3,
        any::<u16>(),
        prop::collection::vec(any::<u64>(), 0..5),
        any::<bool>(),
    )
        .prop_map(|(sender, session, seq, time, flags, raw, keyed)| {
            let values: Vec<f64> = raw.into_iter().map(f64::from_bits).collect();
            let key = keyed.then(|| Key::new(&[sender as u8; 16]).unwrap());
            let mut buf = vec![0u8; MAX_DATAGRAM];
            let n =
                encode_frame(&Frame { sender, session, seq, time, flags }, &values, key.as_ref(), &mut buf).unwrap();
            buf.truncate(n);
            buf
        })
}

#[derive(Debug, Clone)]
enum Mutation {
    None,
    Flip { at: usize, mask: u8 },
    Truncate { len: usize },
    Extend { bytes: Vec<u8> },
    SetU16 { at: usize, value: u16 },
}

fn arb_mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        2 => Just(Mutation::None),
        4 => (0usize..80, 1u8..=255).prop_map(|(at, mask)| Mutation::Flip { at, mask }),
        2 => (0usize..80).prop_map(|len| Mutation::Truncate { len }),
        1 => prop::collection::vec(any::<u8>(), 1..16).prop_map(|bytes| Mutation::Extend { bytes }),
        2 => (prop::sample::select(vec![4usize, 6, 12, 14, 16, 24]), any::<u16>())
            .prop_map(|(at, value)| Mutation::SetU16 { at, value }),
    ]
}

fn mutate(mut buf: Vec<u8>, m: &Mutation) -> Vec<u8> {
    match m {
        Mutation::None => {}
        Mutation::Flip { at, mask } => {
            if let Some(b) = buf.get_mut(*at) {
                *b ^= mask;
            }
        }
        Mutation::Truncate { len } => buf.truncate(*len),
        Mutation::Extend { bytes } => buf.extend_from_slice(bytes),
        Mutation::SetU16 { at, value } => {
            if let Some(s) = buf.get_mut(*at..*at + 2) {
                s.copy_from_slice(&value.to_le_bytes());
            }
        }
    }
    buf
}

/// Feed everything to the free functions and to receivers; check what holds for any input.
fn exercise(rxs: &mut [(Receiver, Vec<f64>)], buf: &[u8]) {
    match decode_header(buf) {
        Ok(h) => {
            assert_eq!(h.version, VERSION);
            assert!(usize::from(h.count) <= MAX_SIGNALS);
            assert_eq!(h.datagram_len(), buf.len());
            assert!(h.time.is_finite());
            let mut out = vec![0.0; usize::from(h.count)];
            assert_eq!(decode_values(buf, &h, &mut out), Ok(()));
            let mut wrong = vec![0.0; usize::from(h.count) + 1];
            assert!(decode_values(buf, &h, &mut wrong).is_err());
        }
        Err(e) => {
            let forged = Header { version: VERSION, flags: 0, sender: 0, count: 3, session: 0, seq: 0, time: 0.0 };
            let mut out = [0.0; 3];
            if buf.len() != HEADER_LEN + 24 {
                assert!(decode_values(buf, &forged, &mut out).is_err());
            }
            let _ = e.to_string();
        }
    }
    for (rx, out) in rxs.iter_mut() {
        let before = rx.last_seq();
        let session = rx.session();
        match rx.accept(buf, out) {
            Ok(h) => {
                assert_eq!(h.sender, rx.expected_sender());
                assert_eq!(usize::from(h.count), rx.expected_count());
                // within a session numbers only grow; a new session only a larger id
                match session {
                    Some(s) if s == h.session => assert!(before.is_none_or(|last| h.seq > last)),
                    Some(s) => assert!(h.session > s),
                    None => {}
                }
                assert_eq!(rx.last_seq(), Some(h.seq));
            }
            Err(_) => assert_eq!((rx.last_seq(), rx.session()), (before, session)),
        }
        assert_balanced(rx.counters());
    }
}

fn receivers() -> Vec<(Receiver, Vec<f64>)> {
    let mut v = Vec::new();
    for sender in 0..2 {
        for count in [0usize, 2, 4] {
            v.push((Receiver::new(sender, count), vec![0.0; count]));
            v.push((Receiver::with_key(sender, count, Some(Key::new(&[sender as u8; 16]).unwrap())), vec![0.0; count]));
        }
    }
    v
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic_and_counters_balance(
        packets in prop::collection::vec(prop::collection::vec(any::<u8>(), 0..2 * MAX_DATAGRAM), 1..4),
    ) {
        let mut rxs = receivers();
        for p in &packets {
            exercise(&mut rxs, p);
        }
        for (rx, _) in &rxs {
            prop_assert_eq!(rx.counters().received, packets.len() as u64);
        }
    }

    #[test]
    fn random_bytes_behind_a_valid_magic_never_panic(
        tail in prop::collection::vec(any::<u8>(), 0..120),
        version_ok in any::<bool>(),
    ) {
        let mut buf = MAGIC.to_vec();
        // v2 and a random rest: lengths, flags (the tag bit), counts all arbitrary
        if version_ok {
            buf.extend_from_slice(&VERSION.to_le_bytes());
        }
        buf.extend_from_slice(&tail);
        exercise(&mut receivers(), &buf);
    }

    #[test]
    fn mutated_datagrams_never_panic_and_counters_balance(
        stream in prop::collection::vec((arb_valid(), arb_mutation()), 1..24),
    ) {
        let mut rxs = receivers();
        for (buf, m) in &stream {
            exercise(&mut rxs, &mutate(buf.clone(), m));
        }
        for (rx, _) in &rxs {
            let c = rx.counters();
            prop_assert_eq!(c.received, stream.len() as u64);
            prop_assert_eq!(c.received, c.accepted + c.dropped());
        }
    }

    #[test]
    fn round_trip_random(
        sender in any::<u32>(),
        seq in any::<u64>(),
        time in any::<f64>().prop_filter("finite", |t| t.is_finite()),
        flags in any::<u16>(),
        raw in prop::collection::vec(any::<u64>(), 0..=MAX_SIGNALS),
    ) {
        let values: Vec<f64> = raw.iter().copied().map(f64::from_bits).collect();
        let buf = datagram(sender, seq, time, flags, &values);
        let (h, out) = decode_all(&buf).unwrap();
        prop_assert_eq!((h.sender, h.seq, h.flags, usize::from(h.count)), (sender, seq, flags & !FLAG_TAGGED, values.len()));
        prop_assert_eq!(h.time.to_bits(), time.to_bits());
        for (a, b) in out.iter().zip(&values) {
            if b.is_nan() {
                prop_assert!(a.is_nan());
            } else {
                prop_assert_eq!(a.to_bits(), b.to_bits());
            }
        }
    }
}
