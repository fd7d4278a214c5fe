//! The docs against the results files: every quoted table current (and a changed value caught),
//! no measured number in a table that is not rendered from `benches/results/`, every page of
//! `docs/` reachable from the README and every relative link resolving, the README a guide.

use magnets::results::{self, blocks, markdown, ResultsFile};
use std::collections::{BTreeSet, VecDeque};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn pages() -> Vec<PathBuf> {
    let mut pages = vec![root().join("README.md"), root().join("benches/results/README.md")];
    pages.extend(results::tree::markdown_pages(&root().join("docs")).unwrap());
    pages
}

/// A fresh, empty directory of this test process.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("magnets-docs-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn rel(p: &Path) -> String {
    p.strip_prefix(root()).unwrap().to_string_lossy().into_owned()
}

#[test]
fn every_rendering_of_the_results_files_is_current() {
    let stale = results::check(&root()).unwrap();
    let lines: Vec<String> = stale.iter().map(|s| s.to_string()).collect();
    assert!(stale.is_empty(), "run `magnets results render`:\n{}", lines.join("\n"));
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let dest = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &dest);
        } else if p.extension().is_some_and(|e| e == "md" || e == "json") {
            std::fs::copy(&p, &dest).unwrap();
        }
    }
}

/// The first quoted table of the README, its results file and one of its numeric cells.
fn a_quoted_number() -> (blocks::Block, PathBuf, usize, usize) {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    for b in blocks::find(&readme).unwrap() {
        let file = root().join(&b.file);
        let t = ResultsFile::read(&file).unwrap();
        let table = t.table(&b.table).unwrap();
        let shown = |c: usize| b.selection.columns.is_empty() || b.selection.columns.contains(&table.columns[c].key);
        for (r, row) in table.rows.iter().enumerate() {
            if let Some(c) = (0..row.len()).find(|&c| matches!(row[c], results::Cell::Float(_)) && shown(c)) {
                if b.selection.row_filter.is_none() {
                    return (b, file, r, c);
                }
            }
        }
    }
    panic!("the README quotes no table with a number");
}

#[test]
fn a_changed_value_in_a_results_file_makes_the_check_fail() {
    let tmp = scratch("changed");
    copy_dir(&root().join("benches/results"), &tmp.as_path().join("benches/results"));
    copy_dir(&root().join("docs"), &tmp.as_path().join("docs"));
    std::fs::copy(root().join("README.md"), tmp.as_path().join("README.md")).unwrap();
    assert_eq!(results::check(tmp.as_path()).unwrap(), vec![], "the copy is current before the change");

    let (block, file, row, col) = a_quoted_number();
    let copied = tmp.as_path().join(file.strip_prefix(root()).unwrap());
    let mut json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&copied).unwrap()).unwrap();
    let table = json["tables"].as_array_mut().unwrap().iter_mut().find(|t| t["id"] == block.table.as_str()).unwrap();
    let cell = &mut table["rows"][row][col];
    *cell = serde_json::json!(cell.as_f64().unwrap() + 1.0);
    std::fs::write(&copied, serde_json::to_string(&json).unwrap()).unwrap();

    let stale: Vec<(String, Option<usize>)> =
        results::check(tmp.as_path()).unwrap().into_iter().map(|s| (s.path, s.line)).collect();
    let md = block.file.replace(".json", ".md");
    assert!(stale.contains(&(md.clone(), None)), "{md} not found stale: {stale:?}");
    assert!(
        stale.contains(&("README.md".into(), Some(block.open_line + 1))),
        "the README's table not stale: {stale:?}"
    );
    // and refreshing makes the copy current again, with the new value in the README
    results::refresh(tmp.as_path()).unwrap();
    assert_eq!(results::check(tmp.as_path()).unwrap(), vec![]);
}

#[test]
fn a_table_renders_as_markdown_with_its_decimals_selection_and_filter() {
    let json = r#"{"title": "T", "provenance": {"command": "c", "commit": "abc", "date": "d", "machine": "m",
        "peers": {"sb3": "2.3"}}, "notes": ["n"], "tables": [{"id": "t", "columns": [{"key": "env", "name": "env"},
        {"key": "x", "name": "mean", "decimals": 2}, {"key": "ok", "name": "passed"}, {"key": "n", "name": "n"}],
        "rows": [["cartpole", 499.999, true, 3], ["a|b", -0.5, false, null]]}]}"#;
    let tmp = scratch("render");
    let path = tmp.join("x.json");
    std::fs::write(&path, json).unwrap();
    let file = ResultsFile::read(&path).unwrap();
    assert_eq!(
        markdown::render_file(&file),
        "# T\n\n- command: `c`\n- commit: abc\n- date: d\n- machine: m\n- peers: sb3 2.3\n- n\n\n\
         | env | mean | passed | n |\n|---|---|---|---|\n| cartpole | 500.00 | yes | 3 |\n| a\\|b | -0.50 | no |  |\n"
    );
    let sel = markdown::Selection {
        columns: vec!["x".into(), "env".into()],
        row_filter: Some(("env".into(), "cartpole".into())),
    };
    assert_eq!(
        markdown::render_table(&file.tables[0], &sel).unwrap(),
        "| mean | env |\n|---|---|\n| 500.00 | cartpole |\n"
    );
    let bad = markdown::Selection { columns: vec!["nope".into()], row_filter: None };
    assert_eq!(markdown::render_table(&file.tables[0], &bad).unwrap_err(), "nope");
}

#[test]
fn a_malformed_results_file_or_marker_is_refused_by_name() {
    let tmp = scratch("malformed");
    let path = tmp.join("x.json");
    std::fs::write(
        &path,
        r#"{"title": "T", "provenance": {"command": "c", "commit": "a", "date": "d", "machine": "m"},
        "tables": [{"id": "t", "columns": [{"key": "a", "name": "a"}], "rows": [[1, 2]]}]}"#,
    )
    .unwrap();
    let err = ResultsFile::read(&path).unwrap_err().to_string();
    assert!(err.contains("row 0 has 2 cells for 1 columns"), "{err}");
    let err = blocks::find("<!-- results benches/results/x.json -->\n<!-- /results -->\n").unwrap_err().to_string();
    assert!(err.contains("names no table"), "{err}");
    let err = blocks::find("<!-- results benches/results/x.json#t -->\nno end\n").unwrap_err().to_string();
    assert!(err.starts_with("line 1:") && err.contains("never closed"), "{err}");
}

/// The measurement-like numbers of one Markdown table row, outside code spans and link targets:
/// words that start with a digit (after a sign or a point) and hold a decimal point, a percent or
/// a ratio's `x`, or have three digits or more. Small whole numbers in prose ("Table 2", "dims
/// 3–4") are names, not measurements; a setting belongs in a code span (`--episodes 100`).
fn numbers_in_row(row: &str) -> Vec<String> {
    let mut text = String::new();
    let mut in_code = false;
    let mut chars = row.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '`' {
            in_code = !in_code;
        } else if !in_code && c == ']' && chars.peek() == Some(&'(') {
            for d in chars.by_ref() {
                if d == ')' {
                    break;
                }
            }
        } else if !in_code {
            text.push(c);
        }
    }
    let word = |c: char| c.is_alphanumeric() || "_.,%+-−×x".contains(c);
    let measured = |w: &str| {
        let digits = w.chars().filter(char::is_ascii_digit).count();
        w.contains('.') || w.contains('%') || w.ends_with('x') || w.contains('×') || digits >= 3
    };
    text.split(|c: char| !word(c))
        .map(|w| w.trim_end_matches(['.', ',']))
        .filter(|w| w.trim_start_matches(['+', '-', '−', '.']).starts_with(|c: char| c.is_ascii_digit()))
        .filter(|w| measured(w))
        .map(str::to_string)
        .collect()
}

#[test]
fn a_number_in_a_table_row_is_found_outside_code_and_links() {
    assert_eq!(
        numbers_in_row("| CartPole-v1 | `--episodes 100` | [x](a/b123.md) | Table 2, dims 3–4 |"),
        Vec::<String>::new()
    );
    assert_eq!(
        numbers_in_row("| VIPER | 498.68 | −5.2% | 3.8x | 1024 cubes | 1,000 |"),
        vec!["498.68", "−5.2%", "3.8x", "1024", "1,000"]
    );
}

#[test]
fn tables_outside_rendered_blocks_hold_no_numbers() {
    let mut found = Vec::new();
    for page in pages() {
        let doc = std::fs::read_to_string(&page).unwrap();
        let quoted: Vec<(usize, usize)> =
            blocks::find(&doc).unwrap().iter().map(|b| (b.open_line, b.close_line)).collect();
        let mut fenced = false;
        for (i, line) in doc.lines().enumerate() {
            let t = line.trim_start();
            if t.starts_with("```") {
                fenced = !fenced;
            }
            if fenced || !t.starts_with('|') || quoted.iter().any(|&(a, b)| a < i && i < b) {
                continue;
            }
            for n in numbers_in_row(t) {
                found.push(format!("{}:{}: {n}", rel(&page), i + 1));
            }
        }
    }
    assert!(
        found.is_empty(),
        "numbers in tables not rendered from benches/results/ (quote them with a \
        `<!-- results FILE#TABLE -->` block, or put a setting in a code span):\n{}",
        found.join("\n")
    );
}

/// The relative link targets of a Markdown page (no scheme, no pure anchors), anchors cut.
fn links(doc: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = doc;
    while let Some(i) = rest.find("](") {
        rest = &rest[i + 2..];
        let end = rest.find(')').unwrap_or(rest.len());
        let target = rest[..end].split_whitespace().next().unwrap_or("");
        let target = target.split('#').next().unwrap();
        if !target.is_empty() && !target.contains("://") && !target.starts_with("mailto:") {
            out.push(target.to_string());
        }
    }
    out
}

#[test]
fn every_docs_page_is_reachable_from_the_readme_and_every_link_resolves() {
    let mut seen = BTreeSet::new();
    let mut queue = VecDeque::from([root().join("README.md")]);
    let mut broken = Vec::new();
    while let Some(page) = queue.pop_front() {
        let page = page.canonicalize().unwrap();
        if !seen.insert(page.clone()) {
            continue;
        }
        let doc = std::fs::read_to_string(&page).unwrap();
        for target in links(&doc) {
            let path = page.parent().unwrap().join(&target);
            match path.canonicalize() {
                Ok(p) if p.extension().is_some_and(|e| e == "md") => queue.push_back(p),
                Ok(_) => {}
                Err(_) => broken.push(format!("{}: {target}", rel(&page))),
            }
        }
    }
    assert!(broken.is_empty(), "links that resolve to nothing:\n{}", broken.join("\n"));
    let unreached: Vec<String> = results::tree::markdown_pages(&root().join("docs"))
        .unwrap()
        .into_iter()
        .filter(|p| !seen.contains(&p.canonicalize().unwrap()))
        .map(|p| rel(&p))
        .collect();
    assert!(unreached.is_empty(), "docs pages no link from README.md reaches: {unreached:?}");
}

#[test]
fn the_readme_is_a_guide_that_opens_with_the_two_commands() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let lines = readme.lines().count();
    assert!(lines <= 250, "README.md has {lines} lines; the details belong in docs/");
    let opening: String = readme.lines().take(8).collect::<Vec<_>>().join("\n");
    assert!(opening.contains("cargo run --release -- pipeline cartpole"), "{opening}");
    assert!(opening.contains(".ci/run") || opening.contains("cargo test --release"), "{opening}");
}

#[test]
fn the_results_index_names_every_results_file() {
    let index = std::fs::read_to_string(root().join("benches/results/README.md")).unwrap();
    let mut missing = Vec::new();
    for e in std::fs::read_dir(root().join("benches/results")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "json") {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            if !index.contains(&format!("`{name}`")) {
                missing.push(name);
            }
        }
    }
    assert!(missing.is_empty(), "benches/results/README.md does not name {missing:?}");
}
