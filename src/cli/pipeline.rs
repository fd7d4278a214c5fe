//! `magnets pipeline <ENV>`: the whole method end to end, or a sweep of Layer-M and MAGNet sizes.

use super::progress::Bars;
use anyhow::{bail, Result};
use magnets::config::RunConfig;
use magnets::pipeline::{self, PipelineOptions, TeacherOptions};
use std::path::PathBuf;

/// Train, distil, evaluate, verify and export one env end to end.
#[derive(clap::Args)]
pub struct Args {
    /// Env id or alias, e.g. cartpole or CartPole-v1.
    env: String,
    /// Random seed of the run.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Run directory (default runs/<env>-s<seed>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Layer-M size of the modified policy (default: the env's config); a list such as
    /// 1,2,4 runs a sweep.
    #[arg(long, value_delimiter = ',')]
    layer_m: Vec<usize>,
    /// MAGNet size k (k x k hidden units; default: the env's config); a list such as 2,4,8
    /// runs a sweep.
    #[arg(long, value_delimiter = ',')]
    magnet_size: Vec<usize>,
    /// A TOML file whose keys override the env's defaults (assets/<env>.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// A policy trained elsewhere (ONNX from PyTorch or Stable-Baselines3, NNet, network or
    /// policy JSON) instead of training the original policy: the modified policy imitates it
    /// (DAgger, [imitation]), MAGNets are distilled from that, and the teacher is evaluated,
    /// verified and exported where the original policy would be.
    #[arg(long)]
    teacher: Option<PathBuf>,
    /// With --teacher: PPO steps on the imitating modified policy before distillation.
    #[arg(long, default_value_t = 0, requires = "teacher")]
    finetune_steps: u64,
}

/// Run the pipeline (or the sweep) and print its summary table.
pub fn run(args: Args) -> Result<()> {
    let entry = magnets::envs::resolve_id(&args.env)?;
    let mut cfg = RunConfig::load(&args.env, args.config.as_deref())?;
    if let [m] = args.layer_m[..] {
        cfg.magnets.layer_m = m;
    }
    if let [k] = args.magnet_size[..] {
        cfg.magnets.magnet_size = k;
    }
    cfg.magnets.validate().map_err(anyhow::Error::msg)?;
    let env = cfg.env_id(&args.env);
    let bars = Bars::new();
    let teacher = args.teacher.as_deref().map(|path| TeacherOptions { path, finetune_steps: args.finetune_steps });
    if args.layer_m.len() > 1 || args.magnet_size.len() > 1 {
        if teacher.is_some() {
            bail!("--teacher runs one Layer-M and MAGNet size at a time; give single values of --layer-m and --magnet-size");
        }
        let ms = if args.layer_m.is_empty() { vec![cfg.magnets.layer_m] } else { args.layer_m.clone() };
        let ks = if args.magnet_size.is_empty() { vec![cfg.magnets.magnet_size] } else { args.magnet_size.clone() };
        if ms.contains(&0) || ks.contains(&0) {
            bail!("--layer-m and --magnet-size take sizes of at least 1");
        }
        let dir = args.out.unwrap_or_else(|| PathBuf::from(format!("runs/{}-s{}-sweep", entry.alias, args.seed)));
        eprintln!("sweep {} (seed {}): Layer-M {ms:?} x MAGNets {ks:?} into {}", entry.id, args.seed, dir.display());
        let opts = PipelineOptions { env: &env, cfg: &cfg, seed: args.seed, dir: &dir, teacher: None };
        let s = pipeline::sweep(&opts, &ms, &ks, &bars)?;
        println!("{}", pipeline::sweep_markdown(&s));
        eprintln!("sweep table: {} and sweep.json", dir.join("sweep.md").display());
        return Ok(());
    }
    let dir = args.out.unwrap_or_else(|| pipeline::default_dir(entry.alias, args.seed));
    eprintln!("pipeline {} (seed {}) into {}", entry.id, args.seed, dir.display());
    let opts = PipelineOptions { env: &env, cfg: &cfg, seed: args.seed, dir: &dir, teacher };
    let s = pipeline::run(&opts, &bars)?;
    println!("{}", pipeline::summary_markdown(&s));
    eprintln!(
        "run directory: {} (summary.json, summary.md, original.json, modified.json, magnets.json, export/, frames/, episode.gif, *.png)",
        dir.display()
    );
    Ok(())
}
