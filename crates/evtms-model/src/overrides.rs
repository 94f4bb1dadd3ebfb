//! Dotted-key overrides of a scenario: what a sweep plan varies and what
//! `evtms.Scenario(..., overrides=...)` sets. Every value goes through the check of the
//! file it would come from, so an override is valid exactly when the same value written in
//! the component, layout or vehicle file, or given as the run condition, would be.
//!
//! Key grammar (`docs/sweeps.md`):
//!
//! - `components.SECTION.PARAM` (one-entry types: `components.hose.segment_length_m`,
//!   `components.motor.thermal.k_heat_fluid`) and `components.SECTION.ENTRY.PARAM` (named
//!   entries: `components.pump.ecp65.max_power_w`): the library entry's parameter, checked by
//!   its declaration (range), then the type's entry check; every layout element is rebuilt
//!   from the changed library and the layout checked again;
//! - `layout.ELEMENT.PARAM` (`layout.h_f_supply.diameter_mm`): an element's own parameter,
//!   rebuilt and checked the same way;
//! - `vehicle.SECTION.KEY` (`vehicle.vehicle.mass_kg`, `vehicle.motor.loss_model.copper_w_per_nm2`):
//!   set in the vehicle file's TOML and the file parsed again with every check;
//! - `conditions.KEY` (`ambient_c`, `initial_temp_c`, `motor_min_flow_lpm`,
//!   `inverter_min_flow_lpm`, `motor_max_inlet_c`, `inverter_max_inlet_c`, `fan`, `derating`,
//!   `rtol`, `sample_hz`), then [`RunConditions::validate`];
//! - `layout` and `cycle`: a built-in name or a file.

use crate::conditions::RunConditions;
use crate::scenario::Scenario;
use evtms_core::circuit::{Layout, Library, NamedElement};
use evtms_core::component::{ComponentType, Entries, ParamKind, ParamSpec, ParamValue, params::find_spec};
use evtms_core::tms::coupled::Source;
use evtms_io::vehicle::{VehicleConfig, parse_vehicle};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The value of an override: a number (in the key's unit), a flag or a word (names, files).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// a number, in the unit its key names
    Number(f64),
    /// true or false
    Bool(bool),
    /// a name or a file
    Text(String),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Number(v) => write!(f, "{v}"),
            Value::Bool(b) => write!(f, "{b}"),
            Value::Text(s) => write!(f, "{s}"),
        }
    }
}

/// An override refused: the key, and the rule it breaks (for an unknown key, what is known
/// at that level).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{key}`: {rule}")]
pub struct OverrideError {
    /// the key as given
    pub key: String,
    /// what is wrong
    pub rule: String,
}

fn err(key: &str, rule: impl Into<String>) -> OverrideError {
    OverrideError { key: key.to_string(), rule: rule.into() }
}

/// The run conditions a key can set.
pub const CONDITION_KEYS: [&str; 10] = [
    "ambient_c",
    "initial_temp_c",
    "motor_min_flow_lpm",
    "inverter_min_flow_lpm",
    "motor_max_inlet_c",
    "inverter_max_inlet_c",
    "fan",
    "derating",
    "rtol",
    "sample_hz",
];

/// The first level of keys.
pub const TOP_KEYS: &str = "components.…, layout.…, vehicle.…, conditions.…, layout, cycle";

fn number(key: &str, v: &Value) -> Result<f64, OverrideError> {
    match v {
        Value::Number(x) => Ok(*x),
        other => Err(err(key, format!("must be a number, not `{other}`"))),
    }
}

/// Sets a declared parameter in `set` from an override value, checked by its declaration.
fn set_param(
    key: &str,
    set: &mut evtms_core::component::ParamSet,
    spec: &ParamSpec,
    v: &Value,
) -> Result<(), OverrideError> {
    match (spec.kind, v) {
        (ParamKind::Number { .. }, _) => {
            let x = number(key, v)?;
            spec.kind.check(x).map_err(|m| err(key, m))?;
            set.set_number(spec, x).map_err(|e| err(key, e.message))
        }
        (ParamKind::Bool, Value::Bool(b)) => {
            set.insert(spec.key, ParamValue::Bool(*b), None);
            Ok(())
        }
        (ParamKind::Choice(words), Value::Text(s)) if words.contains(&s.as_str()) => {
            set.insert(spec.key, ParamValue::Text(s.clone()), None);
            Ok(())
        }
        (ParamKind::Bool, _) => Err(err(key, "must be true or false")),
        (ParamKind::Choice(words), _) => Err(err(key, format!("must be one of {}", words.join(", ")))),
        _ => Err(err(key, "is not a number, flag or choice: set it in the file")),
    }
}

fn settable(specs: &[ParamSpec]) -> String {
    specs
        .iter()
        .filter(|s| matches!(s.kind, ParamKind::Number { .. } | ParamKind::Bool | ParamKind::Choice(_)))
        .map(|s| s.key)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The error for `key` when none of `scenarios` uses it ([`Scenario::uses`]): a key that
/// reaches nothing in any of the layouts a study runs would vary nothing (a library entry of
/// another name than the layouts use), a mistake, not a result. A key used by some of them
/// is fine; an unknown key is [`Scenario::set`]'s to refuse.
pub fn check_used_by_any<'a>(
    key: &str,
    scenarios: impl IntoIterator<Item = &'a Scenario> + Clone,
) -> Result<(), OverrideError> {
    if scenarios.clone().into_iter().any(|s| s.uses(key).unwrap_or(true)) {
        return Ok(());
    }
    let mut names: Vec<&str> = Vec::new();
    for s in scenarios {
        if !names.contains(&s.layout.name.as_str()) {
            names.push(&s.layout.name);
        }
    }
    let plural = if names.len() == 1 { "" } else { "s" };
    Err(err(
        key,
        format!(
            "no element of layout{plural} {} is built from this library entry, so its value would change nothing",
            names.join(", ")
        ),
    ))
}

/// Whether element `e` is built from the library entry `entry` of type `kind` (`""`: the
/// type's one entry).
fn builds_from(e: &NamedElement, kind: &str, entry: &str) -> bool {
    e.kind == kind && (entry.is_empty() || e.entry.as_deref() == Some(entry))
}

/// Rebuilds the elements of `layout` that `changed` selects from `library` (an element is
/// built from its own parameters and its type's entry alone) and checks the layout again.
fn rebuild(
    layout: &Layout,
    library: Arc<Library>,
    key: &str,
    changed: impl Fn(&NamedElement) -> bool,
) -> Result<Layout, OverrideError> {
    let branches: Vec<String> = layout.branches.iter().map(|b| b.name.clone()).collect();
    let mut out = layout.clone();
    for b in &mut out.branches {
        for e in b.elements.iter_mut().filter(|e| changed(e)) {
            e.component = library
                .build(&e.kind, e.entry.as_deref(), &e.params, &e.name, &branches)
                .map_err(|x| err(key, format!("element `{}`: {x}", e.name)))?;
        }
    }
    out.library = library;
    out.check().map_err(|e| err(key, e.to_string()))?;
    Ok(out)
}

impl Scenario {
    /// Sets one overridable value by its dotted key (`components.…`, `layout.ELEMENT.PARAM`,
    /// `conditions.…`); the keys that name files (`vehicle.…`, `layout`, `cycle`) need the
    /// scenario's files: [`ScenarioFiles::set`]. On an error the scenario is unchanged.
    pub fn set(&mut self, key: &str, value: &Value) -> Result<(), OverrideError> {
        let (head, rest) = key.split_once('.').unwrap_or((key, ""));
        match head {
            "components" => self.set_component(key, rest, value),
            "layout" if !rest.is_empty() => self.set_element(key, rest, value),
            "conditions" => {
                let mut c = self.conditions;
                set_checked_condition(&mut c, key, rest, value)?;
                self.conditions = c;
                Ok(())
            }
            "vehicle" | "layout" | "cycle" => Err(err(key, "names a file: set it through ScenarioFiles")),
            _ => Err(err(key, format!("unknown key (known: {TOP_KEYS})"))),
        }
    }

    /// Whether the value `key` names reaches this scenario's model: `false` only for a
    /// parameter of a component library entry (or of a one-entry type) that no element of
    /// the layout is built from, whose value then changes nothing (a sweep or a sensitivity
    /// over it would measure nothing). An unknown `components.…` key is the error
    /// [`Scenario::set`] gives; every other key counts as used (`set` checks it).
    pub fn uses(&self, key: &str) -> Result<bool, OverrideError> {
        match key.split_once('.') {
            Some(("components", rest)) => {
                let (ty, entry, _) = self.component_target(key, rest)?;
                Ok(self.layout.elements().any(|e| builds_from(e, ty.name(), entry)))
            }
            _ => Ok(true),
        }
    }

    /// The error for the first of `keys` that reaches nothing in this scenario
    /// ([`Scenario::uses`]): a single scenario's overrides must each change something.
    pub fn check_used<'a>(&self, keys: impl IntoIterator<Item = &'a str>) -> Result<(), OverrideError> {
        for k in keys {
            if !self.uses(k)? {
                check_used_by_any(k, [self])?;
            }
        }
        Ok(())
    }

    /// The component type (its kind), library entry ("" for one-entry types) and parameter
    /// that `components.REST` names, each checked against the library.
    fn component_target<'a>(
        &self,
        key: &str,
        rest: &'a str,
    ) -> Result<(&dyn ComponentType, &'a str, &'static ParamSpec), OverrideError> {
        let lib = &self.layout.library;
        let (section, tail) = rest.split_once('.').unwrap_or((rest, ""));
        let Some(ty) = lib.registry.by_section(section) else {
            let known: Vec<&str> = lib.registry.types().map(|t| t.section()).collect();
            return Err(err(key, format!("unknown component section `{section}` (known: {})", known.join(", "))));
        };
        let (entry, param) = match ty.entries() {
            Entries::Single => ("", tail),
            Entries::Named => {
                let (entry, param) = tail.split_once('.').unwrap_or((tail, ""));
                if lib.entry(ty.name(), entry).is_none() {
                    return Err(err(
                        key,
                        format!(
                            "unknown entry `{entry}` of [{section}] (known: {}); the key is components.{section}.ENTRY.PARAM",
                            lib.entry_names(ty.name()).join(", ")
                        ),
                    ));
                }
                (entry, param)
            }
        };
        let specs = ty.library_params();
        let Some(spec) = find_spec(specs, param) else {
            return Err(err(key, format!("unknown parameter `{param}` of [{section}] (known: {})", settable(specs))));
        };
        Ok((ty, entry, spec))
    }

    /// Sets every `(key, value)` of this scenario (the keys [`Scenario::set`] takes) as a
    /// whole: each value is checked as [`Scenario::set`] checks it, then the layout is rebuilt
    /// and checked once for all the `components.…` and `layout.…` keys, where setting them one
    /// by one rebuilds and checks it once per key (a sweep run's values). The result is the
    /// scenario the keys give one after the other; only the layout between two keys is not
    /// checked, so values that are valid together are accepted whatever their order. If
    /// anything is refused, the keys are set one by one instead, so the error is the one the
    /// first refused key gives then (the keys before it set, as with [`Scenario::set`] in
    /// turn).
    pub fn set_all<'a>(
        &mut self,
        overrides: impl IntoIterator<Item = (&'a str, &'a Value)>,
    ) -> Result<(), OverrideError> {
        let overrides: Vec<(&str, &Value)> = overrides.into_iter().collect();
        if self.set_together(&overrides).is_err() {
            for (k, v) in overrides {
                self.set(k, v)?;
            }
        }
        Ok(())
    }

    /// [`Scenario::set_all`]'s single rebuild: the scenario is changed only if every key is
    /// accepted.
    fn set_together(&mut self, overrides: &[(&str, &Value)]) -> Result<(), OverrideError> {
        let mut library: Option<Library> = None;
        let mut layout: Option<Layout> = None;
        let mut conditions = self.conditions;
        // what the rebuild builds again: (kind, entry) of the library, and element names
        let mut entries: Vec<(&'static str, String)> = Vec::new();
        let mut elements: Vec<String> = Vec::new();
        for &(key, value) in overrides {
            let (head, rest) = key.split_once('.').unwrap_or((key, ""));
            match head {
                "components" => {
                    let lib = library.get_or_insert_with(|| (*self.layout.library).clone());
                    entries.push(self.set_entry_param(lib, key, rest, value)?);
                }
                "layout" if !rest.is_empty() => {
                    let l = layout.get_or_insert_with(|| self.layout.clone());
                    elements.push(self.set_element_param(l, key, rest, value)?);
                }
                "conditions" => set_checked_condition(&mut conditions, key, rest, value)?,
                _ => return Err(err(key, "not a key of the scenario")),
            }
        }
        if library.is_some() || layout.is_some() {
            let base = layout.as_ref().unwrap_or(&self.layout);
            let lib = library.map(Arc::new).unwrap_or_else(|| self.layout.library.clone());
            let key = overrides.first().map(|(k, _)| *k).unwrap_or("");
            let changed =
                |e: &NamedElement| elements.contains(&e.name) || entries.iter().any(|(k, n)| builds_from(e, k, n));
            self.layout = rebuild(base, lib, key, changed)?;
        }
        self.conditions = conditions;
        Ok(())
    }

    fn set_component(&mut self, key: &str, rest: &str, value: &Value) -> Result<(), OverrideError> {
        let mut new = (*self.layout.library).clone();
        let (kind, entry) = self.set_entry_param(&mut new, key, rest, value)?;
        self.layout = rebuild(&self.layout, Arc::new(new), key, |e| builds_from(e, kind, &entry))?;
        Ok(())
    }

    fn set_element(&mut self, key: &str, rest: &str, value: &Value) -> Result<(), OverrideError> {
        let mut layout = self.layout.clone();
        let name = self.set_element_param(&mut layout, key, rest, value)?;
        self.layout = rebuild(&layout, self.layout.library.clone(), key, |e| e.name == name)?;
        Ok(())
    }

    /// Sets the library parameter `components.REST` in `lib` (a copy of this scenario's
    /// library) and checks its entry: the (kind, entry) whose elements need building again.
    fn set_entry_param(
        &self,
        lib: &mut Library,
        key: &str,
        rest: &str,
        value: &Value,
    ) -> Result<(&'static str, String), OverrideError> {
        let (ty, entry, spec) = self.component_target(key, rest)?;
        let (kind, section) = (ty.name(), ty.section());
        let Some(set) = lib.entries.get_mut(&(kind.to_string(), entry.to_string())) else {
            return Err(err(key, format!("the component library has no [{section}] section")));
        };
        set_param(key, set, spec, value)?;
        ty.check_entry(set).map_err(|e| err(key, e.to_string()))?;
        Ok((kind, entry.to_string()))
    }

    /// Sets the element parameter `layout.REST` (`ELEMENT.PARAM`) in `layout` (a copy of this
    /// scenario's): the element's name, whose component needs building again.
    fn set_element_param(
        &self,
        layout: &mut Layout,
        key: &str,
        rest: &str,
        value: &Value,
    ) -> Result<String, OverrideError> {
        let (name, param) = rest.split_once('.').unwrap_or((rest, ""));
        let Some(e) = layout.branches.iter_mut().flat_map(|b| b.elements.iter_mut()).find(|e| e.name == name) else {
            let names: Vec<String> = self.layout.elements().map(|e| e.name.clone()).collect();
            return Err(err(
                key,
                format!("unknown element `{name}` of layout {} (known: {})", self.layout.name, names.join(", ")),
            ));
        };
        let Some(ty) = self.layout.library.registry.get(&e.kind) else {
            return Err(err(key, format!("unknown kind `{}`", e.kind)));
        };
        let specs = ty.element_params();
        let Some(spec) = find_spec(specs, param) else {
            return Err(err(
                key,
                format!(
                    "unknown parameter `{param}` of element `{name}` (kind `{}`; known: {})",
                    e.kind,
                    settable(specs)
                ),
            ));
        };
        set_param(key, &mut e.params, spec, value)?;
        Ok(name.to_string())
    }
}

/// Sets one run condition and checks the conditions with it.
fn set_checked_condition(c: &mut RunConditions, key: &str, name: &str, v: &Value) -> Result<(), OverrideError> {
    set_condition(c, key, name, v)?;
    c.validate().map_err(|e| err(key, e.rule))
}

/// Sets one run condition (not yet validated).
fn set_condition(c: &mut RunConditions, key: &str, name: &str, v: &Value) -> Result<(), OverrideError> {
    let opt = |v: &Value| number(key, v).map(Some);
    match name {
        "ambient_c" => c.ambient_c = number(key, v)?,
        "initial_temp_c" => c.initial_temp_c = opt(v)?,
        "motor_min_flow_lpm" => c.motor_min_flow_lpm = opt(v)?,
        "inverter_min_flow_lpm" => c.inverter_min_flow_lpm = opt(v)?,
        "motor_max_inlet_c" => c.motor_max_inlet_c = opt(v)?,
        "inverter_max_inlet_c" => c.inverter_max_inlet_c = opt(v)?,
        "fan" => c.fan = number(key, v)?,
        "sample_hz" => c.sample_hz = number(key, v)?,
        "rtol" => c.set_rtol(number(key, v)?),
        "derating" => match v {
            Value::Bool(b) => c.derating.enabled = *b,
            _ => return Err(err(key, "must be true or false")),
        },
        _ => return Err(err(key, format!("unknown condition `{name}` (known: {})", CONDITION_KEYS.join(", ")))),
    }
    Ok(())
}

/// A scenario of a cycle run together with the files it was made from, so that every key
/// can be set, the ones naming files too.
#[derive(Debug, Clone)]
pub struct ScenarioFiles {
    /// the scenario
    pub scenario: Scenario,
    /// the layout: a built-in name or a file
    pub layout: String,
    /// the cycle: a built-in name or a file
    pub cycle: String,
    /// the component library file laid over the built-in one
    pub components: Option<PathBuf>,
    /// the vehicle file (`None`: built-in)
    pub vehicle_file: Option<PathBuf>,
    /// the vehicle file's text, with the overrides set so far
    vehicle_text: String,
}

impl ScenarioFiles {
    /// Loads layout, cycle and vehicle as `evtms run` does, with `conditions`.
    pub fn load(
        layout: &str,
        cycle: &str,
        components: Option<&Path>,
        vehicle: Option<&Path>,
        conditions: RunConditions,
    ) -> Result<Self, evtms_io::InputError> {
        let lay = evtms_io::layouts::load_layout(layout, components)?.layout;
        let cyc = evtms_io::cycles::load_cycle(cycle)?;
        let (veh, text) = match vehicle {
            Some(p) => {
                let text = evtms_io::limits::read_toml_file(p)?;
                (parse_vehicle(&p.display().to_string(), &text, p.parent())?, text)
            }
            None => (VehicleConfig::builtin(), String::new()),
        };
        let name = cyc.name().to_string();
        let scenario = Scenario::new(lay, Some(veh), Source::Cycle(cyc), name, conditions)
            .map_err(|e| evtms_io::InputError::new("conditions", e.to_string()))?;
        Ok(Self {
            scenario,
            layout: layout.to_string(),
            cycle: cycle.to_string(),
            components: components.map(Path::to_path_buf),
            vehicle_file: vehicle.map(Path::to_path_buf),
            vehicle_text: text,
        })
    }

    /// Sets one value by its dotted key (module doc). `layout` reloads the layout: component
    /// and element overrides set before it are gone ([`ScenarioFiles::set_all`] orders them).
    pub fn set(&mut self, key: &str, value: &Value) -> Result<(), OverrideError> {
        let text = |v: &Value| match v {
            Value::Text(s) => Ok(s.clone()),
            other => Err(err(key, format!("must be a name or a file, not `{other}`"))),
        };
        match key.split_once('.').map(|(h, r)| (h, Some(r))).unwrap_or((key, None)) {
            ("layout", None) => {
                let name = text(value)?;
                let l = evtms_io::layouts::load_layout(&name, self.components.as_deref())
                    .map_err(|e| err(key, e.to_string()))?;
                self.scenario.layout = l.layout;
                self.layout = name;
                Ok(())
            }
            ("cycle", None) => {
                let name = text(value)?;
                let c = evtms_io::cycles::load_cycle(&name).map_err(|e| err(key, e.to_string()))?;
                self.scenario.name = c.name().to_string();
                self.scenario.source = Source::Cycle(c);
                self.cycle = name;
                Ok(())
            }
            ("vehicle", Some(rest)) => self.set_vehicle(key, rest, value),
            _ => self.scenario.set(key, value),
        }
    }

    /// Sets every `(key, value)`, `layout` and `cycle` first, so that the others apply to the
    /// layout and cycle chosen.
    pub fn set_all<'a>(
        &mut self,
        overrides: impl IntoIterator<Item = (&'a str, &'a Value)>,
    ) -> Result<(), OverrideError> {
        let (first, rest): (Vec<_>, Vec<_>) =
            overrides.into_iter().partition(|(k, _)| matches!(*k, "layout" | "cycle"));
        // the files first, then the scenario's own keys with one rebuild of the layout
        let (files, own): (Vec<_>, Vec<_>) = rest.into_iter().partition(|(k, _)| k.starts_with("vehicle."));
        for (k, v) in first.into_iter().chain(files) {
            self.set(k, v)?;
        }
        self.scenario.set_all(own)
    }

    fn set_vehicle(&mut self, key: &str, rest: &str, value: &Value) -> Result<(), OverrideError> {
        let mut table: toml::Table =
            toml::from_str(&self.vehicle_text).map_err(|e| err(key, format!("vehicle file: {}", e.message())))?;
        let path: Vec<&str> = rest.split('.').collect();
        if path.len() < 2 {
            return Err(err(key, "the key is vehicle.SECTION.KEY (sections: vehicle, driver, motor, inverter)"));
        }
        let mut t = &mut table;
        for seg in &path[..path.len() - 1] {
            let entry = t.entry(seg.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
            let toml::Value::Table(sub) = entry else {
                return Err(err(key, format!("`{seg}` is not a section of the vehicle file")));
            };
            t = sub;
        }
        let v = match value {
            Value::Number(x) => toml::Value::Float(*x),
            Value::Bool(b) => toml::Value::Boolean(*b),
            Value::Text(s) => toml::Value::String(s.clone()),
        };
        t.insert(path[path.len() - 1].to_string(), v);
        let text = toml::to_string(&table).map_err(|e| err(key, e.to_string()))?;
        let origin =
            self.vehicle_file.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "built-in vehicle".into());
        let base = self.vehicle_file.as_deref().and_then(Path::parent);
        let veh = parse_vehicle(&origin, &text, base).map_err(|e| err(key, e.message))?;
        self.scenario.vehicle = Some(veh);
        self.vehicle_text = text;
        Ok(())
    }
}
