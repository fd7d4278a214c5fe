//! Measured numbers as data: the results files of `benches/results/` (`NAME.json`, each with its
//! provenance and tables, `file.rs`), their Markdown renderings (`markdown.rs`: `NAME.md` beside
//! each file, and the tables the README and `docs/` quote between `<!-- results ... -->` markers,
//! `blocks.rs`), and the check that every rendering in a tree is current (`tree.rs`), which
//! `magnets results render --check` and `tests/docs.rs` run.

pub mod blocks;
pub mod file;
pub mod markdown;
pub mod tree;

pub use blocks::{Block, BlockError};
pub use file::{Cell, Column, Provenance, ResultsError, ResultsFile, Table};
pub use tree::{check, refresh, Stale, TreeError};
