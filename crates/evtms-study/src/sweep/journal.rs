//! The results journal: `DIR/results.csv`, one row per finished run appended and flushed as
//! it ends, so a killed sweep loses at most the row being written. On restart a torn last
//! line is cut off and the runs already in it are skipped. At the end the journal is
//! rewritten sorted by run id and `DIR/results.parquet` written whole from it (temporary
//! names, then rename), in row groups: memory stays flat in the run count (an index of 24
//! bytes per run).

use super::parquet_out::{self, Cell};
use serde::{Deserialize, Serialize};
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// The type of a results column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// a count
    Int,
    /// a number
    Float,
    /// true or false
    Bool,
    /// a word or message
    Text,
}

/// A results column: name (unit in it) and type.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Column {
    /// the name
    pub name: String,
    /// the type
    pub kind: Kind,
}

/// Rows per Parquet row group (and per block read when sorting).
pub const ROW_GROUP: usize = 8192;

/// One CSV line of `cells` (no line breaks inside: cells are folded onto one line).
pub fn csv_line(cells: &[String]) -> String {
    let mut w = csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(Vec::new());
    let clean: Vec<String> = cells.iter().map(|c| c.replace(['\n', '\r'], " ")).collect();
    w.write_record(&clean).expect("writing to memory");
    String::from_utf8(w.into_inner().expect("writing to memory")).expect("cells are UTF-8")
}

fn parse_line(line: &str) -> Option<Vec<String>> {
    let mut r = csv::ReaderBuilder::new().has_headers(false).from_reader(line.as_bytes());
    let rec = r.records().next()?.ok()?;
    Some(rec.iter().map(str::to_string).collect())
}

/// An open journal, appending.
pub struct Journal {
    file: File,
    path: PathBuf,
}

impl Journal {
    /// Opens (or creates) the journal at `path` with `header`; returns it and the run ids
    /// it already holds. A torn last line (no line end, or not a whole row) is cut off; a
    /// journal of other columns is refused.
    pub fn open(path: &Path, header: &[String]) -> std::io::Result<(Self, Vec<u64>)> {
        let head = csv_line(header);
        let mut done = Vec::new();
        if path.exists() {
            let mut bytes = Vec::new();
            File::open(path)?.read_to_end(&mut bytes)?;
            let mut good = 0usize;
            let mut pos = 0usize;
            let mut first = true;
            while let Some(n) = bytes[pos..].iter().position(|&b| b == b'\n') {
                let line = std::str::from_utf8(&bytes[pos..pos + n + 1]).ok();
                if first {
                    if line != Some(head.as_str()) {
                        return Err(std::io::Error::other(format!(
                            "{}: holds other columns than this sweep's: another sweep's results",
                            path.display()
                        )));
                    }
                    first = false;
                } else {
                    let cells = line.and_then(|l| parse_line(l.trim_end_matches('\n')));
                    let Some(cells) = cells.filter(|c| c.len() == header.len()) else { break };
                    let Ok(id) = cells[0].parse::<u64>() else { break };
                    done.push(id);
                }
                pos += n + 1;
                good = pos;
            }
            let file = OpenOptions::new().read(true).write(true).open(path)?;
            if first {
                file.set_len(0)?;
            } else {
                file.set_len(good as u64)?;
            }
            drop(file);
        }
        let mut file = OpenOptions::new().create(true).append(true).open(path)?;
        if file.metadata()?.len() == 0 {
            file.write_all(head.as_bytes())?;
            file.sync_data()?;
        }
        Ok((Self { file, path: path.to_path_buf() }, done))
    }

    /// Appends one row, written with one call and flushed.
    pub fn append(&mut self, cells: &[String]) -> std::io::Result<()> {
        self.file.write_all(csv_line(cells).as_bytes()).map_err(|e| named(&self.path, e))?;
        self.file.flush()
    }
}

fn named(path: &Path, e: std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), format!("{}: {e}", path.display()))
}

/// Where one row lies: run id, journal, byte offset, length.
type RowRef = (u64, u32, u64, u32);

/// Indexes the rows of journals (header checked), sorted by run id, duplicates dropped.
fn index(journals: &[PathBuf], header: &str) -> std::io::Result<Vec<RowRef>> {
    let mut rows = Vec::new();
    for (j, p) in journals.iter().enumerate() {
        let mut r = BufReader::new(File::open(p).map_err(|e| named(p, e))?);
        let mut line = String::new();
        let mut off = 0u64;
        let mut first = true;
        loop {
            line.clear();
            let n = r.read_line(&mut line)?;
            if n == 0 || !line.ends_with('\n') {
                break;
            }
            if first {
                if line != header {
                    return Err(std::io::Error::other(format!("{}: other columns than the sweep's", p.display())));
                }
                first = false;
            } else if let Some(id) = line.split(',').next().and_then(|s| s.parse::<u64>().ok()) {
                rows.push((id, j as u32, off, n as u32));
            }
            off += n as u64;
        }
    }
    rows.sort_by_key(|r| r.0);
    rows.dedup_by_key(|r| r.0);
    Ok(rows)
}

/// Writes `dir/results.csv` (sorted by run id) and `dir/results.parquet` from `journals`
/// (each under a temporary name, then renamed); returns the rows written.
pub fn finish(journals: &[PathBuf], columns: &[Column], dir: &Path) -> std::io::Result<u64> {
    let names: Vec<String> = columns.iter().map(|c| c.name.clone()).collect();
    let header = csv_line(&names);
    let rows = index(journals, &header)?;
    let mut files: Vec<File> = journals.iter().map(File::open).collect::<Result<_, _>>()?;
    let csv_tmp = dir.join("results.csv.partial");
    let pq_tmp = dir.join("results.parquet.partial");
    let mut csv = std::io::BufWriter::new(File::create(&csv_tmp).map_err(|e| named(&csv_tmp, e))?);
    csv.write_all(header.as_bytes())?;
    let mut pq = parquet_out::Writer::create(&pq_tmp, columns)?;
    let mut block: Vec<Vec<Cell>> = Vec::with_capacity(ROW_GROUP);
    let mut buf = Vec::new();
    for &(_, j, off, len) in &rows {
        let f = &mut files[j as usize];
        f.seek(SeekFrom::Start(off))?;
        buf.resize(len as usize, 0);
        f.read_exact(&mut buf)?;
        csv.write_all(&buf)?;
        let line = std::str::from_utf8(&buf).map_err(std::io::Error::other)?;
        let cells = parse_line(line.trim_end_matches('\n')).unwrap_or_default();
        block.push(
            columns
                .iter()
                .zip(cells.iter().map(String::as_str).chain(std::iter::repeat("")))
                .map(|(c, s)| Cell::parse(c.kind, s))
                .collect(),
        );
        if block.len() == ROW_GROUP {
            pq.row_group(&block)?;
            block.clear();
        }
    }
    if !block.is_empty() {
        pq.row_group(&block)?;
    }
    pq.close()?;
    csv.into_inner().map_err(|e| e.into_error())?.sync_all()?;
    std::fs::rename(&pq_tmp, dir.join("results.parquet"))?;
    std::fs::rename(&csv_tmp, dir.join("results.csv"))?;
    Ok(rows.len() as u64)
}
