//! Deterministic evaluation of a policy over many episodes.

use super::{ActionOut, PolicyFile};
use crate::envs::{make, Action, EnvError};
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

/// Run `episodes` episodes in parallel, episode `e` from `reset(seed + e)`, with actions from
/// `act(obs, continuous_buffer)` of `make_actor(e)`: `Some(index)` or `None` for the vector it
/// wrote. The result does not depend on the thread count.
fn run_episodes<A>(
    env_id: &str,
    episodes: usize,
    seed: u64,
    make_actor: impl Fn(u64) -> A + Sync,
) -> Result<EvalResult, EnvError>
where
    A: FnMut(&[f32], &mut [f32]) -> Option<i64>,
{
    let per_episode: Vec<(f64, u32)> = (0..episodes)
        .into_par_iter()
        .map(|e| {
            let mut env = make(env_id)?;
            let mut act = make_actor(e as u64);
            let mut cont = vec![0.0f32; env.spec().action_space.num_outputs()];
            let mut obs = env.reset(Some(seed + e as u64));
            let (mut ret, mut len) = (0.0, 0u32);
            loop {
                let step = match act(&obs, &mut cont) {
                    Some(a) => env.step_into(Action::Discrete(a), &mut obs)?,
                    None => env.step_into(Action::Continuous(&cont), &mut obs)?,
                };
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

/// Run `episodes` episodes with deterministic actions; episode `e` starts from `reset(seed + e)`.
/// Episodes run in parallel; the result does not depend on the thread count.
pub fn evaluate(policy: &PolicyFile, env_id: &str, episodes: usize, seed: u64) -> Result<EvalResult, EnvError> {
    run_episodes(env_id, episodes, seed, |_| {
        let mut runner = policy.runner();
        move |obs: &[f32], cont: &mut [f32]| match runner.act(obs) {
            ActionOut::Discrete(a) => Some(a as i64),
            ActionOut::Continuous(a) => {
                cont.copy_from_slice(a);
                None
            }
        }
    })
}

/// `evaluate` for the env's hand-written controller (`heuristic::heuristic_action`).
pub fn evaluate_heuristic(env_id: &str, episodes: usize, seed: u64) -> Result<EvalResult, EnvError> {
    let id = make(env_id)?.spec().id.clone();
    run_episodes(env_id, episodes, seed, |_| {
        let id = id.clone();
        move |obs: &[f32], cont: &mut [f32]| super::heuristic::heuristic_action(&id, obs, cont)
    })
}

/// `evaluate` for uniform-random actions: episode `e` draws them from its own stream
/// (`seeds::stream(seed + e, seeds::RANDOM_ACTIONS)`), so the result does not depend on the thread count.
pub fn evaluate_random(env_id: &str, episodes: usize, seed: u64) -> Result<EvalResult, EnvError> {
    let space = make(env_id)?.spec().action_space.clone();
    run_episodes(env_id, episodes, seed, |e| {
        let mut rng = crate::seeds::stream(seed + e, crate::seeds::RANDOM_ACTIONS);
        let space = space.clone();
        move |_obs: &[f32], cont: &mut [f32]| super::random_action(&space, &mut rng, cont)
    })
}
