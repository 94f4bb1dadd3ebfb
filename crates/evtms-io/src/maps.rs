//! Efficiency-map files: CSV (long format, one grid point per row) or TOML (axes and grids).
//!
//! CSV: header `speed_rpm,torque_nm,motoring,generating`, every (speed, torque) pair of a
//! rectangular grid exactly once, any order. TOML: `speed_rpm = [...]`, `torque_nm = [...]`,
//! `motoring = [[...], ...]` and `generating = [[...], ...]`, one inner array per speed.
//! Efficiencies are fractions, 0 < η ≤ 1; axes strictly increasing and ≥ 0.

use crate::error::InputError;
use evtms_core::interp::Grid2;
use evtms_core::powertrain::EfficiencyMap;
use evtms_core::units::{rads_to_rpm, rpm_to_rads};
use serde::Deserialize;
use std::fmt::Write as _;
use std::path::Path;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MapToml {
    speed_rpm: Vec<f64>,
    torque_nm: Vec<f64>,
    motoring: Vec<Vec<f64>>,
    generating: Vec<Vec<f64>>,
}

/// Loads an efficiency map from a `.csv` or `.toml` file.
pub fn load_efficiency_map(path: &Path) -> Result<EfficiencyMap, InputError> {
    let origin = path.display().to_string();
    match path.extension().and_then(|e| e.to_str()) {
        Some("csv") => parse_map_csv(&origin, &crate::limits::read_csv_file(path)?),
        Some("toml") => parse_map_toml(&origin, &crate::limits::read_toml_file(path)?),
        _ => Err(InputError::new(&origin, "efficiency map must be a .csv or .toml file")),
    }
}

fn build(
    origin: &str,
    speed_rpm: Vec<f64>,
    torque: Vec<f64>,
    mot: Vec<f64>,
    gen_: Vec<f64>,
) -> Result<EfficiencyMap, InputError> {
    if let Some(v) = speed_rpm.iter().chain(torque.iter()).find(|v| **v < 0.0) {
        return Err(InputError::new(origin, format!("axis value {v} is negative (use magnitudes)")));
    }
    // the axes are checked here, in the file's units (rpm, N·m), before the speed becomes rad/s
    for (name, axis) in [("speed_rpm", &speed_rpm), ("torque_nm", &torque)] {
        if axis.len() < 2 {
            return Err(InputError::new(origin, format!("{name}: needs at least 2 values, found {}", axis.len())));
        }
        if let Some(v) = axis.iter().find(|v| !v.is_finite()) {
            return Err(InputError::new(origin, format!("{name}: {v} is not a finite number")));
        }
        if let Some(w) = axis.windows(2).find(|w| w[1] <= w[0]) {
            return Err(InputError::new(origin, format!("{name}: not strictly increasing ({} after {})", w[1], w[0])));
        }
    }
    let ws: Vec<f64> = speed_rpm.iter().map(|&n| rpm_to_rads(n)).collect();
    let g = |z: Vec<f64>, which: &str| {
        Grid2::with_axis_names(ws.clone(), torque.clone(), z, "speed_rpm", "torque_nm")
            .map_err(|e| InputError::new(origin, format!("{which}: {e}")))
    };
    let m = g(mot, "motoring")?;
    let gg = g(gen_, "generating")?;
    EfficiencyMap::new(m, gg).map_err(|e| InputError::new(origin, e.to_string()))
}

/// Parses a TOML efficiency map.
pub fn parse_map_toml(origin: &str, text: &str) -> Result<EfficiencyMap, InputError> {
    let t: MapToml = toml::from_str(text).map_err(|e| crate::error::toml_error(origin, text, &e))?;
    for (name, grid) in [("motoring", &t.motoring), ("generating", &t.generating)] {
        if grid.len() != t.speed_rpm.len() || grid.iter().any(|r| r.len() != t.torque_nm.len()) {
            return Err(InputError::new(
                origin,
                format!(
                    "`{name}` must have one row per speed ({}) of one value per torque ({})",
                    t.speed_rpm.len(),
                    t.torque_nm.len()
                ),
            ));
        }
    }
    let flat = |g: Vec<Vec<f64>>| g.into_iter().flatten().collect::<Vec<_>>();
    build(origin, t.speed_rpm, t.torque_nm, flat(t.motoring), flat(t.generating))
}

/// Parses a CSV efficiency map (long format).
pub fn parse_map_csv(origin: &str, text: &str) -> Result<EfficiencyMap, InputError> {
    let g =
        crate::grid_csv::read_grid(origin, text, "speed_rpm", "torque_nm", &["motoring", "generating"], |_, _| None)?;
    let mut values = g.values.into_iter();
    let (mot, gen_) = (values.next().expect("motoring"), values.next().expect("generating"));
    build(origin, g.x, g.y, mot, gen_)
}

/// Writes a map in the CSV long format.
pub fn map_to_csv(map: &EfficiencyMap) -> String {
    let mut s = String::from("speed_rpm,torque_nm,motoring,generating\n");
    let (m, g) = (map.motoring(), map.generating());
    let ny = m.y().len();
    for (i, &w) in m.x().iter().enumerate() {
        for (j, &t) in m.y().iter().enumerate() {
            let _ = writeln!(s, "{:.4},{:.4},{:.6},{:.6}", rads_to_rpm(w), t, m.z()[i * ny + j], g.z()[i * ny + j]);
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip() {
        let text =
            "speed_rpm,torque_nm,motoring,generating\n0,0,0.5,0.4\n0,10,0.6,0.5\n100,0,0.7,0.6\n100,10,0.9,0.8\n";
        let m = parse_map_csv("m.csv", text).unwrap();
        let back = parse_map_csv("m2.csv", &map_to_csv(&m)).unwrap();
        let w = rpm_to_rads(50.0);
        assert!((m.eta(5.0, w) - back.eta(5.0, w)).abs() < 1e-5);
        assert!((m.eta(5.0, w) - 0.675).abs() < 1e-9);
    }

    #[test]
    fn rejects_bad_maps() {
        let e = parse_map_csv(
            "m.csv",
            "speed_rpm,torque_nm,motoring,generating\n0,0,0.5,0.4\n0,10,1.2,0.5\n100,0,0.7,0.6\n100,10,0.9,0.8\n",
        )
        .unwrap_err();
        assert!(e.message.contains("0 < η ≤ 1"), "{e}");
        let e = parse_map_csv(
            "m.csv",
            "speed_rpm,torque_nm,motoring,generating\n0,0,0.5,0.4\n0,10,0.6,0.5\n100,0,0.7,0.6\n",
        )
        .unwrap_err();
        assert!(e.message.contains("missing"), "{e}");
        let e = parse_map_toml(
            "m.toml",
            "speed_rpm=[0,1]\ntorque_nm=[1,0]\nmotoring=[[0.5,0.5],[0.5,0.5]]\ngenerating=[[0.5,0.5],[0.5,0.5]]\n",
        )
        .unwrap_err();
        assert!(e.message.contains("not strictly increasing"), "{e}");
        // a speed axis is reported in rpm, the unit of the file
        let e = parse_map_toml(
            "m.toml",
            "speed_rpm=[0,3000,2000]\ntorque_nm=[0,1]\nmotoring=[[0.5,0.5],[0.5,0.5],[0.5,0.5]]\ngenerating=[[0.5,0.5],[0.5,0.5],[0.5,0.5]]\n",
        )
        .unwrap_err();
        assert!(e.message.contains("speed_rpm") && e.message.contains("2000 after 3000"), "{e}");
    }
}
