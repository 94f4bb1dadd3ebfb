//! Measured points for curve fitting: CSV files with named numeric columns.

use crate::csv_text::{CsvText, line_of, number};
use crate::error::InputError;

/// Largest magnitude of a measured value (flows in l/min, pressures in kPa, commands) \[-\].
pub const MAX_POINT_MAGNITUDE: f64 = 1e9;

/// Reads the columns `names` (all required, in that order) of a CSV file; `#` comments allowed.
pub fn read_columns(origin: &str, text: &str, names: &[&str]) -> Result<Vec<Vec<f64>>, InputError> {
    let mut csv = CsvText::open(origin, text, &format!("file is empty (expected a header {})", names.join(",")))?;
    let idx = csv.columns(origin, names)?;
    let mut cols = vec![Vec::new(); names.len()];
    for rec in csv.reader.records() {
        let rec = rec.map_err(|e| crate::error::csv_record_error(origin, &e))?;
        let line = line_of(&rec);
        crate::csv_text::check_rows(origin, line, cols[0].len())?;
        for (k, &i) in idx.iter().enumerate() {
            let v = number(origin, line, &rec, i, names[k])?;
            if !v.is_finite() {
                return Err(InputError::at(origin, line, format!("{} is not a finite number", names[k])));
            }
            if v.abs() > MAX_POINT_MAGNITUDE {
                return Err(InputError::at(
                    origin,
                    line,
                    format!(
                        "{} = {}: a measured value must lie within ±{MAX_POINT_MAGNITUDE:e}",
                        names[k],
                        crate::error::num(v)
                    ),
                ));
            }
            cols[k].push(v);
        }
    }
    Ok(cols)
}
