//! The slave's log (DCP logging): one category, a few templates, entries kept in a bounded
//! ring for INF_log (log on request) or sent as NTF_log (log on notification). An entry is
//! `time` (Unix time, i64 \[s\]), `template id` (u8), then the template's arguments.

use crate::codes::LogLevel;

/// The one log category.
pub const CATEGORY: u8 = 1;
/// Entries kept for INF_log (the oldest are dropped).
pub const RING: usize = 256;
/// Longest entry \[bytes\].
pub const ENTRY_MAX: usize = 9 + 3 * 8;

/// A log template.
#[derive(Debug, Clone, Copy)]
pub struct Template {
    /// id
    pub id: u8,
    /// level
    pub level: LogLevel,
    /// message with `%float64` and `%uint64` placeholders
    pub msg: &'static str,
}

/// A step failed.
pub const STEP_FAILED: u8 = 1;
/// Inputs stopped: safe state.
pub const SAFE_ON: u8 = 2;
/// Inputs back.
pub const SAFE_OFF: u8 = 3;
/// An input value refused.
pub const INPUT_REJECTED: u8 = 4;

/// The templates.
pub const TEMPLATES: [Template; 4] = [
    Template { id: STEP_FAILED, level: LogLevel::ERROR, msg: "[t = %float64 s] the step failed; the state is held" },
    Template {
        id: SAFE_ON,
        level: LogLevel::WARNING,
        msg: "[t = %float64 s] no inputs for %float64 s: safe state, every pump at its full command",
    },
    Template {
        id: SAFE_OFF,
        level: LogLevel::INFORMATION,
        msg: "[t = %float64 s] inputs back after %float64 s in the safe state",
    },
    Template {
        id: INPUT_REJECTED,
        level: LogLevel::WARNING,
        msg: "[t = %float64 s] input value reference %uint64 = %float64 refused (out of range or not finite)",
    },
];

/// The level of a template.
pub fn level_of(id: u8) -> LogLevel {
    TEMPLATES.iter().find(|t| t.id == id).map(|t| t.level).unwrap_or(LogLevel::INFORMATION)
}

/// One entry, encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Entry {
    bytes: [u8; ENTRY_MAX],
    len: usize,
}

/// An argument of an entry.
#[derive(Debug, Clone, Copy)]
pub enum Arg {
    /// float64
    F(f64),
    /// uint64
    U(u64),
}

impl Entry {
    /// An entry of template `id` at Unix time `time_s` with up to three arguments.
    pub fn new(time_s: i64, id: u8, args: &[Arg]) -> Self {
        let mut bytes = [0u8; ENTRY_MAX];
        bytes[..8].copy_from_slice(&time_s.to_le_bytes());
        bytes[8] = id;
        let mut len = 9;
        for a in args.iter().take(3) {
            let b = match *a {
                Arg::F(x) => x.to_le_bytes(),
                Arg::U(x) => x.to_le_bytes(),
            };
            bytes[len..len + 8].copy_from_slice(&b);
            len += 8;
        }
        Self { bytes, len }
    }

    /// The encoded entry.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

/// The ring of entries for INF_log.
#[derive(Debug, Clone)]
pub struct LogBook {
    ring: std::collections::VecDeque<Entry>,
    /// entries dropped because the ring was full
    pub dropped: u64,
}

impl Default for LogBook {
    fn default() -> Self {
        Self { ring: std::collections::VecDeque::with_capacity(RING), dropped: 0 }
    }
}

impl LogBook {
    /// Keeps an entry (the oldest goes when full; no allocation).
    pub fn push(&mut self, e: Entry) {
        if self.ring.len() == RING {
            self.ring.pop_front();
            self.dropped += 1;
        }
        self.ring.push_back(e);
    }

    /// Takes up to `max` of the oldest entries, appended to `out`.
    pub fn take(&mut self, max: u8, out: &mut Vec<u8>) {
        for _ in 0..max {
            let Some(e) = self.ring.pop_front() else { break };
            out.extend_from_slice(e.bytes());
        }
    }

    /// Entries kept.
    pub fn len(&self) -> usize {
        self.ring.len()
    }

    /// Whether none is kept.
    pub fn is_empty(&self) -> bool {
        self.ring.is_empty()
    }

    /// Drops every entry.
    pub fn clear(&mut self) {
        self.ring.clear();
    }
}
