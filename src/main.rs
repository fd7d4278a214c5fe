//! The `magnets` command line: parses, calls the library, prints. No logic here.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use magnets::envs::{self, serve::serve};
use magnets::policy::{ActionOut, PolicyFile};
use std::io::{BufRead, BufWriter, Write};
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "magnets",
    version,
    about = "From a control task to a small, verified policy: Gymnasium-exact envs, PPO, MAGNets"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List every env with its spaces, time limit and reward threshold.
    Envs,
    /// Serve one Gymnasium env to a parent magnets process over stdin/stdout (internal: each
    /// bridged env runs in a worker of its own).
    #[cfg(feature = "gym")]
    #[command(hide = true)]
    GymWorker {
        /// The env request, JSON.
        request: String,
    },
    /// Drive one env from outside.
    Env {
        #[command(subcommand)]
        command: EnvCommand,
    },
    /// Quick throughput checks.
    Bench {
        #[command(subcommand)]
        command: BenchCommand,
    },
    /// Train a PPO policy (the original, or with --layer-m the modified one).
    Train {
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
    },
    /// Evaluate a policy file with deterministic actions.
    Eval {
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
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Print one JSON line instead of a sentence.
        #[arg(long)]
        json: bool,
    },
    /// Answer observations read as JSON lines on stdin with {"outputs": [...], "action": ...}.
    Predict {
        /// Policy JSON file.
        #[arg(long)]
        policy: PathBuf,
    },
    /// Output ranges of a policy over every hypercube of the env's grid (writes verify.json),
    /// or of any network over one box (--net FILE --box "lo:hi,..."; prints
    /// {"outputs": [{"min", "max", "argmin", "argmax", "exact"}]}).
    Verify {
        /// Env id or alias: verify --policy over the env's grid (assets/<env>.toml or --grid).
        /// Or `merge`: join the shard reports FILES... into --out.
        env: Option<String>,
        /// With `merge`: the shard reports to join.
        files: Vec<PathBuf>,
        /// Verify only slice K of N equal slices of the grid (0 <= K < N), e.g. one task of a
        /// Slurm array (--array=0-(N-1)); join the reports with `verify merge`.
        #[arg(long)]
        shard: Option<String>,
        /// Policy JSON file (grid mode).
        #[arg(long)]
        policy: Option<PathBuf>,
        /// A TOML file with [verify] keys (grid, max_boxes) overriding the env's defaults.
        #[arg(long)]
        grid: Option<PathBuf>,
        /// Output file of grid mode.
        #[arg(long, default_value = "verify.json")]
        out: PathBuf,
        /// Network file for one box: NNet (.nnet), ONNX (.onnx), a policy JSON, or a network JSON.
        #[arg(long)]
        net: Option<PathBuf>,
        /// The box, "lo:hi,lo:hi,..." (one pair per input).
        #[arg(long = "box", allow_hyphen_values = true)]
        bx: Option<String>,
        /// random (uniform samples, a lower estimate), bayesopt (Gaussian-process Bayesian
        /// optimization, a lower estimate) or exact (sound bounds, closed by branch and bound).
        #[arg(long, default_value = "exact")]
        method: String,
        /// Samples of the random method.
        #[arg(long, default_value_t = 10_000)]
        samples: usize,
        /// Evaluations per extreme of the bayesopt method (default: the env's
        /// verify.bayesopt.budget, 50 for one box).
        #[arg(long)]
        budget: Option<usize>,
        /// Kernel of the bayesopt method: matern52 or rbf.
        #[arg(long)]
        kernel: Option<String>,
        /// Exact method: input splitting only (no ReLU branch and bound by linear programs).
        #[arg(long)]
        no_relu_split: bool,
        /// Boxes the exact method may bound per extreme, and ten linear programs per box
        /// besides (default: 200000 for one box, the env's verify.max_boxes per cube on a grid).
        #[arg(long)]
        max_boxes: Option<usize>,
    },
    /// Train, distil, evaluate, verify and export one env end to end.
    Pipeline {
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
    },
    /// Write a policy as a program (Python, C, Rust) and for verification tools (ONNX, NNet,
    /// VNN-LIB): DIR/policy.py, policy.h + policy.c, policy.rs, policy.onnx, policy.nnet, vnnlib/.
    Export {
        /// Policy JSON file (from train, distill or pipeline), or a bare network (.nnet, .onnx
        /// or network JSON), exported as a discrete policy over inputs x0, x1, ...
        #[arg(long)]
        policy: PathBuf,
        /// Formats, comma-separated (default: all).
        #[arg(long, value_delimiter = ',', value_enum)]
        format: Vec<magnets::export::Format>,
        /// Output directory.
        #[arg(long, default_value = "export")]
        out: PathBuf,
        /// Round the programs' constants to D decimals for reading (the paper rounds to 2) and
        /// report the return of the rounded policy; ONNX, NNet and VNN-LIB stay exact.
        #[arg(long)]
        decimals: Option<u32>,
        /// A verify.json of this policy: the VNN-LIB properties use its grid and state its
        /// claims (needed for continuous actions).
        #[arg(long)]
        verify: Option<PathBuf>,
        /// A TOML file with [verify] keys (the grid of the VNN-LIB properties).
        #[arg(long)]
        grid: Option<PathBuf>,
        /// Episodes of the return comparison (with --decimals).
        #[arg(long, default_value_t = 100)]
        episodes: usize,
        /// Write the C program as weight tables and loops instead of straight-line code.
        #[arg(long)]
        c_tables: bool,
    },
    /// Build a policy's C program for an Arduino Uno (ATmega328P) with avr-gcc and time one
    /// decision on simavr: cycles, flash and RAM bytes (writes DIR/profile.json).
    Profile {
        /// Policy JSON file, or a bare network (.nnet, .onnx or network JSON) as for export.
        #[arg(long)]
        policy: PathBuf,
        /// Working and output directory.
        #[arg(long, default_value = "avr")]
        out: PathBuf,
        /// Round the constants to D decimals first.
        #[arg(long)]
        decimals: Option<u32>,
        /// Build the C program as weight tables in flash and loops (for networks too big to
        /// write out straight-line, such as the original 64 x 64 PPO policy).
        #[arg(long)]
        tables: bool,
    },
    /// Render episodes headless to PNG frames (DIR/frame_0000.png, ...) and DIR/episode.gif.
    Render {
        /// Env id or alias.
        env: String,
        /// Who acts: a policy JSON file, `random`, or `heuristic` (a simple hand-written controller).
        #[arg(long, default_value = "heuristic")]
        policy: String,
        /// Episodes, one after the other (frames are numbered across them).
        #[arg(long, default_value_t = 1)]
        episodes: usize,
        /// At most this many frames in all.
        #[arg(long, default_value_t = 1000)]
        frames: usize,
        /// Output directory.
        #[arg(long, default_value = "frames")]
        out: PathBuf,
        /// Also write DIR/episode.gif (at the env's Gymnasium frame rate).
        #[arg(long)]
        gif: bool,
        /// Episode e starts from reset(seed + e).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Frame width and height in pixels.
        #[arg(long, default_value_t = 600)]
        width: u32,
        #[arg(long, default_value_t = 400)]
        height: u32,
    },
    /// Distil a modified policy (trained with --layer-m) into MAGNets.
    Distill {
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
    },
}

#[derive(Subcommand)]
enum EnvCommand {
    /// Serve an env over JSON lines on stdin/stdout.
    ///
    /// Requests: {"reset": {"seed": 3}}, {"reset": {"state": [...]}}, {"step": 1} or
    /// {"step": [0.3]}, {"spec": null}. Each gets one JSON line back; a bad line gets
    /// {"error": "..."} and serving goes on. End of input ends the process with status 0.
    Serve {
        /// Env id or alias, e.g. cartpole or CartPole-v1.
        env: String,
    },
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Steps per second with random actions and autoreset: one env on one thread, then a
    /// VecEnv on all threads (set RAYON_NUM_THREADS to change their number).
    Envs {
        /// Env id or alias; all envs when left out.
        #[arg(long)]
        env: Option<String>,
        /// Number of envs in the VecEnv.
        #[arg(long, default_value_t = 1024)]
        num_envs: usize,
        /// Seconds per measurement.
        #[arg(long, default_value_t = 1.0)]
        seconds: f64,
        /// Print one JSON line per measurement instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// How often random sampling and BayesOpt find the true max (and min) of a network over a
    /// box on the same budget, against exact extremes (default: the big-M MILP cases of
    /// tests/fixtures/verify_milp.json).
    Search {
        /// Reference cases: {"cases": [{"net", "box", "outputs": [{"min", "max"}]}]}.
        #[arg(long, default_value = "tests/fixtures/verify_milp.json")]
        cases: PathBuf,
        /// Evaluations per extreme, one comparison per budget.
        #[arg(long, value_delimiter = ',', default_value = "25,50,100")]
        budget: Vec<usize>,
        /// BayesOpt kernel: matern52 or rbf.
        #[arg(long, default_value = "matern52")]
        kernel: String,
        /// A found value counts when within tol * max(1, |true|) of the true extreme.
        #[arg(long, default_value_t = 1e-3)]
        tol: f64,
        /// Print one JSON line per budget instead of a table.
        #[arg(long)]
        json: bool,
    },
}

fn main() {
    // Ctrl-C: training loops checkpoint and stop after their current update.
    let _ = ctrlc::set_handler(magnets::ppo::run::request_stop);
    if let Err(e) = run(Cli::parse()) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Envs => list_envs(),
        #[cfg(feature = "gym")]
        Command::GymWorker { request } => {
            let stdin = std::io::stdin().lock();
            let stdout = BufWriter::new(envs::gym::protocol_stdout().context("gym-worker")?);
            envs::gym::serve_worker(&request, stdin, stdout).context("gym-worker: I/O error")
        }
        Command::Env { command: EnvCommand::Serve { env } } => {
            let mut e = envs::make(&env)?;
            let stdin = std::io::stdin().lock();
            let stdout = BufWriter::new(std::io::stdout().lock());
            serve(e.as_mut(), stdin, stdout).context("env serve: I/O error")
        }
        Command::Bench { command: BenchCommand::Search { cases, budget, kernel, tol, json } } => {
            bench_search(&cases, &budget, &kernel, tol, json)
        }
        Command::Bench { command: BenchCommand::Envs { env, num_envs, seconds, json } } => {
            bench_envs(env, num_envs, seconds, json)
        }
        Command::Train {
            env,
            seed,
            steps,
            layer_m,
            config,
            out,
            resume,
            eval_every,
            eval_episodes,
            target,
            stop_when_solved,
        } => {
            let periodic = eval_every.map(|every| magnets::ppo::PeriodicEval {
                every,
                episodes: eval_episodes,
                target,
                stop_when_solved,
            });
            train(&env, seed, steps, layer_m, config, out, resume, periodic.as_ref())
        }
        Command::Eval { env, policy, episodes, seed, json } => eval(&env, &policy, episodes, seed, json),
        Command::Predict { policy } => predict(&policy),
        Command::Pipeline { env, seed, out, layer_m, magnet_size, config } => {
            pipeline(&env, seed, out, layer_m, magnet_size, config)
        }
        Command::Verify {
            env,
            files,
            shard,
            policy,
            grid,
            out,
            net,
            bx,
            method,
            samples,
            budget,
            kernel,
            no_relu_split,
            max_boxes,
        } => {
            let search = SearchArgs { samples, budget, kernel, relu_split: !no_relu_split };
            match (env, net) {
                (Some(m), None) if m == "merge" => verify_merge(&files, &out),
                (Some(env), None) => {
                    if !files.is_empty() {
                        bail!("verify <ENV> takes no further file arguments (did you mean `verify merge FILES...`?)");
                    }
                    let policy = policy.ok_or_else(|| anyhow::anyhow!("verify <ENV> needs --policy FILE"))?;
                    verify_grid(&env, &policy, grid, &out, &method, &search, max_boxes, shard.as_deref())
                }
                (None, Some(net)) => {
                    let bx = bx.ok_or_else(|| anyhow::anyhow!("verify --net needs --box \"lo:hi,...\""))?;
                    verify(&net, &bx, &method, &search, max_boxes.unwrap_or(200_000))
                }
                _ => bail!(
                    "verify takes either <ENV> --policy FILE (a grid) or --net FILE --box \"lo:hi,...\" (one box)"
                ),
            }
        }
        Command::Export { policy, format, out, decimals, verify, grid, episodes, c_tables } => {
            export(&policy, &format, &out, decimals, verify.as_deref(), grid.as_deref(), episodes, c_tables)
        }
        Command::Profile { policy, out, decimals, tables } => profile(&policy, &out, decimals, tables),
        Command::Render { env, policy, episodes, frames, out, gif, seed, width, height } => {
            render(&env, &policy, episodes, frames, &out, gif, seed, (width, height))
        }
        Command::Distill { env, policy, magnet_size, config, seed, out } => {
            distill(&env, &policy, magnet_size, config, seed, out)
        }
    }
}

fn list_envs() -> Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "{:<26} {:<24} {:<14} {:>6} {:>9}  observation", "id", "alias", "action", "steps", "threshold")?;
    for entry in envs::registered() {
        let e = match envs::make(entry.id) {
            Ok(e) => e,
            Err(err) if entry.is_bridged() => {
                writeln!(out, "{:<26} {:<24} bridged from Gymnasium: {err}", entry.id, entry.alias)?;
                continue;
            }
            Err(err) => return Err(err.into()),
        };
        let s = e.spec();
        let threshold = s.reward_threshold.map_or("-".to_string(), |t| t.to_string());
        let steps = s.max_episode_steps.map_or("-".to_string(), |t| t.to_string());
        writeln!(
            out,
            "{:<26} {:<24} {:<14} {:>6} {:>9}  {}",
            s.id,
            entry.alias,
            s.action_space.describe(),
            steps,
            threshold,
            envs::Space::Box(s.observation_space.clone()).describe()
        )?;
    }
    Ok(())
}

fn bench_envs(env: Option<String>, num_envs: usize, seconds: f64, json: bool) -> Result<()> {
    if num_envs == 0 {
        bail!("--num-envs must be at least 1");
    }
    if !(seconds > 0.0 && seconds.is_finite()) {
        bail!("--seconds must be a positive number, got {seconds}");
    }
    let ids: Vec<String> = match env {
        Some(e) => vec![envs::make(&e)?.spec().id.clone()],
        None => envs::registered().iter().filter(|e| !e.is_bridged()).map(|e| e.id.to_string()).collect(),
    };
    let bar = indicatif::ProgressBar::new(2 * ids.len() as u64);
    bar.set_style(indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}").expect("template"));
    let mut results = Vec::new();
    for id in &ids {
        bar.set_message(format!("{id}, 1 env"));
        results.push(magnets::bench::single_env(id, seconds)?);
        bar.inc(1);
        bar.set_message(format!("{id}, {num_envs} envs"));
        results.push(magnets::bench::vec_env(id, num_envs, seconds)?);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let mut out = std::io::stdout().lock();
    if json {
        for r in &results {
            writeln!(out, "{}", serde_json::to_string(r)?)?;
        }
    } else {
        writeln!(out, "{:<26} {:>8} {:>8} {:>14}", "env", "num_envs", "threads", "steps/s")?;
        for r in &results {
            writeln!(out, "{:<26} {:>8} {:>8} {:>14.3e}", r.env, r.num_envs, r.threads, r.steps_per_s)?;
        }
    }
    Ok(())
}

fn train(
    env: &str,
    seed: u64,
    steps: Option<u64>,
    layer_m: Option<usize>,
    config: Option<PathBuf>,
    out: Option<PathBuf>,
    resume: bool,
    periodic: Option<&magnets::ppo::PeriodicEval>,
) -> Result<()> {
    let entry = envs::resolve_id(env)?;
    let mut cfg = magnets::config::RunConfig::load(env, config.as_deref())?;
    if let Some(s) = steps {
        cfg.ppo.total_steps = s;
    }
    if let Some(m) = layer_m {
        cfg.ppo.layer_m = m;
    }
    cfg.ppo.validate().map_err(anyhow::Error::msg)?;
    let suffix = if cfg.ppo.layer_m > 0 { format!("-m{}", cfg.ppo.layer_m) } else { String::new() };
    let dir = out.unwrap_or_else(|| PathBuf::from(format!("runs/train-{}-s{seed}{suffix}", entry.alias)));
    if resume {
        let ckpt = dir.join(magnets::ppo::run::CHECKPOINT_FILE);
        if !ckpt.exists() {
            bail!("--resume: {} has no {}", dir.display(), magnets::ppo::run::CHECKPOINT_FILE);
        }
        // the run keeps its own settings; only --steps may raise the budget
        let c = magnets::ppo::checkpoint::Checkpoint::load(&ckpt)?;
        cfg.ppo = c.cfg;
        if let Some(s) = steps {
            cfg.ppo.total_steps = s;
        }
    }
    let run = magnets::ppo::train_to_dir(&cfg.env_id(env), &cfg, seed, &dir, true, resume, periodic)?;
    let last = run.metrics.last();
    eprintln!(
        "trained {} ({}) for {} steps in {:.1} s: last mean return {:.2}",
        entry.id,
        if cfg.ppo.layer_m > 0 { format!("modified, Layer-M {}", cfg.ppo.layer_m) } else { "original".into() },
        run.steps,
        run.wall_s,
        last.map_or(f64::NAN, |m| m.mean_return)
    );
    eprintln!("policy: {}", run.policy_path.display());
    if let Some((steps, mean)) = run.selected {
        eprintln!(
            "  the best of the selection evaluations: step {steps} (mean {mean:.2} over {} episodes); the last policy is policy_last.json",
            cfg.ppo.select_episodes
        );
    }
    eprintln!("metrics: {}", dir.join("metrics.csv").display());
    if periodic.is_some() {
        eprintln!("evaluations: {} ({} rows)", dir.join("eval.csv").display(), run.evals.len());
        match &run.solved {
            Some(s) => eprintln!(
                "solved: mean {:.2} over {} episodes at {} steps, {:.1} s of training",
                s.mean,
                periodic.map_or(0, |p| p.episodes),
                s.steps,
                s.wall_s
            ),
            None => eprintln!("not solved: no periodic evaluation reached the target"),
        }
    }
    Ok(())
}

/// A policy file checked against `env` (an id or alias, with options if any); returns the
/// env's full id.
fn load_policy_for(env: &str, path: &Path) -> Result<(PolicyFile, String)> {
    let spec = envs::make(env)?.spec().clone();
    let policy = PolicyFile::load(path)?;
    policy.check_env(&spec, &path.display().to_string())?;
    Ok((policy, spec.id))
}

fn eval(env: &str, policy: &Path, episodes: usize, seed: u64, json: bool) -> Result<()> {
    if episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    let r = if policy == Path::new("heuristic") {
        magnets::policy::evaluate_heuristic(env, episodes, seed)?
    } else if policy == Path::new("random") {
        magnets::policy::evaluate_random(env, episodes, seed)?
    } else {
        let (policy, id) = load_policy_for(env, policy)?;
        magnets::policy::evaluate(&policy, &id, episodes, seed)?
    };
    let id = envs::make(env)?.spec().id.clone();
    if json {
        println!(
            "{}",
            serde_json::json!({"env": id, "episodes": r.episodes, "mean": r.mean, "std": r.std, "mean_length": r.mean_length})
        );
    } else {
        println!("{id}: {:.2} ± {:.2} over {} episodes (mean length {:.1})", r.mean, r.std, r.episodes, r.mean_length);
    }
    Ok(())
}

fn predict(path: &Path) -> Result<()> {
    let policy = PolicyFile::load(path)?;
    let mut runner = policy.runner();
    let dim = policy.in_dim();
    let mut out = BufWriter::new(std::io::stdout().lock());
    for (n, line) in std::io::stdin().lock().lines().enumerate() {
        let line = line.context("reading stdin")?;
        if line.trim().is_empty() {
            continue;
        }
        let reply = match serde_json::from_str::<Vec<f32>>(&line) {
            Ok(obs) if obs.len() == dim && obs.iter().all(|v| v.is_finite()) => {
                let outputs = runner.outputs(&obs).to_vec();
                let action = match runner.act(&obs) {
                    ActionOut::Discrete(a) => serde_json::json!(a),
                    ActionOut::Continuous(a) => serde_json::json!(a),
                };
                serde_json::json!({"outputs": outputs, "action": action})
            }
            Ok(obs) => {
                serde_json::json!({"error": format!("line {}: expected {dim} finite numbers, got {}", n + 1, obs.len())})
            }
            Err(e) => {
                serde_json::json!({"error": format!("line {}: not a JSON array of numbers: {e}", n + 1)})
            }
        };
        writeln!(out, "{reply}")?;
        out.flush()?;
    }
    Ok(())
}

fn pipeline(
    env: &str,
    seed: u64,
    out: Option<PathBuf>,
    layer_m: Vec<usize>,
    magnet_size: Vec<usize>,
    config: Option<PathBuf>,
) -> Result<()> {
    let entry = envs::resolve_id(env)?;
    let mut cfg = magnets::config::RunConfig::load(env, config.as_deref())?;
    if let [m] = layer_m[..] {
        cfg.magnets.layer_m = m;
    }
    if let [k] = magnet_size[..] {
        cfg.magnets.magnet_size = k;
    }
    cfg.magnets.validate().map_err(anyhow::Error::msg)?;
    if layer_m.len() > 1 || magnet_size.len() > 1 {
        let ms = if layer_m.is_empty() { vec![cfg.magnets.layer_m] } else { layer_m };
        let ks = if magnet_size.is_empty() { vec![cfg.magnets.magnet_size] } else { magnet_size };
        if ms.contains(&0) || ks.contains(&0) {
            bail!("--layer-m and --magnet-size take sizes of at least 1");
        }
        let dir = out.unwrap_or_else(|| PathBuf::from(format!("runs/{}-s{seed}-sweep", entry.alias)));
        eprintln!("sweep {} (seed {seed}): Layer-M {ms:?} x MAGNets {ks:?} into {}", entry.id, dir.display());
        let s = magnets::pipeline::sweep(&cfg.env_id(env), &cfg, seed, &dir, &ms, &ks, |line| eprintln!("{line}"))?;
        println!("{}", magnets::pipeline::sweep_markdown(&s));
        eprintln!("sweep table: {} and sweep.json", dir.join("sweep.md").display());
        return Ok(());
    }
    let dir = out.unwrap_or_else(|| magnets::pipeline::default_dir(entry.alias, seed));
    eprintln!("pipeline {} (seed {seed}) into {}", entry.id, dir.display());
    let mut stage = 0;
    let s = magnets::pipeline::run(&cfg.env_id(env), &cfg, seed, &dir, |line| {
        stage += 1;
        eprintln!("[{stage}/8] {line}");
    })?;
    for skipped in &s.stages_not_built {
        eprintln!("skipped: {skipped} (not built yet)");
    }
    println!("{}", magnets::pipeline::summary_markdown(&s));
    eprintln!(
        "run directory: {} (summary.json, summary.md, original.json, modified.json, magnets.json, export/, frames/, episode.gif, *.png)",
        dir.display()
    );
    Ok(())
}

fn distill(
    env: &str,
    policy: &Path,
    magnet_size: Option<usize>,
    config: Option<PathBuf>,
    seed: u64,
    out: Option<PathBuf>,
) -> Result<()> {
    let (modified, id) = load_policy_for(env, policy)?;
    let entry = envs::resolve_id(env)?;
    let mut cfg = magnets::config::RunConfig::load(env, config.as_deref())?;
    if let Some(k) = magnet_size {
        cfg.magnets.magnet_size = k;
    }
    let m = &cfg.magnets;
    let dir = out.unwrap_or_else(|| PathBuf::from(format!("runs/distill-{}-s{seed}", entry.alias)));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let ds = magnets::magnets::collect(&modified, &id, m.episodes_deterministic, m.episodes_stochastic, seed)?;
    eprintln!("dataset: {} states; dead Layer-M neurons {:?}", ds.len(), ds.dead_neurons());
    let bar = indicatif::ProgressBar::new(m.epochs as u64);
    let d = magnets::magnets::distill(&modified, &ds, m, seed, |_, loss| {
        bar.inc(1);
        bar.set_message(format!("mse {loss:.3e}"));
    })?;
    bar.finish_and_clear();
    let policy = magnets::magnets::magnets_policy(&modified, &d);
    let path = dir.join("magnets.json");
    policy.save(&path)?;
    println!("{:<8} {:>12} {:>12} {:>8}", "neuron", "train MSE", "val MSE", "val R²");
    for f in &d.fits {
        println!("{:<8} {:>12.4e} {:>12.4e} {:>8.4}", f.neuron, f.train_mse, f.val_mse, f.val_r2);
    }
    println!("action agreement with the modified policy on held-out states: {:.4}", d.agreement);
    let fit = dir.join("distill_fit.png");
    magnets::render::heatmap::distill_fit(&fit, &id, &d.fits).with_context(|| format!("writing {}", fit.display()))?;
    println!("fit plot: {}", fit.display());
    println!("MAGNets policy: {} ({} parameters)", path.display(), policy.num_params());
    Ok(())
}

/// What a network file holds: a policy file, or a bare network with the input domain its
/// format declares (NNet's min/max; unbounded otherwise).
enum NetFile {
    Policy(PolicyFile),
    Net(magnets::nn::ReluNet, magnets::envs::BoxSpace),
}

fn has_ext(path: &Path, ext: &str) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

/// Read an NNet (.nnet), ONNX (.onnx, as `export` writes it), policy JSON or network JSON file.
fn read_net_file(path: &Path) -> Result<NetFile> {
    let unbounded = |n: usize| magnets::envs::BoxSpace::new(vec![f32::NEG_INFINITY; n], vec![f32::INFINITY; n]);
    if has_ext(path, "nnet") {
        let n = magnets::nn::nnet::read(path)?;
        return Ok(NetFile::Net(n.net, magnets::envs::BoxSpace::new(n.input_min, n.input_max)));
    }
    if has_ext(path, "onnx") {
        let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        let net = magnets::export::onnx::read(&bytes, &path.display().to_string())?;
        let n = net.in_dim();
        return Ok(NetFile::Net(net, unbounded(n)));
    }
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    if let Ok(p) = serde_json::from_str::<PolicyFile>(&text) {
        p.validate(&path.display().to_string())?;
        return Ok(NetFile::Policy(p));
    }
    let net = serde_json::from_str::<magnets::nn::ReluNet>(&text).with_context(|| {
        format!("{}: neither an NNet or ONNX file, a policy file nor a network JSON", path.display())
    })?;
    let n = net.in_dim();
    Ok(NetFile::Net(net, unbounded(n)))
}

/// A network from any file `read_net_file` reads (a policy's network, MAGNets flattened).
fn load_any_net(path: &Path) -> Result<magnets::nn::ReluNet> {
    Ok(match read_net_file(path)? {
        NetFile::Policy(p) => p.relu_net(),
        NetFile::Net(n, _) => n,
    })
}

fn bench_search(cases: &Path, budgets: &[usize], kernel: &str, tol: f64, json: bool) -> Result<()> {
    use magnets::verify::search_compare::{compare, ReferenceFile};
    let text = std::fs::read_to_string(cases).with_context(|| format!("reading {}", cases.display()))?;
    let file: ReferenceFile =
        serde_json::from_str(&text).with_context(|| format!("{}: not a reference-case file", cases.display()))?;
    if file.cases.is_empty() || budgets.is_empty() || budgets.contains(&0) {
        bail!("bench search needs at least one case and budgets of at least 1");
    }
    let opts = magnets::verify::bayesopt::BayesOptOptions {
        kernel: kernel.parse().map_err(|e: String| anyhow::anyhow!("--kernel: {e}"))?,
        ..Default::default()
    };
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_message(format!("{} cases, budgets {budgets:?}", file.cases.len()));
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    let rows = compare(&file.cases, budgets, &opts, tol);
    bar.finish_and_clear();
    if json {
        for r in &rows {
            println!("{}", serde_json::to_string(r)?);
        }
        return Ok(());
    }
    println!(
        "{} cases from {}; a hit is within {tol:e} x max(1, |true|) of the exact extreme",
        file.cases.len(),
        cases.display()
    );
    println!("| budget | extremes | random hits | BayesOpt hits | random mean gap | BayesOpt mean gap | random s | BayesOpt s |");
    println!("|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let pct = |h: usize| 100.0 * h as f64 / r.extremes as f64;
        println!(
            "| {} | {} | {} ({:.1} %) | {} ({:.1} %) | {:.2e} | {:.2e} | {:.2} | {:.2} |",
            r.budget,
            r.extremes,
            r.random_hits,
            pct(r.random_hits),
            r.bayesopt_hits,
            pct(r.bayesopt_hits),
            r.random_mean_gap,
            r.bayesopt_mean_gap,
            r.random_s,
            r.bayesopt_s
        );
    }
    Ok(())
}

/// The sampling methods' command-line settings.
struct SearchArgs {
    samples: usize,
    budget: Option<usize>,
    kernel: Option<String>,
    relu_split: bool,
}

fn parse_method(
    method: &str,
    search: &SearchArgs,
    bayesopt: magnets::verify::bayesopt::BayesOptOptions,
    max_boxes: usize,
) -> Result<magnets::verify::grid::Method> {
    Ok(match method {
        "random" => magnets::verify::grid::Method::Random { samples: search.samples },
        "bayesopt" => {
            let mut o = bayesopt;
            if let Some(b) = search.budget {
                o.budget = b;
                o.initial = o.initial.min(b);
            }
            if let Some(k) = &search.kernel {
                o.kernel = k.parse().map_err(|e: String| anyhow::anyhow!("--kernel: {e}"))?;
            }
            o.validate().map_err(anyhow::Error::msg)?;
            magnets::verify::grid::Method::BayesOpt(o)
        }
        "exact" => magnets::verify::grid::Method::Exact(magnets::verify::ExactOptions {
            max_boxes,
            relu_split: search.relu_split,
            ..Default::default()
        }),
        other => bail!("unknown --method '{other}': use random, bayesopt or exact"),
    })
}

#[allow(clippy::too_many_arguments)]
fn verify_grid(
    env: &str,
    policy: &Path,
    grid: Option<PathBuf>,
    out: &Path,
    method: &str,
    search: &SearchArgs,
    max_boxes: Option<usize>,
    shard: Option<&str>,
) -> Result<()> {
    let (policy, id) = load_policy_for(env, policy)?;
    let cfg = magnets::config::RunConfig::load(env, grid.as_deref())?;
    let method = parse_method(method, search, cfg.verify.bayesopt, max_boxes.unwrap_or(cfg.verify.max_boxes))?;
    let g = &cfg.verify.grid;
    let shard =
        shard.map(|s| magnets::verify::grid::Shard::parse(s, g.len())).transpose().map_err(anyhow::Error::msg)?;
    let todo = shard.map_or(g.len(), |s| s.end - s.start);
    let bar = indicatif::ProgressBar::new(todo as u64);
    let report = magnets::verify::grid::verify_policy_shard(&policy, g, shard, method, &|| bar.inc(1));
    bar.finish_and_clear();
    report.save(out).with_context(|| format!("writing {}", out.display()))?;
    if shard.is_none() {
        let png = out.with_extension("png");
        let names = envs::make(&id)?.spec().observation_names.clone();
        magnets::render::heatmap::verify_heatmap(&png, &report, &policy.action_space, &names)
            .with_context(|| format!("writing {}", png.display()))?;
        eprintln!("heatmap: {}", png.display());
    }
    let what = match shard {
        Some(s) => format!("shard {}/{} (cubes {}..{} of {})", s.k, s.n, s.start, s.end, g.len()),
        None => format!("{} hypercubes", g.len()),
    };
    println!(
        "{id}: {what} in {:.2} s, {} with every range exact; {}",
        report.seconds,
        report.exact_cubes,
        out.display()
    );
    let cubes = &report.cubes;
    if let magnets::envs::Space::Discrete(n) = policy.action_space {
        let mut hist = vec![0usize; n + 1];
        for c in cubes {
            hist[c.actions.len()] += 1;
        }
        println!("cubes by number of possible actions (the paper's overlap rule): {:?}", &hist[1..]);
        if cubes.iter().any(|c| !c.argmax_actions.is_empty()) {
            let mut exact = vec![0usize; n + 1];
            for c in cubes {
                exact[c.argmax_actions.len()] += 1;
            }
            let shown = cubes.iter().filter(|c| c.argmax_exact).count();
            println!(
                "cubes by number of actions that are the argmax somewhere (exact): {:?}; {shown} cubes fully shown by witnesses",
                &exact[1..]
            );
        }
    }
    Ok(())
}

fn verify(net: &Path, bx: &str, method: &str, search: &SearchArgs, max_boxes: usize) -> Result<()> {
    let net = load_any_net(net)?;
    let bx = magnets::verify::parse_box(bx).map_err(anyhow::Error::msg)?;
    if bx.len() != net.in_dim() {
        bail!("--box has {} dimensions, the network reads {} inputs", bx.len(), net.in_dim());
    }
    let method = parse_method(method, search, Default::default(), max_boxes)?;
    let ranges: Vec<magnets::verify::Range> = match method {
        magnets::verify::grid::Method::Random { samples } => magnets::verify::random_ranges(&net, &bx, samples, 0),
        magnets::verify::grid::Method::BayesOpt(o) => magnets::verify::bayesopt::bayesopt_ranges(&net, &bx, &o, 0),
        magnets::verify::grid::Method::Exact(opts) => {
            (0..net.out_dim()).map(|j| magnets::verify::exact_range(&net, &bx, j, &opts)).collect()
        }
    };
    println!("{}", serde_json::json!({ "outputs": ranges }));
    Ok(())
}

/// A policy file, or a bare network wrapped as a discrete policy over inputs x0, x1, ...
fn load_export_policy(path: &Path) -> Result<(PolicyFile, Vec<String>, magnets::envs::BoxSpace)> {
    let (net, space) = match read_net_file(path)? {
        NetFile::Policy(p) => {
            let spec = envs::make(&p.env)?.spec().clone();
            p.check_env(&spec, &path.display().to_string())?;
            return Ok((p, spec.observation_names, spec.observation_space));
        }
        NetFile::Net(net, space) => (net, space),
    };
    let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("network").to_string();
    let policy = PolicyFile {
        env: name,
        kind: magnets::policy::PolicyKind::Original,
        action_space: magnets::envs::Space::Discrete(net.out_dim()),
        layer_m: None,
        net: magnets::policy::PolicyNet::Relu(net),
        log_std: None,
        live_neurons: None,
    };
    let names = (0..policy.in_dim()).map(|i| format!("x{i}")).collect();
    Ok((policy, names, space))
}

fn export(
    path: &Path,
    formats: &[magnets::export::Format],
    out: &Path,
    decimals: Option<u32>,
    verify: Option<&Path>,
    grid: Option<&Path>,
    episodes: usize,
    c_tables: bool,
) -> Result<()> {
    use magnets::export::{export, ExportInput, Format};
    let formats = if formats.is_empty() { Format::ALL.to_vec() } else { formats.to_vec() };
    let (policy, names, observation_space) = load_export_policy(path)?;
    let is_env = envs::resolve_id(&policy.env).is_ok();
    let report = verify.map(magnets::verify::grid::GridReport::load).transpose().map_err(anyhow::Error::msg)?;
    let grid = match (&report, is_env, formats.contains(&Format::Vnnlib)) {
        (Some(r), _, _) => Some(r.grid.clone()),
        (None, true, true) => Some(magnets::config::RunConfig::load(&policy.env, grid)?.verify.grid),
        (None, false, true) => bail!("--format vnnlib of a bare network needs --verify verify.json (for its grid)"),
        _ => None,
    };
    let input =
        ExportInput { policy: &policy, names, observation_space, grid, report: report.as_ref(), decimals, c_tables };
    let done = export(&input, &formats, out)?;
    println!("{}", done.program.title);
    println!("{} multiplications per decision; written:", done.program.num_multiplies());
    for w in &done.files {
        println!("  {}", w.display());
    }
    if let Some(v) = &done.vnnlib {
        println!("VNN-LIB: {} properties, {} claimed unsat (expected.csv)", v.files, v.claimed_unsat);
    }
    if let (Some(d), true) = (decimals, is_env) {
        if episodes == 0 {
            bail!("--episodes must be at least 1");
        }
        let seed = magnets::pipeline::EVAL_SEED;
        let exact = magnets::policy::evaluate(&policy, &policy.env, episodes, seed)?;
        let rounded = magnets::export::program::round_policy(&policy, d);
        let r = magnets::policy::evaluate(&rounded, &policy.env, episodes, seed)?;
        println!(
            "return over {episodes} episodes (seeds {seed}..): exact {:.2} ± {:.2}, rounded to {d} decimals {:.2} ± {:.2}",
            exact.mean, exact.std, r.mean, r.std
        );
    }
    Ok(())
}

fn profile(path: &Path, out: &Path, decimals: Option<u32>, tables: bool) -> Result<()> {
    use magnets::export::avr::ProfileOutcome;
    let (policy, names, observation_space) = load_export_policy(path)?;
    let input = magnets::export::ExportInput {
        policy: &policy,
        names,
        observation_space,
        grid: None,
        report: None,
        decimals,
        c_tables: tables,
    };
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_message("avr-gcc, then simavr");
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    let outcome = magnets::export::profile_avr(&input, out, 0)?;
    bar.finish_and_clear();
    match &outcome {
        ProfileOutcome::Skipped(line) => println!("{line}"),
        ProfileOutcome::Profiled(p) => {
            println!("{}", magnets::export::avr::describe(p));
            println!("profile: {}", out.join("profile.json").display());
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn render(
    env: &str,
    who: &str,
    episodes: usize,
    frames: usize,
    out: &Path,
    gif: bool,
    seed: u64,
    (width, height): (u32, u32),
) -> Result<()> {
    use magnets::policy::Actor;
    use magnets::render::episode::{render_episode, Recorder};
    if episodes == 0 || frames == 0 {
        bail!("--episodes and --frames must be at least 1");
    }
    let mut e = envs::make(env)?;
    let id = e.spec().id.clone();
    let policy = match who {
        "random" | "heuristic" => None,
        path => Some(load_policy_for(env, Path::new(path))?.0),
    };
    let actor = match (who, &policy) {
        (_, Some(p)) => Actor::Policy(p),
        ("random", None) => Actor::Random,
        _ => Actor::Heuristic,
    };
    let mut renderer = magnets::render::gpu::Renderer::new(width, height)?;
    let gif_path = out.join("episode.gif");
    let mut rec = Recorder::new(out, width, height, e.render_fps(), gif.then_some(gif_path.as_path()))?;
    let bar = indicatif::ProgressBar::new(frames as u64);
    bar.set_style(indicatif::ProgressStyle::with_template("render {bar:30} {pos}/{len} frames").expect("template"));
    let mut lines = Vec::new();
    let mut render_s = 0.0;
    for ep in 0..episodes {
        if rec.files.len() >= frames {
            break;
        }
        let r = render_episode(&mut renderer, e.as_mut(), actor, seed + ep as u64, frames, &mut rec, |n| {
            bar.set_position(n as u64)
        })?;
        render_s += r.render_s;
        lines.push(format!("episode {ep}: {} steps, return {:.2}, {} frames", r.steps, r.episode_return, r.frames));
    }
    bar.finish_and_clear();
    let n = rec.files.len();
    let gif_path = rec.finish()?;
    println!(
        "{id} on {}: {n} frames of {width}x{height}, {:.1} ms per frame to render and read back",
        renderer.adapter,
        1e3 * render_s / n as f64
    );
    for l in lines {
        println!("{l}");
    }
    println!("frames: {}/frame_0000.png .. frame_{:04}.png", out.display(), n - 1);
    if let Some(g) = gif_path {
        println!("gif: {}", g.display());
    }
    Ok(())
}

fn verify_merge(files: &[PathBuf], out: &Path) -> Result<()> {
    if files.is_empty() {
        bail!("verify merge needs the shard reports: magnets verify merge verify-0.json verify-1.json ... --out verify.json");
    }
    let parts = files
        .iter()
        .map(|f| magnets::verify::grid::GridReport::load(f))
        .collect::<Result<Vec<_>, String>>()
        .map_err(anyhow::Error::msg)?;
    let report = magnets::verify::grid::merge(parts).map_err(anyhow::Error::msg)?;
    report.save(out).with_context(|| format!("writing {}", out.display()))?;
    if let Ok(e) = envs::make(&report.env) {
        let png = out.with_extension("png");
        let space = e.spec().action_space.clone();
        magnets::render::heatmap::verify_heatmap(&png, &report, &space, &e.spec().observation_names)
            .with_context(|| format!("writing {}", png.display()))?;
        eprintln!("heatmap: {}", png.display());
    }
    println!(
        "{}: {} reports merged into {} hypercubes ({:.2} s of verification in all, {} with every range exact); {}",
        report.env,
        files.len(),
        report.cubes.len(),
        report.seconds,
        report.exact_cubes,
        out.display()
    );
    Ok(())
}
