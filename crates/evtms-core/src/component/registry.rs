//! The component types a model can be built from: the built-in ones, and any a program
//! registers. Adding a type is one line in [`builtin_registry`] (or one call to
//! [`Registry::register`] from outside the crate).

use super::ComponentType;
use std::sync::{Arc, Mutex};

/// Component types by name.
#[derive(Clone)]
pub struct Registry {
    types: Vec<Arc<dyn ComponentType>>,
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.types.iter().map(|t| t.name())).finish()
    }
}

impl Registry {
    /// No types.
    pub fn empty() -> Self {
        Self { types: Vec::new() }
    }
    /// Adds (or replaces) a type.
    pub fn register(&mut self, t: Arc<dyn ComponentType>) {
        self.types.retain(|x| x.name() != t.name());
        self.types.push(t);
    }
    /// The type of that name.
    pub fn get(&self, name: &str) -> Option<&dyn ComponentType> {
        self.types.iter().find(|t| t.name() == name).map(|t| t.as_ref())
    }
    /// The type whose library section is `section`.
    pub fn by_section(&self, section: &str) -> Option<&dyn ComponentType> {
        self.types.iter().find(|t| t.section() == section).map(|t| t.as_ref())
    }
    /// Every type, in registration order.
    pub fn types(&self) -> impl Iterator<Item = &dyn ComponentType> {
        self.types.iter().map(|t| t.as_ref())
    }
    /// The names of every type, comma-separated (for messages).
    pub fn names(&self) -> String {
        self.types.iter().map(|t| t.name()).collect::<Vec<_>>().join(", ")
    }
}

/// The built-in types: hose (`pipe`), `pump`, `motor`, `inverter`, `radiator`, `cold_plate`.
pub fn builtin_registry() -> Registry {
    let mut r = Registry::empty();
    r.register(Arc::new(super::hose::HoseType));
    r.register(Arc::new(super::motor::MotorType));
    r.register(Arc::new(super::inverter::InverterType));
    r.register(Arc::new(super::radiator::RadiatorType));
    r.register(Arc::new(super::pump::PumpType));
    r.register(Arc::new(super::cold_plate::ColdPlateType));
    r
}

/// Interpolation tables kept for reuse, by what they were sampled from: a comparison of
/// layouts, or several FMU instances, sample them once. Used when a model is built, never in
/// a right-hand side.
pub struct TableCache<K, V> {
    entries: Mutex<Vec<(K, Arc<V>)>>,
}

/// Sets of tables a cache keeps.
const CACHE_LEN: usize = 8;

impl<K, V> TableCache<K, V> {
    /// An empty cache.
    pub const fn new() -> Self {
        Self { entries: Mutex::new(Vec::new()) }
    }
}

impl<K, V> Default for TableCache<K, V> {
    fn default() -> Self {
        Self::new()
    }
}

/// The tables for `key` from `cache`, sampled by `make` on a miss.
pub fn cached<K: PartialEq, V>(cache: &TableCache<K, V>, key: K, make: impl FnOnce() -> V) -> Arc<V> {
    // a poisoned lock only means another thread panicked while sampling: the list is intact
    let hit = {
        let c = cache.entries.lock().unwrap_or_else(|e| e.into_inner());
        c.iter().find(|(k, _)| *k == key).map(|(_, t)| Arc::clone(t))
    };
    if let Some(t) = hit {
        return t;
    }
    let t = Arc::new(make());
    let mut c = cache.entries.lock().unwrap_or_else(|e| e.into_inner());
    if c.len() >= CACHE_LEN {
        c.remove(0);
    }
    c.push((key, Arc::clone(&t)));
    t
}
