//! The summary as typed columns, for Python's frames and the Parquet file. Rows come from
//! the sweep ([`Table::push_row`]) or from a CSV summary or journal ([`Table::push_csv`], for
//! rows finished by an earlier invocation); both go through the same cells, so a column
//! holds exactly what the CSV holds.

use std::path::Path;

use super::plan::Plan;
use super::row::Row;
use super::sink::Sink;
use super::summary::{self, ColumnType};

/// One typed column.
#[derive(Clone, Debug, PartialEq)]
pub enum Column {
    /// Text cells.
    Text(Vec<String>),
    /// Numbers (NaN never stands for "empty" here: the column has no empty cells).
    Number(Vec<f64>),
    /// Numbers or empty.
    OptNumber(Vec<Option<f64>>),
    /// Booleans or empty.
    OptBool(Vec<Option<bool>>),
}

impl Column {
    fn new(t: ColumnType) -> Column {
        match t {
            ColumnType::Text => Column::Text(Vec::new()),
            ColumnType::Number => Column::Number(Vec::new()),
            ColumnType::OptNumber => Column::OptNumber(Vec::new()),
            ColumnType::OptBool => Column::OptBool(Vec::new()),
        }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        match self {
            Column::Text(v) => v.len(),
            Column::Number(v) => v.len(),
            Column::OptNumber(v) => v.len(),
            Column::OptBool(v) => v.len(),
        }
    }

    /// True without cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn push(&mut self, cell: &str) -> Result<(), String> {
        let num = |c: &str| c.parse::<f64>().map_err(|_| format!("{c:?} is not a number"));
        match self {
            Column::Text(v) => v.push(cell.to_string()),
            Column::Number(v) => v.push(num(cell)?),
            Column::OptNumber(v) => v.push(if cell.is_empty() { None } else { Some(num(cell)?) }),
            Column::OptBool(v) => v.push(match cell {
                "" => None,
                "true" => Some(true),
                "false" => Some(false),
                other => return Err(format!("{other:?} is not true or false")),
            }),
        }
        Ok(())
    }

    fn clear(&mut self) {
        match self {
            Column::Text(v) => v.clear(),
            Column::Number(v) => v.clear(),
            Column::OptNumber(v) => v.clear(),
            Column::OptBool(v) => v.clear(),
        }
    }
}

/// A summary as columns.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Column names.
    pub names: Vec<String>,
    /// The columns, as many as names.
    pub columns: Vec<Column>,
}

impl Table {
    /// An empty table with `plan`'s summary columns.
    pub fn new(plan: &Plan) -> Table {
        Table::with_columns(&summary::columns(plan))
    }

    /// An empty table with these columns.
    pub fn with_columns(cols: &[(String, ColumnType)]) -> Table {
        Table {
            names: cols.iter().map(|c| c.0.clone()).collect(),
            columns: cols.iter().map(|c| Column::new(c.1)).collect(),
        }
    }

    /// Rows held.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Column::len)
    }

    /// True without rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Drops the rows, keeps the columns.
    pub fn clear(&mut self) {
        self.columns.iter_mut().for_each(Column::clear);
    }

    /// Appends one row given as its text cells.
    ///
    /// # Errors
    /// A wrong cell count or a cell that does not parse as its column's type.
    pub fn push_cells<S: AsRef<str>>(&mut self, cells: &[S]) -> Result<(), String> {
        if cells.len() != self.columns.len() {
            return Err(format!("{} cells for {} columns", cells.len(), self.columns.len()));
        }
        for (k, (c, cell)) in self.columns.iter_mut().zip(cells).enumerate() {
            c.push(cell.as_ref())
                .map_err(|e| format!("column {}: {e}", self.names[k]))?;
        }
        Ok(())
    }

    /// Appends a finished row.
    pub fn push_row(&mut self, plan: &Plan, row: &Row) {
        self.push_cells(&summary::cells(plan, row))
            .expect("a row's own cells parse as its columns");
    }

    /// Appends the first `limit` rows of a CSV summary or journal (all when `None`),
    /// checking its header.
    ///
    /// # Errors
    /// I/O, another header, a malformed row (naming file and line).
    pub fn push_csv(&mut self, path: &Path, limit: Option<usize>) -> Result<(), String> {
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_path(path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let header: Vec<String> = rdr
            .headers()
            .map_err(|e| format!("{}: {e}", path.display()))?
            .iter()
            .map(str::to_string)
            .collect();
        if header != self.names {
            return Err(format!("{}: another summary's header", path.display()));
        }
        for (i, rec) in rdr.records().enumerate() {
            if limit.is_some_and(|n| i >= n) {
                break;
            }
            let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
            let cells: Vec<&str> = rec.iter().collect();
            self.push_cells(&cells)
                .map_err(|e| format!("{}:{}: {e}", path.display(), i + 2))?;
        }
        Ok(())
    }
}

/// Collects a sweep's rows as a [`Table`] (the rows of an earlier invocation included,
/// read from the journal at `begin`).
pub struct ColumnSink {
    dir: std::path::PathBuf,
    /// The rows so far.
    pub table: Option<Table>,
}

impl ColumnSink {
    /// A collector for the sweep writing into `dir`.
    pub fn new(dir: &Path) -> ColumnSink {
        ColumnSink {
            dir: dir.to_path_buf(),
            table: None,
        }
    }
}

impl Sink for ColumnSink {
    fn begin(&mut self, plan: &Plan, resumed: usize) -> std::io::Result<()> {
        let mut t = Table::new(plan);
        if resumed > 0 {
            // an interrupted sweep's journal, or the summary of a complete one
            let journal = self.dir.join(super::sink::PARTIAL);
            let src = if journal.exists() {
                Some(journal)
            } else {
                super::sink::final_summary(&self.dir)
            };
            match src {
                Some(p) if p.extension().is_some_and(|e| e == "parquet") => {
                    let (_, rows) = super::parquet_out::read_cells(&p)?;
                    for r in rows.iter().take(resumed) {
                        t.push_cells(r).map_err(std::io::Error::other)?;
                    }
                }
                Some(p) => t.push_csv(&p, Some(resumed)).map_err(std::io::Error::other)?,
                None => return Err(std::io::Error::other("no summary to resume from")),
            }
        }
        self.table = Some(t);
        Ok(())
    }

    fn row(&mut self, plan: &Plan, row: &Row) -> std::io::Result<()> {
        if let Some(t) = &mut self.table {
            t.push_row(plan, row);
        }
        Ok(())
    }

    fn commit(&mut self, _plan: &Plan) -> std::io::Result<()> {
        Ok(())
    }
}
