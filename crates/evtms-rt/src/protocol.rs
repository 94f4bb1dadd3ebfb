//! The X-in-the-loop signal datagram, version 1, and its receive-side filter.
//!
//! One UDP datagram carries a fixed 32-byte little-endian header and `count` f64 signal values.
//! Which value is which signal is not in the datagram: both ends share a configuration that
//! fixes the layout of each direction. The full description, a hex dump and the comparison
//! with the Distributed Co-Simulation Protocol (DCP) are in `docs/xil-protocol.md`.
//!
//! ```text
//! offset size field
//! 0      4    magic b"EVTM"
//! 4      2    protocol version u16 (= 1)
//! 6      2    flags u16 (bit 0: the sender is in its safe state; others 0, ignored on receipt)
//! 8      4    sender id u32
//! 12     2    signal count u16
//! 14     2    reserved u16 (0, ignored on receipt)
//! 16     8    sequence number u64 (starts at 0, +1 per datagram sent by that sender)
//! 24     8    simulation time f64 [s] at which the values hold
//! 32     8*n  values f64
//! ```
//!
//! Everything here works on caller-provided buffers and never allocates. The decoding side
//! never panics on any byte sequence: lengths are checked before any field is read.

use serde::Serialize;
use thiserror::Error;

/// The first four bytes of every datagram: rejects traffic that is not ours.
pub const MAGIC: [u8; 4] = *b"EVTM";
/// The protocol version this module writes and accepts.
pub const VERSION: u16 = 1;
/// Length of the fixed header in bytes; the values start at this offset (8-byte aligned).
pub const HEADER_LEN: usize = 32;
/// Largest number of values one datagram may carry.
pub const MAX_SIGNALS: usize = 256;
/// Largest valid datagram in bytes: the header and [`MAX_SIGNALS`] values.
pub const MAX_DATAGRAM: usize = HEADER_LEN + 8 * MAX_SIGNALS;
/// Flag bit 0: the sender is in its safe state (its outputs are safe substitutes, not live values).
pub const FLAG_SAFE_STATE: u16 = 1;

const OFF_MAGIC: usize = 0;
const OFF_VERSION: usize = 4;
const OFF_FLAGS: usize = 6;
const OFF_SENDER: usize = 8;
const OFF_COUNT: usize = 12;
const OFF_RESERVED: usize = 14;
const OFF_SEQ: usize = 16;
const OFF_TIME: usize = 24;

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
    /// Sequence number: 0 for the first datagram of a sender run, +1 per datagram.
    pub seq: u64,
    /// Simulation time of the sender, in seconds, at which the values hold (finite).
    pub time: f64,
}

impl Header {
    /// Whether the sender declared itself in its safe state ([`FLAG_SAFE_STATE`]).
    pub fn safe_state(&self) -> bool {
        self.flags & FLAG_SAFE_STATE != 0
    }

    /// Length in bytes of the datagram this header describes.
    pub fn datagram_len(&self) -> usize {
        datagram_len(usize::from(self.count))
    }
}

/// Length in bytes of a datagram carrying `count` values.
pub const fn datagram_len(count: usize) -> usize {
    HEADER_LEN + 8 * count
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
    /// The length is not the header plus 8 bytes per declared value.
    #[error("datagram declares {declared} bytes but has {len}")]
    LengthMismatch {
        /// Length implied by the declared count, in bytes.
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

/// Encode one datagram into `buf` without allocating; returns its length in bytes.
///
/// `flags` is written as given (bits other than [`FLAG_SAFE_STATE`] should be 0). Values may be
/// any f64, NaN and infinities included; their bits are written unchanged. Bytes of `buf` past
/// the returned length are left untouched; on error nothing is written.
pub fn encode(
    sender: u32,
    seq: u64,
    time: f64,
    flags: u16,
    values: &[f64],
    buf: &mut [u8],
) -> Result<usize, EncodeError> {
    let count = values.len();
    if count > MAX_SIGNALS {
        return Err(EncodeError::TooManySignals { count });
    }
    if !time.is_finite() {
        return Err(EncodeError::NonFiniteTime);
    }
    let needed = datagram_len(count);
    let Some(out) = buf.get_mut(..needed) else {
        return Err(EncodeError::BufferTooSmall { needed, available: buf.len() });
    };
    let (header, payload) = out.split_at_mut(HEADER_LEN);
    header[OFF_MAGIC..OFF_VERSION].copy_from_slice(&MAGIC);
    header[OFF_VERSION..OFF_FLAGS].copy_from_slice(&VERSION.to_le_bytes());
    header[OFF_FLAGS..OFF_SENDER].copy_from_slice(&flags.to_le_bytes());
    header[OFF_SENDER..OFF_COUNT].copy_from_slice(&sender.to_le_bytes());
    // count <= MAX_SIGNALS = 256 fits u16
    header[OFF_COUNT..OFF_RESERVED].copy_from_slice(&(count as u16).to_le_bytes());
    header[OFF_RESERVED..OFF_SEQ].copy_from_slice(&0u16.to_le_bytes());
    header[OFF_SEQ..OFF_TIME].copy_from_slice(&seq.to_le_bytes());
    header[OFF_TIME..HEADER_LEN].copy_from_slice(&time.to_le_bytes());
    let (chunks, _) = payload.as_chunks_mut::<8>();
    for (chunk, v) in chunks.iter_mut().zip(values) {
        *chunk = v.to_le_bytes();
    }
    Ok(needed)
}

/// The `N` bytes at `off`, or `Short` if the buffer ends before (never after the length checks).
fn field<const N: usize>(buf: &[u8], off: usize) -> Result<[u8; N], DecodeError> {
    buf.get(off..off + N).and_then(|s| s.try_into().ok()).ok_or(DecodeError::Short { len: buf.len() })
}

/// Check a datagram and decode its header.
///
/// The checks, in order: at most [`MAX_DATAGRAM`] bytes (`Oversized`), at least the header
/// (`Short`), [`MAGIC`] (`BadMagic`), [`VERSION`] (`BadVersion`), count at most [`MAX_SIGNALS`]
/// (`TooManySignals`), length exactly header plus 8 bytes per value (`LengthMismatch`), finite
/// time (`NonFiniteTime`). The reserved field and undefined flag bits are not checked.
/// Non-finite values in the payload are not an error here.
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
    let declared = datagram_len(usize::from(count));
    if len != declared {
        return Err(DecodeError::LengthMismatch { declared, len });
    }
    let seq = u64::from_le_bytes(field(buf, OFF_SEQ)?);
    let time = f64::from_le_bytes(field(buf, OFF_TIME)?);
    if !time.is_finite() {
        return Err(DecodeError::NonFiniteTime);
    }
    Ok(Header { version, flags, sender, count, seq, time })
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
    let declared = datagram_len(count);
    if buf.len() != declared {
        return Err(DecodeError::LengthMismatch { declared, len: buf.len() });
    }
    if out.len() != count {
        return Err(DecodeError::OutputLength { expected: count, found: out.len() });
    }
    let payload = buf.get(HEADER_LEN..).unwrap_or_default();
    let (chunks, _) = payload.as_chunks::<8>();
    for (v, chunk) in out.iter_mut().zip(chunks) {
        *v = f64::from_le_bytes(*chunk);
    }
    Ok(())
}

/// Why [`Receiver::accept`] dropped a datagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Drop {
    /// Too short, foreign magic, length not matching the declared count, count above
    /// [`MAX_SIGNALS`], or non-finite time.
    Malformed,
    /// Longer than [`MAX_DATAGRAM`].
    Oversized,
    /// Another protocol version.
    WrongVersion,
    /// Well formed, but from another sender than the configured peer.
    WrongSender,
    /// From the configured peer, but with another number of values than configured.
    WrongCount,
    /// Same sequence number as the last accepted datagram.
    Duplicate,
    /// Sequence number below the last accepted one (late, reordered, or a restarted peer).
    OutOfOrder,
}

impl From<DecodeError> for Drop {
    fn from(e: DecodeError) -> Self {
        match e {
            DecodeError::Oversized { .. } => Drop::Oversized,
            DecodeError::BadVersion { .. } => Drop::WrongVersion,
            DecodeError::Short { .. }
            | DecodeError::BadMagic
            | DecodeError::LengthMismatch { .. }
            | DecodeError::TooManySignals { .. }
            | DecodeError::NonFiniteTime
            | DecodeError::OutputLength { .. } => Drop::Malformed,
        }
    }
}

/// Counts of what a [`Receiver`] saw. `received == accepted + dropped()` always holds;
/// `lost` is not a drop count but the number of sequence numbers skipped between accepted
/// datagrams.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Counters {
    /// Datagrams given to [`Receiver::accept`].
    pub received: u64,
    /// Datagrams accepted.
    pub accepted: u64,
    /// Dropped as [`Drop::Malformed`].
    pub malformed: u64,
    /// Dropped as [`Drop::Oversized`].
    pub oversized: u64,
    /// Dropped as [`Drop::WrongVersion`].
    pub wrong_version: u64,
    /// Dropped as [`Drop::WrongSender`].
    pub wrong_sender: u64,
    /// Dropped as [`Drop::WrongCount`].
    pub wrong_count: u64,
    /// Dropped as [`Drop::Duplicate`].
    pub duplicates: u64,
    /// Dropped as [`Drop::OutOfOrder`].
    pub out_of_order: u64,
    /// Sequence numbers skipped by accepted datagrams (`seq - last - 1` summed over gaps).
    /// A skipped datagram that arrives later is also counted in `out_of_order`.
    pub lost: u64,
}

impl Counters {
    /// Sum of all drop counters (everything received and not accepted).
    pub fn dropped(&self) -> u64 {
        self.malformed
            + self.oversized
            + self.wrong_version
            + self.wrong_sender
            + self.wrong_count
            + self.duplicates
            + self.out_of_order
    }

    fn count(&mut self, reason: Drop) {
        let c = match reason {
            Drop::Malformed => &mut self.malformed,
            Drop::Oversized => &mut self.oversized,
            Drop::WrongVersion => &mut self.wrong_version,
            Drop::WrongSender => &mut self.wrong_sender,
            Drop::WrongCount => &mut self.wrong_count,
            Drop::Duplicate => &mut self.duplicates,
            Drop::OutOfOrder => &mut self.out_of_order,
        };
        *c += 1;
    }
}

/// The receive side of one direction: accepts only well-formed datagrams of the configured
/// peer with the configured number of values, in strictly increasing sequence order, and
/// counts every reason for dropping one.
///
/// The first datagram after [`Receiver::new`] or [`Receiver::reset`] is accepted whatever its
/// sequence number (the peer may have started before us); nothing is counted lost for it.
#[derive(Debug, Clone)]
pub struct Receiver {
    expected_sender: u32,
    expected_count: usize,
    last_seq: Option<u64>,
    counters: Counters,
}

impl Receiver {
    /// A receiver for datagrams of `expected_sender` carrying `expected_count` values.
    ///
    /// # Panics
    /// If `expected_count > MAX_SIGNALS` (a configuration error: no datagram could match).
    pub fn new(expected_sender: u32, expected_count: usize) -> Self {
        assert!(expected_count <= MAX_SIGNALS, "expected_count {expected_count} exceeds MAX_SIGNALS {MAX_SIGNALS}");
        Self { expected_sender, expected_count, last_seq: None, counters: Counters::default() }
    }

    /// Check one received datagram. When accepted, its values are copied into `out` and its
    /// header returned; when dropped, the reason is counted and returned and `out` is left
    /// untouched.
    ///
    /// Duplicates (`seq == last`) and out-of-order datagrams (`seq < last`) are dropped; a gap
    /// (`seq > last + 1`) is accepted and the skipped sequence numbers counted in `lost`.
    ///
    /// # Panics
    /// If `out.len() != expected_count`. This depends only on the caller, never on the
    /// datagram: no byte sequence in `buf` can make this function panic.
    pub fn accept(&mut self, buf: &[u8], out: &mut [f64]) -> Result<Header, Drop> {
        assert_eq!(out.len(), self.expected_count, "output slice length must equal the expected count");
        self.counters.received += 1;
        let result = self.check(buf, out);
        match result {
            Ok(_) => self.counters.accepted += 1,
            Err(reason) => self.counters.count(reason),
        }
        result
    }

    fn check(&mut self, buf: &[u8], out: &mut [f64]) -> Result<Header, Drop> {
        let header = decode_header(buf)?;
        if header.sender != self.expected_sender {
            return Err(Drop::WrongSender);
        }
        if usize::from(header.count) != self.expected_count {
            return Err(Drop::WrongCount);
        }
        let skipped = match self.last_seq {
            None => 0,
            Some(last) if header.seq == last => return Err(Drop::Duplicate),
            Some(last) if header.seq < last => return Err(Drop::OutOfOrder),
            Some(last) => header.seq - last - 1,
        };
        decode_values(buf, &header, out)?;
        self.counters.lost = self.counters.lost.saturating_add(skipped);
        self.last_seq = Some(header.seq);
        Ok(header)
    }

    /// What has been received, accepted, dropped and lost so far.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// Forget the last sequence number (the peer restarted): the next datagram is accepted
    /// whatever its sequence number. The counters are kept.
    pub fn reset(&mut self) {
        self.last_seq = None;
    }

    /// Sequence number of the last accepted datagram, `None` before the first one or after
    /// [`Receiver::reset`].
    pub fn last_seq(&self) -> Option<u64> {
        self.last_seq
    }

    /// The sender id this receiver accepts.
    pub fn expected_sender(&self) -> u32 {
        self.expected_sender
    }

    /// The number of values this receiver accepts.
    pub fn expected_count(&self) -> usize {
        self.expected_count
    }
}

/// The send side of one direction: the sender id and the next sequence number.
#[derive(Debug, Clone)]
pub struct Sender {
    sender: u32,
    next_seq: u64,
}

impl Sender {
    /// A sender with id `sender` whose first datagram has sequence number 0.
    pub fn new(sender: u32) -> Self {
        Self { sender, next_seq: 0 }
    }

    /// Encode the next datagram into `buf` (see [`encode`]); the sequence number advances only
    /// when encoding succeeds.
    pub fn encode(&mut self, time: f64, flags: u16, values: &[f64], buf: &mut [u8]) -> Result<usize, EncodeError> {
        let n = encode(self.sender, self.next_seq, time, flags, values, buf)?;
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_are_consistent() {
        assert_eq!(HEADER_LEN, 32);
        assert_eq!(MAX_DATAGRAM, 2080);
        assert!(MAX_SIGNALS <= usize::from(u16::MAX));
        assert_eq!(datagram_len(MAX_SIGNALS), MAX_DATAGRAM);
    }

    #[test]
    fn field_past_the_end_is_short_not_a_panic() {
        let buf = [0u8; 3];
        assert_eq!(field::<4>(&buf, 0), Err(DecodeError::Short { len: 3 }));
        assert_eq!(field::<2>(&buf, 2), Err(DecodeError::Short { len: 3 }));
        assert_eq!(field::<2>(&buf, 1), Ok([0, 0]));
    }

    #[test]
    fn every_decode_error_maps_to_a_drop() {
        assert_eq!(Drop::from(DecodeError::Oversized { len: 5000 }), Drop::Oversized);
        assert_eq!(Drop::from(DecodeError::BadVersion { found: 2 }), Drop::WrongVersion);
        for e in [
            DecodeError::Short { len: 0 },
            DecodeError::BadMagic,
            DecodeError::LengthMismatch { declared: 40, len: 48 },
            DecodeError::TooManySignals { count: 300 },
            DecodeError::NonFiniteTime,
        ] {
            assert_eq!(Drop::from(e), Drop::Malformed);
        }
    }

    #[test]
    fn sender_advances_only_on_success() {
        let mut s = Sender::new(9);
        let mut buf = [0u8; 48];
        assert_eq!(s.encode(0.0, 0, &[1.0, 2.0], &mut buf), Ok(48));
        assert_eq!(s.next_seq(), 1);
        assert_eq!(s.encode(f64::NAN, 0, &[1.0, 2.0], &mut buf), Err(EncodeError::NonFiniteTime));
        assert_eq!(s.next_seq(), 1);
        assert_eq!(decode_header(&buf).map(|h| (h.sender, h.seq)), Ok((9, 0)));
    }
}
