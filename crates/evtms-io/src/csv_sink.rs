//! A [`Sink`] that writes CSV. Rows go to `NAME.partial` and the file is renamed to its final
//! name only when the run ends, so a failed run leaves no half-written output.

use evtms_solve::Sink;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes rows to a CSV file, atomically on [`Sink::end`].
pub struct CsvSink {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<BufWriter<File>>,
    every: usize,
    seen: usize,
}

impl CsvSink {
    /// A sink writing to `path`, keeping every `every`-th row (1 = all).
    pub fn create(path: &Path, every: usize) -> std::io::Result<Self> {
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".partial");
        let tmp = PathBuf::from(tmp);
        let out = BufWriter::new(File::create(&tmp).map_err(|e| named(path, e))?);
        Ok(Self { path: path.to_path_buf(), tmp, out: Some(out), every: every.max(1), seen: 0 })
    }
}

/// The error `e` with `path` in its message (its kind kept).
fn named(path: &Path, e: std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), format!("{}: {e}", path.display()))
}

impl Sink for CsvSink {
    fn begin(&mut self, columns: &[String]) -> std::io::Result<()> {
        let Some(out) = self.out.as_mut() else { return Ok(()) };
        writeln!(out, "{}", columns.join(",")).map_err(|e| named(&self.path, e))
    }
    fn record(&mut self, row: &[f64]) -> std::io::Result<()> {
        let keep = self.seen.is_multiple_of(self.every);
        self.seen += 1;
        if !keep {
            return Ok(());
        }
        let Some(out) = self.out.as_mut() else { return Ok(()) };
        let mut write = || -> std::io::Result<()> {
            for (i, v) in row.iter().enumerate() {
                if i > 0 {
                    out.write_all(b",")?;
                }
                write!(out, "{}", Fmt(*v))?;
            }
            out.write_all(b"\n")
        };
        write().map_err(|e| named(&self.path, e))
    }
    fn end(&mut self) -> std::io::Result<()> {
        if let Some(mut out) = self.out.take() {
            let done = out.flush();
            drop(out);
            if let Err(e) = done.and_then(|_| std::fs::rename(&self.tmp, &self.path)) {
                let _ = std::fs::remove_file(&self.tmp);
                return Err(named(&self.path, e));
            }
        }
        Ok(())
    }
}

impl Drop for CsvSink {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Compact number formatting: 6 significant digits, no trailing zeros (no allocation).
struct Fmt(f64);

/// A fixed buffer to format one number into.
struct Buf {
    b: [u8; 48],
    n: usize,
}

impl std::fmt::Write for Buf {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let end = self.n + s.len();
        if end > self.b.len() {
            return Err(std::fmt::Error);
        }
        self.b[self.n..end].copy_from_slice(s.as_bytes());
        self.n = end;
        Ok(())
    }
}

impl std::fmt::Display for Fmt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use std::fmt::Write as _;
        let v = self.0;
        if v == 0.0 || !v.is_finite() {
            return write!(f, "{v}");
        }
        let mag = v.abs().log10().floor() as i32;
        let decimals = (5 - mag).clamp(0, 9) as usize;
        let mut buf = Buf { b: [0; 48], n: 0 };
        if write!(buf, "{v:.decimals$}").is_err() {
            // |v| ≥ 1e42: too long for the buffer, and no decimals to trim
            return write!(f, "{v:.0}");
        }
        let mut s = &buf.b[..buf.n];
        if s.contains(&b'.') {
            while s.last() == Some(&b'0') {
                s = &s[..s.len() - 1];
            }
            if s.last() == Some(&b'.') {
                s = &s[..s.len() - 1];
            }
        }
        // the buffer holds only what `write!` put there: ASCII digits, sign and point
        f.write_str(std::str::from_utf8(s).map_err(|_| std::fmt::Error)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_compactly() {
        assert_eq!(Fmt(1.0).to_string(), "1");
        assert_eq!(Fmt(0.123456789).to_string(), "0.123457");
        assert_eq!(Fmt(12345.678).to_string(), "12345.7");
        assert_eq!(Fmt(-45.0).to_string(), "-45");
        assert_eq!(Fmt(1e50).to_string(), format!("{:.0}", 1e50));
        assert_eq!(Fmt(-0.000123456789).to_string(), "-0.000123457");
    }

    #[test]
    fn no_file_unless_ended() {
        let dir = std::env::temp_dir().join(format!("evtms-sink-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.csv");
        {
            let mut s = CsvSink::create(&p, 1).unwrap();
            s.begin(&["x".into()]).unwrap();
            s.record(&[1.0]).unwrap();
        }
        assert!(!p.exists());
        let mut s = CsvSink::create(&p, 1).unwrap();
        s.begin(&["x".into()]).unwrap();
        s.record(&[1.0]).unwrap();
        s.end().unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "x\n1\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
