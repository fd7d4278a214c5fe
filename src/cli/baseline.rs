//! `magnets baseline viper|pirl <ENV> --teacher POLICY`: an interpretable baseline fitted to a
//! teacher, written as a policy file with its summary.

use super::progress::Bars;
use anyhow::Result;
use magnets::baselines::Baseline;
use magnets::config::RunConfig;
use magnets::stages::baseline::{self, BaselineOptions};
use std::path::PathBuf;

/// Fit VIPER's decision tree or PIRL's program to a teacher policy.
#[derive(clap::Args)]
pub struct Args {
    /// viper (DAgger into CART trees, states weighted by the teacher's output spread) or pirl
    /// (programs of linear guards and action / affine leaves, tuned by CMA-ES).
    baseline: Baseline,
    /// Env id or alias, e.g. cartpole or CartPole-v1.
    env: String,
    /// The teacher: any policy file of the env (original, modified or MAGNets JSON, ONNX from
    /// PyTorch or Stable-Baselines3, NNet, network JSON).
    #[arg(long)]
    teacher: PathBuf,
    /// Seed of the DAgger episodes, the resampling and the search.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// VIPER: the tree's largest depth; PIRL: the largest program depth searched (default:
    /// [viper] max_depth / [pirl] max_depth of the env's config).
    #[arg(long)]
    depth: Option<usize>,
    /// Episodes of the reported return (from the report seeds, as the pipeline's).
    #[arg(long, default_value_t = 100)]
    episodes: usize,
    /// A TOML file whose keys override the env's defaults (assets/<env>.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output directory (default runs/<env>-s<seed>-<baseline>): policy.json and summary.json.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Fit, score, write, and print the summary.
pub fn run(args: Args) -> Result<()> {
    let entry = magnets::envs::resolve_id(&args.env)?;
    let cfg = RunConfig::load(&args.env, args.config.as_deref())?;
    let env = cfg.env_id(&args.env);
    let name = args.baseline.name();
    let dir = args.out.unwrap_or_else(|| PathBuf::from(format!("runs/{}-s{}-{name}", entry.alias, args.seed)));
    let bars = Bars::new();
    let opts = BaselineOptions {
        baseline: args.baseline,
        teacher: &args.teacher,
        env: &env,
        cfg: &cfg,
        seed: args.seed,
        depth: args.depth,
        episodes: args.episodes,
        out_dir: &dir,
    };
    let done = baseline::run(&opts, &bars)?;
    let s = &done.summary;
    println!("{:<6} {:>9} {:>14} {:>8} {:>8}", "round", "states", "selection ret", "nodes", "consts");
    for (k, r) in s.rounds.iter().enumerate() {
        let mark = if k == s.kept_round { " <- kept" } else { "" };
        println!("{k:<6} {:>9} {:>14.2} {:>8} {:>8}{mark}", r.states, r.selection_return, r.nodes, r.constants);
    }
    println!(
        "{name} on {}: return {:.2} ± {:.2} over {} episodes (teacher {:.2} ± {:.2}); depth {}, {} nodes, {} leaves, {} constants; fidelity {:.4}; {:.1} s",
        s.env,
        s.ret.mean,
        s.ret.std,
        s.ret.episodes,
        s.teacher_return.mean,
        s.teacher_return.std,
        s.size.depth,
        s.size.nodes,
        s.size.leaves,
        s.size.constants,
        s.fidelity,
        s.wall_s
    );
    println!("written: {}, {}", dir.join("policy.json").display(), dir.join("summary.json").display());
    Ok(())
}
