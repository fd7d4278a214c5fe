//! The evaluate stage: the deterministic return of an actor (a policy file, the env's
//! hand-written controller, or random actions) over many episodes.

use super::StageError;
use crate::policy::{evaluate_actor, Actor, EvalResult};
use crate::progress::Progress;

/// Who is evaluated, where, and on which episodes.
pub struct EvaluateOptions<'a> {
    pub actor: Actor<'a>,
    /// Env id with options.
    pub env: &'a str,
    pub episodes: usize,
    /// Episode `e` resets with `seed + e`.
    pub seed: u64,
}

/// Evaluate (a policy file is the env's: `PolicyFile::load_for`).
pub fn run(opts: &EvaluateOptions, progress: &dyn Progress) -> Result<EvalResult, StageError> {
    if opts.episodes == 0 {
        return Err(StageError::Invalid("--episodes must be at least 1".into()));
    }
    progress.begin("evaluate", None, "episodes");
    let r = evaluate_actor(opts.actor, opts.env, opts.episodes, opts.seed);
    progress.end();
    Ok(r?)
}
