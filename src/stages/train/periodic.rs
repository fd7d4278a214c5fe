//! What training does every so many steps besides updating: the periodic evaluation of
//! `--eval-every` (rows of `eval.csv`, the stop when solved) and model selection
//! (`ppo.select_every`: keep the best policy of evaluations on seeds of their own).

use super::files::append_line;
use crate::policy::{evaluate, EvalResult, PolicyFile, Score};
use crate::ppo::checkpoint::SelectedPolicy;
use crate::ppo::{PpoError, Trainer};
use crate::seeds;
use std::path::Path;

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

impl PeriodicEvalRow {
    /// The row as `eval.csv` has it.
    fn csv(&self) -> String {
        format!("{},{:.3},{},{},{}", self.steps, self.wall_s, self.mean, self.std, self.mean_length)
    }
}

/// The first multiple of `every` after `steps`.
fn next_multiple(steps: u64, every: u64) -> u64 {
    (steps / every + 1) * every
}

/// Evaluate `policy` deterministically, leaving the time it takes out of the trainer's clock.
pub(super) fn evaluate_off_the_clock(
    trainer: &mut Trainer,
    policy: &PolicyFile,
    episodes: usize,
    seed: u64,
) -> Result<EvalResult, PpoError> {
    let clock = std::time::Instant::now();
    let r = evaluate(policy, &trainer.spec().id, episodes, seed)?;
    trainer.exclude_from_clock(clock.elapsed().as_secs_f64());
    Ok(r)
}

/// The periodic evaluations of one run: when the next is due, what they found.
pub struct PeriodicEvals {
    settings: PeriodicEval,
    target: Option<f64>,
    next: u64,
    pub rows: Vec<PeriodicEvalRow>,
    /// The first row at or above the target.
    pub solved: Option<PeriodicEvalRow>,
}

/// What a periodic evaluation did.
pub struct EvalOutcome {
    pub row: PeriodicEvalRow,
    /// Training should stop: this row solved the env and `stop_when_solved` is set.
    pub stop: bool,
}

impl PeriodicEvals {
    /// Evaluations of `settings` with the resolved `target`, the first after `steps`.
    pub fn new(settings: PeriodicEval, target: Option<f64>, steps: u64) -> Self {
        let next = next_multiple(steps, settings.every);
        PeriodicEvals { settings, target, next, rows: Vec::new(), solved: None }
    }

    /// Evaluate if one is due, appending its row to `eval.csv` at `path`.
    pub fn maybe_run(&mut self, trainer: &mut Trainer, path: &Path) -> Result<Option<EvalOutcome>, PpoError> {
        if trainer.steps() < self.next {
            return Ok(None);
        }
        self.next = next_multiple(trainer.steps(), self.settings.every);
        let policy = trainer.policy();
        let r = evaluate_off_the_clock(trainer, &policy, self.settings.episodes, seeds::PERIODIC_EVAL_SEED)?;
        let row = PeriodicEvalRow {
            steps: trainer.steps(),
            wall_s: trainer.wall_s(),
            mean: r.mean,
            std: r.std,
            mean_length: r.mean_length,
        };
        append_line(path, &row.csv()).map_err(|cause| PpoError::Io { path: path.display().to_string(), cause })?;
        self.rows.push(row.clone());
        let first_solve = self.target.is_some_and(|t| row.mean >= t) && self.solved.is_none();
        if first_solve {
            self.solved = Some(row.clone());
        }
        Ok(Some(EvalOutcome { stop: first_solve && self.settings.stop_when_solved, row }))
    }

    /// Episodes per evaluation.
    pub fn episodes(&self) -> usize {
        self.settings.episodes
    }
}

/// Model selection: every `select_every` steps, the deterministic policy is scored on
/// `select_episodes` episodes from `seeds::SELECTION_SEED`, and the best one is kept — under
/// PPO-Lagrangian the best within the cost limit (`policy::Score::beats`). With
/// `select_finalists`, the best few are also kept for a second look at the end
/// ([`Selection::second_look`]).
pub struct Selection {
    every: u64,
    next: u64,
    cost_limit: Option<f64>,
    pub kept: SelectionState,
}

/// What model selection has kept so far (a checkpoint holds it, so that a resumed run goes on
/// choosing among the same candidates).
#[derive(Clone, Debug, Default)]
pub struct SelectionState {
    /// The best candidate of the selection evaluations.
    pub best: Option<SelectedPolicy>,
    /// The candidates for the second look by return among those whose cost could be within
    /// the limit, best first (at most `select_finalists`; `Score::outranks_as_finalist`).
    pub finalists: Vec<SelectedPolicy>,
    /// And by the selection rule itself, best first (at most `select_finalists`;
    /// `Score::beats`): the candidates likeliest to be within the limit.
    pub feasible_finalists: Vec<SelectedPolicy>,
    /// The finalist the second look kept, once it has looked.
    pub looked: Option<SelectedPolicy>,
}

/// What the second look found: the kept finalist and its score over the episodes it was
/// scored on again.
pub struct SecondLook {
    pub kept: SelectedPolicy,
    pub episodes: usize,
}

impl Selection {
    /// Selection as the trainer's config asks for (none when `select_every` is 0), continuing
    /// from what a resumed run had kept.
    pub fn new(trainer: &Trainer, kept: SelectionState) -> Self {
        let every = trainer.cfg().select_every;
        let next = if every > 0 { next_multiple(trainer.steps(), every) } else { u64::MAX };
        let cost_limit = trainer.cfg().enforced_cost_limit();
        Selection { every, next, cost_limit, kept }
    }

    /// The best candidate of the selection evaluations so far.
    pub fn best(&self) -> Option<&SelectedPolicy> {
        self.kept.best.as_ref()
    }

    /// Forget every candidate: the policy of the moment is the one to save (it solved the task).
    pub fn forget(&mut self) {
        self.kept = SelectionState::default();
    }

    /// Score the policy if a selection evaluation is due, keeping it if it is the best so far
    /// (and among the finalists if it ranks there); its row goes to `selection.csv` at `path`.
    pub fn maybe_run(&mut self, trainer: &mut Trainer, path: &Path) -> Result<(), PpoError> {
        if trainer.steps() < self.next {
            return Ok(());
        }
        self.next = next_multiple(trainer.steps(), self.every);
        let policy = trainer.policy();
        let episodes = trainer.cfg().select_episodes;
        let r = evaluate_off_the_clock(trainer, &policy, episodes, seeds::SELECTION_SEED)?;
        let score = Score::from(&r);
        let kept = self.best().is_none_or(|s| score.beats(&s.score(), self.cost_limit));
        let (steps, mean, cost, cost_se) = (trainer.steps(), score.mean, score.cost, score.cost_se);
        append_line(path, &format!("{steps},{}", score_fields(&r, &score, kept)))
            .map_err(|cause| PpoError::Io { path: path.display().to_string(), cause })?;
        let candidate = SelectedPolicy { steps, mean, cost, cost_se, policy };
        let (places, limit) = (trainer.cfg().select_finalists, self.cost_limit);
        insert_ranked(&mut self.kept.finalists, &candidate, places, |a, b| a.outranks_as_finalist(b, limit));
        insert_ranked(&mut self.kept.feasible_finalists, &candidate, places, |a, b| a.beats(b, limit));
        if kept {
            self.kept.best = Some(candidate);
        }
        Ok(())
    }

    /// The second look (`select_finalists`): the finalists of both rankings (the screening's
    /// best leads the second), each once, scored again on `select_final_episodes` episodes from
    /// `seeds::FINALIST_SEED`, one row each in `finalists.csv` at `path`, and the best of those
    /// scores kept (`Score::beats`). `None` without finalists; a finished run's earlier look
    /// when it has one. `note` hears of each finalist as it is scored.
    pub fn second_look(
        &mut self,
        trainer: &mut Trainer,
        path: &Path,
        note: &dyn Fn(&str),
    ) -> Result<Option<SecondLook>, PpoError> {
        let episodes = trainer.cfg().select_final_episodes;
        if let Some(kept) = &self.kept.looked {
            return Ok(Some(SecondLook { kept: kept.clone(), episodes }));
        }
        if self.kept.finalists.is_empty() && self.kept.feasible_finalists.is_empty() {
            return Ok(None);
        }
        let io = |cause| PpoError::Io { path: path.display().to_string(), cause };
        std::fs::write(path, format!("{}\n", super::files::FINALISTS_HEADER)).map_err(io)?;
        let mut kept: Option<SelectedPolicy> = None;
        let by_return = &self.kept.finalists;
        let by_rule = self.kept.feasible_finalists.iter().filter(|b| by_return.iter().all(|f| f.steps != b.steps));
        for f in by_return.iter().chain(by_rule) {
            let r = evaluate_off_the_clock(trainer, &f.policy, episodes, seeds::FINALIST_SEED)?;
            let score = Score::from(&r);
            let better = kept.as_ref().is_none_or(|k| score.beats(&k.score(), self.cost_limit));
            note(&format!(
                "second look at step {}: {} over {episodes} episodes (screened: {}){}",
                f.steps,
                score.describe(),
                f.score().describe(),
                if better { ", best so far" } else { "" }
            ));
            let screened = f.score();
            let row =
                format!("{},{},{},{}", f.steps, screened.mean, field(screened.cost), score_fields(&r, &score, better));
            append_line(path, &row).map_err(io)?;
            if better {
                let (mean, cost, cost_se) = (score.mean, score.cost, score.cost_se);
                kept = Some(SelectedPolicy { steps: f.steps, mean, cost, cost_se, policy: f.policy.clone() });
            }
        }
        self.kept.looked = kept.clone();
        Ok(kept.map(|kept| SecondLook { kept, episodes }))
    }
}

/// Put `candidate` into `list` (best first by `outranks`, ties after the incumbents) if it
/// ranks within its first `places`.
fn insert_ranked(
    list: &mut Vec<SelectedPolicy>,
    candidate: &SelectedPolicy,
    places: usize,
    outranks: impl Fn(&Score, &Score) -> bool,
) {
    let at = list.iter().position(|f| outranks(&candidate.score(), &f.score())).unwrap_or(list.len());
    if at < places {
        list.insert(at, candidate.clone());
        list.truncate(places);
    }
}

/// An optional value as a CSV field (empty when there is none).
fn field(v: Option<f64>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

/// A scored candidate's fields of `selection.csv` and `finalists.csv`: mean, std, cost mean,
/// its standard error (the cost fields empty without costs), kept.
fn score_fields(r: &EvalResult, score: &Score, kept: bool) -> String {
    format!("{},{},{},{},{}", score.mean, r.std, field(score.cost), field(score.cost_se), kept as u8)
}
