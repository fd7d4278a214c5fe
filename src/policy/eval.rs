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
    /// Mean and population std of the episodes' safety costs (tasks with costs only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost_mean: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost_std: Option<f64>,
    #[serde(skip)]
    pub returns: Vec<f64>,
    #[serde(skip)]
    pub lengths: Vec<u32>,
    /// Per-episode costs (empty for tasks without costs).
    #[serde(skip)]
    pub costs: Vec<f64>,
}

impl EvalResult {
    /// Summary statistics of per-episode returns and lengths (population std, as numpy's default).
    pub fn from_episodes(returns: Vec<f64>, lengths: Vec<u32>) -> Self {
        let n = returns.len().max(1) as f64;
        let mean = returns.iter().sum::<f64>() / n;
        let std = (returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n).sqrt();
        let mean_length = lengths.iter().map(|l| *l as f64).sum::<f64>() / n;
        EvalResult {
            episodes: returns.len(),
            mean,
            std,
            mean_length,
            cost_mean: None,
            cost_std: None,
            returns,
            lengths,
            costs: Vec::new(),
        }
    }

    /// With the episodes' safety costs (a task with costs).
    pub fn with_costs(mut self, costs: Vec<f64>) -> Self {
        let (mean, std) = mean_std(&costs);
        (self.cost_mean, self.cost_std, self.costs) = (Some(mean), Some(std), costs);
        self
    }
}

/// Mean and population std.
fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    (mean, (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt())
}

impl EvalResult {
    /// `mean ± std` of the returns, and of the costs where there are any.
    pub fn describe(&self) -> String {
        let mut s = format!("{:.2} ± {:.2}", self.mean, self.std);
        if let (Some(m), Some(sd)) = (self.cost_mean, self.cost_std) {
            s += &format!(", cost {m:.2} ± {sd:.2}");
        }
        s
    }
}

/// Run `episodes` episodes of `actor` in parallel, episode `e` from `reset(seed + e)`; returns
/// and lengths per episode. The result does not depend on the thread count.
pub fn evaluate_actor(actor: Actor, env_id: &str, episodes: usize, seed: u64) -> Result<EvalResult, EnvError> {
    let has_costs = make(env_id)?.has_costs();
    let per_episode: Vec<(f64, u32, f64)> = (0..episodes)
        .into_par_iter()
        .map(|e| {
            let episode_seed = seed + e as u64;
            let mut env = make(env_id)?;
            let mut act = actor.for_episode(episode_seed, env.spec().action_space.num_outputs());
            let mut obs = env.reset(Some(episode_seed));
            let (mut ret, mut len, mut cost) = (0.0, 0u32, 0.0);
            loop {
                let action = act.act(env.as_ref(), &obs)?;
                let step = env.step_into(action, &mut obs)?;
                ret += step.reward;
                cost += step.cost;
                len += 1;
                if step.terminated || step.truncated {
                    return Ok((ret, len, cost));
                }
            }
        })
        .collect::<Result<_, EnvError>>()?;
    let returns = per_episode.iter().map(|e| e.0).collect();
    let lengths = per_episode.iter().map(|e| e.1).collect();
    let r = EvalResult::from_episodes(returns, lengths);
    Ok(if has_costs { r.with_costs(per_episode.iter().map(|e| e.2).collect()) } else { r })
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
