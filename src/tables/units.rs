//! Units, shards, the run of a table's units, and the merge of shard files.

use super::invalid;
use crate::progress::Progress;
use crate::stages::StageError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Which table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TableKind {
    Table2,
    Table7,
    Table8,
}

impl TableKind {
    pub fn name(self) -> &'static str {
        match self {
            TableKind::Table2 => "table2",
            TableKind::Table7 => "table7",
            TableKind::Table8 => "table8",
        }
    }
}

/// One unit: an env (its alias), a seed, and for sweeps the Layer-M and MAGNet size.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct UnitKey {
    pub env: String,
    pub seed: u64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layer_m: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub magnet_size: Option<usize>,
}

impl UnitKey {
    /// The unit's run directory under the runs directory: `<alias>-s<seed>` (`-m<M>-k<k>`
    /// for a sweep's size).
    pub fn dir_name(&self) -> String {
        match (self.layer_m, self.magnet_size) {
            (Some(m), Some(k)) => format!("{}-s{}-m{m}-k{k}", self.env, self.seed),
            _ => format!("{}-s{}", self.env, self.seed),
        }
    }
    pub fn describe(&self) -> String {
        match (self.layer_m, self.magnet_size) {
            (Some(m), Some(k)) => format!("{} seed {} (M = {m}, {k}x{k})", self.env, self.seed),
            _ => format!("{} seed {}", self.env, self.seed),
        }
    }
}

/// What a finished unit measured: per row, the 100-episode mean return and the policy's size
/// (parameters, or a baseline's constants).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UnitResult {
    pub key: UnitKey,
    /// The env's Gymnasium id.
    pub env_id: String,
    pub returns: BTreeMap<String, f64>,
    pub sizes: BTreeMap<String, usize>,
}

/// Slice `k` (0-based) of `n` of a table's units.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl Shard {
    /// Parse `"K/N"` with 0 <= K < N.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let bad = || format!("--shard '{text}': expected K/N with 0 <= K < N, e.g. 0/4");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if n == 0 || k >= n {
            return Err(format!("--shard '{text}': slice {k} is out of range for {n} slices (0 <= K < N)"));
        }
        Ok(Shard { k, n })
    }
    /// The units of this slice: a contiguous run of `len * k / n .. len * (k + 1) / n`.
    pub fn range(&self, len: usize) -> std::ops::Range<usize> {
        self.k * len / self.n..(self.k + 1) * len / self.n
    }
}

/// What one run of a table (a shard or all of it) wrote: `OUT/<table>-shard-K-of-N.json`
/// (`OUT/<table>-units.json` for a whole run), the input of `merge`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShardFile {
    pub table: TableKind,
    /// Every unit of the whole table, in order (what `merge` checks the slices against).
    pub units_of_table: Vec<UnitKey>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    pub units: Vec<UnitResult>,
}

/// A table run's settings.
pub struct TableOptions<'a> {
    pub table: TableKind,
    /// The units, in table order.
    pub units: Vec<UnitKey>,
    /// Where the units' run directories are (shared between slices on a cluster).
    pub runs: &'a Path,
    /// Where this run writes its shard file (and, for a whole run, the table).
    pub out: &'a Path,
    pub shard: Option<Shard>,
    /// A TOML file of overrides for every unit's config.
    pub config: Option<&'a Path>,
}

fn shard_file_name(table: TableKind, shard: Option<Shard>) -> String {
    match shard {
        Some(s) => format!("{}-shard-{}-of-{}.json", table.name(), s.k, s.n),
        None => format!("{}-units.json", table.name()),
    }
}

fn write_json<T: Serialize>(path: &Path, v: &T) -> Result<(), StageError> {
    crate::atomic_file::write_atomic(path, serde_json::to_string_pretty(v).expect("serializes").as_bytes())
        .map_err(crate::stages::io(path))
}

/// Run the units of `opts` (its shard's, or all), each resumed from a finished run directory
/// where there is one; write the shard file and, for a whole run, the table. Returns the
/// shard file and the table's files (none for a shard).
pub fn run_table(opts: &TableOptions, progress: &dyn Progress) -> Result<(ShardFile, Vec<PathBuf>), StageError> {
    if opts.units.is_empty() {
        return Err(invalid("the table has no units (give --envs and --seeds)"));
    }
    let mut seen = std::collections::BTreeSet::new();
    if let Some(u) = opts.units.iter().find(|u| !seen.insert((*u).clone())) {
        return Err(invalid(format!("unit {} is listed twice (--envs or --seeds repeats a value)", u.describe())));
    }
    let range = opts.shard.map_or(0..opts.units.len(), |s| s.range(opts.units.len()));
    let mut results = Vec::new();
    for (i, key) in opts.units[range.clone()].iter().enumerate() {
        progress.note(&format!("[unit {}/{}] {}", i + 1, range.len(), key.describe()));
        let r = match opts.table {
            TableKind::Table2 => super::table2::run_unit(key, opts, progress)?,
            TableKind::Table7 | TableKind::Table8 => super::sweeps::run_unit(key, opts, progress)?,
        };
        results.push(r);
    }
    let file = ShardFile { table: opts.table, units_of_table: opts.units.clone(), shard: opts.shard, units: results };
    // the output directory appears once there is something to put in it
    std::fs::create_dir_all(opts.out).map_err(crate::stages::io(opts.out))?;
    write_json(&opts.out.join(shard_file_name(opts.table, opts.shard)), &file)?;
    let written = if opts.shard.is_none() { write_table(&file, opts.out)? } else { Vec::new() };
    Ok((file, written))
}

/// Write the table of a complete set of units into `out`.
fn write_table(file: &ShardFile, out: &Path) -> Result<Vec<PathBuf>, StageError> {
    match file.table {
        TableKind::Table2 => super::table2::write(file, out),
        TableKind::Table7 | TableKind::Table8 => super::sweeps::write(file, out),
    }
}

/// Join the shard files found in `dirs` (`<table>-shard-*-of-*.json`) into the whole table,
/// written into `out`. Every slice must be of the same table and units, and every unit must
/// be in exactly one slice.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<(ShardFile, Vec<PathBuf>), StageError> {
    let mut files = Vec::new();
    for d in dirs {
        let entries = std::fs::read_dir(d).map_err(crate::stages::io(d))?;
        let mut names: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.contains("-shard-") && n.ends_with(".json"))
            })
            .collect();
        names.sort();
        for p in names {
            let text = std::fs::read_to_string(&p).map_err(crate::stages::io(&p))?;
            let f: ShardFile = serde_json::from_str(&text)
                .map_err(|e| invalid(format!("{}: not a table shard file: {e}", p.display())))?;
            files.push((p, f));
        }
    }
    let Some((first_path, first)) = files.first().cloned() else {
        return Err(invalid(format!("no shard files (*-shard-K-of-N.json) in {}", show(dirs))));
    };
    for (p, f) in &files {
        if f.table != first.table || f.units_of_table != first.units_of_table {
            return Err(invalid(format!(
                "{} is a slice of another table than {} (other table or units)",
                p.display(),
                first_path.display()
            )));
        }
    }
    let mut found: BTreeMap<UnitKey, PathBuf> = BTreeMap::new();
    let rows = required_rows(first.table);
    for (p, f) in &files {
        for u in &f.units {
            if let Some(r) = rows.iter().find(|r| !u.returns.contains_key(**r) || !u.sizes.contains_key(**r)) {
                return Err(invalid(format!("{}: unit {} has no '{r}' result", p.display(), u.key.describe())));
            }
            if let Some(q) = found.insert(u.key.clone(), p.clone()) {
                return Err(invalid(format!(
                    "unit {} is in two slices: {} and {}",
                    u.key.describe(),
                    q.display(),
                    p.display()
                )));
            }
        }
    }
    if let Some(missing) = first.units_of_table.iter().find(|k| !found.contains_key(*k)) {
        let count = first.units_of_table.iter().filter(|k| !found.contains_key(*k)).count();
        return Err(invalid(format!(
            "unit {} is in no slice ({count} missing); is a shard missing?",
            missing.describe()
        )));
    }
    let mut by_key: BTreeMap<UnitKey, UnitResult> =
        files.iter().flat_map(|(_, f)| f.units.iter().map(|u| (u.key.clone(), u.clone()))).collect();
    let units = first.units_of_table.iter().map(|k| by_key.remove(k).expect("checked above")).collect();
    let file = ShardFile { table: first.table, units_of_table: first.units_of_table.clone(), shard: None, units };
    std::fs::create_dir_all(out).map_err(crate::stages::io(out))?;
    write_json(&out.join(shard_file_name(file.table, None)), &file)?;
    let written = write_table(&file, out)?;
    Ok((file, written))
}

/// The rows every unit of `table` reports.
fn required_rows(table: TableKind) -> Vec<&'static str> {
    match table {
        TableKind::Table2 => super::table2::ROWS.iter().map(|(k, _)| *k).collect(),
        TableKind::Table7 | TableKind::Table8 => vec!["original", "modified", "magnets"],
    }
}

fn show(dirs: &[PathBuf]) -> String {
    dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", ")
}
