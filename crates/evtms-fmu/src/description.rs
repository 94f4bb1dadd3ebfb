//! `modelDescription.xml` for FMI 2.0 and FMI 3.0 from the variable list.

use crate::config::FmuConfig;
use crate::variables::{Causality, Variables};
use std::fmt::Write;

/// The FMI units used by the variables, with their SI base units: (name, base-unit
/// attributes).
pub const UNITS: [(&str, &str); 14] = [
    ("s", r#"s="1""#),
    ("degC", r#"K="1" offset="273.15""#),
    ("K", r#"K="1""#),
    ("W", r#"kg="1" m="2" s="-3""#),
    ("kW", r#"kg="1" m="2" s="-3" factor="1000""#),
    ("W/K", r#"kg="1" m="2" s="-3" K="-1""#),
    ("kJ", r#"kg="1" m="2" s="-2" factor="1000""#),
    ("l/min", r#"m="3" s="-1" factor="1.6666666666666667e-05""#),
    ("km/h", r#"m="1" s="-1" factor="0.2777777777777778""#),
    ("rpm", r#"rad="1" s="-1" factor="0.10471975511965977""#),
    ("N", r#"kg="1" m="1" s="-2""#),
    ("N.m", r#"kg="1" m="2" s="-2""#),
    ("m/s2", r#"m="1" s="-2""#),
    ("1", ""),
];

/// XML-escapes text for an attribute value.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Shortest exact text of an f64.
fn num(v: f64) -> String {
    format!("{v:?}")
}

fn used_units(vars: &Variables) -> Vec<(&'static str, &'static str)> {
    UNITS.iter().copied().filter(|(u, _)| vars.list.iter().any(|v| v.unit == *u)).collect()
}

/// `UnitDefinitions` and `DefaultExperiment` (the same in both versions).
fn units_and_experiment(x: &mut String, cfg: &FmuConfig, vars: &Variables, stop_time: f64) {
    let _ = writeln!(x, "  <UnitDefinitions>");
    for (u, base) in used_units(vars) {
        let _ = writeln!(x, r#"    <Unit name="{}"><BaseUnit {base}/></Unit>"#, esc(u));
    }
    let _ = writeln!(x, "  </UnitDefinitions>");
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0.0" stopTime="{}" stepSize="{}"/>"#,
        num(stop_time),
        num((cfg.step_s * 100.0).min(0.1))
    );
}

/// Common header attributes.
fn header(cfg: &FmuConfig) -> String {
    format!(
        r#"modelName="evtms_{layout}_{part}" description="evtms: TMS of layout {layout}, part {part} (hydraulics and thermal network{drive})" author="evtms" version="{ver}" generationTool="evtms {ver}" variableNamingConvention="flat""#,
        layout = esc(&cfg.layout_name),
        part = cfg.part.name(),
        drive = if cfg.part == crate::Part::Full { ", vehicle and e-drives" } else { "" },
        ver = env!("CARGO_PKG_VERSION"),
    )
}

/// The FMI 2.0 model description.
pub fn fmi2(cfg: &FmuConfig, vars: &Variables, stop_time: f64) -> String {
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" {} guid="{}" numberOfEventIndicators="0">"#,
        header(cfg),
        esc(&cfg.token)
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>"#,
        esc(&cfg.model_identifier)
    );
    units_and_experiment(&mut x, cfg, vars, stop_time);
    let _ = writeln!(x, "  <ModelVariables>");
    for (i, v) in vars.list.iter().enumerate() {
        let _ = writeln!(x, "    <!-- {} -->", i + 1);
        let initial = match v.causality {
            Causality::Parameter => r#" initial="exact""#,
            _ => "",
        };
        let _ = writeln!(
            x,
            r#"    <ScalarVariable name="{}" valueReference="{}" causality="{}" variability="{}"{initial} description="{}">"#,
            esc(&v.name),
            v.vr,
            v.causality.name(),
            v.variability.name(),
            esc(&v.description)
        );
        let start = v.start.map(|s| format!(r#" start="{}""#, num(s))).unwrap_or_default();
        let _ = writeln!(x, r#"      <Real unit="{}"{start}/>"#, esc(v.unit));
        let _ = writeln!(x, "    </ScalarVariable>");
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    let outputs: Vec<usize> =
        vars.list.iter().enumerate().filter(|(_, v)| v.causality == Causality::Output).map(|(i, _)| i + 1).collect();
    let _ = writeln!(x, "    <Outputs>");
    for i in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{i}"/>"#);
    }
    let _ = writeln!(x, "    </Outputs>");
    let _ = writeln!(x, "    <InitialUnknowns>");
    for i in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{i}"/>"#);
    }
    let _ = writeln!(x, "    </InitialUnknowns>");
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// The FMI 3.0 model description.
pub fn fmi3(cfg: &FmuConfig, vars: &Variables, stop_time: f64) -> String {
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="3.0" {} instantiationToken="{}">"#,
        header(cfg),
        esc(&cfg.token)
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="false" canSerializeFMUState="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" fixedInternalStepSize="{}" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>"#,
        esc(&cfg.model_identifier),
        num(cfg.step_s)
    );
    units_and_experiment(&mut x, cfg, vars, stop_time);
    let _ = writeln!(x, "  <ModelVariables>");
    for v in &vars.list {
        let initial = match v.causality {
            Causality::Parameter => r#" initial="exact""#,
            _ => "",
        };
        let start = v.start.map(|s| format!(r#" start="{}""#, num(s))).unwrap_or_default();
        let _ = writeln!(
            x,
            r#"    <Float64 name="{}" valueReference="{}" causality="{}" variability="{}"{initial}{start} unit="{}" description="{}"/>"#,
            esc(&v.name),
            v.vr,
            v.causality.name(),
            v.variability.name(),
            esc(v.unit),
            esc(&v.description)
        );
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    for v in vars.list.iter().filter(|v| v.causality == Causality::Output) {
        let _ = writeln!(x, r#"    <Output valueReference="{}"/>"#, v.vr);
    }
    for v in vars.list.iter().filter(|v| v.causality == Causality::Output) {
        let _ = writeln!(x, r#"    <InitialUnknown valueReference="{}"/>"#, v.vr);
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// `documentation/index.html`: the variables in a table.
pub fn documentation(cfg: &FmuConfig, vars: &Variables) -> String {
    let mut h = format!(
        "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>{id}</title></head><body>\n<h1>{id}</h1>\n\
         <p>evtms {ver}: layout {layout}, part {part}, internal step {step} ms. See docs/fmu.md of evtms.</p>\n\
         <table border=\"1\"><tr><th>vr</th><th>name</th><th>causality</th><th>unit</th><th>start</th><th>description</th></tr>\n",
        id = esc(&cfg.model_identifier),
        ver = env!("CARGO_PKG_VERSION"),
        layout = esc(&cfg.layout_name),
        part = cfg.part.name(),
        step = cfg.step_s * 1e3
    );
    for v in &vars.list {
        let s = v.start.map(|s| s.to_string()).unwrap_or_default();
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{s}</td><td>{}</td></tr>",
            v.vr,
            esc(&v.name),
            v.causality.name(),
            esc(v.unit),
            esc(&v.description)
        );
    }
    h.push_str("</table></body></html>\n");
    h
}
