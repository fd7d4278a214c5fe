//! Results as Markdown: a whole file (`NAME.md` beside `NAME.json`: title, provenance, notes,
//! text, every table) and one table, whole or a selection of its columns and rows, as the README
//! and `docs/` quote it.

use super::file::{ResultsFile, Table};

/// Which part of a table to show: the columns by key, in this order (all when empty), and the
/// rows whose cell in column `key` renders as `value` (all when `None`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Selection {
    pub columns: Vec<String>,
    pub row_filter: Option<(String, String)>,
}

/// The whole file as Markdown.
pub fn render_file(file: &ResultsFile) -> String {
    let p = &file.provenance;
    let mut out = format!("# {}\n\n", file.title);
    out += &format!("- command: `{}`\n- commit: {}\n", p.command, p.commit);
    if !p.runs_made_by.is_empty() {
        out += &format!("- runs made by: {}\n", p.runs_made_by.join("; "));
    }
    out += &format!("- date: {}\n- machine: {}\n", p.date, p.machine);
    if !p.peers.is_empty() {
        let peers: Vec<String> = p.peers.iter().map(|(k, v)| format!("{k} {v}")).collect();
        out += &format!("- peers: {}\n", peers.join(", "));
    }
    for n in &file.notes {
        out += &format!("- {n}\n");
    }
    if let Some(t) = &file.text {
        out += &format!("\n{}\n", t.trim_end());
    }
    for t in &file.tables {
        if let Some(c) = &t.caption {
            out += &format!("\n## {c}\n");
        }
        if let Some(text) = &t.text {
            out += &format!("\n{}\n", text.trim_end());
        }
        out += "\n";
        out += &render_table(t, &Selection::default()).expect("the whole table is always a selection");
    }
    out
}

/// The selected part of `table` as a Markdown table, or the key the selection names that the
/// table does not have.
pub fn render_table(table: &Table, selection: &Selection) -> Result<String, String> {
    let columns: Vec<usize> = if selection.columns.is_empty() {
        (0..table.columns.len()).collect()
    } else {
        selection.columns.iter().map(|k| table.column(k).ok_or_else(|| k.clone())).collect::<Result<_, _>>()?
    };
    let filter = match &selection.row_filter {
        Some((k, v)) => Some((table.column(k).ok_or_else(|| k.clone())?, v)),
        None => None,
    };
    let cell = |r: &[super::file::Cell], c: usize| escape(&r[c].render(table.columns[c].decimals));
    let line = |cells: Vec<String>| format!("| {} |\n", cells.join(" | "));
    let mut out = line(columns.iter().map(|&c| escape(&table.columns[c].name)).collect());
    out += &format!("|{}\n", "---|".repeat(columns.len()));
    for r in &table.rows {
        if filter.is_some_and(|(c, v)| cell(r, c) != *v) {
            continue;
        }
        out += &line(columns.iter().map(|&c| cell(r, c)).collect());
    }
    Ok(out)
}

/// A cell's text safe inside a Markdown table row.
fn escape(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}
