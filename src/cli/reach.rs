//! `magnets reach <ENV> --policy FILE --init "lo:hi,..." [--steps K] [--safe ...] [--goal ...]
//! [--split N] [--invariant] [--out DIR]`: closed-loop reachability (the reach stage), every
//! default from the env's `[reach]` section of `assets/<env>.toml`.

use super::progress::Bars;
use anyhow::{anyhow, Result};
use magnets::config::RunConfig;
use magnets::stages::reach::{self, ReachOptions};
use std::path::PathBuf;

/// Sound over-approximations of the states env ∘ policy reaches from every state of an
/// initial box, step by step; answers `proved`, `falsified` (with a trajectory that breaks the
/// property) or `unknown` (with the step where the over-approximation failed). Writes
/// DIR/reach.json and DIR/reach.png. Envs: CartPole, MountainCar, MountainCarContinuous, Pendulum.
#[derive(clap::Args)]
pub struct Args {
    /// Env id or alias.
    env: String,
    /// Policy file (original, modified or MAGNets JSON, or an ONNX policy).
    #[arg(long)]
    policy: PathBuf,
    /// The initial box over the env's state, "lo:hi,..." (default: the env's reset box).
    #[arg(long, allow_hyphen_values = true)]
    init: Option<String>,
    /// Steps of the horizon (default: the env's time limit).
    #[arg(long)]
    steps: Option<usize>,
    /// The safe set, "lo:hi,..." (inf allowed): every reachable state must lie in it.
    #[arg(long, allow_hyphen_values = true)]
    safe: Option<String>,
    /// The first step the safe set applies to (default 0: every step, the initial box included;
    /// ARCH-COMP's single pendulum asks for steps 10 to 20).
    #[arg(long)]
    safe_from: Option<usize>,
    /// The goal, "lo:hi,..." (inf allowed): every branch must end inside it within the horizon.
    #[arg(long, allow_hyphen_values = true)]
    goal: Option<String>,
    /// Use only the flags' property: drop the env's default --safe / --goal.
    #[arg(long)]
    no_default_property: bool,
    /// Pieces per dimension the initial box starts cut into.
    #[arg(long)]
    split: Option<usize>,
    /// Search an invariant for all time (a union of grid cells that one step maps into itself)
    /// before computing the tube.
    #[arg(long)]
    invariant: bool,
    /// Cells per dimension of the invariant's grid.
    #[arg(long)]
    invariant_cells: Option<usize>,
    /// Cells of one box per state dimension, "a,b,...".
    #[arg(long)]
    resolution: Option<String>,
    /// Bisections of a box where the policy's action is ambiguous.
    #[arg(long)]
    refine_depth: Option<usize>,
    /// Seconds the best-first refinement of the initial box may take.
    #[arg(long)]
    budget: Option<f64>,
    /// Initial states simulated (counterexample search; the first 100 are drawn).
    #[arg(long)]
    simulations: Option<usize>,
    /// Seed of the simulated initial states.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A TOML file overriding the env's defaults (its [reach] table).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Directory of reach.json and reach.png.
    #[arg(long, default_value = "runs/reach")]
    out: PathBuf,
}

/// Run the reach stage and print its summary.
pub fn run(args: Args) -> Result<()> {
    let cfg = RunConfig::load(&args.env, args.config.as_deref())?;
    let mut r = cfg.reach.clone().ok_or_else(|| {
        anyhow!(
            "{} has no dynamics over boxes: reach runs on {}",
            args.env,
            magnets::reach::dynamics::envs_with_box_dynamics()
        )
    })?;
    if args.no_default_property {
        (r.safe, r.safe_from, r.goal) = (None, 0, None);
    }
    if let Some(v) = args.init {
        r.init = v;
    }
    if let Some(v) = args.safe {
        r.safe = Some(v);
    }
    if let Some(v) = args.safe_from {
        r.safe_from = v;
    }
    if let Some(v) = args.goal {
        r.goal = Some(v);
    }
    if let Some(v) = args.steps {
        r.steps = v;
    }
    if let Some(v) = args.split {
        r.split = v;
    }
    if let Some(v) = args.invariant_cells {
        r.invariant_cells = v;
    }
    if let Some(v) = args.refine_depth {
        r.refine_depth = v;
    }
    if let Some(v) = args.budget {
        r.budget_s = v;
    }
    if let Some(v) = args.simulations {
        r.simulations = v;
    }
    if let Some(text) = args.resolution {
        r.resolution = text
            .split(',')
            .map(|s| s.trim().parse::<f64>().map_err(|_| anyhow!("--resolution: '{s}' is not a number")))
            .collect::<Result<_>>()?;
    }
    r.invariant |= args.invariant;
    let env = cfg.env_id(&args.env);
    let opts = ReachOptions { env: &env, policy: &args.policy, cfg: &r, seed: args.seed, out_dir: &args.out };
    let done = reach::run(&opts, &Bars::new())?;
    println!("{}", done.report.summary());
    println!("wrote {}", done.json.display());
    println!("wrote {}", done.png.display());
    Ok(())
}
