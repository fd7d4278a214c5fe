//! The paper's sweeps. Table 7: Layer-M sizes at a fixed MAGNet size on the MuJoCo tasks
//! through the Gymnasium bridge (Ant M = 4 / 10 / 14 with 4x4, Hopper M = 2 / 3 / 4 with 8x8,
//! HalfCheetah M = 1 / 2 / 4 with 4x4; a build with `--features gym`). Table 8: MAGNet sizes at
//! a fixed Layer-M (Acrobot 6x6 / 8x8 / 10x10 at M = 1, LunarLander 2x2 / 3x3 / 4x4 at M = 4,
//! BipedalWalker 4x4 / 6x6 / 8x8 at M = 4). A unit is one env, seed and size: the pipeline at
//! that Layer-M and MAGNet size into `RUNS/<alias>-s<seed>-m<M>-k<k>/` (kept if its
//! `summary.json` is there; the trainings it shares with a sibling unit are copied from it).

use super::{invalid, mean_std, paper, ShardFile, TableKind, TableOptions, UnitKey, UnitResult};
use crate::config::RunConfig;
use crate::pipeline::{self, PipelineOptions};
use crate::progress::Progress;
use crate::stages::{self, StageError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The units of a table's sweeps over `seeds`: (env alias, Layer-M, MAGNet size) per size.
pub fn units(table: TableKind, seeds: &[u64]) -> Vec<UnitKey> {
    let sizes: &[(&str, usize, usize)] = match table {
        TableKind::Table7 => &paper::TABLE7_SIZES,
        _ => &paper::TABLE8_SIZES,
    };
    let mut units = Vec::new();
    for (env, m, k) in sizes {
        for s in seeds {
            units.push(UnitKey { env: env.to_string(), seed: *s, layer_m: Some(*m), magnet_size: Some(*k) });
        }
    }
    units
}

/// Run (or resume) one unit of a sweep.
pub fn run_unit(key: &UnitKey, opts: &TableOptions, progress: &dyn Progress) -> Result<UnitResult, StageError> {
    let (Some(m), Some(k)) = (key.layer_m, key.magnet_size) else {
        return Err(invalid(format!("unit {} of a sweep needs a Layer-M and MAGNet size", key.describe())));
    };
    let dir = opts.runs.join(key.dir_name());
    let mut cfg = RunConfig::load(&key.env, opts.config)?;
    cfg.magnets.layer_m = m;
    cfg.magnets.magnet_size = k;
    let env = cfg.env_id(&key.env);
    let path = dir.join("summary.json");
    if !path.exists() {
        let id = crate::envs::make(&env)?.spec().id.clone();
        share_trainings(&dir, opts.runs, key, &id, &cfg, progress)?;
        pipeline::run(&PipelineOptions { env: &env, cfg: &cfg, seed: key.seed, dir: &dir, teacher: None }, progress)?;
    }
    let text = std::fs::read_to_string(&path).map_err(crate::stages::io(&path))?;
    let s: serde_json::Value = serde_json::from_str(&text).map_err(|e| invalid(format!("{}: {e}", path.display())))?;
    let mut returns = BTreeMap::new();
    let mut sizes = BTreeMap::new();
    for row in ["original", "modified", "magnets"] {
        let r = s[format!("return_{row}")]["mean"].as_f64();
        let p = s[format!("params_{row}")].as_u64();
        let (Some(r), Some(p)) = (r, p) else {
            return Err(invalid(format!("{}: no return_{row} (not a finished pipeline run?)", path.display())));
        };
        returns.insert(row.to_string(), r);
        sizes.insert(row.to_string(), p as usize);
    }
    let env_id = s["env"].as_str().unwrap_or(&env).to_string();
    Ok(UnitResult { key: key.clone(), env_id, returns, sizes })
}

/// A sweep's units of one env and seed train the same original policy, and those of one
/// Layer-M the same modified one (the MAGNet size comes after training): before a unit runs,
/// each training it lacks is copied from a sibling run directory under `runs` that holds it
/// finished — another size's unit (`<alias>-s<seed>-m<M>-k<k>`) or Table 2's unit of the seed
/// (`<alias>-s<seed>`) — and the pipeline then reuses it. Which trainings are the same is
/// decided by their checkpoints (env, seed and every `[ppo]` setting), never by names alone.
fn share_trainings(
    dir: &Path,
    runs: &Path,
    key: &UnitKey,
    id: &str,
    cfg: &RunConfig,
    progress: &dyn Progress,
) -> Result<(), StageError> {
    let Ok(entries) = std::fs::read_dir(runs) else { return Ok(()) };
    let prefix = format!("{}-s{}", key.env, key.seed);
    let mut siblings: Vec<PathBuf> = entries
        .filter_map(|e| e.ok())
        .filter(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            name == prefix || name.strip_prefix(&prefix).is_some_and(|rest| rest.starts_with("-m"))
        })
        .map(|e| e.path())
        .filter(|p| p != dir)
        .collect();
    siblings.sort();
    let layer_m = key.layer_m.unwrap_or(cfg.magnets.layer_m);
    for (name, m) in [("train-original", 0), ("train-modified", layer_m)] {
        let mut ppo = cfg.ppo.clone();
        ppo.layer_m = m;
        let finished =
            |d: &Path| stages::train::matching_checkpoint(d, id, &ppo, key.seed).is_some_and(|c| c.finished());
        let target = dir.join(name);
        if finished(&target) {
            continue;
        }
        if let Some(source) = siblings.iter().map(|s| s.join(name)).find(|d| finished(d)) {
            copy_files(&source, &target)?;
            progress.note(&format!("{}: {} copied from {}", key.describe(), name, source.display()));
        }
    }
    Ok(())
}

/// Copy the files of directory `from` (a training directory: no subdirectories) into `to`.
fn copy_files(from: &Path, to: &Path) -> Result<(), StageError> {
    std::fs::create_dir_all(to).map_err(stages::io(to))?;
    for entry in std::fs::read_dir(from).map_err(stages::io(from))? {
        let path = entry.map_err(stages::io(from))?.path();
        if path.is_file() {
            let dest = to.join(path.file_name().expect("a file has a name"));
            std::fs::copy(&path, &dest).map_err(stages::io(&dest))?;
        }
    }
    Ok(())
}

/// One row of `table7.json` / `table8.json`: an env at one Layer-M and MAGNet size.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SizeRow {
    pub env: String,
    pub layer_m: usize,
    pub magnet_size: usize,
    pub seeds: Vec<u64>,
    pub magnets_mean: f64,
    pub magnets_std: f64,
    pub modified_mean: f64,
    pub magnets_params: usize,
    pub paper: Option<f64>,
}

/// The rows of a complete set of units, in table order.
pub fn assemble(file: &ShardFile) -> Vec<SizeRow> {
    let value = |env: &str, m: usize, k: usize| match file.table {
        TableKind::Table7 => paper::table7(env, m, k),
        _ => paper::table8(env, m, k),
    };
    let mut rows: Vec<SizeRow> = Vec::new();
    for u in &file.units {
        let (m, k) = (u.key.layer_m.unwrap_or(0), u.key.magnet_size.unwrap_or(0));
        if rows.iter().any(|r| r.env == u.env_id && r.layer_m == m && r.magnet_size == k) {
            continue;
        }
        let same: Vec<&UnitResult> = file
            .units
            .iter()
            .filter(|v| {
                v.env_id == u.env_id && v.key.layer_m == u.key.layer_m && v.key.magnet_size == u.key.magnet_size
            })
            .collect();
        let mags: Vec<f64> = same.iter().map(|v| v.returns["magnets"]).collect();
        let mods: Vec<f64> = same.iter().map(|v| v.returns["modified"]).collect();
        let (mean, std) = mean_std(&mags);
        rows.push(SizeRow {
            env: u.env_id.clone(),
            layer_m: m,
            magnet_size: k,
            seeds: same.iter().map(|v| v.key.seed).collect(),
            magnets_mean: mean,
            magnets_std: std,
            modified_mean: mean_std(&mods).0,
            magnets_params: u.sizes["magnets"],
            paper: value(&u.env_id, m, k),
        });
    }
    rows
}

/// Write `<table>.json` and `<table>.md` into `out`.
pub fn write(file: &ShardFile, out: &Path) -> Result<Vec<PathBuf>, StageError> {
    let rows = assemble(file);
    let (name, fixed) = match file.table {
        TableKind::Table7 => ("Table 7", "Layer-M sizes at a fixed MAGNet size"),
        _ => ("Table 8", "MAGNet sizes at a fixed Layer-M"),
    };
    let mut md = format!(
        "{name}, {fixed}: the MAGNets' mean return over 100 episodes, mean ± std over seeds (ddof 0); the modified policy they were distilled from beside; the paper's value last.\n\n| env | Layer-M | MAGNet | seeds | MAGNets | modified | MAGNets params | paper |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in &rows {
        let seeds: Vec<String> = r.seeds.iter().map(|s| s.to_string()).collect();
        let paper = r.paper.map_or("—".to_string(), |p| format!("{p:.2}"));
        md += &format!(
            "| {} | {} | {k}x{k} | {} | {:.2} ± {:.2} | {:.2} | {} | {paper} |\n",
            r.env,
            r.layer_m,
            seeds.join(","),
            r.magnets_mean,
            r.magnets_std,
            r.modified_mean,
            r.magnets_params,
            k = r.magnet_size
        );
    }
    let (json, mdp) = (out.join(format!("{}.json", file.table.name())), out.join(format!("{}.md", file.table.name())));
    crate::atomic_file::write_atomic(&json, serde_json::to_string_pretty(&rows).expect("serializes").as_bytes())
        .map_err(crate::stages::io(&json))?;
    crate::atomic_file::write_atomic(&mdp, md.as_bytes()).map_err(crate::stages::io(&mdp))?;
    Ok(vec![json, mdp])
}
