//! Component library files (TOML): one section per component type (`[motor]`, `[hose]`) or
//! per named entry of a type (`[pump.ecp65]`, `[cold_plate.battery]`), sub-tables as groups
//! of parameters (`[motor.thermal]`), every key with its unit in its name. The keys, units and
//! ranges are the ones each type declares (`evtms_core::component`); this reader knows no
//! type. The built-in library is `resources/components.toml`, shared by every built-in layout;
//! a user file is laid over it: each section it has replaces the built-in section of the same
//! type (or entry) whole, the others stay.
//!
//! ```toml
//! [motor]                       # in-wheel motor cooling jacket
//! kp1_kpa_per_lpm2 = 0.3        # Δp[kPa] = kp1 Q[l/min]² + kp2 Q[l/min]
//! …
//! [pump.ecp65]
//! k1_kpa = 85.0                 # Δp[kPa] = k1 Cmd² − k2 Cmd Q − k3 Q², Q in l/min
//! …
//! [pump.ecp65.efficiency]       # a loss model … or `map = "file.csv"` (flow_lpm,dp_kpa,efficiency)
//! bep_flow_lpm = 28.0
//! ```

use crate::error::{InputError, key_line, toml_error};
use evtms_core::circuit::Library;
use evtms_core::component::{
    ComponentType, Entries, ParamError, ParamKind, ParamSet, ParamSpec, ParamValue, builtin_registry,
};
use evtms_core::interp::Grid2;
use std::path::Path;
use toml::{Table, Value};

const BUILTIN: &str = include_str!("../../../resources/components.toml");

/// The text of the built-in library.
pub fn builtin_text() -> &'static str {
    BUILTIN
}

/// Origin name of the built-in library in messages.
pub const BUILTIN_ORIGIN: &str = "built-in components.toml";

/// Largest component file read \[bytes\].
pub const MAX_FILE_BYTES: u64 = 4 << 20;

/// Loads a component library: the built-in one, with the sections of the file at `path`
/// (when given) laid over it.
pub fn load_components(path: Option<&Path>) -> Result<Library, InputError> {
    let mut lib = parse_components(BUILTIN_ORIGIN, BUILTIN, None, None)?;
    if let Some(p) = path {
        let origin = p.display().to_string();
        let text = crate::read_text(p, MAX_FILE_BYTES)?;
        lib = parse_components(&origin, &text, p.parent(), Some(lib))?;
    }
    Ok(lib)
}

/// Parses a component library; map paths are relative to `base`; the sections are laid over
/// `over` (or an empty library of the built-in types).
pub fn parse_components(
    origin: &str,
    text: &str,
    base: Option<&Path>,
    over: Option<Library>,
) -> Result<Library, InputError> {
    let t: Table = toml::from_str(text).map_err(|e| toml_error(origin, text, &e))?;
    let mut lib = over.unwrap_or_else(|| Library::new(builtin_registry()));
    let cx = Ctx { origin, text, base };
    for (section, value) in &t {
        let registry = lib.registry.clone();
        let Some(ty) = registry.by_section(section) else {
            let known: Vec<&str> = registry.types().map(|t| t.section()).collect();
            return Err(
                cx.at_section(section, format!("unknown section [{section}] (component types: {})", known.join(", ")))
            );
        };
        let Value::Table(table) = value else {
            return Err(cx.at_section(section, format!("`{section}` must be a section [{section}]")));
        };
        match ty.entries() {
            Entries::Single => {
                let set = cx.entry(ty, section, table)?;
                lib.entries.insert((ty.name().to_string(), String::new()), set);
            }
            Entries::Named => {
                for (name, v) in table {
                    let sec = format!("{section}.{name}");
                    let Value::Table(entry) = v else {
                        return Err(cx.at_section(
                            &sec,
                            format!("[{section}] holds named entries: `{name}` must be a section [{sec}]"),
                        ));
                    };
                    let set = cx.entry(ty, &sec, entry)?;
                    lib.entries.insert((ty.name().to_string(), name.clone()), set);
                }
            }
        }
    }
    Ok(lib)
}

struct Ctx<'a> {
    origin: &'a str,
    text: &'a str,
    base: Option<&'a Path>,
}

/// Every (dotted key, value) of a table, sub-tables flattened.
fn flatten<'a>(prefix: &str, t: &'a Table, out: &mut Vec<(String, &'a Value)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            Value::Table(sub) => flatten(&key, sub, out),
            _ => out.push((key, v)),
        }
    }
}

impl Ctx<'_> {
    fn at_section(&self, section: &str, msg: String) -> InputError {
        let line = self.text.lines().position(|l| {
            let l = l.trim();
            l.starts_with('[') && l.trim_matches(|c| c == '[' || c == ']').trim() == section
        });
        match line {
            Some(l) => InputError::at(self.origin, l + 1, msg),
            None => InputError::new(self.origin, msg),
        }
    }

    /// An error about `key` (dotted, below `section`): `[section.sub] `last` …`.
    fn bad(&self, section: &str, e: &ParamError) -> InputError {
        let (sub, last) = match e.key.rsplit_once('.') {
            Some((s, l)) => (format!("{section}.{s}"), l.to_string()),
            None => (section.to_string(), e.key.clone()),
        };
        let msg = format!("[{sub}] `{last}` {}", e.message);
        match key_line(self.text, Some(&sub), &last) {
            Some(l) => InputError::at(self.origin, l, msg),
            None => self.at_section(&sub, msg),
        }
    }

    /// Reads one entry of `ty` from `table` (section `section`), checked.
    fn entry(&self, ty: &dyn ComponentType, section: &str, table: &Table) -> Result<ParamSet, InputError> {
        let specs = ty.library_params();
        let mut keys = Vec::new();
        flatten("", table, &mut keys);
        let mut set = ParamSet::new();
        for (key, v) in keys {
            let Some(spec) = specs.iter().find(|s| s.key == key) else {
                let e = ParamError::new(&key, format!("is not a parameter of `{}`", ty.name()));
                return Err(self.bad(section, &e));
            };
            read_value(&mut set, spec, v, self.base).map_err(|e| self.bad(section, &e))?;
        }
        set.complete(specs).map_err(|e| self.bad(section, &e))?;
        ty.check_entry(&set).map_err(|e| self.bad(section, &e))?;
        Ok(set)
    }
}

/// Checks one TOML value against its declaration and stores it (numbers in SI); map files are
/// read relative to `base`.
pub fn read_value(set: &mut ParamSet, spec: &ParamSpec, v: &Value, base: Option<&Path>) -> Result<(), ParamError> {
    let wrong = |what: &str| ParamError::new(spec.key, format!("must be {what}"));
    match spec.kind {
        ParamKind::Number { .. } => {
            let x = match v {
                Value::Float(f) => *f,
                Value::Integer(i) => *i as f64,
                _ => return Err(wrong("a number")),
            };
            set.set_number(spec, x)
        }
        ParamKind::Bool => match v {
            Value::Boolean(b) => {
                set.insert(spec.key, ParamValue::Bool(*b), None);
                Ok(())
            }
            _ => Err(wrong("true or false")),
        },
        ParamKind::Choice(choices) => match v {
            Value::String(s) if choices.contains(&s.as_str()) => {
                set.insert(spec.key, ParamValue::Text(s.clone()), None);
                Ok(())
            }
            Value::String(s) => Err(ParamError::new(spec.key, format!("`{s}` is not one of {}", choices.join(", ")))),
            _ => Err(wrong(&format!("one of {}", choices.join(", ")))),
        },
        ParamKind::Name => match v {
            Value::String(s) if !s.is_empty() => {
                set.insert(spec.key, ParamValue::Text(s.clone()), None);
                Ok(())
            }
            _ => Err(wrong("a name")),
        },
        ParamKind::Names => match v {
            Value::Array(a) => {
                let mut names = Vec::with_capacity(a.len());
                for x in a {
                    match x {
                        Value::String(s) => names.push(s.clone()),
                        _ => return Err(wrong("a list of names")),
                    }
                }
                set.insert(spec.key, ParamValue::Names(names), None);
                Ok(())
            }
            _ => Err(wrong("a list of names")),
        },
        ParamKind::Map { x, y, z, z_lo, z_hi } => {
            let Value::String(file) = v else { return Err(wrong("a CSV file name")) };
            let path = match base {
                Some(b) => b.join(file),
                None => Path::new(file).to_path_buf(),
            };
            let g = load_map(&path, x, y, z, z_lo, z_hi).map_err(|e| ParamError::new(spec.key, format!("{e}")))?;
            set.insert(spec.key, ParamValue::Map(Box::new(g)), None);
            Ok(())
        }
    }
}

/// Largest map file read \[bytes\].
pub const MAX_MAP_BYTES: u64 = 16 << 20;

/// Loads a map CSV `x,y,z` (a complete rectangular grid), axes converted to SI, values in
/// (`z_lo`, `z_hi`].
pub fn load_map(
    path: &Path,
    x: (&str, evtms_core::component::Unit),
    y: (&str, evtms_core::component::Unit),
    z: &str,
    z_lo: f64,
    z_hi: f64,
) -> Result<Grid2, InputError> {
    let origin = path.display().to_string();
    let text = crate::read_text(path, MAX_MAP_BYTES)?;
    let ok = |_, v: f64| (!(v > z_lo && v <= z_hi)).then(|| format!("must lie in ({z_lo}, {z_hi}]"));
    let g = crate::grid_csv::read_grid(&origin, &text, x.0, y.0, &[z], ok)?;
    let values = g.values.into_iter().next().unwrap_or_default();
    Grid2::with_axis_names(
        g.x.iter().map(|&v| x.1.to_si(v)).collect(),
        g.y.iter().map(|&v| y.1.to_si(v)).collect(),
        values,
        x.0,
        y.0,
    )
    .map_err(|e| InputError::new(&origin, e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_builtin_library_reads_and_holds_every_paper_type() {
        let lib = load_components(None).unwrap();
        for (kind, entry) in [("motor", ""), ("inverter", ""), ("radiator", ""), ("pipe", ""), ("pump", "ecp65")] {
            assert!(lib.entry(kind, entry).is_some(), "{kind} {entry}");
        }
        let m = lib.entry("motor", "").unwrap();
        // units: 8 l/min in m³/s, 65 °C in K
        assert!((m.num("min_flow_lpm").unwrap() - 8.0 / 60_000.0).abs() < 1e-15);
        assert!((m.num("thermal.max_inlet_temp_c").unwrap() - 338.15).abs() < 1e-9);
    }

    #[test]
    fn bad_entries_name_the_section_key_and_line() {
        let text = "[motor]\nkp1_kpa_per_lpm2 = -1\n";
        let e = parse_components("c.toml", text, None, None).unwrap_err();
        assert_eq!(e.line, Some(2), "{e}");
        assert!(e.message.contains("[motor] `kp1_kpa_per_lpm2`") && e.message.contains("≥ 0"), "{e}");
        let e = parse_components("c.toml", "[pump.p1]\nk1_kpa = 70\nfoo = 1\n", None, None).unwrap_err();
        assert!(e.message.contains("[pump.p1] `foo` is not a parameter of `pump`"), "{e}");
        let e = parse_components("c.toml", "[gearbox]\nx = 1\n", None, None).unwrap_err();
        assert!(e.message.contains("unknown section [gearbox]"), "{e}");
        let over = load_components(None).unwrap();
        let t = BUILTIN.replace("drive_max = 0.8 ", "drive_max = 1.5 ");
        assert_ne!(t, BUILTIN, "the built-in file names drive_max = 0.8");
        let e = parse_components("c.toml", &t, None, Some(over)).unwrap_err();
        assert!(e.message.contains("[pump.ecp65.efficiency] `drive_max` = 1.5"), "{e}");
    }

    #[test]
    fn a_user_file_replaces_only_its_own_sections() {
        let base = load_components(None).unwrap();
        let text = "[pump.small]\nk1_kpa = 40\nk2_kpa_per_lpm = 0.5\nk3_kpa_per_lpm2 = 0.01\nmax_power_w = 30\n\
                    volume_l = 0.1\nflow_length_m = 0.1\nflow_area_mm2 = 100\n\
                    [pump.small.efficiency]\nbep_flow_lpm = 20\nhydraulic_max = 0.6\nx_width = 1.2\n\
                    drive_max = 0.7\nfixed_loss_w = 0.5\n";
        let lib = parse_components("c.toml", text, None, Some(base)).unwrap();
        assert_eq!(lib.entry_names("pump"), vec!["ecp65", "small"]);
        assert!(lib.entry("motor", "").is_some());
    }
}
