//! The X-in-the-loop signal datagram, version 2 (EVTM v2), and its send side.
//!
//! One UDP datagram carries a fixed 40-byte little-endian header, `count` f64 signal values
//! and, on a keyed link, a 32-byte HMAC-SHA256 tag over everything before it. Which value is
//! which signal is not in the datagram: both ends share a configuration that fixes the layout
//! of each direction. The full description, a hex dump and the comparison with the
//! Distributed Co-Simulation Protocol (DCP) are in `docs/xil-protocol.md`.
//!
//! ```text
//! offset size field
//! 0      4    magic b"EVTM"
//! 4      2    protocol version u16 (= 2)
//! 6      2    flags u16 (bit 0 safe state, bit 1 new session, bit 2 tagged; others 0, ignored)
//! 8      4    sender id u32
//! 12     2    signal count u16
//! 14     2    reserved u16 (0, ignored on receipt)
//! 16     8    session id u64 (fresh, and larger, at every start of the sender)
//! 24     8    sequence number u64 (starts at 0 in each session, +1 per datagram)
//! 32     8    simulation time f64 [s] at which the values hold
//! 40     8*n  values f64
//! 40+8n  32   HMAC-SHA256 tag of bytes 0..40+8n (only with the tagged flag)
//! ```
//!
//! Everything here works on caller-provided buffers and never allocates. The decoding side
//! never panics on any byte sequence: lengths are checked before any field is read. The
//! receive-side filter is [`crate::receiver`] (re-exported here).

use crate::auth::{Key, TAG_LEN};
use std::sync::atomic::{AtomicU64, Ordering};
use thiserror::Error;

pub use crate::receiver::{Counters, Drop, RESYNC_RUN, Receiver, SEQ_WINDOW};

/// The first four bytes of every datagram: rejects traffic that is not ours.
pub const MAGIC: [u8; 4] = *b"EVTM";
/// The protocol version this module writes and accepts.
pub const VERSION: u16 = 2;
/// Length of the fixed header in bytes; the values start at this offset (8-byte aligned).
pub const HEADER_LEN: usize = 40;
/// Largest number of values one datagram may carry.
pub const MAX_SIGNALS: usize = 256;
/// Largest valid datagram in bytes: the header, [`MAX_SIGNALS`] values and a tag.
pub const MAX_DATAGRAM: usize = HEADER_LEN + 8 * MAX_SIGNALS + TAG_LEN;
/// Flag bit 0: the sender is in its safe state (its outputs are safe substitutes, not live values).
pub const FLAG_SAFE_STATE: u16 = 1;
/// Flag bit 1: the sender started a new session (set on the first [`SEQ_WINDOW`] datagrams of
/// each session); a receiver follows a new session only when this flag is set.
pub const FLAG_NEW_SESSION: u16 = 2;
/// Flag bit 2: a [`TAG_LEN`]-byte HMAC-SHA256 tag follows the values.
pub const FLAG_TAGGED: u16 = 4;
/// Offset of the simulation time (f64) in the header (the split SiL's shim shifts it).
pub const TIME_OFFSET: usize = OFF_TIME;

const OFF_MAGIC: usize = 0;
const OFF_VERSION: usize = 4;
const OFF_FLAGS: usize = 6;
const OFF_SENDER: usize = 8;
const OFF_COUNT: usize = 12;
const OFF_RESERVED: usize = 14;
const OFF_SESSION: usize = 16;
const OFF_SEQ: usize = 24;
const OFF_TIME: usize = 32;

/// The decoded fixed header of a datagram.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Header {
    /// Protocol version (always [`VERSION`] once decoded).
    pub version: u16,
    /// Flag bits as received, including bits this version does not define.
    pub flags: u16,
    /// Identifier of the sending node, fixed by the shared configuration.
    pub sender: u32,
    /// Number of f64 values after the header.
    pub count: u16,
    /// Session of the sender: a new, larger one at each start of the sender.
    pub session: u64,
    /// Sequence number: 0 for the first datagram of a session, +1 per datagram.
    pub seq: u64,
    /// Simulation time of the sender, in seconds, at which the values hold (finite).
    pub time: f64,
}

impl Header {
    /// Whether the sender declared itself in its safe state ([`FLAG_SAFE_STATE`]).
    pub fn safe_state(&self) -> bool {
        self.flags & FLAG_SAFE_STATE != 0
    }

    /// Whether the sender declared a new session ([`FLAG_NEW_SESSION`]).
    pub fn new_session(&self) -> bool {
        self.flags & FLAG_NEW_SESSION != 0
    }

    /// Whether a tag follows the values ([`FLAG_TAGGED`]).
    pub fn tagged(&self) -> bool {
        self.flags & FLAG_TAGGED != 0
    }

    /// Length in bytes of the datagram this header describes.
    pub fn datagram_len(&self) -> usize {
        datagram_len(usize::from(self.count), self.tagged())
    }
}

/// Length in bytes of a datagram carrying `count` values, with a tag or without.
pub const fn datagram_len(count: usize, tagged: bool) -> usize {
    HEADER_LEN + 8 * count + if tagged { TAG_LEN } else { 0 }
}

/// Why a datagram could not be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum EncodeError {
    /// More than [`MAX_SIGNALS`] values.
    #[error("{count} values exceed the maximum of {MAX_SIGNALS} per datagram")]
    TooManySignals {
        /// The number of values given.
        count: usize,
    },
    /// The output buffer cannot hold the datagram.
    #[error("buffer of {available} bytes is too small for a datagram of {needed} bytes")]
    BufferTooSmall {
        /// Bytes the datagram needs.
        needed: usize,
        /// Bytes the buffer has.
        available: usize,
    },
    /// The simulation time is NaN or infinite.
    #[error("simulation time is not finite")]
    NonFiniteTime,
}

/// Why a datagram was rejected while decoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum DecodeError {
    /// Shorter than the header.
    #[error("datagram of {len} bytes is shorter than the {HEADER_LEN}-byte header")]
    Short {
        /// Length of the datagram.
        len: usize,
    },
    /// Longer than [`MAX_DATAGRAM`].
    #[error("datagram of {len} bytes exceeds the maximum of {MAX_DATAGRAM} bytes")]
    Oversized {
        /// Length of the datagram.
        len: usize,
    },
    /// The first four bytes are not [`MAGIC`].
    #[error("bad magic: not an evtms datagram")]
    BadMagic,
    /// The version field is not [`VERSION`].
    #[error("protocol version {found} is not the supported version {VERSION}")]
    BadVersion {
        /// The version found in the datagram.
        found: u16,
    },
    /// The length is not the header plus 8 bytes per declared value (plus the tag).
    #[error("datagram declares {declared} bytes but has {len}")]
    LengthMismatch {
        /// Length implied by the declared count and flags, in bytes.
        declared: usize,
        /// Actual length, in bytes.
        len: usize,
    },
    /// The declared count exceeds [`MAX_SIGNALS`].
    #[error("declared count {count} exceeds the maximum of {MAX_SIGNALS}")]
    TooManySignals {
        /// The declared count.
        count: usize,
    },
    /// The simulation time is NaN or infinite.
    #[error("simulation time is not finite")]
    NonFiniteTime,
    /// The output slice given to [`decode_values`] does not have `header.count` elements
    /// (a caller error, not a property of the datagram).
    #[error("output slice has {found} elements, the datagram has {expected} values")]
    OutputLength {
        /// The number of values in the datagram.
        expected: usize,
        /// The length of the output slice.
        found: usize,
    },
}

/// The header fields a sender chooses for one datagram.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// sender id
    pub sender: u32,
    /// session id
    pub session: u64,
    /// sequence number within the session
    pub seq: u64,
    /// simulation time \[s\]
    pub time: f64,
    /// flags ([`FLAG_SAFE_STATE`], [`FLAG_NEW_SESSION`]); [`FLAG_TAGGED`] is set from the key
    pub flags: u16,
}

/// Encode one datagram into `buf` without allocating; returns its length in bytes.
///
/// With a `key` the [`FLAG_TAGGED`] bit is set and the HMAC-SHA256 tag appended; without, the
/// bit is cleared. Values may be any f64, NaN and infinities included; their bits are written
/// unchanged. Bytes of `buf` past the returned length are left untouched; on error nothing is
/// written.
pub fn encode_frame(frame: &Frame, values: &[f64], key: Option<&Key>, buf: &mut [u8]) -> Result<usize, EncodeError> {
    let count = values.len();
    if count > MAX_SIGNALS {
        return Err(EncodeError::TooManySignals { count });
    }
    if !frame.time.is_finite() {
        return Err(EncodeError::NonFiniteTime);
    }
    let needed = datagram_len(count, key.is_some());
    let Some(out) = buf.get_mut(..needed) else {
        return Err(EncodeError::BufferTooSmall { needed, available: buf.len() });
    };
    let flags = if key.is_some() { frame.flags | FLAG_TAGGED } else { frame.flags & !FLAG_TAGGED };
    let body_len = datagram_len(count, false);
    let (body, tag) = out.split_at_mut(body_len);
    let (header, payload) = body.split_at_mut(HEADER_LEN);
    header[OFF_MAGIC..OFF_VERSION].copy_from_slice(&MAGIC);
    header[OFF_VERSION..OFF_FLAGS].copy_from_slice(&VERSION.to_le_bytes());
    header[OFF_FLAGS..OFF_SENDER].copy_from_slice(&flags.to_le_bytes());
    header[OFF_SENDER..OFF_COUNT].copy_from_slice(&frame.sender.to_le_bytes());
    // count <= MAX_SIGNALS = 256 fits u16
    header[OFF_COUNT..OFF_RESERVED].copy_from_slice(&(count as u16).to_le_bytes());
    header[OFF_RESERVED..OFF_SESSION].copy_from_slice(&0u16.to_le_bytes());
    header[OFF_SESSION..OFF_SEQ].copy_from_slice(&frame.session.to_le_bytes());
    header[OFF_SEQ..OFF_TIME].copy_from_slice(&frame.seq.to_le_bytes());
    header[OFF_TIME..HEADER_LEN].copy_from_slice(&frame.time.to_le_bytes());
    let (chunks, _) = payload.as_chunks_mut::<8>();
    for (chunk, v) in chunks.iter_mut().zip(values) {
        *chunk = v.to_le_bytes();
    }
    if let Some(k) = key {
        tag.copy_from_slice(&k.tag(body));
    }
    Ok(needed)
}

/// Encode an untagged datagram of session 0 (tests and tools; a running link uses [`Sender`]).
pub fn encode(
    sender: u32,
    seq: u64,
    time: f64,
    flags: u16,
    values: &[f64],
    buf: &mut [u8],
) -> Result<usize, EncodeError> {
    encode_frame(&Frame { sender, session: 0, seq, time, flags }, values, None, buf)
}

/// The `N` bytes at `off`, or `Short` if the buffer ends before (never after the length checks).
fn field<const N: usize>(buf: &[u8], off: usize) -> Result<[u8; N], DecodeError> {
    buf.get(off..off + N).and_then(|s| s.try_into().ok()).ok_or(DecodeError::Short { len: buf.len() })
}

/// Check a datagram and decode its header.
///
/// The checks, in order: at most [`MAX_DATAGRAM`] bytes (`Oversized`), at least the header
/// (`Short`), [`MAGIC`] (`BadMagic`), [`VERSION`] (`BadVersion`), count at most [`MAX_SIGNALS`]
/// (`TooManySignals`), length exactly header plus 8 bytes per value plus the tag when flagged
/// (`LengthMismatch`), finite time (`NonFiniteTime`). The reserved field and undefined flag
/// bits are not checked, nor is the tag (see [`verify_tag`]). Non-finite values in the payload
/// are not an error here.
pub fn decode_header(buf: &[u8]) -> Result<Header, DecodeError> {
    let len = buf.len();
    if len > MAX_DATAGRAM {
        return Err(DecodeError::Oversized { len });
    }
    if len < HEADER_LEN {
        return Err(DecodeError::Short { len });
    }
    if field::<4>(buf, OFF_MAGIC)? != MAGIC {
        return Err(DecodeError::BadMagic);
    }
    let version = u16::from_le_bytes(field(buf, OFF_VERSION)?);
    if version != VERSION {
        return Err(DecodeError::BadVersion { found: version });
    }
    let flags = u16::from_le_bytes(field(buf, OFF_FLAGS)?);
    let sender = u32::from_le_bytes(field(buf, OFF_SENDER)?);
    let count = u16::from_le_bytes(field(buf, OFF_COUNT)?);
    if usize::from(count) > MAX_SIGNALS {
        return Err(DecodeError::TooManySignals { count: usize::from(count) });
    }
    let declared = datagram_len(usize::from(count), flags & FLAG_TAGGED != 0);
    if len != declared {
        return Err(DecodeError::LengthMismatch { declared, len });
    }
    let session = u64::from_le_bytes(field(buf, OFF_SESSION)?);
    let seq = u64::from_le_bytes(field(buf, OFF_SEQ)?);
    let time = f64::from_le_bytes(field(buf, OFF_TIME)?);
    if !time.is_finite() {
        return Err(DecodeError::NonFiniteTime);
    }
    Ok(Header { version, flags, sender, count, session, seq, time })
}

/// Whether the tag of a tagged datagram `buf` (with its `header` from [`decode_header`]) is
/// the HMAC-SHA256 of the rest under `key`. False for an untagged datagram or a length that
/// does not match the header; never panics.
pub fn verify_tag(buf: &[u8], header: &Header, key: &Key) -> bool {
    if !header.tagged() || buf.len() != header.datagram_len() {
        return false;
    }
    let (body, tag) = buf.split_at(buf.len() - TAG_LEN);
    key.verify(body, tag)
}

/// Copy the values of a datagram into `out` (`out.len() == header.count`), bit for bit.
///
/// `header` should come from [`decode_header`] on the same `buf`; the length is checked again,
/// so a mismatched header gives an error, never a panic or an out-of-bounds read. `out` is left
/// untouched on error.
pub fn decode_values(buf: &[u8], header: &Header, out: &mut [f64]) -> Result<(), DecodeError> {
    let count = usize::from(header.count);
    if count > MAX_SIGNALS {
        return Err(DecodeError::TooManySignals { count });
    }
    let declared = datagram_len(count, header.tagged());
    if buf.len() != declared {
        return Err(DecodeError::LengthMismatch { declared, len: buf.len() });
    }
    if out.len() != count {
        return Err(DecodeError::OutputLength { expected: count, found: out.len() });
    }
    let payload = buf.get(HEADER_LEN..HEADER_LEN + 8 * count).unwrap_or_default();
    let (chunks, _) = payload.as_chunks::<8>();
    for (v, chunk) in out.iter_mut().zip(chunks) {
        *v = f64::from_le_bytes(*chunk);
    }
    Ok(())
}

/// A fresh session id: the wall-clock time in microseconds since the Unix epoch, and larger
/// than any earlier id of this process. A sender restarted later gets a larger id, so a
/// receiver can tell a new session from a replayed old one.
pub fn fresh_session_id() -> u64 {
    static LAST: AtomicU64 = AtomicU64::new(0);
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_micros().min(u128::from(u64::MAX)) as u64)
        .unwrap_or(1);
    let prev = LAST.fetch_max(now, Ordering::Relaxed);
    if prev >= now {
        // two senders in the same microsecond: one more than the last
        LAST.fetch_add(1, Ordering::Relaxed) + 1
    } else {
        now
    }
}

/// The send side of one direction: sender id, session, the next sequence number, the key.
#[derive(Debug, Clone)]
pub struct Sender {
    sender: u32,
    session: u64,
    next_seq: u64,
    key: Option<Key>,
}

impl Sender {
    /// A sender with id `sender` in a fresh session ([`fresh_session_id`]), untagged, whose
    /// first datagram has sequence number 0.
    pub fn new(sender: u32) -> Self {
        Self::with_session(sender, fresh_session_id(), None)
    }

    /// A sender with a given session and an optional key.
    pub fn with_session(sender: u32, session: u64, key: Option<Key>) -> Self {
        Self { sender, session, next_seq: 0, key }
    }

    /// Encode the next datagram into `buf` (see [`encode_frame`]); [`FLAG_NEW_SESSION`] is
    /// added to the first [`SEQ_WINDOW`] datagrams of the session. The sequence number
    /// advances only when encoding succeeds.
    pub fn encode(&mut self, time: f64, flags: u16, values: &[f64], buf: &mut [u8]) -> Result<usize, EncodeError> {
        let flags = if self.next_seq < SEQ_WINDOW { flags | FLAG_NEW_SESSION } else { flags & !FLAG_NEW_SESSION };
        let frame = Frame { sender: self.sender, session: self.session, seq: self.next_seq, time, flags };
        let n = encode_frame(&frame, values, self.key.as_ref(), buf)?;
        self.next_seq += 1;
        Ok(n)
    }

    /// The sequence number the next datagram will carry.
    pub fn next_seq(&self) -> u64 {
        self.next_seq
    }

    /// This sender's id.
    pub fn id(&self) -> u32 {
        self.sender
    }

    /// This sender's session.
    pub fn session(&self) -> u64 {
        self.session
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_are_consistent() {
        assert_eq!(HEADER_LEN, 40);
        assert_eq!(MAX_DATAGRAM, 2120);
        assert!(MAX_SIGNALS <= usize::from(u16::MAX));
        assert_eq!(datagram_len(MAX_SIGNALS, true), MAX_DATAGRAM);
    }

    #[test]
    fn field_past_the_end_is_short_not_a_panic() {
        let buf = [0u8; 3];
        assert_eq!(field::<4>(&buf, 0), Err(DecodeError::Short { len: 3 }));
        assert_eq!(field::<2>(&buf, 2), Err(DecodeError::Short { len: 3 }));
        assert_eq!(field::<2>(&buf, 1), Ok([0, 0]));
    }

    #[test]
    fn sender_advances_only_on_success_and_flags_its_new_session() {
        let mut s = Sender::with_session(9, 77, None);
        let mut buf = [0u8; 56];
        assert_eq!(s.encode(0.0, 0, &[1.0, 2.0], &mut buf), Ok(56));
        assert_eq!(s.next_seq(), 1);
        assert_eq!(s.encode(f64::NAN, 0, &[1.0, 2.0], &mut buf), Err(EncodeError::NonFiniteTime));
        assert_eq!(s.next_seq(), 1);
        let h = decode_header(&buf).unwrap();
        assert_eq!((h.sender, h.session, h.seq, h.new_session(), h.tagged()), (9, 77, 0, true, false));
        s.next_seq = SEQ_WINDOW;
        s.encode(0.0, 0, &[1.0, 2.0], &mut buf).unwrap();
        assert!(!decode_header(&buf).unwrap().new_session());
    }

    #[test]
    fn session_ids_only_grow() {
        let a = fresh_session_id();
        let b = fresh_session_id();
        assert!(b > a && a > 1_700_000_000_000_000, "{a} {b}");
    }
}
