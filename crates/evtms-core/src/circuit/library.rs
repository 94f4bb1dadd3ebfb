//! The component library: checked library entries of every component type, by type and entry
//! name, with the registry of types that reads them. A component file (`evtms-io`) is read
//! into one; layout elements are built from it.

use crate::component::{BuildContext, Component, Entries, ParamError, ParamSet, Registry};
use std::collections::BTreeMap;

/// Library entries by (type name, entry name); types with a single entry use the name `""`.
#[derive(Debug, Clone)]
pub struct Library {
    /// the component types
    pub registry: Registry,
    /// the checked entries, numbers in SI
    pub entries: BTreeMap<(String, String), ParamSet>,
}

/// Why an element could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ElementError {
    /// no type of that name
    #[error("unknown kind `{kind}` (known: {known})")]
    UnknownKind {
        /// the kind asked for
        kind: String,
        /// the registered types
        known: String,
    },
    /// a named entry the library does not hold
    #[error("unknown model `{entry}` of kind `{kind}` (library has: {known})")]
    UnknownEntry {
        /// the type
        kind: String,
        /// the entry asked for
        entry: String,
        /// the entries there are
        known: String,
    },
    /// the library has no data for the type
    #[error("the component library has no [{section}] section for kind `{kind}`")]
    NoData {
        /// the type
        kind: String,
        /// its section
        section: String,
    },
    /// a parameter problem
    #[error("{0}")]
    Param(#[from] ParamError),
}

impl Library {
    /// An empty library of the types in `registry`.
    pub fn new(registry: Registry) -> Self {
        Self { registry, entries: BTreeMap::new() }
    }

    /// The entry `name` of type `kind` (`""` for single-entry types).
    pub fn entry(&self, kind: &str, name: &str) -> Option<&ParamSet> {
        self.entries.get(&(kind.to_string(), name.to_string()))
    }

    /// Names of the entries of type `kind`.
    pub fn entry_names(&self, kind: &str) -> Vec<&str> {
        self.entries.keys().filter(|(k, _)| k == kind).map(|(_, n)| n.as_str()).collect()
    }

    /// Builds an element of type `kind` from library entry `entry` (named types) and its own
    /// checked parameters `element`.
    pub fn build(
        &self,
        kind: &str,
        entry: Option<&str>,
        element: &ParamSet,
        name: &str,
        branches: &[String],
    ) -> Result<Box<dyn Component>, ElementError> {
        let t = self
            .registry
            .get(kind)
            .ok_or_else(|| ElementError::UnknownKind { kind: kind.into(), known: self.registry.names() })?;
        let entry_name = match t.entries() {
            Entries::Single => "",
            Entries::Named => entry.unwrap_or(""),
        };
        let data = self.entry(kind, entry_name).ok_or_else(|| match t.entries() {
            Entries::Single => ElementError::NoData { kind: kind.into(), section: t.section().into() },
            Entries::Named => ElementError::UnknownEntry {
                kind: kind.into(),
                entry: entry_name.into(),
                known: self.entry_names(kind).join(", "),
            },
        })?;
        let ctx = BuildContext { element: name, entry: (!entry_name.is_empty()).then_some(entry_name), branches };
        Ok(t.build(data, element, &ctx)?)
    }
}
