//! The paper's sweeps (Tables 7 and 8): one original policy, a modified policy per Layer-M
//! size, each distilled into every MAGNet size, all evaluated on the reported episodes.

use super::{report_return, train_policy, PipelineOptions, ReturnStats};
use crate::atomic_file::write_atomic;
use crate::config::RunConfig;
use crate::progress::Progress;
use crate::stages::dataset::DatasetOptions;
use crate::stages::distill::DistillOptions;
use crate::stages::{self, io, StageError};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One cell of a sweep: a Layer-M size and a MAGNet size.
#[derive(Clone, Debug, Serialize)]
pub struct SweepRow {
    pub layer_m: usize,
    pub magnet_size: usize,
    pub dead_neurons: Vec<usize>,
    pub return_modified: ReturnStats,
    pub return_magnets: ReturnStats,
    pub params_magnets: usize,
}

/// The sweep's result: the original policy's return and one row per (Layer-M, MAGNet size).
#[derive(Clone, Debug, Serialize)]
pub struct Sweep {
    pub env: String,
    pub seed: u64,
    pub return_original: ReturnStats,
    pub rows: Vec<SweepRow>,
}

/// Train the original policy once, a modified policy per Layer-M size, distil each into every
/// MAGNet size, evaluate all; write `sweep.json` and `sweep.md` (the paper's Tables 7-8 shape).
pub fn sweep(
    opts: &PipelineOptions,
    layer_ms: &[usize],
    sizes: &[usize],
    progress: &dyn Progress,
) -> Result<Sweep, StageError> {
    let id = crate::envs::make(opts.env)?.spec().id.clone();
    let (cfg, seed, dir) = (opts.cfg, opts.seed, opts.dir);
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let (original, _) = train_policy(&id, cfg, 0, seed, &dir.join("train-original"), progress)?;
    let r_orig = report_return(&original.policy, &id, cfg, progress)?;
    progress.note(&format!("original: {:.2}", r_orig.mean));
    let mut rows = Vec::new();
    for &lm in layer_ms {
        let (modified, _) = train_policy(&id, cfg, lm, seed, &modified_dir(dir, &id, cfg, lm, seed), progress)?;
        let r_mod = report_return(&modified.policy, &id, cfg, progress)?;
        let mut m = cfg.magnets.clone();
        m.layer_m = lm;
        let ds_opts = DatasetOptions { modified: &modified.policy, env: &id, cfg: &m, seed };
        let ds = stages::dataset::run(&ds_opts, progress)?;
        for &k in sizes {
            m.magnet_size = k;
            let path = dir.join(format!("magnets-m{lm}-k{k}.json"));
            let d_opts = DistillOptions {
                modified: &modified.policy,
                env: &id,
                dataset: &ds,
                cfg: &m,
                seed,
                cost_limit: cfg.ppo.enforced_cost_limit(),
                policy_path: Some(&path),
                plot_path: None,
            };
            let (d, policy) = stages::distill::run(&d_opts, progress)?;
            let r_mag = report_return(&policy, &id, cfg, progress)?;
            progress
                .note(&format!("Layer-M {lm}, MAGNets {k}x{k}: modified {:.2}, MAGNets {:.2}", r_mod.mean, r_mag.mean));
            rows.push(SweepRow {
                layer_m: lm,
                magnet_size: k,
                dead_neurons: d.dead.clone(),
                return_modified: (&r_mod).into(),
                return_magnets: (&r_mag).into(),
                params_magnets: policy.num_params(),
            });
        }
    }
    let sweep = Sweep { env: id, seed, return_original: (&r_orig).into(), rows };
    let json_path = dir.join("sweep.json");
    write_atomic(&json_path, serde_json::to_string_pretty(&sweep).expect("sweep serializes").as_bytes())
        .map_err(io(&json_path))?;
    let md_path = dir.join("sweep.md");
    write_atomic(&md_path, sweep_markdown(&sweep).as_bytes()).map_err(io(&md_path))?;
    Ok(sweep)
}

/// Where the sweep trains its modified policy of Layer-M `lm`: `train-modified-m<lm>`, or the
/// plain pipeline's `train-modified` when that holds this very training (a sweep run into a
/// finished pipeline's directory reuses both of its trainings).
fn modified_dir(dir: &Path, id: &str, cfg: &RunConfig, lm: usize, seed: u64) -> PathBuf {
    let plain = dir.join("train-modified");
    let mut ppo = cfg.ppo.clone();
    ppo.layer_m = lm;
    match stages::train::matching_checkpoint(&plain, id, &ppo, seed) {
        Some(_) => plain,
        None => dir.join(format!("train-modified-m{lm}")),
    }
}

/// The sweep as a table: Layer-M size, MAGNets size, return of PPO (modified), return of MAGNets.
pub fn sweep_markdown(s: &Sweep) -> String {
    let mut md = format!(
        "# {} — seed {}; original PPO {:.2} ± {:.2}\n\n| Layer-M size | MAGNets size | return PPO (modified) | return MAGNets | MAGNets params | dead neurons |\n|---|---|---|---|---|---|\n",
        s.env, s.seed, s.return_original.mean, s.return_original.std
    );
    for r in &s.rows {
        md += &format!(
            "| {} | {}x{} | {:.2} ± {:.2} | {:.2} ± {:.2} | {} | {:?} |\n",
            r.layer_m,
            r.magnet_size,
            r.magnet_size,
            r.return_modified.mean,
            r.return_modified.std,
            r.return_magnets.mean,
            r.return_magnets.std,
            r.params_magnets,
            r.dead_neurons
        );
    }
    md
}
