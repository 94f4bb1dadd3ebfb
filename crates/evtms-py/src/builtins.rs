//! The built-in layouts, cycles and vehicle, parsed once per process: they are compiled in
//! and cannot change, and parsing them costs a few percent of a run. Files are read anew on
//! every call (a user may edit them between calls).

use evtms_core::circuit::Layout;
use evtms_core::cycle::DriveCycle;
use evtms_io::InputError;
use evtms_io::cycles::load_cycle;
use evtms_io::layouts::{builtin_layout_names, load_layout};
use evtms_io::vehicle::{VehicleConfig, load_vehicle};
use std::collections::HashMap;
use std::path::Path;
use std::sync::{Mutex, OnceLock};

/// Parsed built-ins by name.
struct Cache<T>(OnceLock<Mutex<HashMap<String, T>>>);

impl<T: Clone> Cache<T> {
    const fn new() -> Self {
        Self(OnceLock::new())
    }

    /// The built-in `name`, parsed by `load` the first time.
    fn get(&self, name: &str, load: impl FnOnce() -> Result<T, InputError>) -> Result<T, InputError> {
        let map = self.0.get_or_init(|| Mutex::new(HashMap::new()));
        if let Some(v) = map.lock().unwrap_or_else(|p| p.into_inner()).get(name) {
            return Ok(v.clone());
        }
        let v = load()?;
        map.lock().unwrap_or_else(|p| p.into_inner()).insert(name.to_string(), v.clone());
        Ok(v)
    }
}

static LAYOUTS: Cache<Layout> = Cache::new();
static CYCLES: Cache<DriveCycle> = Cache::new();
static VEHICLE: Cache<VehicleConfig> = Cache::new();

/// `load_layout(spec, components)?.layout`, a built-in with its own library parsed once.
pub fn layout(spec: &str, components: Option<&Path>) -> Result<Layout, InputError> {
    let load = || Ok(load_layout(spec, components)?.layout);
    if components.is_none() && builtin_layout_names().contains(&spec) { LAYOUTS.get(spec, load) } else { load() }
}

/// `load_cycle(spec)`, a built-in parsed once.
pub fn cycle(spec: &str) -> Result<DriveCycle, InputError> {
    if evtms_io::cycles::BUILTIN_CYCLES.iter().any(|c| c.name == spec) {
        CYCLES.get(spec, || load_cycle(spec))
    } else {
        load_cycle(spec)
    }
}

/// `load_vehicle(path)`, the built-in car parsed once.
pub fn vehicle(path: Option<&Path>) -> Result<VehicleConfig, InputError> {
    match path {
        None => VEHICLE.get("", || load_vehicle(None)),
        Some(_) => load_vehicle(path),
    }
}
