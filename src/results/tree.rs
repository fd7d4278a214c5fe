//! A repository's renderings against its results files: `benches/results/NAME.md` beside each
//! `NAME.json`, and the quoted tables of `README.md` and every page under `docs/` (its built
//! book, `docs/book/`, aside). `check` lists what is stale; `refresh` rewrites it.

use super::blocks::{self, BlockError};
use super::file::{ResultsError, ResultsFile};
use super::markdown::render_file;
use crate::atomic_file::write_atomic;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Where the results files live, from the repository root.
pub const RESULTS_DIR: &str = "benches/results";

/// A rendering that differs from what its results file renders.
#[derive(Clone, Debug, PartialEq)]
pub struct Stale {
    /// The page or rendering, from the repository root.
    pub path: String,
    /// 1-based line of the block's opening marker; `None` for a whole `NAME.md`.
    pub line: Option<usize>,
    /// The results file it renders.
    pub source: String,
}

impl std::fmt::Display for Stale {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{l}: the table differs from what {} renders", self.path, self.source),
            None => write!(f, "{}: differs from what {} renders", self.path, self.source),
        }
    }
}

/// Why a tree cannot be checked: a results file or a marker that cannot be read, a block that
/// names what is not there.
#[derive(Debug, thiserror::Error)]
pub enum TreeError {
    #[error(transparent)]
    Results(#[from] ResultsError),
    #[error("{page}:{source}")]
    Marker { page: String, source: BlockError },
    #[error("{page}:{line}: {what}")]
    Names { page: String, line: usize, what: String },
    #[error("{path}: {source}")]
    Io { path: String, source: std::io::Error },
}

/// One file that holds renderings: what it holds now, what it should, and the stale parts.
struct Rendering {
    path: String,
    now: String,
    should: String,
    stale: Vec<Stale>,
}

/// Every file under `root` that holds renderings.
fn renderings(root: &Path) -> Result<Vec<Rendering>, TreeError> {
    let mut files: BTreeMap<String, ResultsFile> = BTreeMap::new();
    let mut out = Vec::new();
    for json in sorted_files(&root.join(RESULTS_DIR), "json")? {
        let rel = relative(root, &json);
        let results = ResultsFile::read(&json)?;
        let md = json.with_extension("md");
        let should = render_file(&results);
        let now = read_or_empty(&md)?;
        let path = relative(root, &md);
        let stale = vec![Stale { path: path.clone(), line: None, source: rel.clone() }];
        out.push(Rendering { path, now, should, stale });
        files.insert(rel, results);
    }
    let mut pages = vec![root.join("README.md")];
    pages.extend(markdown_pages(&root.join("docs"))?);
    for page in pages.into_iter().filter(|p| p.exists()) {
        let rel = relative(root, &page);
        let doc = read_or_empty(&page)?;
        let found = blocks::find(&doc).map_err(|source| TreeError::Marker { page: rel.clone(), source })?;
        let mut stale = Vec::new();
        let mut fault = None;
        let should = blocks::replace(&doc, &found, |b| {
            let names = |what: String| TreeError::Names { page: rel.clone(), line: b.open_line + 1, what };
            let rendered = match files.get(&b.file) {
                Some(results) => blocks::render(b, results, &rel).map_err(names),
                None => Err(names(format!("{} is not a results file of {RESULTS_DIR}/", b.file))),
            };
            match rendered {
                Ok(text) => {
                    if blocks::current(&doc, b) != text {
                        stale.push(Stale { path: rel.clone(), line: Some(b.open_line + 1), source: b.file.clone() });
                    }
                    text
                }
                Err(e) => {
                    fault.get_or_insert(e);
                    blocks::current(&doc, b)
                }
            }
        });
        if let Some(e) = fault {
            return Err(e);
        }
        out.push(Rendering { path: rel, now: doc, should, stale });
    }
    Ok(out)
}

/// What under `root` is stale: each `NAME.md` and each quoted table that differs from what its
/// results file renders now.
pub fn check(root: &Path) -> Result<Vec<Stale>, TreeError> {
    Ok(renderings(root)?.into_iter().filter(|r| r.now != r.should).flat_map(|r| r.stale).collect())
}

/// Rewrite every stale rendering under `root` (whole files, atomically); the paths rewritten.
pub fn refresh(root: &Path) -> Result<Vec<String>, TreeError> {
    let mut written = Vec::new();
    for r in renderings(root)? {
        if r.now != r.should {
            let io = |source| TreeError::Io { path: r.path.clone(), source };
            write_atomic(&root.join(&r.path), r.should.as_bytes()).map_err(io)?;
            written.push(r.path);
        }
    }
    Ok(written)
}

fn relative(root: &Path, p: &Path) -> String {
    p.strip_prefix(root).unwrap_or(p).to_string_lossy().replace('\\', "/")
}

fn read_or_empty(p: &Path) -> Result<String, TreeError> {
    match std::fs::read_to_string(p) {
        Ok(s) => Ok(s),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(String::new()),
        Err(source) => Err(TreeError::Io { path: p.display().to_string(), source }),
    }
}

fn sorted_files(dir: &Path, ext: &str) -> Result<Vec<PathBuf>, TreeError> {
    let io = |source| TreeError::Io { path: dir.display().to_string(), source };
    if !dir.exists() {
        return Ok(Vec::new());
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == ext))
        .collect();
    files.sort();
    Ok(files)
}

/// Every `.md` under `dir`, recursively, but the built book (`dir/book/`).
pub fn markdown_pages(dir: &Path) -> Result<Vec<PathBuf>, TreeError> {
    let mut pages = sorted_files(dir, "md")?;
    if dir.exists() {
        let mut subdirs: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|source| TreeError::Io { path: dir.display().to_string(), source })?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_dir() && p.file_name().is_some_and(|n| n != "book"))
            .collect();
        subdirs.sort();
        for d in subdirs {
            pages.extend(markdown_pages(&d)?);
        }
    }
    Ok(pages)
}
