//! The receive-side filter of one direction of the link: accepts only well-formed,
//! authentic datagrams of the configured peer with the configured number of values, of its
//! current session, in increasing sequence order within a window ahead of the last one, and
//! counts every reason for dropping one.

use crate::auth::Key;
use crate::protocol::{DecodeError, Header, decode_header, decode_values, verify_tag};
use serde::Serialize;

/// How far ahead of the last accepted sequence number a datagram may be (4.1 s at 1 kHz):
/// one far beyond it is dropped as [`Drop::TooFarAhead`], so a single forged number cannot
/// push the window away from the real peer.
pub const SEQ_WINDOW: u64 = 4096;
/// Consecutive sequence numbers beyond the window after which the receiver follows them (the
/// real peer after an outage longer than the window; on a keyed link only the peer can send
/// them).
pub const RESYNC_RUN: u32 = 8;

/// Why [`Receiver::accept`] dropped a datagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Drop {
    /// Too short, foreign magic, length not matching the declared count, count above
    /// `MAX_SIGNALS`, or non-finite time.
    Malformed,
    /// Longer than `MAX_DATAGRAM`.
    Oversized,
    /// Another protocol version.
    WrongVersion,
    /// Well formed, but from another sender than the configured peer.
    WrongSender,
    /// From the configured peer, but with another number of values than configured.
    WrongCount,
    /// A keyed link and a wrong or missing tag (forged, corrupted, or a peer without the key),
    /// or a tagged datagram on a link without a key.
    AuthFailed,
    /// Another session than the current one, not a valid start of a newer one (a replay of an
    /// old session, or a new session without [`crate::protocol::FLAG_NEW_SESSION`]).
    WrongSession,
    /// Same sequence number as the last accepted datagram.
    Duplicate,
    /// Sequence number below the last accepted one (late, reordered, or replayed).
    OutOfOrder,
    /// Sequence number more than [`SEQ_WINDOW`] ahead of the last accepted one.
    TooFarAhead,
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
/// datagrams; `restarts` and `resyncs` count accepted datagrams that began a new session or
/// followed the peer past the window.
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
    /// Dropped as [`Drop::AuthFailed`] (spoofed or corrupted on a keyed link).
    pub auth_failed: u64,
    /// Dropped as [`Drop::WrongSession`] (replays of another session).
    pub wrong_session: u64,
    /// Dropped as [`Drop::Duplicate`].
    pub duplicates: u64,
    /// Dropped as [`Drop::OutOfOrder`] (late, reordered or replayed).
    pub out_of_order: u64,
    /// Dropped as [`Drop::TooFarAhead`].
    pub too_far_ahead: u64,
    /// Sequence numbers skipped by accepted datagrams (`seq - last - 1` summed over gaps).
    /// A skipped datagram that arrives later is also counted in `out_of_order`.
    pub lost: u64,
    /// New sessions of the peer followed (it restarted, and said so).
    pub restarts: u64,
    /// Times the receiver followed [`RESYNC_RUN`] consecutive datagrams beyond the window.
    pub resyncs: u64,
}

impl Counters {
    /// Sum of all drop counters (everything received and not accepted).
    pub fn dropped(&self) -> u64 {
        self.malformed
            + self.oversized
            + self.wrong_version
            + self.wrong_sender
            + self.wrong_count
            + self.auth_failed
            + self.wrong_session
            + self.duplicates
            + self.out_of_order
            + self.too_far_ahead
    }

    fn count(&mut self, reason: Drop) {
        let c = match reason {
            Drop::Malformed => &mut self.malformed,
            Drop::Oversized => &mut self.oversized,
            Drop::WrongVersion => &mut self.wrong_version,
            Drop::WrongSender => &mut self.wrong_sender,
            Drop::WrongCount => &mut self.wrong_count,
            Drop::AuthFailed => &mut self.auth_failed,
            Drop::WrongSession => &mut self.wrong_session,
            Drop::Duplicate => &mut self.duplicates,
            Drop::OutOfOrder => &mut self.out_of_order,
            Drop::TooFarAhead => &mut self.too_far_ahead,
        };
        *c += 1;
    }
}

/// The receive side of one direction.
///
/// The first datagram after [`Receiver::new`] or [`Receiver::reset`] is accepted whatever its
/// session and sequence number (the peer may have started before us); nothing is counted lost
/// for it. After that, the receiver accepts:
/// - in the current session, sequence numbers in `last + 1 ..= last + SEQ_WINDOW` (gaps are
///   counted in `lost`), or [`RESYNC_RUN`] consecutive ones beyond that window;
/// - a new session only when its datagram carries `FLAG_NEW_SESSION`, a session id larger
///   than the current one and a sequence number below [`SEQ_WINDOW`]; or, while the start of
///   the current session has not been seen (the receiver locked onto a session already under
///   way, which may have been a replayed recording), any larger session id: a recording can
///   only hold sessions older than the peer's current one.
///
/// With a key, every datagram must carry a valid HMAC-SHA256 tag, checked before any of the
/// rules above looks at it.
#[derive(Debug, Clone)]
pub struct Receiver {
    expected_sender: u32,
    expected_count: usize,
    key: Option<Key>,
    session: Option<u64>,
    last_seq: Option<u64>,
    /// whether the current session's start (a datagram flagged as a new session) was accepted
    start_seen: bool,
    /// last sequence number seen beyond the window, and how many consecutive ones led to it
    ahead: Option<(u64, u32)>,
    counters: Counters,
}

impl Receiver {
    /// A receiver for untagged datagrams of `expected_sender` carrying `expected_count` values.
    ///
    /// # Panics
    /// If `expected_count > MAX_SIGNALS` (a configuration error: no datagram could match).
    pub fn new(expected_sender: u32, expected_count: usize) -> Self {
        Self::with_key(expected_sender, expected_count, None)
    }

    /// A receiver that, with a `key`, accepts only datagrams tagged with it.
    ///
    /// # Panics
    /// If `expected_count > MAX_SIGNALS`.
    pub fn with_key(expected_sender: u32, expected_count: usize, key: Option<Key>) -> Self {
        let max = crate::protocol::MAX_SIGNALS;
        assert!(expected_count <= max, "expected_count {expected_count} exceeds MAX_SIGNALS {max}");
        Self {
            expected_sender,
            expected_count,
            key,
            session: None,
            last_seq: None,
            start_seen: false,
            ahead: None,
            counters: Counters::default(),
        }
    }

    /// Check one received datagram. When accepted, its values are copied into `out` and its
    /// header returned; when dropped, the reason is counted and returned and `out` is left
    /// untouched. Never allocates.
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
        let authentic = match &self.key {
            Some(k) => verify_tag(buf, &header, k),
            None => !header.tagged(),
        };
        if !authentic {
            return Err(Drop::AuthFailed);
        }
        let (skipped, restart, resync) = self.sequence(&header)?;
        decode_values(buf, &header, out)?;
        self.counters.lost = self.counters.lost.saturating_add(skipped);
        self.counters.restarts += u64::from(restart);
        self.counters.resyncs += u64::from(resync);
        // an accepted datagram ends any run beyond the window
        self.ahead = None;
        if self.session != Some(header.session) {
            self.start_seen = false;
        }
        self.start_seen |= header.new_session() && header.seq < SEQ_WINDOW;
        self.session = Some(header.session);
        self.last_seq = Some(header.seq);
        Ok(header)
    }

    /// The session and sequence rules: `(skipped, new session, resync)` for an acceptable
    /// datagram. Changes only the run of datagrams beyond the window.
    fn sequence(&mut self, h: &Header) -> Result<(u64, bool, bool), Drop> {
        let (Some(session), Some(last)) = (self.session, self.last_seq) else {
            return Ok((0, false, false));
        };
        if h.session != session {
            let announced = h.new_session() && h.seq < SEQ_WINDOW;
            return if h.session > session && (announced || !self.start_seen) {
                Ok((if announced { h.seq } else { 0 }, true, false))
            } else {
                Err(Drop::WrongSession)
            };
        }
        if h.seq == last {
            return Err(Drop::Duplicate);
        }
        if h.seq < last {
            return Err(Drop::OutOfOrder);
        }
        let skipped = h.seq - last - 1;
        if skipped < SEQ_WINDOW {
            return Ok((skipped, false, false));
        }
        let run = match self.ahead {
            Some((prev, run)) if h.seq == prev.wrapping_add(1) => run + 1,
            _ => 1,
        };
        self.ahead = Some((h.seq, run));
        if run >= RESYNC_RUN { Ok((skipped, false, true)) } else { Err(Drop::TooFarAhead) }
    }

    /// What has been received, accepted, dropped and lost so far.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// Forget the session and last sequence number: the next datagram is accepted whatever
    /// its session and sequence number. The counters are kept.
    pub fn reset(&mut self) {
        self.session = None;
        self.last_seq = None;
        self.start_seen = false;
        self.ahead = None;
    }

    /// Sequence number of the last accepted datagram, `None` before the first one or after
    /// [`Receiver::reset`].
    pub fn last_seq(&self) -> Option<u64> {
        self.last_seq
    }

    /// Session of the last accepted datagram.
    pub fn session(&self) -> Option<u64> {
        self.session
    }

    /// The sender id this receiver accepts.
    pub fn expected_sender(&self) -> u32 {
        self.expected_sender
    }

    /// The number of values this receiver accepts.
    pub fn expected_count(&self) -> usize {
        self.expected_count
    }

    /// Whether this receiver checks tags.
    pub fn keyed(&self) -> bool {
        self.key.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_decode_error_maps_to_a_drop() {
        assert_eq!(Drop::from(DecodeError::Oversized { len: 5000 }), Drop::Oversized);
        assert_eq!(Drop::from(DecodeError::BadVersion { found: 1 }), Drop::WrongVersion);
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
}
