//! The DCP slave description (`slave.dcpx`, XML, DCP 1.0 schema): every variable of the model
//! (name, value reference as the FMU's, causality, float64, unit, range and start value of the
//! inputs), the operating modes SRT and NRT, the time resolutions and steps, the UDP/IPv4
//! transport with the control address, the log categories and templates.

use crate::log::TEMPLATES;
use crate::model::SlaveModel;
use evtms_fmu::variables::{Causality, Variability};
use std::fmt::Write;
use std::net::SocketAddrV4;

/// The slave's UUID in its text form from bytes.
pub fn uuid_text(u: &[u8; 16]) -> String {
    let h: String = u.iter().map(|b| format!("{b:02x}")).collect();
    format!("{}-{}-{}-{}-{}", &h[0..8], &h[8..12], &h[12..16], &h[16..20], &h[20..32])
}

/// A UUID (version 4 form) from what identifies the slave: the same layout text, part and
/// evtms version give the same UUID, so that `describe` and `serve` agree without a file.
pub fn uuid_of(parts: &[&str]) -> [u8; 16] {
    // FNV-1a 64 twice, with different offsets: stable across builds and platforms
    let fnv = |seed: u64| {
        let mut h = seed;
        for p in parts {
            for b in p.bytes().chain(std::iter::once(0u8)) {
                h ^= b as u64;
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
        h
    };
    let (a, b) = (fnv(0xcbf2_9ce4_8422_2325), fnv(0x6c62_272e_07bb_0142));
    let mut u = [0u8; 16];
    u[..8].copy_from_slice(&a.to_be_bytes());
    u[8..].copy_from_slice(&b.to_be_bytes());
    u[6] = (u[6] & 0x0f) | 0x40;
    u[8] = (u[8] & 0x3f) | 0x80;
    u
}

fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c if (c as u32) < 0x20 => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

fn num(x: f64) -> String {
    // shortest text that reads back to the same f64
    format!("{x:?}")
}

/// What the description says besides the variables.
#[derive(Debug, Clone)]
pub struct DescriptionInfo<'a> {
    /// slave name
    pub name: &'a str,
    /// UUID
    pub uuid: [u8; 16],
    /// control address
    pub control: SocketAddrV4,
    /// what it is
    pub description: &'a str,
}

/// The slave description XML of `model`.
pub fn write_description(model: &SlaveModel, info: &DescriptionInfo<'_>) -> String {
    let mut x = String::new();
    let w = &mut x;
    let max_steps = (model.max_comm_step_s() / 1e-3).floor() as u64;
    let _ = writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        w,
        r#"<dcpSlaveDescription dcpMajorVersion="1" dcpMinorVersion="0" dcpSlaveName="{}" uuid="{}" description="{}" generationTool="evtms {}" variableNamingConvention="flat">"#,
        esc(info.name),
        uuid_text(&info.uuid),
        esc(info.description),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(w, "  <OpMode>");
    let _ = writeln!(w, "    <SoftRealTime/>");
    let _ =
        writeln!(w, r#"    <NonRealTime defaultSteps="1" fixedSteps="false" minSteps="1" maxSteps="{max_steps}"/>"#);
    let _ = writeln!(w, "  </OpMode>");
    let mut units: Vec<&str> = Vec::new();
    for v in model.vars.list.iter().filter(|v| model.exposed(v.vr)) {
        let u = v.unit;
        if !u.is_empty() && !units.contains(&u) {
            units.push(u);
        }
    }
    let _ = writeln!(w, "  <UnitDefinitions>");
    for u in &units {
        let _ = writeln!(w, r#"    <Unit name="{}"/>"#, esc(u));
    }
    let _ = writeln!(w, "  </UnitDefinitions>");
    let _ = writeln!(w, "  <TimeRes>");
    let _ = writeln!(w, r#"    <Resolution numerator="1" denominator="1000" fixed="false" recommended="true"/>"#);
    let _ = writeln!(w, r#"    <ResolutionRange numeratorFrom="1" numeratorTo="1000" denominator="1000"/>"#);
    let _ = writeln!(w, "  </TimeRes>");
    let _ = writeln!(w, "  <TransportProtocols>");
    let _ = writeln!(w, r#"    <UDP_IPv4 maxPduSize="{}">"#, crate::pdu::MAX_PDU);
    let _ = writeln!(w, r#"      <Control host="{}" port="{}"/>"#, info.control.ip(), info.control.port());
    let _ = writeln!(w, r#"      <DAT_input_output host="{}">"#, info.control.ip());
    let _ = writeln!(w, r#"        <AvailablePortRange from="1024" to="65535"/>"#);
    let _ = writeln!(w, "      </DAT_input_output>");
    let _ = writeln!(w, r#"      <DAT_parameter host="{}">"#, info.control.ip());
    let _ = writeln!(w, r#"        <AvailablePortRange from="1024" to="65535"/>"#);
    let _ = writeln!(w, "      </DAT_parameter>");
    let _ = writeln!(w, "    </UDP_IPv4>");
    let _ = writeln!(w, "  </TransportProtocols>");
    let _ = writeln!(
        w,
        r#"  <CapabilityFlags canAcceptConfigPdus="true" canHandleReset="true" canHandleVariableSteps="true" canMonitorHeartbeat="false" canProvideLogOnRequest="true" canProvideLogOnNotification="true"/>"#
    );
    let _ = writeln!(w, "  <Variables>");
    for v in model.vars.list.iter().filter(|v| model.exposed(v.vr)) {
        let (tag, variability) = match v.causality {
            Causality::Independent => continue,
            Causality::Input => ("Input", "continuous"),
            Causality::Output => ("Output", "continuous"),
            Causality::Parameter => {
                ("Parameter", if v.variability == Variability::Tunable { "tunable" } else { "fixed" })
            }
        };
        let _ = writeln!(
            w,
            r#"    <Variable name="{}" valueReference="{}" description="{}" variability="{variability}">"#,
            esc(&v.name),
            v.vr,
            esc(&v.description)
        );
        let unit = v.unit;
        let mut attrs = format!(r#"unit="{}""#, esc(unit));
        if let crate::model::VarRole::Input(i, _) = v.role {
            let s = &model.vars.inputs[i];
            let _ = write!(attrs, r#" min="{}" max="{}""#, num(s.lo), num(s.hi));
        }
        if let Some(s) = v.start {
            let _ = write!(attrs, r#" start="{}""#, num(s));
        }
        let _ = writeln!(w, "      <{tag}>");
        let _ = writeln!(w, "        <Float64 {attrs}/>");
        let _ = writeln!(w, "      </{tag}>");
        let _ = writeln!(w, "    </Variable>");
    }
    let _ = writeln!(w, "  </Variables>");
    let _ = writeln!(w, "  <Log>");
    let _ = writeln!(w, "    <Categories>");
    let _ = writeln!(w, r#"      <Category id="{}" name="EVTMS"/>"#, crate::log::CATEGORY);
    let _ = writeln!(w, "    </Categories>");
    let _ = writeln!(w, "    <Templates>");
    for t in TEMPLATES {
        let _ = writeln!(
            w,
            r#"      <Template id="{}" category="{}" level="{}" msg="{}"/>"#,
            t.id,
            crate::log::CATEGORY,
            t.level.code(),
            esc(t.msg)
        );
    }
    let _ = writeln!(w, "    </Templates>");
    let _ = writeln!(w, "  </Log>");
    let _ = writeln!(w, "</dcpSlaveDescription>");
    x
}
