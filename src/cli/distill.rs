//! `magnets distill <ENV> --policy MODIFIED.json`: the dataset and distill stages into a
//! directory of its own, then the fit per MAGNet.

use super::progress::Bars;
use anyhow::Result;
use magnets::config::RunConfig;
use magnets::policy::PolicyFile;
use magnets::progress::Progress;
use magnets::stages::dataset::{self, DatasetOptions};
use magnets::stages::distill::{self, DistillOptions};
use std::path::PathBuf;

/// Distil a modified policy (trained with --layer-m) into MAGNets.
#[derive(clap::Args)]
pub struct Args {
    /// Env id or alias.
    env: String,
    /// The modified policy's JSON file.
    #[arg(long)]
    policy: PathBuf,
    /// MAGNet size k (default: the env's config).
    #[arg(long)]
    magnet_size: Option<usize>,
    /// A TOML file whose keys override the env's defaults.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Seed of the dataset episodes and the MAGNets' initialization.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output directory (default runs/distill-<env>-s<seed>).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Collect, distil, write `magnets.json` and `distill_fit.png`, print the fit.
pub fn run(args: Args) -> Result<()> {
    let (modified, spec) = PolicyFile::load_for(&args.policy, &args.env)?;
    let entry = magnets::envs::resolve_id(&args.env)?;
    let mut cfg = RunConfig::load(&args.env, args.config.as_deref())?;
    if let Some(k) = args.magnet_size {
        cfg.magnets.magnet_size = k;
    }
    let dir = args.out.unwrap_or_else(|| PathBuf::from(format!("runs/distill-{}-s{}", entry.alias, args.seed)));
    std::fs::create_dir_all(&dir).map_err(|e| anyhow::anyhow!("creating {}: {e}", dir.display()))?;
    let bars = Bars::new();
    let ds_opts = DatasetOptions { modified: &modified, env: &spec.id, cfg: &cfg.magnets, seed: args.seed };
    let ds = dataset::run(&ds_opts, &bars)?;
    bars.note(&format!("dataset: {} states; dead Layer-M neurons {:?}", ds.len(), ds.dead_neurons()));
    let (path, plot) = (dir.join("magnets.json"), dir.join("distill_fit.png"));
    let d_opts = DistillOptions {
        modified: &modified,
        env: &spec.id,
        dataset: &ds,
        cfg: &cfg.magnets,
        seed: args.seed,
        cost_limit: cfg.ppo.enforced_cost_limit(),
        policy_path: Some(&path),
        plot_path: Some(&plot),
    };
    let (d, policy) = distill::run(&d_opts, &bars)?;
    println!("{:<8} {:>12} {:>12} {:>8}", "neuron", "train MSE", "val MSE", "val R²");
    for f in &d.fits {
        println!("{:<8} {:>12.4e} {:>12.4e} {:>8.4}", f.neuron, f.train_mse, f.val_mse, f.val_r2);
    }
    if let Some(a) = d.agreement {
        println!("action agreement with the modified policy on held-out states: {a:.4}");
    }
    if let Some(e) = d.mean_abs_error {
        println!("mean |difference| of the action means from the modified policy's on held-out states: {e:.4}");
    }
    if let Some(kept) = d.dagger_kept {
        let returns: Vec<String> = d.dagger_selection.iter().map(|s| s.describe()).collect();
        println!(
            "DAgger: selection scores per round [{}] (round 0: before DAgger); kept round {kept} (+{} states of the MAGNets policy's episodes)",
            returns.join(", "),
            d.dagger_rows
        );
    }
    println!("fit plot: {}", plot.display());
    println!("MAGNets policy: {} ({} parameters)", path.display(), policy.num_params());
    Ok(())
}
