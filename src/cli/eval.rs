//! `magnets eval <ENV> --policy FILE|heuristic|random`: the deterministic return over many
//! episodes (the evaluate stage).

use super::progress::Bars;
use anyhow::Result;
use magnets::policy::{Actor, PolicyFile};
use magnets::stages::evaluate::{self, EvaluateOptions};
use std::path::PathBuf;

/// Evaluate a policy file with deterministic actions.
#[derive(clap::Args)]
pub struct Args {
    /// Env id or alias.
    env: String,
    /// Policy JSON file (from train, distill or pipeline), `heuristic` (the env's
    /// hand-written controller; for LunarLander, Gymnasium's) or `random` (uniform-random
    /// actions, a stream per episode).
    #[arg(long)]
    policy: PathBuf,
    /// Number of episodes.
    #[arg(long, default_value_t = 100)]
    episodes: usize,
    /// Episode e starts from reset(seed + e).
    #[arg(long, default_value_t = magnets::seeds::EVAL_DEFAULT_SEED)]
    seed: u64,
    /// Print one JSON line instead of a sentence.
    #[arg(long)]
    json: bool,
}

/// Evaluate and print the mean return.
pub fn run(args: Args) -> Result<()> {
    let file;
    let actor = match args.policy.to_str() {
        Some("heuristic") => Actor::Heuristic,
        Some("random") => Actor::Random,
        _ => {
            file = PolicyFile::load_for(&args.policy, &args.env)?.0;
            Actor::Policy(&file)
        }
    };
    let opts = EvaluateOptions { actor, env: &args.env, episodes: args.episodes, seed: args.seed };
    let r = evaluate::run(&opts, &Bars::new())?;
    let id = magnets::envs::make(&args.env)?.spec().id.clone();
    if args.json {
        let mut j = serde_json::json!({"env": id, "episodes": r.episodes, "mean": r.mean, "std": r.std, "mean_length": r.mean_length});
        if let (Some(m), Some(s)) = (r.cost_mean, r.cost_std) {
            j["cost_mean"] = m.into();
            j["cost_std"] = s.into();
        }
        println!("{j}");
    } else {
        println!("{id}: {} over {} episodes (mean length {:.1})", r.describe(), r.episodes, r.mean_length);
    }
    Ok(())
}
