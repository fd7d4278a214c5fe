//! `magnets train <ENV>`: PPO into a training directory (the train stage), then a summary.

use super::progress::Bars;
use anyhow::Result;
use magnets::config::RunConfig;
use magnets::stages::train::{self, PeriodicEval, Start, TrainOptions};
use std::path::PathBuf;

/// Train a PPO policy (the original, or with --layer-m the modified one).
#[derive(clap::Args)]
pub struct Args {
    /// Env id or alias, e.g. cartpole or CartPole-v1.
    env: String,
    /// Random seed (weights, sampling, env resets).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Total env steps (default: the env's config).
    #[arg(long)]
    steps: Option<u64>,
    /// Insert a Layer-M of M ReLU units before the action head (the modified policy).
    #[arg(long)]
    layer_m: Option<usize>,
    /// The algorithm: ppo, or ppo-lag (PPO-Lagrangian, for tasks with a safety cost such as
    /// point-goal1; its settings are [ppo] cost_limit, lagrangian_lr, lagrangian_init).
    /// Default: the config's ppo.algo.
    #[arg(long, value_parser = ["ppo", "ppo-lag"])]
    algo: Option<String>,
    /// A TOML file whose keys override the env's defaults (assets/<env>.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output directory (default runs/train-<env>-s<seed>[-m<M>]).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Continue the run in the output directory from its checkpoint.json (Ctrl-C writes
    /// one; so does every 30 s of training). --steps may raise the budget.
    #[arg(long)]
    resume: bool,
    /// Evaluate the deterministic policy every N env steps (eval.csv; the time it takes is
    /// left out of the training wall time).
    #[arg(long, value_name = "N")]
    eval_every: Option<u64>,
    /// Episodes per periodic evaluation.
    #[arg(long, default_value_t = 100, requires = "eval_every")]
    eval_episodes: usize,
    /// Mean return that counts as solved (default: the env's reward threshold).
    #[arg(long, requires = "eval_every", allow_hyphen_values = true)]
    target: Option<f64>,
    /// Stop at the first periodic evaluation that reaches the target.
    #[arg(long, requires = "eval_every")]
    stop_when_solved: bool,
}

/// Train, then say what was trained and where it is.
pub fn run(args: Args) -> Result<()> {
    let entry = magnets::envs::resolve_id(&args.env)?;
    let mut cfg = RunConfig::load(&args.env, args.config.as_deref())?;
    if let Some(m) = args.layer_m {
        cfg.ppo.layer_m = m;
    }
    if let Some(a) = &args.algo {
        cfg.ppo.algo = if a == "ppo-lag" { magnets::ppo::Algo::PpoLag } else { magnets::ppo::Algo::Ppo };
    }
    cfg.ppo.validate().map_err(anyhow::Error::msg)?;
    let dir = args.out.clone().unwrap_or_else(|| train::default_dir(entry.alias, args.seed, cfg.ppo.layer_m));
    let periodic = args.eval_every.map(|every| PeriodicEval {
        every,
        episodes: args.eval_episodes,
        target: args.target,
        stop_when_solved: args.stop_when_solved,
    });
    let env = cfg.env_id(&args.env);
    let opts = TrainOptions {
        env: &env,
        cfg: &cfg,
        seed: args.seed,
        dir: &dir,
        start: if args.resume { Start::Resume } else { Start::Fresh },
        steps: args.steps,
        periodic,
    };
    let run = train::run(&opts, &Bars::new())?;
    let layer_m = run.policy.layer_m.unwrap_or(0);
    let last = match run.metrics.last() {
        Some(m) => format!("last mean return {:.2}", m.mean_return),
        // --resume of a run that had already finished: nothing was trained now
        None => "it had finished already, no update this time".into(),
    };
    eprintln!(
        "trained {} ({}) for {} steps in {:.1} s: {last}",
        run.policy.env,
        if layer_m > 0 { format!("modified, Layer-M {layer_m}") } else { "original".into() },
        run.steps,
        run.wall_s,
    );
    if let Some(m) = run.metrics.last().filter(|_| entry.make().is_ok_and(|e| e.has_costs())) {
        let lag = if cfg.ppo.algo == magnets::ppo::Algo::PpoLag {
            let target = match cfg.ppo.lagrangian_target {
                Some(t) => format!(", multiplier's target {t}"),
                None => String::new(),
            };
            let pid = if cfg.ppo.lagrangian == magnets::ppo::LagrangianUpdate::Pid { " (PID)" } else { "" };
            format!(" (limit {}{target}), Lagrange multiplier{pid} {:.4}", cfg.ppo.cost_limit, m.lagrange)
        } else {
            String::new()
        };
        eprintln!("  last mean episode cost {:.2}{lag}", m.mean_cost);
    }
    if let Some(asked) = args.steps.filter(|s| run.steps > *s) {
        eprintln!(
            "  (--steps {asked} rounded up to {}: training runs whole rollouts of ppo.n_envs x ppo.n_steps)",
            run.steps
        );
    }
    eprintln!("policy: {}", run.policy_path.display());
    if run.attempt > 0 {
        eprintln!(
            "  from attempt {} (ppo.restart_at restarted the run {} time(s); steps and metrics.csv are the kept attempt's, the seconds all attempts')",
            run.attempt, run.attempt
        );
    }
    if let Some(s) = run.selected {
        let cost = s.cost.map(|c| format!(", cost {c:.2}")).unwrap_or_default();
        let how = if s.second_look {
            "second look at the selection's finalists (finalists.csv)"
        } else {
            "selection evaluations"
        };
        eprintln!(
            "  the best of the {how}: step {} (mean {:.2}{cost} over {} episodes); the last policy is policy_last.json",
            s.steps, s.mean, s.episodes
        );
    }
    eprintln!("metrics: {}", dir.join("metrics.csv").display());
    if args.eval_every.is_some() {
        eprintln!("evaluations: {} ({} rows)", dir.join("eval.csv").display(), run.evals.len());
        match &run.solved {
            Some(s) => eprintln!(
                "solved: mean {:.2} over {} episodes at {} steps, {:.1} s of training",
                s.mean, run.eval_episodes, s.steps, s.wall_s
            ),
            None => eprintln!("not solved: no periodic evaluation reached the target"),
        }
    }
    Ok(())
}
