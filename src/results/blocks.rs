//! The tables a Markdown page quotes from results files, between markers:
//!
//! ```text
//! <!-- results benches/results/table5.json#runs columns=task,seed,mean where=task:car-goal1 -->
//! (the rendered table and a line naming its file, commit and date)
//! <!-- /results -->
//! ```
//!
//! The path is from the repository root; `columns=` (keys, in order) and `where=KEY:VALUE` (the
//! rows whose cell renders as VALUE) are optional. Everything between the markers is the
//! renderer's: `refresh` rewrites it, the check compares it.

use super::file::ResultsFile;
use super::markdown::{render_table, Selection};

const OPEN: &str = "<!-- results ";
const CLOSE: &str = "<!-- /results -->";

/// One quoted table: the marker's lines (0-based: the opening marker and the closing one) and
/// what it names.
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    pub open_line: usize,
    pub close_line: usize,
    /// The results file, relative to the repository root.
    pub file: String,
    pub table: String,
    pub selection: Selection,
}

/// A marker that cannot be read, with its line (1-based) and the fault.
#[derive(Debug, thiserror::Error)]
#[error("line {line}: {what}")]
pub struct BlockError {
    pub line: usize,
    pub what: String,
}

/// Every block of a Markdown page, in order.
pub fn find(doc: &str) -> Result<Vec<Block>, BlockError> {
    let mut blocks = Vec::new();
    let mut open: Option<(usize, &str)> = None;
    for (i, line) in doc.lines().enumerate() {
        let t = line.trim();
        let err = |what: String| BlockError { line: i + 1, what };
        if t == CLOSE {
            let (open_line, marker) = open.take().ok_or_else(|| err("a closing marker with no block open".into()))?;
            blocks.push(parse_marker(marker, open_line, i).map_err(|what| BlockError { line: open_line + 1, what })?);
        } else if let Some(rest) = t.strip_prefix(OPEN) {
            if open.is_some() {
                return Err(err("a block opened inside another".into()));
            }
            let marker = rest.strip_suffix("-->").ok_or_else(|| err("the marker does not end with -->".into()))?;
            open = Some((i, marker.trim()));
        }
    }
    match open {
        Some((line, _)) => Err(BlockError { line: line + 1, what: format!("the block is never closed ({CLOSE})") }),
        None => Ok(blocks),
    }
}

fn parse_marker(marker: &str, open_line: usize, close_line: usize) -> Result<Block, String> {
    let mut words = marker.split_whitespace();
    let target = words.next().ok_or("the marker names no results file")?;
    let (file, table) = target.split_once('#').ok_or_else(|| format!("{target:?} names no table (FILE#TABLE)"))?;
    let mut selection = Selection::default();
    for w in words {
        if let Some(keys) = w.strip_prefix("columns=") {
            selection.columns = keys.split(',').map(str::to_string).collect();
        } else if let Some(filter) = w.strip_prefix("where=") {
            let (k, v) = filter.split_once(':').ok_or_else(|| format!("{w:?}: where=KEY:VALUE"))?;
            selection.row_filter = Some((k.to_string(), v.to_string()));
        } else {
            return Err(format!("{w:?}: expected columns=KEYS or where=KEY:VALUE"));
        }
    }
    Ok(Block { open_line, close_line, file: file.to_string(), table: table.to_string(), selection })
}

/// What belongs between the markers of `block`, quoted in the page at `page` (its path from the
/// repository root, for the link to the results file).
pub fn render(block: &Block, results: &ResultsFile, page: &str) -> Result<String, String> {
    let table = results.table(&block.table).ok_or_else(|| format!("{} has no table {:?}", block.file, block.table))?;
    let body = render_table(table, &block.selection)
        .map_err(|k| format!("{}#{} has no column {k:?}", block.file, block.table))?;
    let depth = std::path::Path::new(page).parent().map_or(0, |p| p.components().count());
    let rendering = block.file.strip_suffix(".json").map_or(block.file.clone(), |stem| format!("{stem}.md"));
    let link = format!("{}{rendering}", "../".repeat(depth));
    let p = &results.provenance;
    Ok(format!(
        "{body}\n<sub>From `{}` ([provenance and all its tables]({link})) · commit {} · {}</sub>\n",
        block.file, p.commit, p.date
    ))
}

/// `doc` with each block's content replaced by `content(block)`.
pub fn replace(doc: &str, blocks: &[Block], mut content: impl FnMut(&Block) -> String) -> String {
    let lines: Vec<&str> = doc.lines().collect();
    let mut out = String::new();
    let mut next = 0;
    for b in blocks {
        for l in &lines[next..=b.open_line] {
            out += l;
            out += "\n";
        }
        out += &content(b);
        next = b.close_line;
    }
    for l in &lines[next..] {
        out += l;
        out += "\n";
    }
    out
}

/// The text between a block's markers as the page holds it now.
pub fn current(doc: &str, block: &Block) -> String {
    doc.lines()
        .skip(block.open_line + 1)
        .take(block.close_line - block.open_line - 1)
        .map(|l| format!("{l}\n"))
        .collect()
}
