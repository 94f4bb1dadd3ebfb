//! Signals files (TOML) of the real-time link: the ordered input and output names and the
//! link settings. Names are checked against the model later ([`crate::signals`]).
//!
//! ```toml
//! inputs = ["torque_FL_nm", "motor_speed_FL_rpm", "ambient_c"]   # values of incoming datagrams
//! outputs = ["motor_FL_body_c", "motor_FL_inlet_c"]              # values of outgoing datagrams
//!
//! [link]
//! sender_id = 1          # ours
//! peer_id = 2            # the only one we accept
//! timeout_ms = 100       # silence before the safe state (pumps at full command)
//! missing = "hold"       # or "extrapolate"
//! send_every = 1         # steps between outgoing datagrams
//! key_file = "link.key"  # pre-shared key (16…1024 bytes), relative to this file: HMAC-SHA256 tags
//! ```
//!
//! Every problem is one [`SignalsFileError`] line naming the file, the line and the key.

use crate::auth::Key;
use crate::protocol::MAX_SIGNALS;
use crate::signals::{LinkConfig, Missing, SignalConfig};
use serde::Deserialize;
use std::path::Path;

/// Largest signals file read \[bytes\] (256 names each way fit in a few kB).
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// A refused signals file. Displays as one line: `file[:line]: message`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}{}: {message}", origin, line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct SignalsFileError {
    /// the file
    pub origin: String,
    /// 1-based line, when known
    pub line: Option<usize>,
    /// what is wrong, on one line
    pub message: String,
}

impl SignalsFileError {
    fn new(origin: &str, line: Option<usize>, message: impl AsRef<str>) -> Self {
        let message = message.as_ref().split_whitespace().collect::<Vec<_>>().join(" ");
        Self { origin: origin.to_string(), line, message }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    #[serde(default)]
    inputs: Vec<String>,
    #[serde(default)]
    outputs: Vec<String>,
    #[serde(default)]
    link: Option<LinkFile>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct LinkFile {
    sender_id: Option<u32>,
    peer_id: Option<u32>,
    timeout_ms: Option<f64>,
    missing: Option<String>,
    send_every: Option<usize>,
    key_file: Option<String>,
}

/// Loads a signals file; a `key_file` is read relative to the file's folder.
pub fn load_signals(path: &Path) -> Result<SignalConfig, SignalsFileError> {
    let origin = path.display().to_string();
    let len =
        std::fs::metadata(path).map_err(|e| SignalsFileError::new(&origin, None, format!("cannot read: {e}")))?.len();
    if len > MAX_FILE_BYTES {
        return Err(SignalsFileError::new(
            &origin,
            None,
            format!("{len} bytes: a signals file has at most {MAX_FILE_BYTES}"),
        ));
    }
    let text =
        std::fs::read_to_string(path).map_err(|e| SignalsFileError::new(&origin, None, format!("cannot read: {e}")))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    parse_signals_in(&origin, &text, dir)
}

/// Parses signals TOML text; a `key_file` is refused (there is no folder to find it in).
pub fn parse_signals(origin: &str, text: &str) -> Result<SignalConfig, SignalsFileError> {
    parse(origin, text, None)
}

/// Parses signals TOML text whose `key_file` is relative to `dir`.
pub fn parse_signals_in(origin: &str, text: &str, dir: &Path) -> Result<SignalConfig, SignalsFileError> {
    parse(origin, text, Some(dir))
}

fn parse(origin: &str, text: &str, dir: Option<&Path>) -> Result<SignalConfig, SignalsFileError> {
    let f: File = toml::from_str(text)
        .map_err(|e| SignalsFileError::new(origin, e.span().map(|s| line_of(text, s.start)), e.message()))?;
    let at = |section: Option<&str>, key: &str, msg: String| {
        SignalsFileError::new(origin, key_line(text, section, key), msg)
    };
    for (key, list) in [("inputs", &f.inputs), ("outputs", &f.outputs)] {
        if list.len() > MAX_SIGNALS {
            return Err(at(None, key, format!("{key}: {} signals, at most {MAX_SIGNALS} fit a datagram", list.len())));
        }
    }
    if f.inputs.is_empty() && f.outputs.is_empty() {
        return Err(SignalsFileError::new(
            origin,
            None,
            "no inputs and no outputs: the link would carry nothing (give `inputs = [...]` and/or `outputs = [...]`)",
        ));
    }
    let d = LinkConfig::default();
    let l = f.link.unwrap_or_default();
    let timeout_ms = l.timeout_ms.unwrap_or(d.timeout * 1e3);
    if !(timeout_ms.is_finite() && (1.0..=60_000.0).contains(&timeout_ms)) {
        return Err(at(
            Some("link"),
            "timeout_ms",
            format!("[link] timeout_ms = {timeout_ms}: must lie in 1…60000 ms"),
        ));
    }
    let missing = match l.missing.as_deref() {
        None | Some("hold") => Missing::Hold,
        Some("extrapolate") => Missing::Extrapolate,
        Some(other) => {
            return Err(at(
                Some("link"),
                "missing",
                format!("[link] missing = \"{other}\": use \"hold\" or \"extrapolate\""),
            ));
        }
    };
    let send_every = l.send_every.unwrap_or(d.send_every);
    if !(1..=10_000).contains(&send_every) {
        return Err(at(
            Some("link"),
            "send_every",
            format!("[link] send_every = {send_every}: must lie in 1…10000 steps"),
        ));
    }
    let key = match &l.key_file {
        None => None,
        Some(name) => {
            let bad = |msg: String| at(Some("link"), "key_file", format!("[link] key_file = \"{name}\": {msg}"));
            let Some(dir) = dir else { return Err(bad("no folder to read it from".into())) };
            let path = dir.join(name);
            let len = std::fs::metadata(&path).map_err(|e| bad(format!("cannot read {}: {e}", path.display())))?.len();
            if len > crate::auth::MAX_KEY_LEN as u64 {
                return Err(bad(format!("{len} bytes: a key has at most {} bytes", crate::auth::MAX_KEY_LEN)));
            }
            let bytes = std::fs::read(&path).map_err(|e| bad(format!("cannot read {}: {e}", path.display())))?;
            Some(Key::new(&bytes).map_err(|e| bad(e.to_string()))?)
        }
    };
    let link = LinkConfig {
        sender_id: l.sender_id.unwrap_or(d.sender_id),
        peer_id: l.peer_id.unwrap_or(d.peer_id),
        timeout: timeout_ms * 1e-3,
        missing,
        send_every,
        key,
    };
    if link.sender_id == link.peer_id {
        return Err(at(Some("link"), "peer_id", format!("[link] peer_id = {}: the same as sender_id", link.peer_id)));
    }
    Ok(SignalConfig { link, inputs: f.inputs, outputs: f.outputs })
}

/// 1-based line of byte offset `pos` in `text`.
fn line_of(text: &str, pos: usize) -> usize {
    text.as_bytes()[..pos.min(text.len())].iter().filter(|&&b| b == b'\n').count() + 1
}

/// Best-effort line of `key = …` in a TOML text, within `[section]` when given.
fn key_line(text: &str, section: Option<&str>, key: &str) -> Option<usize> {
    let mut in_section = section.is_none();
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.starts_with('[') {
            in_section = section.is_none_or(|s| s == l.trim_matches(|c| c == '[' || c == ']').trim());
        } else if in_section && l.strip_prefix(key).is_some_and(|rest| rest.trim_start().starts_with('=')) {
            return Some(i + 1);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_defaults() {
        let c = parse_signals(
            "s.toml",
            "inputs = [\"ambient_c\"]\noutputs = [\"motor_FL_body_c\"]\n[link]\ntimeout_ms = 50\nmissing = \"extrapolate\"\n",
        )
        .unwrap();
        assert_eq!(c.inputs, vec!["ambient_c"]);
        assert_eq!(c.link.timeout, 0.05);
        assert_eq!(c.link.missing, Missing::Extrapolate);
        assert_eq!(c.link.sender_id, 1);
        assert_eq!(c.link.key, None);
    }

    #[test]
    fn bad_files_name_line_and_key() {
        let e = parse_signals("s.toml", "inputs = [\"fan_cmd\"]\n[link]\ntimeout_ms = 0\n").unwrap_err();
        assert_eq!(e.line, Some(3));
        assert!(e.message.contains("timeout_ms"));
        let e = parse_signals("s.toml", "inputz = []\n").unwrap_err();
        assert!(e.message.contains("inputz"), "{e}");
        assert_eq!(e.line, Some(1));
        let e = parse_signals("s.toml", "inputs = [\"fan_cmd\"]\n[link]\nmissing = \"guess\"\n").unwrap_err();
        assert_eq!(e.line, Some(3));
        let e = parse_signals("s.toml", "inputs = [\"fan_cmd\"]\n[link]\nsender_id = 3\npeer_id = 3\n").unwrap_err();
        assert!(e.message.contains("peer_id"));
        let e = parse_signals("s.toml", "").unwrap_err();
        assert!(e.to_string().starts_with("s.toml: no inputs and no outputs"), "{e}");
        assert_eq!(e.to_string().lines().count(), 1);
    }

    #[test]
    fn key_files_are_read_beside_the_signals_file_and_checked() {
        let dir = std::env::temp_dir().join(format!("evtms-rt-keyfile-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("good.key"), [7u8; 32]).unwrap();
        std::fs::write(dir.join("short.key"), b"too short").unwrap();
        let text = |k: &str| format!("inputs = [\"fan_cmd\"]\n[link]\nkey_file = \"{k}\"\n");
        let c = parse_signals_in("s.toml", &text("good.key"), &dir).unwrap();
        assert_eq!(c.link.key.as_ref().map(|k| k.len()), Some(32));
        let e = parse_signals_in("s.toml", &text("short.key"), &dir).unwrap_err();
        assert_eq!(e.line, Some(3));
        assert!(e.message.contains("key_file") && e.message.contains("at least 16 bytes"), "{e}");
        let e = parse_signals_in("s.toml", &text("missing.key"), &dir).unwrap_err();
        assert!(e.message.contains("cannot read") && e.message.contains("missing.key"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
