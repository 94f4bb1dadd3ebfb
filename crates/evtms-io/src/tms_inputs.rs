//! Tables of TMS inputs (CSV): what drives the TMS alone (`evtms run --inputs`), and what an
//! FMU of part `tms` is fed with. `evtms run --out` writes one, `tms_inputs.csv`, from the
//! drive model's heat powers.
//!
//! Header: `time_s`, the eight heat powers `motor_W_heat_w` and `inverter_W_heat_w` (W in FL
//! FR RL RR), `speed_kmh`, and optionally `ambient_c` and `fan_cmd`; values are linear between
//! rows; `#` starts a comment line.

use crate::csv_text::{CsvText, line_of, number};
use crate::error::InputError;
use evtms_core::powertrain::WHEEL_NAMES;
// the ranges are the schema's: one policy for tables, the FMU and real time
use evtms_core::schema;
use evtms_core::tms::TmsInputs;
use evtms_core::tms::coupled::InputTable;
use evtms_core::units::{c_to_k, kmh_to_ms};
use std::path::Path;

/// The columns of a TMS input table for a model with heat inputs `heat` (their names,
/// `ELEMENT_heat_w`), in the order `evtms` writes them.
pub fn columns(heat: &[String]) -> Vec<String> {
    let mut v = vec!["time_s".to_string()];
    v.extend(heat.iter().cloned());
    v.extend(["speed_kmh".to_string(), "ambient_c".to_string()]);
    v
}

/// The heat inputs of the paper's layouts: the motor and the inverter of every wheel station.
pub fn paper_heat_inputs() -> Vec<String> {
    let mut v: Vec<String> = WHEEL_NAMES.iter().map(|w| format!("motor_{w}_heat_w")).collect();
    v.extend(WHEEL_NAMES.iter().map(|w| format!("inverter_{w}_heat_w")));
    v
}

/// Loads a TMS input table for a model with heat inputs `heat`; `ambient_c` is the ambient
/// where the file has no such column.
pub fn load_tms_inputs(path: &Path, ambient_c: f64, heat: &[String]) -> Result<InputTable, InputError> {
    let origin = path.display().to_string();
    let text = crate::limits::read_csv_file(path)?;
    parse_tms_inputs(&origin, &text, ambient_c, heat)
}

/// Parses a TMS input table for a model with heat inputs `heat`.
pub fn parse_tms_inputs(origin: &str, text: &str, ambient_c: f64, heat: &[String]) -> Result<InputTable, InputError> {
    let mut csv = CsvText::open(origin, text, "file is empty (expected a header time_s,motor_FL_heat_w,…)")?;
    let (headers, header_line) = (csv.headers.clone(), csv.header_line);
    let mut known = columns(heat);
    known.push("fan_cmd".into());
    if let Some(unknown) = headers.iter().find(|h| !known.iter().any(|k| k == h)) {
        return Err(InputError::at(
            origin,
            header_line,
            format!(
                "unknown column `{unknown}` (expected {} and optionally fan_cmd)",
                known[..known.len() - 1].join(",")
            ),
        ));
    }
    let find = |col: &str| csv.find(col);
    let need =
        |col: &str| find(col).ok_or_else(|| InputError::at(origin, header_line, format!("missing column `{col}`")));
    let it = need("time_s")?;
    if heat.len() > evtms_core::tms::MAX_HEAT_INPUTS {
        return Err(InputError::new(origin, "more heat inputs than a model keeps"));
    }
    let mut ih = Vec::with_capacity(heat.len());
    for h in heat {
        ih.push(need(h)?);
    }
    let iv = need("speed_kmh")?;
    let (ia, ifan) = (find("ambient_c"), find("fan_cmd"));
    let mut time: Vec<f64> = Vec::new();
    let mut rows = Vec::new();
    for rec in csv.reader.records() {
        let rec = rec.map_err(|e| crate::error::csv_record_error(origin, &e))?;
        let line = line_of(&rec);
        let num = |i: usize, lo: f64, hi: f64| -> Result<f64, InputError> {
            let col = &headers[i];
            let v = number(origin, line, &rec, i, col)?;
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(InputError::at(
                    origin,
                    line,
                    format!("{col} = {}: must lie in {}…{}", &rec[i], crate::error::num(lo), crate::error::num(hi)),
                ));
            }
            Ok(v)
        };
        crate::csv_text::check_rows(origin, line, time.len())?;
        let t = num(it, -1e9, 1e9)?;
        if let Some(&t0) = time.first()
            && t - t0 > crate::limits::MAX_CYCLE_DURATION_S
        {
            return Err(InputError::at(
                origin,
                line,
                format!(
                    "time {t} s is more than {} s (48 h) after the first row: the longest table",
                    crate::limits::MAX_CYCLE_DURATION_S
                ),
            ));
        }
        if let Some(&prev) = time.last()
            && t <= prev
        {
            return Err(InputError::at(origin, line, format!("time {t} s is not after the previous time {prev} s")));
        }
        let mut u = TmsInputs::idle(c_to_k(ambient_c));
        for (k, &i) in ih.iter().enumerate() {
            u.heat[k] = num(i, 0.0, schema::HEAT_MAX_W)?;
        }
        // a drive model that stops can undershoot zero by a hair: ram air sees no speed
        u.vehicle_speed = kmh_to_ms(num(iv, schema::SPEED_RANGE_KMH.0, schema::SPEED_RANGE_KMH.1)?.max(0.0));
        if let Some(ia) = ia {
            u.ambient = c_to_k(num(ia, schema::AMBIENT_RANGE_C.0, schema::AMBIENT_RANGE_C.1)?);
        }
        if let Some(ifan) = ifan {
            u.fan = num(ifan, 0.0, 1.0)?;
        }
        time.push(t);
        rows.push(u);
    }
    if time.len() < 2 {
        return Err(InputError::new(origin, format!("a table needs at least 2 data rows, found {}", time.len())));
    }
    Ok(InputTable { time, rows })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> String {
        columns(&paper_heat_inputs()).join(",")
    }

    #[test]
    fn a_table_reads_back_with_units_converted() {
        let text = format!("{}\n0,1,2,3,4,5,6,7,8,36,40\n1,1,2,3,4,5,6,7,8,72,41\n", header());
        let t = parse_tms_inputs("x.csv", &text, 45.0, &paper_heat_inputs()).unwrap();
        assert_eq!(t.time, vec![0.0, 1.0]);
        assert_eq!(t.rows[0].heat[2], 3.0);
        assert_eq!(t.rows[0].heat[7], 8.0);
        assert!((t.rows[1].vehicle_speed - 20.0).abs() < 1e-12);
        assert!((t.rows[1].ambient - 314.15).abs() < 1e-9);
    }

    #[test]
    fn bad_tables_name_the_line_and_the_problem() {
        let h = header();
        for (text, want) in [
            (String::new(), "empty"),
            (format!("{h},extra\n"), "unknown column `extra`"),
            ("time_s,speed_kmh\n0,1\n1,2\n".to_string(), "missing column `motor_FL_heat_w`"),
            (format!("{h}\n0,1,2,3,4,5,6,7,8,36,40\n0,1,2,3,4,5,6,7,8,36,40\n"), "x.csv:3: time 0 s is not after"),
            (format!("{h}\n0,-1,2,3,4,5,6,7,8,36,40\n1,1,2,3,4,5,6,7,8,36,40\n"), "x.csv:2: motor_FL_heat_w = -1"),
            (format!("{h}\n0,NaN,2,3,4,5,6,7,8,36,40\n1,1,2,3,4,5,6,7,8,36,40\n"), "motor_FL_heat_w = NaN"),
            (format!("{h}\n0,a,2,3,4,5,6,7,8,36,40\n"), "`a` in column motor_FL_heat_w is not a number"),
            (format!("{h}\n0,1,2,3,4,5,6,7,8,36,40\n"), "at least 2 data rows"),
            (format!("{h}\n0,1,2\n"), "row has 3 fields"),
        ] {
            let e = parse_tms_inputs("x.csv", &text, 45.0, &paper_heat_inputs()).unwrap_err().to_string();
            assert!(e.contains(want), "{e:?} lacks {want:?}");
        }
    }
}
