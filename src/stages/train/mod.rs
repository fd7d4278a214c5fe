//! The train stage: PPO into a training directory. It writes `config.toml` (the resolved
//! config), `metrics.csv` (one row per update), `checkpoint.json` (every 30 s, when a stop is
//! requested and at the end), `eval.csv` (with periodic evaluation), `selection.csv` and
//! `finalists.csv` (with model selection and its second look), `reward_curve.png`, and
//! `policy.json` (the actor in the IR; under model selection the best one, with the last as
//! `policy_last.json`, except after `--stop-when-solved` stopped it: then the policy that solved).
//!
//! The loop reads as the algorithm does: update, log, evaluate when due, select when due,
//! checkpoint when due; at the end, the second look at the selection's finalists.

mod files;
mod periodic;
mod restart;

pub use files::{
    keep_rows_up_to, read_cost_curve, read_return_curve, TrainFiles, CHECKPOINT_FILE, EVAL_HEADER, METRICS_HEADER,
    SELECTION_HEADER,
};
pub use periodic::{PeriodicEval, PeriodicEvalRow};

use super::{io, StageError};
use crate::atomic_file::write_atomic;
use crate::config::RunConfig;
use crate::policy::PolicyFile;
use crate::ppo::checkpoint::Checkpoint;
use crate::ppo::{Trainer, UpdateMetrics};
use crate::progress::Progress;
use files::metrics_row;
use periodic::{PeriodicEvals, Selection, SelectionState};
use restart::{Failure, Restarts};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Seconds of training between periodic checkpoints.
const CHECKPOINT_EVERY_S: f64 = 30.0;

/// How a training run starts.
#[derive(Clone, Debug, PartialEq)]
pub enum Start {
    /// From scratch, with the given config.
    Fresh,
    /// With the given config, the actor starting as this network (PPO fine-tuning of a policy
    /// trained otherwise, e.g. by imitation); critic and log-std fresh.
    Warm(crate::nn::ReluNet),
    /// From the directory's `checkpoint.json`: the run keeps its own settings (only the step
    /// budget may change); the envs restart their episodes, everything else continues.
    Resume,
}

/// What to train, and where.
pub struct TrainOptions<'a> {
    /// Env id or alias, with options (`LunarLander-v3:enable_wind=true`).
    pub env: &'a str,
    /// The run's config: its `[ppo]` trains (when starting fresh), all of it goes to `config.toml`.
    pub cfg: &'a RunConfig,
    pub seed: u64,
    pub dir: &'a Path,
    pub start: Start,
    /// Total env steps, overriding the config's (or, resuming, the checkpoint's).
    pub steps: Option<u64>,
    pub periodic: Option<PeriodicEval>,
}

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
    /// With `select_every`: which policy was saved (`None` when it is the last one).
    pub selected: Option<Selected>,
    /// Episodes of each periodic evaluation.
    pub eval_episodes: usize,
    /// Which attempt this policy comes from (0 unless `ppo.restart_at` or a dead Layer-M
    /// restarted the run).
    pub attempt: usize,
    /// How many of the restarts a dead Layer-M made (`ppo.dead_layer_m_below`).
    pub dead_restarts: usize,
}

/// The policy model selection kept: when, and its score.
#[derive(Clone, Copy, Debug)]
pub struct Selected {
    pub steps: u64,
    /// Mean return over `episodes` selection episodes.
    pub mean: f64,
    /// Mean episode cost over them (tasks with costs).
    pub cost: Option<f64>,
    pub episodes: usize,
    /// Whether the score is the second look's (`ppo.select_finalists`; `finalists.csv`).
    pub second_look: bool,
}

/// The default training directory, `runs/train-<alias>-s<seed>[-m<M>]`.
pub fn default_dir(alias: &str, seed: u64, layer_m: usize) -> PathBuf {
    let suffix = if layer_m > 0 { format!("-m{layer_m}") } else { String::new() };
    PathBuf::from(format!("runs/train-{alias}-s{seed}{suffix}"))
}

/// A training of exactly this run in `dir` — env (with its options), seed and `[ppo]` settings
/// (a restarted run's later attempts included) — read from its checkpoint; `None` when there
/// is none or it is another run's. Started with [`Start::Resume`], a finished one returns its
/// policies without training (as a run that trained them would have: same files, same
/// policy), an interrupted one continues from its checkpoint. What lets an interrupted
/// pipeline, and a sweep's units that share a training, skip the work already done.
pub fn matching_checkpoint(dir: &Path, env: &str, ppo: &crate::ppo::PpoConfig, seed: u64) -> Option<Checkpoint> {
    let c = Checkpoint::load(&dir.join(CHECKPOINT_FILE)).ok()?;
    let mut attempt_seed = seed;
    for _ in 0..c.attempt {
        attempt_seed = crate::seeds::restart_seed(attempt_seed);
    }
    let same_settings = serde_json::to_value(&c.cfg).ok()? == serde_json::to_value(ppo).ok()?;
    (c.env == env && c.seed == attempt_seed && same_settings).then_some(c)
}

/// The return that counts as solved, checked before anything is written.
fn periodic_target(opts: &TrainOptions) -> Result<Option<f64>, StageError> {
    let Some(p) = &opts.periodic else { return Ok(None) };
    if p.every == 0 || p.episodes == 0 {
        return Err(StageError::Invalid("--eval-every and --eval-episodes must be at least 1".into()));
    }
    let spec = crate::envs::make(opts.env)?.spec().clone();
    let target = p.target.or(spec.reward_threshold);
    if p.stop_when_solved && target.is_none() {
        return Err(StageError::Invalid(format!(
            "{} has no reward threshold: give the target return (--target)",
            spec.id
        )));
    }
    Ok(target)
}

/// Where a run's restarts stand: its attempt, and how many restarts a dead Layer-M made.
type Attempts = (usize, usize);

/// The trainer, fresh or from the checkpoint, with the files set up for it to write; and what
/// the resumed run's selection had kept, and its attempts.
fn start(opts: &TrainOptions, files: &TrainFiles) -> Result<(Trainer, SelectionState, Attempts), StageError> {
    match &opts.start {
        Start::Fresh | Start::Warm(_) => {
            let mut ppo = opts.cfg.ppo.clone();
            if let Some(s) = opts.steps {
                ppo.total_steps = s;
            }
            let actor = match &opts.start {
                Start::Warm(a) => Some(a.clone()),
                _ => None,
            };
            let trainer = Trainer::with_actor(opts.env, &ppo, opts.seed, actor)?;
            let cfg = RunConfig { ppo, ..opts.cfg.clone() };
            write_atomic(&files.config, cfg.to_toml().as_bytes()).map_err(io(&files.config))?;
            files.start_tables(opts.periodic.is_some(), cfg.ppo.select_every > 0)?;
            Ok((trainer, SelectionState::default(), (0, 0)))
        }
        Start::Resume => {
            if !files.checkpoint.exists() {
                return Err(StageError::Invalid(format!(
                    "--resume: {} does not exist (nothing to continue)",
                    files.checkpoint.display()
                )));
            }
            let mut c = Checkpoint::load(&files.checkpoint).map_err(crate::ppo::PpoError::from)?;
            if crate::envs::make(opts.env)?.spec().id != c.env {
                return Err(StageError::Invalid(format!(
                    "{} is a checkpoint of {}, not {}",
                    files.checkpoint.display(),
                    c.env,
                    opts.env
                )));
            }
            let selected = SelectionState {
                best: c.selected.take(),
                finalists: std::mem::take(&mut c.finalists),
                feasible_finalists: std::mem::take(&mut c.feasible_finalists),
                looked: c.second_look.take(),
            };
            let attempts = (c.attempt, c.dead_restarts);
            keep_rows_up_to(&files.metrics, METRICS_HEADER, c.updates as u64).map_err(io(&files.metrics))?;
            if opts.periodic.is_some() {
                keep_rows_up_to(&files.evals, EVAL_HEADER, c.steps).map_err(io(&files.evals))?;
            }
            if c.cfg.select_every > 0 {
                keep_rows_up_to(&files.selections, SELECTION_HEADER, c.steps).map_err(io(&files.selections))?;
            }
            Ok((Trainer::resume(c, opts.steps)?, selected, attempts))
        }
    }
}

/// Train as `opts` say, reporting to `progress` (and stopping, checkpointed, when it asks).
pub fn run(opts: &TrainOptions, progress: &dyn Progress) -> Result<TrainedRun, StageError> {
    let target = periodic_target(opts)?;
    std::fs::create_dir_all(opts.dir).map_err(io(opts.dir))?;
    let files = TrainFiles::in_dir(opts.dir);
    let (mut trainer, selected, (attempt, dead_restarts)) = start(opts, &files)?;
    let mut csv = files.metrics_writer()?;
    let mut evals = opts.periodic.clone().map(|p| PeriodicEvals::new(p, target, trainer.steps()));
    let mut selection = Selection::new(&trainer, selected);
    let mut restarts = Restarts::new(opts.env, &trainer, attempt, dead_restarts);
    let total = trainer.cfg().total_steps;
    progress.begin(&trainer.spec().id, Some(total), "steps");
    progress.set(trainer.steps().min(total));
    let mut metrics = Vec::new();
    let mut last_checkpoint = trainer.wall_s();
    while !trainer.done() {
        let m = trainer.update()?;
        writeln!(csv, "{}", metrics_row(&m)).map_err(io(&files.metrics))?;
        progress.set(m.steps.min(total));
        progress.status(&format!("return {:.1} (len {:.0}, {} episodes)", m.mean_return, m.mean_length, m.episodes));
        metrics.push(m);
        if let Some(e) = evals.as_mut() {
            if let Some(done) = e.maybe_run(&mut trainer, &files.evals)? {
                let r = &done.row;
                progress.note(&format!(
                    "eval at {} steps ({:.1} s): {:.2} ± {:.2} over {} episodes",
                    r.steps,
                    r.wall_s,
                    r.mean,
                    r.std,
                    e.episodes()
                ));
                if done.stop {
                    // the policy that solved the task is the one to keep, whatever selection kept
                    selection.forget();
                    break;
                }
            }
        }
        selection.maybe_run(&mut trainer, &files.selections)?;
        if let Some(r) = restarts.maybe_restart(&mut trainer, selection.best().map(|b| b.mean))? {
            let why = match r.failure {
                Failure::Score(score) => format!("returns {score:.2} at {} steps (below ppo.restart_below)", r.steps),
                Failure::DeadLayerM(share) => format!(
                    "has a dead Layer-M at {} steps ({:.2} % of the rollout's states fire it, below ppo.dead_layer_m_below)",
                    r.steps,
                    100.0 * share
                ),
            };
            progress.note(&format!(
                "attempt {} {why}: attempt {} starts from a fresh seed",
                restarts.attempt - 1,
                restarts.attempt
            ));
            (trainer, metrics) = (r.trainer, Vec::new());
            drop(csv);
            files.start_tables(opts.periodic.is_some(), trainer.cfg().select_every > 0)?;
            csv = files.metrics_writer()?;
            evals = opts.periodic.clone().map(|p| PeriodicEvals::new(p, target, 0));
            selection = Selection::new(&trainer, SelectionState::default());
            // the tables were just restarted: the checkpoint must be the new attempt's too, or a
            // resume would continue the failed attempt past its check
            save_checkpoint(&trainer, &selection, &restarts, &files)?;
            last_checkpoint = trainer.wall_s();
        }
        let stop = progress.stop_requested();
        if stop || trainer.wall_s() - last_checkpoint >= CHECKPOINT_EVERY_S {
            csv.flush().map_err(io(&files.metrics))?;
            save_checkpoint(&trainer, &selection, &restarts, &files)?;
            last_checkpoint = trainer.wall_s();
        }
        if stop {
            progress.end();
            return Err(StageError::Interrupted {
                steps: trainer.steps(),
                path: files.checkpoint.display().to_string(),
            });
        }
    }
    progress.end();
    csv.flush().map_err(io(&files.metrics))?;
    finish(trainer, selection, evals, metrics, &restarts, &files, progress)
}

fn save_checkpoint(
    trainer: &Trainer,
    selection: &Selection,
    restarts: &Restarts,
    files: &TrainFiles,
) -> Result<(), StageError> {
    let c = Checkpoint {
        selected: selection.kept.best.clone(),
        finalists: selection.kept.finalists.clone(),
        feasible_finalists: selection.kept.feasible_finalists.clone(),
        second_look: selection.kept.looked.clone(),
        attempt: restarts.attempt,
        dead_restarts: restarts.dead_restarts,
        ..trainer.checkpoint()
    };
    c.save(&files.checkpoint).map_err(crate::ppo::PpoError::from)?;
    Ok(())
}

/// The second look at the finalists (when the config asks for one), the last checkpoint, the
/// reward curve and the policy files.
fn finish(
    mut trainer: Trainer,
    mut selection: Selection,
    evals: Option<PeriodicEvals>,
    metrics: Vec<UpdateMetrics>,
    restarts: &Restarts,
    files: &TrainFiles,
    progress: &dyn Progress,
) -> Result<TrainedRun, StageError> {
    let looked = selection.second_look(&mut trainer, &files.finalists, &|line| progress.note(line))?;
    save_checkpoint(&trainer, &selection, restarts, files)?;
    let points = read_return_curve(&files.metrics).map_err(io(&files.metrics))?;
    let env = &trainer.spec().id;
    if trainer.has_costs() {
        let costs = read_cost_curve(&files.metrics).map_err(io(&files.metrics))?;
        let limit = trainer.cfg().enforced_cost_limit();
        crate::render::plots::reward_cost_curve(&files.reward_curve, env, &[("PPO", points)], &[("PPO", costs)], limit)
    } else {
        crate::render::plots::reward_curve(&files.reward_curve, env, &[("PPO", points)])
    }
    .map_err(io(&files.reward_curve))?;
    let last = trainer.policy();
    let kept = match (looked, selection.kept.best) {
        (Some(look), _) => Some((look.kept, look.episodes, true)),
        (None, Some(best)) => Some((best, trainer.cfg().select_episodes, false)),
        (None, None) => None,
    };
    let (policy, selected) = match kept {
        Some((s, episodes, second_look)) => {
            last.save(&files.policy_last)?;
            (s.policy, Some(Selected { steps: s.steps, mean: s.mean, cost: s.cost, episodes, second_look }))
        }
        None => (last, None),
    };
    policy.save(&files.policy)?;
    let (rows, solved, eval_episodes) = match evals {
        Some(e) => {
            let episodes = e.episodes();
            (e.rows, e.solved, episodes)
        }
        None => (Vec::new(), None, 0),
    };
    Ok(TrainedRun {
        policy,
        policy_path: files.policy.clone(),
        metrics,
        steps: trainer.steps(),
        wall_s: trainer.wall_s(),
        evals: rows,
        solved,
        selected,
        eval_episodes,
        attempt: restarts.attempt,
        dead_restarts: restarts.dead_restarts,
    })
}
