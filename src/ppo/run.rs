//! Training into a directory: progress bar, metrics CSV, resolved config, final policy.

use super::checkpoint::{Checkpoint, SelectedPolicy};
use super::config::SELECTION_SEED;
use super::{PpoError, Trainer, UpdateMetrics};
use crate::atomic_file::write_atomic;
use crate::config::RunConfig;
use crate::policy::PolicyFile;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// What a finished training run left behind.
pub struct TrainedRun {
    pub policy: PolicyFile,
    pub policy_path: PathBuf,
    pub metrics: Vec<UpdateMetrics>,
    pub steps: u64,
    /// Training wall seconds (periodic evaluations not counted).
    pub wall_s: f64,
    /// Periodic evaluations, in order.
    pub evals: Vec<PeriodicEvalRow>,
    /// The first periodic evaluation at or above the target, if one was.
    pub solved: Option<PeriodicEvalRow>,
    /// With `select_every`: the step and selection mean of the policy saved (`None` when the
    /// last policy was saved).
    pub selected: Option<(u64, f64)>,
}

/// Evaluate the deterministic policy every `every` steps during training (`--eval-every`).
#[derive(Clone, Debug)]
pub struct PeriodicEval {
    pub every: u64,
    pub episodes: usize,
    /// The mean return that counts as solved (the env's threshold by default).
    pub target: Option<f64>,
    /// End training at the first evaluation that reaches `target`.
    pub stop_when_solved: bool,
}

/// One row of `eval.csv`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PeriodicEvalRow {
    pub steps: u64,
    /// Training wall seconds at this point, evaluation time excluded.
    pub wall_s: f64,
    pub mean: f64,
    pub std: f64,
    pub mean_length: f64,
}

/// Column names of `eval.csv`.
pub const EVAL_HEADER: &str = "steps,wall_s,mean,std,mean_length";

/// Seed of the first periodic evaluation episode (episode e resets with this + e), the same as
/// `magnets eval`'s default, so a periodic row and `eval --policy` agree.
pub const PERIODIC_EVAL_SEED: u64 = 0;

/// Column names of `metrics.csv`, one row per update.
pub const METRICS_HEADER: &str =
    "update,steps,wall_s,mean_return,mean_length,episodes,pi_loss,v_loss,approx_kl,entropy,clip_frac,pi_lr,pi_steps";

fn csv_row(m: &UpdateMetrics) -> String {
    format!(
        "{},{},{:.3},{},{},{},{},{},{},{},{},{},{}",
        m.update,
        m.steps,
        m.wall_s,
        m.mean_return,
        m.mean_length,
        m.episodes,
        m.pi_loss,
        m.v_loss,
        m.approx_kl,
        m.entropy,
        m.clip_frac,
        m.pi_lr,
        m.pi_steps
    )
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> PpoError + '_ {
    move |e| PpoError::Io { path: path.display().to_string(), cause: e }
}

static STOP: AtomicBool = AtomicBool::new(false);

/// Ask running training loops to checkpoint and stop after their current update (Ctrl-C).
pub fn request_stop() {
    STOP.store(true, Ordering::SeqCst);
}

/// Seconds between periodic checkpoints.
const CHECKPOINT_EVERY_S: f64 = 30.0;

/// Name of the checkpoint file in a training directory.
pub const CHECKPOINT_FILE: &str = "checkpoint.json";

/// Keep the header and the rows of updates `<= updates` of an existing metrics file.
fn truncate_metrics(path: &Path, updates: usize) -> Result<(), PpoError> {
    let text = std::fs::read_to_string(path).map_err(io_err(path))?;
    let mut kept = String::new();
    for (i, line) in text.lines().enumerate() {
        let keep = i == 0 || line.split(',').next().and_then(|u| u.parse::<usize>().ok()).is_some_and(|u| u <= updates);
        if keep {
            kept.push_str(line);
            kept.push('\n');
        }
    }
    write_atomic(path, kept.as_bytes()).map_err(io_err(path))
}

/// (steps, mean_return) of every row of a metrics file (all sessions of a resumed run).
pub fn read_return_curve(path: &Path) -> Result<Vec<(f64, f64)>, PpoError> {
    let text = std::fs::read_to_string(path).map_err(io_err(path))?;
    Ok(text
        .lines()
        .skip(1)
        .filter_map(|l| {
            let mut f = l.split(',');
            let steps = f.nth(1)?.parse().ok()?;
            let ret = f.nth(1)?.parse().ok()?;
            Some((steps, ret))
        })
        .collect())
}

/// Evaluate `policy` deterministically, leaving the time it takes out of the trainer's clock.
fn evaluate_off_the_clock(
    trainer: &mut Trainer,
    policy: &PolicyFile,
    episodes: usize,
    seed: u64,
) -> Result<crate::policy::EvalResult, PpoError> {
    let clock = std::time::Instant::now();
    let r = crate::policy::evaluate(policy, &trainer.spec().id, episodes, seed)?;
    trainer.exclude_from_clock(clock.elapsed().as_secs_f64());
    Ok(r)
}

/// Train `env` with `cfg` and `seed`; write `config.toml`, `metrics.csv`, `checkpoint.json`
/// (every 30 s, on Ctrl-C and at the end) and `policy.json` into `dir`. With `resume`, continue
/// from `dir/checkpoint.json` (then `cfg` only contributes `total_steps`).
pub fn train_to_dir(
    env: &str,
    cfg: &RunConfig,
    seed: u64,
    dir: &Path,
    show_progress: bool,
    resume: bool,
    periodic: Option<&PeriodicEval>,
) -> Result<TrainedRun, PpoError> {
    let mut target = None;
    if let Some(p) = periodic {
        if p.every == 0 || p.episodes == 0 {
            return Err(PpoError::Config("--eval-every and --eval-episodes must be at least 1".into()));
        }
        // checked before anything is written
        let spec = crate::envs::make(env)?.spec().clone();
        target = p.target.or(spec.reward_threshold);
        if p.stop_when_solved && target.is_none() {
            return Err(PpoError::Config(format!(
                "{} has no reward threshold: give the target return (--target)",
                spec.id
            )));
        }
    }
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let ckpt_path = dir.join(CHECKPOINT_FILE);
    let csv_path = dir.join("metrics.csv");
    let mut selected: Option<SelectedPolicy> = None;
    let mut trainer = if resume {
        let mut c = Checkpoint::load(&ckpt_path)?;
        selected = c.selected.take();
        if crate::envs::make(env)?.spec().id != c.env {
            return Err(PpoError::Config(format!("{} is a checkpoint of {}, not {env}", ckpt_path.display(), c.env)));
        }
        truncate_metrics(&csv_path, c.updates)?;
        Trainer::resume(c, Some(cfg.ppo.total_steps))?
    } else {
        let config_path = dir.join("config.toml");
        write_atomic(&config_path, cfg.to_toml().as_bytes()).map_err(io_err(&config_path))?;
        std::fs::write(&csv_path, format!("{METRICS_HEADER}\n")).map_err(io_err(&csv_path))?;
        Trainer::new(env, &cfg.ppo, seed)?
    };
    let total = cfg.ppo.total_steps;
    let mut csv =
        std::io::BufWriter::new(std::fs::OpenOptions::new().append(true).open(&csv_path).map_err(io_err(&csv_path))?);
    let bar = if show_progress { indicatif::ProgressBar::new(total) } else { indicatif::ProgressBar::hidden() };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix} {bar:30} {pos}/{len} steps  {msg}  [{elapsed_precise}]")
            .expect("template"),
    );
    bar.set_prefix(trainer.spec().id.clone());
    bar.set_position(trainer.steps().min(total));
    let mut metrics = Vec::new();
    let mut last_ckpt = trainer.wall_s();
    let eval_path = dir.join("eval.csv");
    let mut evals = Vec::new();
    let mut solved = None;
    let mut next_eval = u64::MAX;
    let select_every = trainer.cfg().select_every;
    let mut next_select = if select_every > 0 { (trainer.steps() / select_every + 1) * select_every } else { u64::MAX };
    if let Some(p) = periodic {
        if resume && eval_path.exists() {
            // rows an interrupted session wrote after its checkpoint go; training redoes them
            let text = std::fs::read_to_string(&eval_path).map_err(io_err(&eval_path))?;
            let mut kept = format!("{EVAL_HEADER}\n");
            for line in text.lines().skip(1) {
                if line.split(',').next().and_then(|v| v.parse::<u64>().ok()).is_some_and(|s| s <= trainer.steps()) {
                    kept.push_str(line);
                    kept.push('\n');
                }
            }
            write_atomic(&eval_path, kept.as_bytes()).map_err(io_err(&eval_path))?;
        } else {
            std::fs::write(&eval_path, format!("{EVAL_HEADER}\n")).map_err(io_err(&eval_path))?;
        }
        next_eval = (trainer.steps() / p.every + 1) * p.every;
    }
    while !trainer.done() {
        let m = trainer.update()?;
        writeln!(csv, "{}", csv_row(&m)).map_err(io_err(&csv_path))?;
        bar.set_position(m.steps.min(total));
        bar.set_message(format!("return {:.1} (len {:.0}, {} episodes)", m.mean_return, m.mean_length, m.episodes));
        metrics.push(m);
        if let (Some(p), true) = (periodic, trainer.steps() >= next_eval) {
            next_eval = (trainer.steps() / p.every + 1) * p.every;
            let policy = trainer.policy();
            let r = evaluate_off_the_clock(&mut trainer, &policy, p.episodes, PERIODIC_EVAL_SEED)?;
            let row = PeriodicEvalRow {
                steps: trainer.steps(),
                wall_s: trainer.wall_s(),
                mean: r.mean,
                std: r.std,
                mean_length: r.mean_length,
            };
            let line = format!("{},{:.3},{},{},{}\n", row.steps, row.wall_s, row.mean, row.std, row.mean_length);
            let mut f = std::fs::OpenOptions::new().append(true).open(&eval_path).map_err(io_err(&eval_path))?;
            f.write_all(line.as_bytes()).map_err(io_err(&eval_path))?;
            bar.println(format!(
                "eval at {} steps ({:.1} s): {:.2} ± {:.2} over {} episodes",
                row.steps, row.wall_s, row.mean, row.std, p.episodes
            ));
            let reached = target.is_some_and(|t| row.mean >= t);
            evals.push(row.clone());
            if reached && solved.is_none() {
                solved = Some(row);
                if p.stop_when_solved {
                    break;
                }
            }
        }
        if trainer.steps() >= next_select {
            next_select = (trainer.steps() / select_every + 1) * select_every;
            let policy = trainer.policy();
            let episodes = trainer.cfg().select_episodes;
            let r = evaluate_off_the_clock(&mut trainer, &policy, episodes, SELECTION_SEED)?;
            if selected.as_ref().is_none_or(|s| r.mean > s.mean) {
                selected = Some(SelectedPolicy { steps: trainer.steps(), mean: r.mean, policy });
            }
        }
        let stop = STOP.load(Ordering::SeqCst);
        if stop || trainer.wall_s() - last_ckpt >= CHECKPOINT_EVERY_S {
            csv.flush().map_err(io_err(&csv_path))?;
            Checkpoint { selected: selected.clone(), ..trainer.checkpoint() }.save(&ckpt_path)?;
            last_ckpt = trainer.wall_s();
        }
        if stop {
            bar.abandon();
            return Err(PpoError::Interrupted { steps: trainer.steps(), path: ckpt_path.display().to_string() });
        }
    }
    bar.finish_and_clear();
    csv.flush().map_err(io_err(&csv_path))?;
    Checkpoint { selected: selected.clone(), ..trainer.checkpoint() }.save(&ckpt_path)?;
    let curve = dir.join("reward_curve.png");
    let points = read_return_curve(&csv_path)?;
    crate::render::plots::reward_curve(&curve, &trainer.spec().id, &[("PPO", points)]).map_err(io_err(&curve))?;
    let last = trainer.policy();
    let policy_path = dir.join("policy.json");
    let (policy, chosen) = match selected {
        Some(s) => {
            let last_path = dir.join("policy_last.json");
            last.save(&last_path).map_err(|e| PpoError::Policy(e.to_string()))?;
            (s.policy, Some((s.steps, s.mean)))
        }
        None => (last, None),
    };
    policy.save(&policy_path).map_err(|e| PpoError::Policy(e.to_string()))?;
    Ok(TrainedRun {
        policy,
        policy_path,
        steps: trainer.steps(),
        wall_s: trainer.wall_s(),
        metrics,
        evals,
        solved,
        selected: chosen,
    })
}
