//! Declared parameters: every parameter of a component type is declared once, with its key
//! (unit in the name), the factor and offset that turn the file's unit into SI, its valid
//! range and its meaning. File readers (`evtms-io`) check values against the declaration and
//! hand the type a [`ParamSet`] in SI; the type reads it when it builds an element.

use crate::interp::Grid2;
use std::collections::BTreeMap;

/// Conversion of a file unit to SI, done in the same floating-point operations everywhere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Unit {
    /// `si = value · factor`
    Scale(f64),
    /// `si = value · a · b` (two factors, applied in turn)
    Scale2(f64, f64),
    /// °C → K
    Celsius,
    /// l/min → m³/s
    Lpm,
}

impl Unit {
    /// Already SI (or dimensionless).
    pub const SI: Unit = Unit::Scale(1.0);
    /// millimetres → m
    pub const MM: Unit = Unit::Scale(1e-3);
    /// litres → m³
    pub const LITRE: Unit = Unit::Scale(1e-3);
    /// mm² → m²
    pub const MM2: Unit = Unit::Scale(1e-6);
    /// kJ/K → J/K
    pub const KJ_PER_K: Unit = Unit::Scale(1e3);
    /// kPa → Pa
    pub const KPA: Unit = Unit::Scale(1e3);
    /// kPa/(l/min) → Pa/(m³/s)
    pub const KPA_PER_LPM: Unit = Unit::Scale2(1e3, 6e4);
    /// kPa/(l/min)² → Pa/(m³/s)²
    pub const KPA_PER_LPM2: Unit = Unit::Scale2(1e3, 3.6e9);
    /// 1/MPa → 1/Pa
    pub const PER_MPA: Unit = Unit::Scale(1e-6);
    /// °C → K
    pub const CELSIUS: Unit = Unit::Celsius;
    /// l/min → m³/s
    pub const LPM: Unit = Unit::Lpm;
    /// Converts a file value to SI.
    #[inline]
    pub fn to_si(self, v: f64) -> f64 {
        match self {
            Unit::Scale(f) => {
                if f == 1.0 {
                    v
                } else {
                    v * f
                }
            }
            Unit::Scale2(a, b) => v * a * b,
            Unit::Celsius => crate::units::c_to_k(v),
            Unit::Lpm => crate::units::lpm_to_m3s(v),
        }
    }
}

/// What kind of value a parameter takes, and its valid range (in the file's unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamKind {
    /// a number in `lo…hi` (`lo_open`: strictly above `lo`)
    Number {
        /// file unit → SI
        unit: Unit,
        /// lower bound
        lo: f64,
        /// the lower bound itself is not valid
        lo_open: bool,
        /// upper bound
        hi: f64,
    },
    /// true or false
    Bool,
    /// a word from a fixed list
    Choice(&'static [&'static str]),
    /// a name of another library entry or layout item, resolved by the type
    Name,
    /// a list of names (branches, …)
    Names,
    /// a CSV map file `x,y,z` read by the loader into a [`Grid2`] in SI: x and y columns with
    /// their units, the value column
    Map {
        /// header and unit of the first axis
        x: (&'static str, Unit),
        /// header and unit of the second axis
        y: (&'static str, Unit),
        /// header of the value column
        z: &'static str,
        /// values must lie in (`z_lo`, `z_hi`]
        z_lo: f64,
        /// upper bound of the values
        z_hi: f64,
    },
}

impl ParamKind {
    /// A number > 0.
    pub const fn positive(unit: Unit) -> Self {
        ParamKind::Number { unit, lo: 0.0, lo_open: true, hi: f64::INFINITY }
    }
    /// A number ≥ 0.
    pub const fn non_negative(unit: Unit) -> Self {
        ParamKind::Number { unit, lo: 0.0, lo_open: false, hi: f64::INFINITY }
    }
    /// A number in `lo…hi` (both valid).
    pub const fn between(unit: Unit, lo: f64, hi: f64) -> Self {
        ParamKind::Number { unit, lo, lo_open: false, hi }
    }
    /// A number in 0…1.
    pub const FRACTION: ParamKind = ParamKind::between(Unit::SI, 0.0, 1.0);

    /// Checks a number against the range; `Err` names the bound it breaks.
    pub fn check(&self, v: f64) -> Result<(), String> {
        let ParamKind::Number { lo, lo_open, hi, .. } = *self else { return Ok(()) };
        if !v.is_finite() {
            return Err("must be a finite number".into());
        }
        if lo_open && v <= lo {
            return Err(format!("must be > {lo}"));
        }
        if !lo_open && v < lo {
            return Err(format!("must be ≥ {lo}"));
        }
        if v > hi {
            return Err(format!("must be ≤ {hi}"));
        }
        Ok(())
    }
}

/// One declared parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// key in the file, unit in the name; dotted for sub-tables (`thermal.k_heat_fluid`)
    pub key: &'static str,
    /// value kind and range
    pub kind: ParamKind,
    /// value when absent (in the file's unit; `None`: required)
    pub default: Option<Default>,
    /// what it is
    pub doc: &'static str,
}

/// A default value of a parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Default {
    /// a number in the file's unit
    Number(f64),
    /// a flag
    Bool(bool),
    /// absent: the type decides (an optional parameter)
    Absent,
}

impl ParamSpec {
    /// A required number.
    pub const fn number(key: &'static str, kind: ParamKind, doc: &'static str) -> Self {
        Self { key, kind, default: None, doc }
    }
    /// A number with a default.
    pub const fn number_or(key: &'static str, kind: ParamKind, default: f64, doc: &'static str) -> Self {
        Self { key, kind, default: Some(Default::Number(default)), doc }
    }
    /// An optional value the type handles when absent.
    pub const fn optional(key: &'static str, kind: ParamKind, doc: &'static str) -> Self {
        Self { key, kind, default: Some(Default::Absent), doc }
    }
    /// A flag with a default.
    pub const fn flag(key: &'static str, default: bool, doc: &'static str) -> Self {
        Self { key, kind: ParamKind::Bool, default: Some(Default::Bool(default)), doc }
    }
    /// A required value of any other kind.
    pub const fn required(key: &'static str, kind: ParamKind, doc: &'static str) -> Self {
        Self { key, kind, default: None, doc }
    }
}

/// A checked parameter value, numbers in SI.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// a number \[SI\]
    Number(f64),
    /// a flag
    Bool(bool),
    /// a word or name
    Text(String),
    /// a list of names
    Names(Vec<String>),
    /// a map read from a file
    Map(Box<Grid2>),
}

/// A parameter problem, naming the key (the reader adds file and line).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{key}`: {message}")]
pub struct ParamError {
    /// the key
    pub key: String,
    /// what is wrong
    pub message: String,
}

impl ParamError {
    /// A problem with `key`.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self { key: key.into(), message: message.into() }
    }
}

/// The checked parameters of one library entry or layout element: SI values by key, and the
/// values in the file's units (for reports and sweeps).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ParamSet {
    values: BTreeMap<String, ParamValue>,
    file_values: BTreeMap<String, f64>,
}

impl ParamSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets a value (SI numbers; `file` is the number as written, for reports).
    pub fn insert(&mut self, key: &str, v: ParamValue, file: Option<f64>) {
        if let Some(f) = file {
            self.file_values.insert(key.to_string(), f);
        }
        self.values.insert(key.to_string(), v);
    }

    /// Checks a number against `spec` and sets it (file unit in, SI stored).
    pub fn set_number(&mut self, spec: &ParamSpec, v: f64) -> Result<(), ParamError> {
        let ParamKind::Number { unit, .. } = spec.kind else {
            return Err(ParamError::new(spec.key, "is not a number parameter"));
        };
        spec.kind.check(v).map_err(|m| ParamError::new(spec.key, format!("= {} {m}", compact(v))))?;
        self.insert(spec.key, ParamValue::Number(unit.to_si(v)), Some(v));
        Ok(())
    }

    /// Fills the defaults of `specs` that are not set, and reports the first missing
    /// required parameter.
    pub fn complete(&mut self, specs: &[ParamSpec]) -> Result<(), ParamError> {
        for s in specs {
            if self.values.contains_key(s.key) {
                continue;
            }
            match s.default {
                None => return Err(ParamError::new(s.key, "is required")),
                Some(Default::Number(v)) => self.set_number(s, v)?,
                Some(Default::Bool(b)) => self.insert(s.key, ParamValue::Bool(b), None),
                Some(Default::Absent) => {}
            }
        }
        Ok(())
    }

    /// Whether `key` is set.
    pub fn has(&self, key: &str) -> bool {
        self.values.contains_key(key)
    }

    /// A number \[SI\].
    pub fn num(&self, key: &str) -> Result<f64, ParamError> {
        match self.values.get(key) {
            Some(ParamValue::Number(v)) => Ok(*v),
            Some(_) => Err(ParamError::new(key, "must be a number")),
            None => Err(ParamError::new(key, "is required")),
        }
    }

    /// A number if set \[SI\].
    pub fn num_opt(&self, key: &str) -> Option<f64> {
        match self.values.get(key) {
            Some(ParamValue::Number(v)) => Some(*v),
            _ => None,
        }
    }

    /// A flag.
    pub fn flag(&self, key: &str) -> Result<bool, ParamError> {
        match self.values.get(key) {
            Some(ParamValue::Bool(v)) => Ok(*v),
            Some(_) => Err(ParamError::new(key, "must be true or false")),
            None => Err(ParamError::new(key, "is required")),
        }
    }

    /// A word or name, if set.
    pub fn text(&self, key: &str) -> Option<&str> {
        match self.values.get(key) {
            Some(ParamValue::Text(s)) => Some(s),
            _ => None,
        }
    }

    /// A list of names, if set.
    pub fn names(&self, key: &str) -> Option<&[String]> {
        match self.values.get(key) {
            Some(ParamValue::Names(v)) => Some(v),
            _ => None,
        }
    }

    /// A map, if set.
    pub fn map(&self, key: &str) -> Option<&Grid2> {
        match self.values.get(key) {
            Some(ParamValue::Map(g)) => Some(g),
            _ => None,
        }
    }

    /// The number as written in the file (its unit in the key), if it was a number.
    pub fn file_value(&self, key: &str) -> Option<f64> {
        self.file_values.get(key).copied()
    }

    /// Every key set, in order.
    pub fn keys(&self) -> impl Iterator<Item = &str> {
        self.values.keys().map(String::as_str)
    }
}

/// The declaration of `key` in `specs`.
pub fn find_spec<'a>(specs: &'a [ParamSpec], key: &str) -> Option<&'a ParamSpec> {
    specs.iter().find(|s| s.key == key)
}

/// A number as a person reads it: plain, or in exponent form when very large or small.
pub fn compact(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-6..1e9).contains(&v.abs()) { format!("{v:e}") } else { format!("{v}") }
}
