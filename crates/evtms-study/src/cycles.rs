//! `evtms cycles`: the statistics of the built-in driving cycles, or of one cycle.

use evtms_io::InputError;
use evtms_io::cycles::{BUILTIN_CYCLES, builtin_cycle, load_cycle};
use serde::Serialize;

/// One cycle's statistics (`evtms cycles --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CycleRow {
    /// name (a built-in's, or the file given)
    pub name: String,
    /// what it is
    pub description: String,
    /// duration \[s\]
    pub duration_s: f64,
    /// distance \[km\]
    pub distance_km: f64,
    /// top speed \[km/h\]
    pub v_max_kmh: f64,
    /// mean speed \[km/h\]
    pub v_mean_kmh: f64,
    /// largest acceleration \[m/s²\]
    pub accel_max_m_per_s2: f64,
    /// largest deceleration \[m/s²\]
    pub decel_max_m_per_s2: f64,
}

/// The rows of cycle `spec` (a built-in name or a CSV file), or of every built-in cycle.
pub fn cycle_rows(spec: Option<&str>) -> Result<Vec<CycleRow>, InputError> {
    let list = match spec {
        Some(spec) => vec![(spec.to_string(), "user cycle".to_string(), load_cycle(spec)?)],
        None => BUILTIN_CYCLES
            .iter()
            .filter_map(|c| Some((c.name.to_string(), c.description.to_string(), builtin_cycle(c.name)?)))
            .collect(),
    };
    Ok(list
        .into_iter()
        .map(|(name, description, c)| {
            let s = c.stats();
            CycleRow {
                name,
                description,
                duration_s: s.duration_s,
                distance_km: s.distance_m * 1e-3,
                v_max_kmh: s.v_max * 3.6,
                v_mean_kmh: s.v_mean * 3.6,
                accel_max_m_per_s2: s.accel_max,
                decel_max_m_per_s2: s.decel_max,
            }
        })
        .collect())
}
