//! Staging FMU resources without the CLI (tests and benchmarks).

use crate::config::{Conditions, DriveInput, FmuConfig, Part, model_identifier, new_token, write_resources};
use evtms_io::layouts::load_layout;
use evtms_model::RunConditions;
use std::path::PathBuf;

/// Writes the resources of a built-in layout's FMU into a fresh directory under the system's
/// temporary directory (tag it for uniqueness); returns the resources directory and the
/// token.
pub fn stage(layout: &str, part: Part, step_s: f64, tag: &str) -> (PathBuf, String) {
    stage_with(layout, part, DriveInput::Speed, step_s, tag)
}

/// As [`stage`], with the drive input of part `full`.
pub fn stage_with(layout: &str, part: Part, drive_input: DriveInput, step_s: f64, tag: &str) -> (PathBuf, String) {
    let loaded = load_layout(layout, None).expect("built-in layout");
    let dir = std::env::temp_dir().join(format!("evtms-fmu-test-{}-{tag}", std::process::id())).join("resources");
    let token = new_token(&[layout, tag]);
    let config = FmuConfig {
        token: token.clone(),
        fmi: 3,
        part,
        drive_input,
        model_identifier: model_identifier(layout, part),
        layout_name: layout.to_string(),
        step_s,
        conditions: Conditions::from_run(&RunConditions::default()),
    };
    write_resources(&dir, &config, &loaded.text, evtms_io::components::builtin_text(), None)
        .expect("writing resources");
    (dir, token)
}
