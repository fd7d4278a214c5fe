//! Evaluation of an actor over many episodes, in parallel and independent of the thread count.

use super::{Actor, PolicyFile};
use crate::envs::{make, EnvError};
use rayon::prelude::*;
use serde::Serialize;

/// Returns of an evaluation.
#[derive(Clone, Debug, Serialize)]
pub struct EvalResult {
    pub episodes: usize,
    pub mean: f64,
    pub std: f64,
    pub mean_length: f64,
    #[serde(skip)]
    pub returns: Vec<f64>,
    #[serde(skip)]
    pub lengths: Vec<u32>,
}

impl EvalResult {
    /// Summary statistics of per-episode returns and lengths (population std, as numpy's default).
    pub fn from_episodes(returns: Vec<f64>, lengths: Vec<u32>) -> Self {
        let n = returns.len().max(1) as f64;
        let mean = returns.iter().sum::<f64>() / n;
        let std = (returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n).sqrt();
        let mean_length = lengths.iter().map(|l| *l as f64).sum::<f64>() / n;
        EvalResult { episodes: returns.len(), mean, std, mean_length, returns, lengths }
    }
}

/// Run `episodes` episodes of `actor` in parallel, episode `e` from `reset(seed + e)`; returns
/// and lengths per episode. The result does not depend on the thread count.
pub fn evaluate_actor(actor: Actor, env_id: &str, episodes: usize, seed: u64) -> Result<EvalResult, EnvError> {
    let per_episode: Vec<(f64, u32)> = (0..episodes)
        .into_par_iter()
        .map(|e| {
            let episode_seed = seed + e as u64;
            let mut env = make(env_id)?;
            let mut act = actor.for_episode(episode_seed, env.spec().action_space.num_outputs());
            let mut obs = env.reset(Some(episode_seed));
            let (mut ret, mut len) = (0.0, 0u32);
            loop {
                let action = act.act(env.as_ref(), &obs)?;
                let step = env.step_into(action, &mut obs)?;
                ret += step.reward;
                len += 1;
                if step.terminated || step.truncated {
                    return Ok((ret, len));
                }
            }
        })
        .collect::<Result<_, EnvError>>()?;
    let (returns, lengths) = per_episode.into_iter().unzip();
    Ok(EvalResult::from_episodes(returns, lengths))
}

/// `evaluate_actor` of a policy file's deterministic actions.
pub fn evaluate(policy: &PolicyFile, env_id: &str, episodes: usize, seed: u64) -> Result<EvalResult, EnvError> {
    evaluate_actor(Actor::Policy(policy), env_id, episodes, seed)
}

/// `evaluate_actor` of the env's hand-written controller (`Env::heuristic_action`).
pub fn evaluate_heuristic(env_id: &str, episodes: usize, seed: u64) -> Result<EvalResult, EnvError> {
    evaluate_actor(Actor::Heuristic, env_id, episodes, seed)
}

/// `evaluate_actor` of uniform-random actions: episode `e` draws them from its own stream
/// (`seeds::stream(seed + e, seeds::RANDOM_ACTIONS)`).
pub fn evaluate_random(env_id: &str, episodes: usize, seed: u64) -> Result<EvalResult, EnvError> {
    evaluate_actor(Actor::Random, env_id, episodes, seed)
}
