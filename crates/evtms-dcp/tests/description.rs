//! The slave description: every variable with its value reference, causality, type and unit;
//! well-formed XML; a UUID that identifies the slave. (DCPLib's reader checks it against the
//! schema in tools/dcp/check.sh.)

mod common;

use evtms_dcp::SlaveModel;
use evtms_dcp::description::{DescriptionInfo, uuid_of, uuid_text, write_description};
use evtms_fmu::variables::Causality;
use std::net::{Ipv4Addr, SocketAddrV4};

fn xml() -> (SlaveModel, String) {
    let model = SlaveModel::new(common::setup()).expect("model");
    let info = DescriptionInfo {
        name: "evtms_B3_tms",
        uuid: uuid_of(&["B3", "tms"]),
        control: SocketAddrV4::new(Ipv4Addr::LOCALHOST, 8110),
        description: "a <test> & \"quotes\"",
    };
    let x = write_description(&model, &info);
    (model, x)
}

/// The element names in document order, checking that each closes in order.
fn well_formed(x: &str) -> Vec<String> {
    let mut stack: Vec<String> = Vec::new();
    let mut names = Vec::new();
    let mut rest = x;
    while let Some(i) = rest.find('<') {
        let j = rest[i..].find('>').expect("tag closes") + i;
        let tag = &rest[i + 1..j];
        rest = &rest[j + 1..];
        if tag.starts_with('?') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(stack.pop().as_deref(), Some(name), "closing {name}");
        } else {
            let name = tag.split_whitespace().next().unwrap().to_string();
            assert_eq!(tag.matches('"').count() % 2, 0, "quotes in {tag}");
            names.push(name.clone());
            if !tag.ends_with('/') {
                stack.push(name);
            }
        }
    }
    assert!(stack.is_empty(), "unclosed {stack:?}");
    names
}

#[test]
fn every_variable_is_described_with_its_value_reference_and_unit() {
    let (model, x) = xml();
    well_formed(&x);
    let vars: Vec<_> = model.vars.list.iter().filter(|v| v.causality != Causality::Independent).collect();
    assert_eq!(x.matches("<Variable ").count(), vars.len());
    for v in vars {
        let at = x.find(&format!(r#"<Variable name="{}" valueReference="{}""#, v.name, v.vr)).expect(&v.name);
        let body = &x[at..at + x[at..].find("</Variable>").unwrap()];
        let tag = match v.causality {
            Causality::Input => "<Input>",
            Causality::Output => "<Output>",
            _ => "<Parameter>",
        };
        assert!(body.contains(tag), "{}: {tag}", v.name);
        assert!(body.contains("<Float64 "), "{}: float64", v.name);
        assert!(!body.contains(r#"unit="""#), "{}: has a unit", v.name);
        if v.causality == Causality::Input {
            assert!(body.contains("min=") && body.contains("max=") && body.contains("start="), "{}", v.name);
        }
    }
    for needle in [
        "<SoftRealTime/>",
        "<NonRealTime ",
        "<UDP_IPv4 ",
        r#"<Control host="127.0.0.1" port="8110"/>"#,
        "a &lt;test&gt; &amp; &quot;quotes&quot;",
        r#"dcpMajorVersion="1" dcpMinorVersion="0""#,
        r#"<Unit name="degC"/>"#,
    ] {
        assert!(x.contains(needle), "{needle}");
    }
    // the ranges are the schema's: heat powers 0…1 MW
    assert!(x.contains(r#"<Float64 unit="W" min="0.0" max="1000000.0" start="0.0"/>"#));
}

#[test]
fn the_uuid_identifies_the_slave() {
    let a = uuid_of(&["layout text", "tms"]);
    assert_eq!(a, uuid_of(&["layout text", "tms"]), "the same slave, the same UUID");
    assert_ne!(a, uuid_of(&["layout text", "full"]));
    assert_ne!(a, uuid_of(&["layout tex", "ttms"]), "parts are separated");
    let t = uuid_text(&a);
    assert_eq!(t.len(), 36);
    assert_eq!(&t[14..15], "4", "version 4 form");
    assert!(matches!(&t[19..20], "8" | "9" | "a" | "b"), "variant bits");
}

#[test]
fn a_signals_list_offers_only_its_variables() {
    let mut model = SlaveModel::new(common::setup()).expect("model");
    model.restrict(&["speed_kmh".into()], &["motor_FL_body_c".into()]).expect("known names");
    let info = DescriptionInfo {
        name: "s",
        uuid: uuid_of(&["s"]),
        control: SocketAddrV4::new(Ipv4Addr::LOCALHOST, 8110),
        description: "",
    };
    let x = write_description(&model, &info);
    well_formed(&x);
    let n_params = model.vars.list.iter().filter(|v| v.causality == Causality::Parameter).count();
    assert_eq!(x.matches("<Variable ").count(), 2 + n_params);
    assert!(x.contains(r#"name="speed_kmh""#) && x.contains(r#"name="motor_FL_body_c""#));
    assert!(!x.contains(r#"name="motor_FR_body_c""#));
    // what is not offered cannot be configured
    let roles = model.roles();
    assert_eq!(roles.len(), 2 + n_params);
    let e = model.restrict(&["speed_kmh".into()], &["speed".into()]).unwrap_err();
    assert!(e.contains("`speed` is no output"), "{e}");
}
