//! Reading the CSV files users give (cycles, TMS input tables, maps, measured points): `#`
//! comments, trimmed fields, the header's line for messages, columns by name.

use crate::error::InputError;
use crate::limits::MAX_CSV_ROWS;

/// An error when `rows` data rows are already read: a file has at most [`MAX_CSV_ROWS`].
pub(crate) fn check_rows(origin: &str, line: usize, rows: usize) -> Result<(), InputError> {
    if rows >= MAX_CSV_ROWS {
        return Err(InputError::at(
            origin,
            line,
            format!("more than {MAX_CSV_ROWS} data rows (the limit of an input file)"),
        ));
    }
    Ok(())
}

/// A CSV text opened for reading: its reader, header and the header's line (1-based).
pub(crate) struct CsvText<'a> {
    /// the records after the header
    pub reader: csv::Reader<&'a [u8]>,
    /// the header
    pub headers: csv::StringRecord,
    /// line of the header in the file
    pub header_line: usize,
}

impl<'a> CsvText<'a> {
    /// Opens `text`; an empty one is an error with `empty` as its message.
    pub fn open(origin: &str, text: &'a str, empty: &str) -> Result<Self, InputError> {
        if text.trim().is_empty() {
            return Err(InputError::new(origin, empty));
        }
        let mut reader =
            csv::ReaderBuilder::new().comment(Some(b'#')).trim(csv::Trim::All).from_reader(text.as_bytes());
        let header_line =
            text.lines().position(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty()).unwrap_or(0) + 1;
        let headers = reader
            .headers()
            .map_err(|e| InputError::at(origin, header_line, format!("cannot read header: {e}")))?
            .clone();
        Ok(Self { reader, headers, header_line })
    }

    /// Index of the column `name`, if the header has it.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.headers.iter().position(|h| h == name)
    }

    /// Indices of the columns `names`; a missing one is an error at the header naming all
    /// that are needed.
    pub fn columns(&self, origin: &str, names: &[&str]) -> Result<Vec<usize>, InputError> {
        names
            .iter()
            .map(|n| {
                self.find(n).ok_or_else(|| {
                    InputError::at(
                        origin,
                        self.header_line,
                        format!("missing column `{n}` (need {})", names.join(", ")),
                    )
                })
            })
            .collect()
    }
}

/// The number in field `i` (column `col`) of a record at `line`.
pub(crate) fn number(
    origin: &str,
    line: usize,
    rec: &csv::StringRecord,
    i: usize,
    col: &str,
) -> Result<f64, InputError> {
    let s = rec.get(i).unwrap_or("");
    s.parse().map_err(|_| InputError::at(origin, line, format!("`{s}` in column {col} is not a number")))
}

/// The line of a record.
pub(crate) fn line_of(rec: &csv::StringRecord) -> usize {
    rec.position().map(|p| p.line() as usize).unwrap_or(0)
}
