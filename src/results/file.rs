//! One results file, `benches/results/NAME.json`: what was measured, by which command, on which
//! commit, date and machine, beside which peer tools, and its tables of cells.
//!
//! ```json
//! {"title": "...", "provenance": {"command": "python3 benches/x.py", "commit": "16c30a4",
//!   "date": "2026-12-24T21:09Z", "machine": "Linux x86_64, 2 cores, AMD EPYC",
//!   "runs_made_by": ["magnets 0.1.0 (commit 16c30a4)"], "peers": {"gymnasium": "1.0.0"}},
//!  "notes": ["one bullet line"], "text": "a paragraph",
//!  "tables": [{"id": "runs", "caption": "...", "columns": [{"key": "seed", "name": "seed"},
//!    {"key": "mean", "name": "return", "decimals": 2}], "rows": [[0, 492.17]]}]}
//! ```

use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// A whole results file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResultsFile {
    /// What the file measures, one line.
    pub title: String,
    pub provenance: Provenance,
    /// Bullet lines after the provenance (how each run was made, what a row is).
    #[serde(default)]
    pub notes: Vec<String>,
    /// A paragraph before the tables (what the columns mean).
    #[serde(default)]
    pub text: Option<String>,
    pub tables: Vec<Table>,
}

/// Where the numbers come from.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// The exact command line that wrote the file, from the repository root.
    pub command: String,
    /// The commit of the tree the command ran in (marked where it had uncommitted changes).
    pub commit: String,
    /// When the file was written (UTC, ISO 8601).
    pub date: String,
    /// The machine: OS, architecture, cores, CPU model.
    pub machine: String,
    /// The binaries that made the runs the file summarizes (`magnets --version` of each).
    #[serde(default)]
    pub runs_made_by: Vec<String>,
    /// The version of every peer tool measured beside ours, by name.
    #[serde(default)]
    pub peers: BTreeMap<String, String>,
}

/// One table: named columns and rows of cells.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    /// Unique within the file: what a `<!-- results FILE#ID -->` marker names.
    pub id: String,
    /// A heading above the table in the file's own rendering.
    #[serde(default)]
    pub caption: Option<String>,
    /// A paragraph between the heading and the table (what this table's rows are).
    #[serde(default)]
    pub text: Option<String>,
    pub columns: Vec<Column>,
    pub rows: Vec<Vec<Cell>>,
}

/// A column: its key (what a marker's `columns=` and `where=` name), its heading and, for
/// numbers, the decimals it is printed with.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Column {
    pub key: String,
    pub name: String,
    #[serde(default)]
    pub decimals: Option<usize>,
}

/// A cell: a number, text, a yes/no, or empty.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Cell {
    Empty,
    Bool(bool),
    Int(i64),
    Float(f64),
    Text(String),
}

impl Cell {
    /// The cell as a table shows it: floats with the column's decimals (else as written),
    /// yes/no, empty for null.
    pub fn render(&self, decimals: Option<usize>) -> String {
        match (self, decimals) {
            (Cell::Empty, _) => String::new(),
            (Cell::Bool(b), _) => (if *b { "yes" } else { "no" }).to_string(),
            (Cell::Int(i), Some(d)) if d > 0 => format!("{:.*}", d, *i as f64),
            (Cell::Int(i), _) => i.to_string(),
            (Cell::Float(x), Some(d)) => format!("{x:.d$}"),
            (Cell::Float(x), None) => x.to_string(),
            (Cell::Text(s), _) => s.clone(),
        }
    }
}

/// Why a results file cannot be used, naming the file and the fault.
#[derive(Debug, thiserror::Error)]
pub enum ResultsError {
    #[error("{path}: {source}")]
    Read { path: String, source: std::io::Error },
    #[error("{path}: not a results file: {source}")]
    Parse { path: String, source: serde_json::Error },
    #[error("{path}: {what}")]
    Invalid { path: String, what: String },
}

impl ResultsFile {
    /// Read and check `path`: unique table ids and column keys, every row as long as its columns.
    pub fn read(path: &Path) -> Result<ResultsFile, ResultsError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ResultsError::Read { path: name.clone(), source })?;
        let file: ResultsFile =
            serde_json::from_str(&text).map_err(|source| ResultsError::Parse { path: name.clone(), source })?;
        file.validate().map_err(|what| ResultsError::Invalid { path: name, what })?;
        Ok(file)
    }

    fn validate(&self) -> Result<(), String> {
        let mut ids = std::collections::BTreeSet::new();
        for t in &self.tables {
            if !ids.insert(&t.id) {
                return Err(format!("two tables with id {:?}", t.id));
            }
            let mut keys = std::collections::BTreeSet::new();
            for c in &t.columns {
                if !keys.insert(&c.key) {
                    return Err(format!("table {:?}: two columns with key {:?}", t.id, c.key));
                }
            }
            for (i, r) in t.rows.iter().enumerate() {
                if r.len() != t.columns.len() {
                    return Err(format!(
                        "table {:?}: row {i} has {} cells for {} columns",
                        t.id,
                        r.len(),
                        t.columns.len()
                    ));
                }
            }
        }
        Ok(())
    }

    /// The table with this id.
    pub fn table(&self, id: &str) -> Option<&Table> {
        self.tables.iter().find(|t| t.id == id)
    }
}

impl Table {
    /// The index of the column with this key.
    pub fn column(&self, key: &str) -> Option<usize> {
        self.columns.iter().position(|c| c.key == key)
    }
}
