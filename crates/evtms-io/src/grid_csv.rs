//! Long-format grid CSV files: one row per grid point `(x, y, values…)`, every point of a
//! rectangular grid exactly once, in any order. Used by efficiency maps of motors, inverters
//! and pumps.

use crate::csv_text::{CsvText, line_of, number};
use crate::error::InputError;
use std::collections::BTreeMap;

/// A grid read from CSV: sorted axes and, per value column, the values in row-major order
/// (`values[k][i * ny + j]` at `x[i]`, `y[j]`).
#[derive(Debug, Clone, PartialEq)]
pub struct GridCsv {
    /// first axis, ascending
    pub x: Vec<f64>,
    /// second axis, ascending
    pub y: Vec<f64>,
    /// one vector per value column
    pub values: Vec<Vec<f64>>,
}

/// Reads columns `x_col`, `y_col` and `value_cols`; `check(k, v)` may refuse value `v` of value
/// column `k` with a message (reported at its line).
pub fn read_grid(
    origin: &str,
    text: &str,
    x_col: &str,
    y_col: &str,
    value_cols: &[&str],
    check: impl Fn(usize, f64) -> Option<String>,
) -> Result<GridCsv, InputError> {
    let mut csv = CsvText::open(origin, text, "file is empty")?;
    let names: Vec<&str> = [x_col, y_col].into_iter().chain(value_cols.iter().copied()).collect();
    let col = csv.columns(origin, &names)?;
    let mut points: BTreeMap<(u64, u64), Vec<f64>> = BTreeMap::new();
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for rec in csv.reader.records() {
        let rec = rec.map_err(|e| crate::error::csv_record_error(origin, &e))?;
        let line = line_of(&rec);
        crate::csv_text::check_rows(origin, line, xs.len())?;
        let mut v = vec![0.0f64; names.len()];
        for k in 0..names.len() {
            v[k] = number(origin, line, &rec, col[k], names[k])?;
            if !v[k].is_finite() {
                return Err(InputError::at(origin, line, format!("{} is not finite", names[k])));
            }
            if let Some(msg) = (k >= 2).then(|| check(k - 2, v[k])).flatten() {
                return Err(InputError::at(origin, line, format!("{} {}: {msg}", names[k], v[k])));
            }
        }
        if points.insert((v[0].to_bits(), v[1].to_bits()), v[2..].to_vec()).is_some() {
            return Err(InputError::at(
                origin,
                line,
                format!("grid point ({x_col} {}, {y_col} {}) appears twice", v[0], v[1]),
            ));
        }
        xs.push(v[0]);
        ys.push(v[1]);
    }
    let uniq = |mut a: Vec<f64>| {
        a.sort_by(f64::total_cmp);
        a.dedup();
        a
    };
    let (x, y) = (uniq(xs), uniq(ys));
    let mut values = vec![Vec::with_capacity(x.len() * y.len()); value_cols.len()];
    for &a in &x {
        for &b in &y {
            let p = points.get(&(a.to_bits(), b.to_bits())).ok_or_else(|| {
                InputError::new(
                    origin,
                    format!("grid point ({x_col} {a}, {y_col} {b}) is missing: the grid must be rectangular"),
                )
            })?;
            for k in 0..value_cols.len() {
                values[k].push(p[k]);
            }
        }
    }
    Ok(GridCsv { x, y, values })
}
