//! Driving cycles: the built-in traces (embedded from `resources/cycles`) and user CSV files
//! with the header `time_s,speed_kmh[,grade_pct]`.

use crate::csv_text::{CsvText, line_of, number};
use crate::error::InputError;
use crate::limits::{MAX_CYCLE_DURATION_S, MAX_CYCLE_SPEED_KMH};
use evtms_core::cycle::{CycleError, DriveCycle};
use std::path::Path;

const WLTC: &str = include_str!("../../../resources/cycles/wltc_class3b.csv");
const URBAN: &str = include_str!("../../../resources/cycles/artemis_urban.csv");
const RURAL: &str = include_str!("../../../resources/cycles/artemis_rural.csv");
const MW130: &str = include_str!("../../../resources/cycles/artemis_motorway130.csv");
const MW150: &str = include_str!("../../../resources/cycles/artemis_motorway150.csv");

/// A built-in cycle: name and description.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BuiltinCycle {
    /// name used on the command line
    pub name: &'static str,
    /// what it is
    pub description: &'static str,
}

/// The built-in cycles, in listing order.
pub const BUILTIN_CYCLES: [BuiltinCycle; 6] = [
    BuiltinCycle { name: "wltc", description: "WLTC class 3b (UN GTR No. 15)" },
    BuiltinCycle { name: "artemis", description: "ARTEMIS urban + rural road (the paper's city + suburban)" },
    BuiltinCycle { name: "artemis-urban", description: "Common ARTEMIS Driving Cycle: urban" },
    BuiltinCycle { name: "artemis-rural", description: "Common ARTEMIS Driving Cycle: rural road" },
    BuiltinCycle {
        name: "artemis-motorway130",
        description: "Common ARTEMIS Driving Cycle: motorway, 130 km/h variant",
    },
    BuiltinCycle {
        name: "artemis-motorway150",
        description: "Common ARTEMIS Driving Cycle: motorway, 150 km/h variant",
    },
];

fn parse_embedded(name: &str, text: &str) -> DriveCycle {
    parse_cycle_text(name, name, text).expect("built-in cycle data is valid")
}

/// A built-in cycle by name, or `None`.
pub fn builtin_cycle(name: &str) -> Option<DriveCycle> {
    Some(match name {
        "wltc" => parse_embedded("wltc", WLTC),
        "artemis-urban" => parse_embedded("artemis-urban", URBAN),
        "artemis-rural" => parse_embedded("artemis-rural", RURAL),
        "artemis-motorway130" => parse_embedded("artemis-motorway130", MW130),
        "artemis-motorway150" => parse_embedded("artemis-motorway150", MW150),
        "artemis" => parse_embedded("artemis-urban", URBAN).then(&parse_embedded("artemis-rural", RURAL), "artemis"),
        _ => return None,
    })
}

/// A built-in cycle by name, or a CSV file by path.
pub fn load_cycle(spec: &str) -> Result<DriveCycle, InputError> {
    if let Some(c) = builtin_cycle(spec) {
        return Ok(c);
    }
    let path = Path::new(spec);
    if !path.exists() {
        let names: Vec<&str> = BUILTIN_CYCLES.iter().map(|c| c.name).collect();
        return Err(InputError::new(
            spec,
            format!("no built-in cycle of that name ({}) and no such file", names.join(", ")),
        ));
    }
    let text = crate::limits::read_csv_file(path)?;
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| spec.to_string());
    parse_cycle_text(spec, &name, &text)
}

/// Parses cycle CSV text; `origin` names the source in errors. Lines starting with `#` are
/// comments.
pub fn parse_cycle_text(origin: &str, name: &str, text: &str) -> Result<DriveCycle, InputError> {
    let mut csv = CsvText::open(origin, text, "file is empty (expected a header `time_s,speed_kmh`)")?;
    let (headers, header_line) = (csv.headers.clone(), csv.header_line);
    let find = |col: &str| csv.find(col);
    let known = ["time_s", "speed_kmh", "grade_pct"];
    if let Some(unknown) = headers.iter().find(|h| !known.contains(h)) {
        return Err(InputError::at(
            origin,
            header_line,
            format!("unknown column `{unknown}` (expected time_s, speed_kmh and optionally grade_pct)"),
        ));
    }
    let it = find("time_s").ok_or_else(|| InputError::at(origin, header_line, "missing column `time_s`"))?;
    let iv = find("speed_kmh").ok_or_else(|| InputError::at(origin, header_line, "missing column `speed_kmh`"))?;
    let ig = find("grade_pct");
    let (mut time, mut speed, mut grade, mut lines) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for rec in csv.reader.records() {
        let rec = rec.map_err(|e| crate::error::csv_record_error(origin, &e))?;
        let line = line_of(&rec);
        crate::csv_text::check_rows(origin, line, time.len())?;
        let num = |i: usize, col: &str| number(origin, line, &rec, i, col);
        let t = num(it, "time_s")?;
        if let Some(&t0) = time.first()
            && t - t0 > MAX_CYCLE_DURATION_S
        {
            return Err(InputError::at(
                origin,
                line,
                format!(
                    "time {t} s is more than {MAX_CYCLE_DURATION_S} s (48 h) after the first row: the longest cycle"
                ),
            ));
        }
        let v = num(iv, "speed_kmh")?;
        if v > MAX_CYCLE_SPEED_KMH {
            return Err(InputError::at(origin, line, format!("speed {v} km/h is above {MAX_CYCLE_SPEED_KMH} km/h")));
        }
        time.push(t);
        speed.push(v / 3.6);
        if let Some(ig) = ig {
            grade.push(num(ig, "grade_pct")? / 100.0);
        }
        lines.push(line);
    }
    let n = time.len();
    if n < 2 {
        return Err(InputError::new(origin, format!("a cycle needs at least 2 data rows, found {n}")));
    }
    DriveCycle::new(name, time, speed, ig.map(|_| grade)).map_err(|e| {
        let (row, msg) = match &e {
            CycleError::TooShort(_) => (None, e.to_string()),
            CycleError::TimeNotIncreasing { row, time_s, prev_s } => {
                (Some(*row), format!("time {time_s} s is not after the previous time {prev_s} s"))
            }
            CycleError::NotFinite { row, column } => (Some(*row), format!("{column} is not a finite number")),
            CycleError::NegativeSpeed { row, speed_kmh } => (Some(*row), format!("speed {speed_kmh} km/h is negative")),
            CycleError::BadGrade { row, grade_pct } => {
                (Some(*row), format!("grade {grade_pct} % is outside -100…100 %"))
            }
        };
        match row {
            Some(r) => InputError::at(origin, lines[r], msg),
            None => InputError::new(origin, msg),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_loads() {
        for c in BUILTIN_CYCLES {
            let cyc = builtin_cycle(c.name).unwrap();
            assert!(cyc.stats().duration_s > 900.0, "{}", c.name);
        }
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse_cycle_text("f.csv", "f", "time_s,speed_kmh\n0,0\n1,x\n").unwrap_err();
        assert_eq!(e.to_string(), "f.csv:3: `x` in column speed_kmh is not a number");
        let e = parse_cycle_text("f.csv", "f", "time_s,speed_kmh\n0,0\n0,1\n").unwrap_err();
        assert_eq!(e.line, Some(3));
    }
}
