//! The signals-file loader on arbitrary text: never a panic, always one line naming the file.

use evtms_rt::signals_file::parse_signals;
use proptest::prelude::*;

const KEYS: [&str; 9] =
    ["inputs", "outputs", "[link]", "sender_id", "peer_id", "timeout_ms", "missing", "send_every", "key_file"];

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics_and_errors_are_one_line(text in "\\PC{0,200}") {
        if let Err(e) = parse_signals("s.toml", &text) {
            let line = e.to_string();
            prop_assert!(line.starts_with("s.toml"), "{}", line);
            prop_assert_eq!(line.lines().count(), 1);
        }
    }

    #[test]
    fn toml_like_text_never_panics(
        lines in prop::collection::vec(
            (prop::sample::select(KEYS.to_vec()), prop_oneof![
                Just("= 1".to_string()), Just("= -1".to_string()), Just("= 1e400".to_string()),
                Just("= \"hold\"".to_string()), Just("= [\"fan_cmd\", \"_\"]".to_string()),
                Just("= nan".to_string()), Just("= \"../../etc/passwd\"".to_string()), "\\PC{0,12}",
            ]),
            0..8,
        ),
    ) {
        let text: String = lines.iter().map(|(k, v)| if k.starts_with('[') { format!("{k}\n") } else { format!("{k} {v}\n") }).collect();
        if let Err(e) = parse_signals("s.toml", &text) {
            prop_assert_eq!(e.to_string().lines().count(), 1);
        }
    }
}
