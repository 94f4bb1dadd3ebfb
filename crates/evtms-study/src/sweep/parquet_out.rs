//! The Parquet copy of a results table (arrow-rs `parquet`, no compression): `run_id` a
//! required int64, every other column optional (an empty cell is a null: a failed run's
//! figures, a group a layout lacks).

use super::journal::{Column, Kind};
use parquet::basic::{ConvertedType, Repetition, Type as Physical};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use std::fs::File;
use std::path::Path;
use std::sync::Arc;

/// One value of a row.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// empty
    Null,
    /// a count
    Int(i64),
    /// a number
    Float(f64),
    /// a flag
    Bool(bool),
    /// text
    Text(String),
}

impl Cell {
    /// A CSV cell read as `kind` (empty or unreadable: null).
    pub fn parse(kind: Kind, s: &str) -> Cell {
        if s.is_empty() {
            return Cell::Null;
        }
        match kind {
            Kind::Int => s.parse().map(Cell::Int).unwrap_or(Cell::Null),
            Kind::Float => s.parse().map(Cell::Float).unwrap_or(Cell::Null),
            Kind::Bool => s.parse().map(Cell::Bool).unwrap_or(Cell::Null),
            Kind::Text => Cell::Text(s.to_string()),
        }
    }
}

fn pq_err(e: parquet::errors::ParquetError) -> std::io::Error {
    std::io::Error::other(format!("parquet: {e}"))
}

/// A Parquet file being written, one row group at a time.
pub struct Writer {
    w: SerializedFileWriter<File>,
    kinds: Vec<Kind>,
}

impl Writer {
    /// Creates the file at `path` with `columns`.
    pub fn create(path: &Path, columns: &[Column]) -> std::io::Result<Self> {
        let fields = columns
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let (phys, conv) = match c.kind {
                    Kind::Int => (Physical::INT64, ConvertedType::NONE),
                    Kind::Float => (Physical::DOUBLE, ConvertedType::NONE),
                    Kind::Bool => (Physical::BOOLEAN, ConvertedType::NONE),
                    Kind::Text => (Physical::BYTE_ARRAY, ConvertedType::UTF8),
                };
                let rep = if i == 0 { Repetition::REQUIRED } else { Repetition::OPTIONAL };
                Type::primitive_type_builder(&c.name, phys)
                    .with_repetition(rep)
                    .with_converted_type(conv)
                    .build()
                    .map(Arc::new)
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(pq_err)?;
        let schema = Type::group_type_builder("evtms_sweep").with_fields(fields).build().map_err(pq_err)?;
        let file = File::create(path)?;
        let props = WriterProperties::builder().build();
        let w = SerializedFileWriter::new(file, Arc::new(schema), Arc::new(props)).map_err(pq_err)?;
        Ok(Self { w, kinds: columns.iter().map(|c| c.kind).collect() })
    }

    /// Writes `rows` (each with one cell per column) as one row group.
    pub fn row_group(&mut self, rows: &[Vec<Cell>]) -> std::io::Result<()> {
        let mut rg = self.w.next_row_group().map_err(pq_err)?;
        let mut i = 0;
        while let Some(mut col) = rg.next_column().map_err(pq_err)? {
            let cells = rows.iter().map(|r| r.get(i).unwrap_or(&Cell::Null));
            let defs: Vec<i16> = cells.clone().map(|c| i16::from(*c != Cell::Null)).collect();
            let defs = (i > 0).then_some(defs.as_slice());
            match self.kinds[i] {
                Kind::Int => {
                    let v: Vec<i64> =
                        cells.filter_map(|c| if let Cell::Int(x) = c { Some(*x) } else { None }).collect();
                    col.typed::<Int64Type>().write_batch(&v, defs, None).map_err(pq_err)?;
                }
                Kind::Float => {
                    let v: Vec<f64> =
                        cells.filter_map(|c| if let Cell::Float(x) = c { Some(*x) } else { None }).collect();
                    col.typed::<DoubleType>().write_batch(&v, defs, None).map_err(pq_err)?;
                }
                Kind::Bool => {
                    let v: Vec<bool> =
                        cells.filter_map(|c| if let Cell::Bool(x) = c { Some(*x) } else { None }).collect();
                    col.typed::<BoolType>().write_batch(&v, defs, None).map_err(pq_err)?;
                }
                Kind::Text => {
                    let v: Vec<ByteArray> = cells
                        .filter_map(|c| if let Cell::Text(s) = c { Some(ByteArray::from(s.as_str())) } else { None })
                        .collect();
                    col.typed::<ByteArrayType>().write_batch(&v, defs, None).map_err(pq_err)?;
                }
            }
            col.close().map_err(pq_err)?;
            i += 1;
        }
        rg.close().map_err(pq_err)?;
        Ok(())
    }

    /// Ends the file (footer) and syncs it.
    pub fn close(self) -> std::io::Result<()> {
        let f = self.w.into_inner().map_err(pq_err)?;
        f.sync_all()
    }
}
