//! The `magnets` command line: parses, calls the library, prints. No logic here.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use magnets::envs::{self, serve::serve};
use std::io::{BufWriter, Write};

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
    /// Train, distil, evaluate, verify and export one env end to end.
    Pipeline {
        /// Env id or alias, e.g. cartpole or CartPole-v1.
        env: String,
        /// Random seed of the run.
        #[arg(long, default_value_t = 0)]
        seed: u64,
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
}

fn main() {
    if let Err(e) = run(Cli::parse()) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Envs => list_envs(),
        Command::Env {
            command: EnvCommand::Serve { env },
        } => {
            let mut e = envs::make(&env)?;
            let stdin = std::io::stdin().lock();
            let stdout = BufWriter::new(std::io::stdout().lock());
            serve(e.as_mut(), stdin, stdout).context("env serve: I/O error")
        }
        Command::Bench {
            command:
                BenchCommand::Envs {
                    env,
                    num_envs,
                    seconds,
                    json,
                },
        } => bench_envs(env, num_envs, seconds, json),
        Command::Pipeline { env, seed } => {
            let entry = envs::resolve_id(&env)?;
            eprintln!("pipeline {} (seed {seed}):", entry.id);
            eprintln!("  envs        built");
            for stage in [
                "train (PPO)",
                "distill (MAGNets)",
                "verify",
                "export",
                "render",
            ] {
                eprintln!("  {stage:<18} not built yet");
            }
            bail!(
                "the pipeline cannot run yet: its training and distillation stages are not built"
            );
        }
    }
}

fn list_envs() -> Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{:<26} {:<24} {:<14} {:>6} {:>9}  observation",
        "id", "alias", "action", "steps", "threshold"
    )?;
    for entry in envs::registered() {
        let e = entry.make();
        let s = e.spec();
        let threshold = s
            .reward_threshold
            .map_or("-".to_string(), |t| t.to_string());
        let steps = s
            .max_episode_steps
            .map_or("-".to_string(), |t| t.to_string());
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
        Some(e) => vec![envs::resolve_id(&e)?.id.to_string()],
        None => envs::registered()
            .iter()
            .map(|e| e.id.to_string())
            .collect(),
    };
    let bar = indicatif::ProgressBar::new(2 * ids.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}").expect("template"),
    );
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
        writeln!(
            out,
            "{:<26} {:>8} {:>8} {:>14}",
            "env", "num_envs", "threads", "steps/s"
        )?;
        for r in &results {
            writeln!(
                out,
                "{:<26} {:>8} {:>8} {:>14.3e}",
                r.env, r.num_envs, r.threads, r.steps_per_s
            )?;
        }
    }
    Ok(())
}
