//! Limits on what a user controls: file sizes, rows, cycle length, output samples. Each is
//! checked before memory or time is spent, and is listed with its reason in `docs/limits.md`.

/// Largest CSV input file (cycles, TMS input tables, maps, measured points) \[bytes\].
pub const MAX_CSV_BYTES: u64 = 64 << 20;
/// Largest TOML input file read by this crate (vehicles, TOML maps) \[bytes\].
pub const MAX_TOML_BYTES: u64 = 4 << 20;
/// Most data rows of a CSV input file \[-\].
pub const MAX_CSV_ROWS: usize = 2_000_000;
/// Longest driving cycle or TMS input table, last time minus first \[s\] (48 h).
pub const MAX_CYCLE_DURATION_S: f64 = 172_800.0;
/// Fastest speed of a driving cycle \[km/h\].
pub const MAX_CYCLE_SPEED_KMH: f64 = 500.0;
/// Most rows of an output time series (duration × sampling rate) \[-\].
pub const MAX_OUTPUT_ROWS: f64 = 10_000_000.0;
/// Most samples per column kept in memory for a plot \[-\] (a longer series is decimated).
pub const MAX_PLOT_SAMPLES: usize = 1 << 16;

use crate::error::InputError;
use std::io::Read;
use std::path::Path;

/// Reads the text of an input file, refusing one larger than `limit` bytes before reading
/// it (a regular file) or once `limit` bytes are read (a device, a pipe, a FIFO).
pub fn read_bounded(path: &Path, limit: u64) -> Result<String, InputError> {
    let origin = path.display().to_string();
    let cannot = |e: std::io::Error| InputError::new(&origin, format!("cannot read: {e}"));
    let file = std::fs::File::open(path).map_err(cannot)?;
    let meta = file.metadata().map_err(cannot)?;
    if meta.is_dir() {
        return Err(InputError::new(&origin, "cannot read: is a directory, not a file"));
    }
    let too_big = || {
        InputError::new(
            &origin,
            format!("larger than the limit of {} MiB of an input file (docs/limits.md)", limit >> 20),
        )
    };
    if meta.is_file() && meta.len() > limit {
        return Err(too_big());
    }
    let mut bytes = Vec::new();
    file.take(limit + 1).read_to_end(&mut bytes).map_err(cannot)?;
    if bytes.len() as u64 > limit {
        return Err(too_big());
    }
    String::from_utf8(bytes).map_err(|e| {
        let valid = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = valid.iter().filter(|&&b| b == b'\n').count() + 1;
        InputError::at(&origin, line, "not UTF-8 text")
    })
}

/// Reads a CSV input file (at most [`MAX_CSV_BYTES`]).
pub fn read_csv_file(path: &Path) -> Result<String, InputError> {
    read_bounded(path, MAX_CSV_BYTES)
}

/// Reads a TOML input file (at most [`MAX_TOML_BYTES`]).
pub fn read_toml_file(path: &Path) -> Result<String, InputError> {
    read_bounded(path, MAX_TOML_BYTES)
}
