//! Table 2 (and Figure 8): PPO (original), modified, MAGNets, VIPER and PIRL on every env,
//! mean ± std over the seeds of each seed's 100-episode mean return, with the paper's value.
//!
//! A unit is one env and seed: the pipeline into `RUNS/<alias>-s<seed>/` (kept if its
//! `summary.json` is there), then VIPER and PIRL fitted to that run's PPO policy
//! (`original.json`) into its `viper/` and `pirl/` (each kept if its `summary.json` is there).

use super::{invalid, mean_std, paper, ShardFile, TableOptions, UnitKey, UnitResult};
use crate::baselines::Baseline;
use crate::config::RunConfig;
use crate::pipeline::{self, PipelineOptions};
use crate::progress::Progress;
use crate::stages::baseline::{self, BaselineOptions, BaselineSummary};
use crate::stages::StageError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The rows: key in the units' results, label in the table.
pub const ROWS: [(&str, &str); 5] = [
    ("original", "PPO (original)"),
    ("modified", "modified (Layer-M)"),
    ("magnets", "MAGNets"),
    ("viper", "VIPER"),
    ("pirl", "PIRL"),
];

/// The default envs: the paper's five (CartPole, MountainCarContinuous, BipedalWalker, Acrobot,
/// LunarLander) and MountainCar and Pendulum.
pub const DEFAULT_ENVS: [&str; 7] =
    ["cartpole", "mountaincar-continuous", "bipedalwalker", "acrobot", "lunarlander", "mountaincar", "pendulum"];

/// A number out of a pipeline's `summary.json`.
fn field(summary: &serde_json::Value, path: &[&str], file: &Path) -> Result<f64, StageError> {
    let mut v = summary;
    for p in path {
        v = &v[*p];
    }
    v.as_f64()
        .ok_or_else(|| invalid(format!("{}: no {} (not a finished pipeline run?)", file.display(), path.join("."))))
}

/// Run (or resume) one unit of Table 2.
pub fn run_unit(key: &UnitKey, opts: &TableOptions, progress: &dyn Progress) -> Result<UnitResult, StageError> {
    let dir = opts.runs.join(key.dir_name());
    let cfg = RunConfig::load(&key.env, opts.config)?;
    let env = cfg.env_id(&key.env);
    let summary_path = dir.join("summary.json");
    if !summary_path.exists() {
        let popts = PipelineOptions { env: &env, cfg: &cfg, seed: key.seed, dir: &dir, teacher: None };
        pipeline::run(&popts, progress)?;
    }
    let text = std::fs::read_to_string(&summary_path).map_err(crate::stages::io(&summary_path))?;
    let s: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| invalid(format!("{}: {e}", summary_path.display())))?;
    let mut returns = BTreeMap::new();
    let mut sizes = BTreeMap::new();
    for row in ["original", "modified", "magnets"] {
        returns.insert(row.to_string(), field(&s, &[&format!("return_{row}"), "mean"], &summary_path)?);
        sizes.insert(row.to_string(), field(&s, &[&format!("params_{row}")], &summary_path)? as usize);
    }
    let env_id = s["env"].as_str().unwrap_or(&env).to_string();
    let teacher = dir.join("original.json");
    for b in Baseline::ALL {
        let bdir = dir.join(b.name());
        let bpath = bdir.join("summary.json");
        let bs = if bpath.exists() {
            BaselineSummary::load(&bpath).map_err(invalid)?
        } else {
            let bopts = BaselineOptions {
                baseline: b,
                teacher: &teacher,
                env: &env,
                cfg: &cfg,
                seed: key.seed,
                depth: None,
                episodes: 100,
                out_dir: &bdir,
            };
            baseline::run(&bopts, progress)?.summary
        };
        returns.insert(b.name().to_string(), bs.ret.mean);
        sizes.insert(b.name().to_string(), bs.size.constants);
    }
    Ok(UnitResult { key: key.clone(), env_id, returns, sizes })
}

/// One cell: over the seeds of an env, a row's mean ± std, with the paper's value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    pub env: String,
    pub mean: f64,
    pub std: f64,
    /// The seeds' 100-episode means, in seed order.
    pub per_seed: Vec<f64>,
    /// The mean size (parameters, or a baseline's constants).
    pub size: f64,
    pub paper: Option<f64>,
}

/// One row of the table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub row: String,
    pub label: String,
    pub cells: Vec<Cell>,
}

/// `table2.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table2 {
    /// Env ids, in column order.
    pub envs: Vec<String>,
    pub seeds: Vec<u64>,
    pub rows: Vec<Row>,
}

/// The table of a complete set of units.
pub fn assemble(file: &ShardFile) -> Table2 {
    let mut envs: Vec<(String, String)> = Vec::new();
    let mut seeds: Vec<u64> = Vec::new();
    for u in &file.units {
        if !envs.iter().any(|(a, _)| *a == u.key.env) {
            envs.push((u.key.env.clone(), u.env_id.clone()));
        }
        if !seeds.contains(&u.key.seed) {
            seeds.push(u.key.seed);
        }
    }
    let rows = ROWS
        .iter()
        .map(|(row, label)| Row {
            row: row.to_string(),
            label: label.to_string(),
            cells: envs
                .iter()
                .map(|(alias, id)| {
                    let units: Vec<&UnitResult> = file.units.iter().filter(|u| u.key.env == *alias).collect();
                    let per_seed: Vec<f64> = units.iter().map(|u| u.returns[*row]).collect();
                    let (mean, std) = mean_std(&per_seed);
                    let sizes: Vec<f64> = units.iter().map(|u| u.sizes[*row] as f64).collect();
                    Cell {
                        env: id.clone(),
                        mean,
                        std,
                        per_seed,
                        size: mean_std(&sizes).0,
                        paper: paper::table2(row, id),
                    }
                })
                .collect(),
        })
        .collect();
    Table2 { envs: envs.into_iter().map(|(_, id)| id).collect(), seeds, rows }
}

/// The table as Markdown: one column per env, `mean ± std` with the paper's value beside it.
pub fn markdown(t: &Table2) -> String {
    let seeds: Vec<String> = t.seeds.iter().map(|s| s.to_string()).collect();
    let mut s = format!(
        "Mean return over 100 episodes (report seeds), mean ± std over seeds {} (ddof 0); in brackets the paper's Table 2 where our sources quote it. Sizes: parameters (networks) or constants (VIPER, PIRL), the mean over seeds.\n\n",
        seeds.join(", ")
    );
    s += &format!("| | {} |\n|---|{}\n", t.envs.join(" | "), "---|".repeat(t.envs.len()));
    for r in &t.rows {
        let cells: Vec<String> = r
            .cells
            .iter()
            .map(|c| {
                let paper = c.paper.map_or(String::new(), |p| format!(" [{p:.2}]"));
                format!("{:.2} ± {:.2}{paper} · {:.0}", c.mean, c.std, c.size)
            })
            .collect();
        s += &format!("| {} | {} |\n", r.label, cells.join(" | "));
    }
    s
}

/// Write `table2.json`, `table2.md` and `figure8.png` into `out`.
pub fn write(file: &ShardFile, out: &Path) -> Result<Vec<PathBuf>, StageError> {
    let t = assemble(file);
    let (json, md, png) = (out.join("table2.json"), out.join("table2.md"), out.join("figure8.png"));
    crate::atomic_file::write_atomic(&json, serde_json::to_string_pretty(&t).expect("serializes").as_bytes())
        .map_err(crate::stages::io(&json))?;
    crate::atomic_file::write_atomic(&md, markdown(&t).as_bytes()).map_err(crate::stages::io(&md))?;
    let panels: Vec<crate::render::bars::Panel> = t
        .envs
        .iter()
        .enumerate()
        .map(|(e, env)| crate::render::bars::Panel {
            title: env.clone(),
            bars: t.rows.iter().map(|r| (r.label.clone(), r.cells[e].mean, r.cells[e].std)).collect(),
        })
        .collect();
    let title = format!("Figure 8: mean return over seeds {:?} (whiskers: std)", t.seeds);
    crate::render::bars::grouped_bars(&png, &title, &panels).map_err(crate::stages::io(&png))?;
    Ok(vec![json, md, png])
}
