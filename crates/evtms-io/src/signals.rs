//! Signals files (TOML) of the real-time link: the ordered input and output names and the
//! link settings. Names are checked against the model later (`evtms_rt::signals`).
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
//! ```

use crate::error::{InputError, key_line, toml_error};
use evtms_rt::protocol::MAX_SIGNALS;
use evtms_rt::signals::{LinkConfig, Missing, SignalConfig};
use serde::Deserialize;
use std::path::Path;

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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LinkFile {
    sender_id: Option<u32>,
    peer_id: Option<u32>,
    timeout_ms: Option<f64>,
    missing: Option<String>,
    send_every: Option<usize>,
}

/// Loads a signals file.
pub fn load_signals(path: &Path) -> Result<SignalConfig, InputError> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| InputError::new(&origin, format!("cannot read: {e}")))?;
    parse_signals(&origin, &text)
}

/// Parses signals TOML text.
pub fn parse_signals(origin: &str, text: &str) -> Result<SignalConfig, InputError> {
    let f: File = toml::from_str(text).map_err(|e| toml_error(origin, text, &e))?;
    let at = |section: Option<&str>, key: &str, msg: String| match key_line(text, section, key) {
        Some(l) => InputError::at(origin, l, msg),
        None => InputError::new(origin, msg),
    };
    for (key, list) in [("inputs", &f.inputs), ("outputs", &f.outputs)] {
        if list.len() > MAX_SIGNALS {
            return Err(at(None, key, format!("{key}: {} signals, at most {MAX_SIGNALS} fit a datagram", list.len())));
        }
    }
    let d = LinkConfig::default();
    let l = f.link.unwrap_or(LinkFile {
        sender_id: None,
        peer_id: None,
        timeout_ms: None,
        missing: None,
        send_every: None,
    });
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
    let link = LinkConfig {
        sender_id: l.sender_id.unwrap_or(d.sender_id),
        peer_id: l.peer_id.unwrap_or(d.peer_id),
        timeout: timeout_ms * 1e-3,
        missing,
        send_every,
    };
    if link.sender_id == link.peer_id {
        return Err(at(Some("link"), "peer_id", format!("[link] peer_id = {}: the same as sender_id", link.peer_id)));
    }
    Ok(SignalConfig { link, inputs: f.inputs, outputs: f.outputs })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_defaults() {
        let c = parse_signals("s.toml", "inputs = [\"ambient_c\"]\noutputs = [\"motor_FL_body_c\"]\n[link]\ntimeout_ms = 50\nmissing = \"extrapolate\"\n").unwrap();
        assert_eq!(c.inputs, vec!["ambient_c"]);
        assert_eq!(c.link.timeout, 0.05);
        assert_eq!(c.link.missing, Missing::Extrapolate);
        assert_eq!(c.link.sender_id, 1);
    }

    #[test]
    fn bad_files_name_line_and_key() {
        let e = parse_signals("s.toml", "inputs = []\n[link]\ntimeout_ms = 0\n").unwrap_err();
        assert_eq!(e.line, Some(3));
        assert!(e.message.contains("timeout_ms"));
        let e = parse_signals("s.toml", "inputz = []\n").unwrap_err();
        assert!(e.message.contains("inputz"), "{e}");
        let e = parse_signals("s.toml", "[link]\nmissing = \"guess\"\n").unwrap_err();
        assert_eq!(e.line, Some(2));
        let e = parse_signals("s.toml", "[link]\nsender_id = 3\npeer_id = 3\n").unwrap_err();
        assert!(e.message.contains("peer_id"));
    }
}
