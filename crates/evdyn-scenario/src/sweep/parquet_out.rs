//! The Parquet summary (`--summary parquet|both`): the summary's columns with their types
//! (text as UTF-8 strings, numbers as f64, empty cells as nulls, `unstable` as a nullable
//! boolean), zstd-compressed, in row groups of [`ROW_GROUP_ROWS`] rows, readable unchanged by
//! pandas, pyarrow, polars and `dask.dataframe.read_parquet`.
//!
//! Written with the `parquet` crate's column writer (no Arrow: a summary is flat and typed
//! already, and the Arrow crates would double the build). The CSV journal stays the source of
//! truth for resume: the Parquet file grows as `summary.parquet.partial` (rebuilt from the
//! journal's rows when a sweep resumes) and is renamed into place when every row is done.

use std::fs::{self, File};
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use parquet::basic::{Compression, LogicalType, Repetition, Type as PhysicalType, ZstdLevel};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType};
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::record::Field;
use parquet::schema::types::Type;

use super::columns::{Column, Table};
use super::plan::Plan;
use super::row::Row;
use super::sink::{Sink, PARTIAL};
use super::summary::{self, ColumnType};

/// Name of the Parquet summary.
pub const PARQUET: &str = "summary.parquet";
/// Rows per row group.
pub const ROW_GROUP_ROWS: usize = 65_536;

fn io_err(e: parquet::errors::ParquetError) -> io::Error {
    io::Error::other(e.to_string())
}

fn schema(cols: &[(String, ColumnType)]) -> io::Result<Arc<Type>> {
    let fields = cols
        .iter()
        .map(|(name, t)| {
            let (phys, rep, logical) = match t {
                ColumnType::Text => (
                    PhysicalType::BYTE_ARRAY,
                    Repetition::REQUIRED,
                    Some(LogicalType::String),
                ),
                ColumnType::Number => (PhysicalType::DOUBLE, Repetition::REQUIRED, None),
                ColumnType::OptNumber => (PhysicalType::DOUBLE, Repetition::OPTIONAL, None),
                ColumnType::OptBool => (PhysicalType::BOOLEAN, Repetition::OPTIONAL, None),
            };
            Type::primitive_type_builder(name, phys)
                .with_repetition(rep)
                .with_logical_type(logical)
                .build()
                .map(Arc::new)
                .map_err(io_err)
        })
        .collect::<io::Result<Vec<_>>>()?;
    Type::group_type_builder("evdyn_summary")
        .with_fields(fields)
        .build()
        .map(Arc::new)
        .map_err(io_err)
}

/// A Parquet summary being written.
pub struct ParquetWriter {
    writer: SerializedFileWriter<BufWriter<File>>,
    buf: Table,
    partial: PathBuf,
    dest: PathBuf,
}

impl ParquetWriter {
    /// Starts `dest` (written as `dest.partial` until [`ParquetWriter::finish`]).
    ///
    /// # Errors
    /// I/O.
    pub fn create(dest: &Path, cols: &[(String, ColumnType)]) -> io::Result<ParquetWriter> {
        let partial = dest.with_extension("parquet.partial");
        let props = WriterProperties::builder()
            .set_compression(Compression::ZSTD(ZstdLevel::try_new(3).map_err(io_err)?))
            .set_created_by(format!("evdyn {}", env!("CARGO_PKG_VERSION")))
            .build();
        let file = BufWriter::new(File::create(&partial)?);
        let writer = SerializedFileWriter::new(file, schema(cols)?, Arc::new(props)).map_err(io_err)?;
        Ok(ParquetWriter {
            writer,
            buf: Table::with_columns(cols),
            partial,
            dest: dest.to_path_buf(),
        })
    }

    /// The rows waiting for the next row group.
    pub fn buffer(&mut self) -> &mut Table {
        &mut self.buf
    }

    /// Writes a row group once enough rows wait (all of them with `force`).
    ///
    /// # Errors
    /// I/O.
    pub fn drain(&mut self, force: bool) -> io::Result<()> {
        if self.buf.is_empty() || (!force && self.buf.len() < ROW_GROUP_ROWS) {
            return Ok(());
        }
        let mut rg = self.writer.next_row_group().map_err(io_err)?;
        let mut k = 0;
        while let Some(mut col) = rg.next_column().map_err(io_err)? {
            let res = match &self.buf.columns[k] {
                Column::Text(v) => {
                    let vals: Vec<ByteArray> = v.iter().map(|s| ByteArray::from(s.as_str())).collect();
                    col.typed::<ByteArrayType>().write_batch(&vals, None, None)
                }
                Column::Number(v) => col.typed::<DoubleType>().write_batch(v, None, None),
                Column::OptNumber(v) => {
                    let vals: Vec<f64> = v.iter().flatten().copied().collect();
                    let defs: Vec<i16> = v.iter().map(|x| i16::from(x.is_some())).collect();
                    col.typed::<DoubleType>().write_batch(&vals, Some(&defs), None)
                }
                Column::OptBool(v) => {
                    let vals: Vec<bool> = v.iter().flatten().copied().collect();
                    let defs: Vec<i16> = v.iter().map(|x| i16::from(x.is_some())).collect();
                    col.typed::<BoolType>().write_batch(&vals, Some(&defs), None)
                }
            };
            res.map_err(io_err)?;
            col.close().map_err(io_err)?;
            k += 1;
        }
        rg.close().map_err(io_err)?;
        self.buf.clear();
        Ok(())
    }

    /// Writes the last row group and the footer, makes the file durable and renames it into
    /// place.
    ///
    /// # Errors
    /// I/O.
    pub fn finish(mut self) -> io::Result<()> {
        self.drain(true)?;
        let file = self.writer.into_inner().map_err(io_err)?;
        file.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        fs::rename(&self.partial, &self.dest)
    }
}

/// Converts a CSV summary into a Parquet summary with the same cells.
///
/// # Errors
/// I/O or a malformed CSV file.
pub fn from_csv(csv: &Path, cols: &[(String, ColumnType)], dest: &Path) -> io::Result<()> {
    let mut w = ParquetWriter::create(dest, cols)?;
    for_each_csv_chunk(csv, None, &mut w)?;
    w.finish()
}

fn for_each_csv_chunk(csv: &Path, limit: Option<usize>, w: &mut ParquetWriter) -> io::Result<()> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(csv)
        .map_err(|e| io::Error::other(format!("{}: {e}", csv.display())))?;
    for (i, rec) in rdr.records().enumerate() {
        if limit.is_some_and(|n| i >= n) {
            break;
        }
        let rec = rec.map_err(|e| io::Error::other(format!("{}: {e}", csv.display())))?;
        let cells: Vec<&str> = rec.iter().collect();
        w.buffer()
            .push_cells(&cells)
            .map_err(|e| io::Error::other(format!("{}:{}: {e}", csv.display(), i + 2)))?;
        w.drain(false)?;
    }
    Ok(())
}

/// The rows of a Parquet summary as CSV cells (numbers in the shortest round-trip form, as
/// the CSV writes them), with the column names.
///
/// # Errors
/// I/O or a file that is not a summary.
pub fn read_cells(path: &Path) -> io::Result<(Vec<String>, Vec<Vec<String>>)> {
    let reader = SerializedFileReader::new(File::open(path)?).map_err(io_err)?;
    let names: Vec<String> = reader
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    let mut rows = Vec::new();
    for row in reader.get_row_iter(None).map_err(io_err)? {
        let row = row.map_err(io_err)?;
        let cells = row
            .get_column_iter()
            .map(|(_, f)| cell(path, f))
            .collect::<io::Result<Vec<String>>>()?;
        rows.push(cells);
    }
    Ok((names, rows))
}

/// The first `n` rows of the columns `names` of a Parquet summary, as CSV cells (as
/// [`read_cells`] writes them), read by projection: no other column is decoded.
///
/// # Errors
/// I/O, a file that is not a summary, or one without a column of `names`.
pub fn read_columns(path: &Path, names: &[&str], n: usize) -> io::Result<Vec<Vec<String>>> {
    let reader = SerializedFileReader::new(File::open(path)?).map_err(io_err)?;
    let schema = reader.metadata().file_metadata().schema();
    // the projection keeps the file's column order; `at[k]` is where names[k] lands in it
    let fields: Vec<_> = schema
        .get_fields()
        .iter()
        .filter(|f| names.contains(&f.name()))
        .cloned()
        .collect();
    let at = names
        .iter()
        .map(|name| {
            fields
                .iter()
                .position(|f| f.name() == *name)
                .ok_or_else(|| io::Error::other(format!("{} has no {name} column", path.display())))
        })
        .collect::<io::Result<Vec<usize>>>()?;
    let projection = Type::group_type_builder(schema.name())
        .with_fields(fields)
        .build()
        .map_err(io_err)?;
    let mut rows = Vec::with_capacity(n.min(reader.metadata().file_metadata().num_rows().max(0) as usize));
    for row in reader.get_row_iter(Some(projection)).map_err(io_err)?.take(n) {
        let row = row.map_err(io_err)?;
        let got = row
            .get_column_iter()
            .map(|(_, f)| cell(path, f))
            .collect::<io::Result<Vec<String>>>()?;
        rows.push(at.iter().map(|&i| got[i].clone()).collect());
    }
    Ok(rows)
}

/// One Parquet cell as the CSV summary writes it.
fn cell(path: &Path, f: &Field) -> io::Result<String> {
    match f {
        Field::Null => Ok(String::new()),
        Field::Bool(b) => Ok(b.to_string()),
        Field::Double(v) => Ok(format!("{v:?}")),
        Field::Str(s) => Ok(s.clone()),
        other => Err(io::Error::other(format!("{}: unexpected cell {other}", path.display()))),
    }
}

/// Writes the sweep's Parquet summary as rows arrive.
pub struct ParquetSink {
    dir: PathBuf,
    writer: Option<ParquetWriter>,
}

impl ParquetSink {
    /// The Parquet summary of the sweep in `dir`.
    pub fn new(dir: &Path) -> ParquetSink {
        ParquetSink {
            dir: dir.to_path_buf(),
            writer: None,
        }
    }
}

impl Sink for ParquetSink {
    fn begin(&mut self, plan: &Plan, resumed: usize) -> io::Result<()> {
        let mut w = ParquetWriter::create(&self.dir.join(PARQUET), &summary::columns(plan))?;
        if resumed > 0 {
            for_each_csv_chunk(&self.dir.join(PARTIAL), Some(resumed), &mut w)?;
        }
        self.writer = Some(w);
        Ok(())
    }

    fn row(&mut self, plan: &Plan, row: &Row) -> io::Result<()> {
        let w = self
            .writer
            .as_mut()
            .ok_or_else(|| io::Error::other("parquet sink not begun"))?;
        w.buffer().push_row(plan, row);
        w.drain(false)
    }

    fn commit(&mut self, _plan: &Plan) -> io::Result<()> {
        match self.writer.take() {
            Some(w) => w.finish(),
            None => Ok(()),
        }
    }
}
