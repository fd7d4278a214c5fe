//! Who acts in an episode: a policy file, the env's hand-written controller, or uniform-random
//! actions. Evaluation and rendering take the same actors.

use super::{random_action, ActionOut, PolicyFile, PolicyRunner};
use crate::envs::{Action, Env, EnvError};
use crate::seeds::{self, Rng};

/// Who chooses the actions of an episode.
#[derive(Clone, Copy, Debug)]
pub enum Actor<'a> {
    /// A policy file's deterministic action (argmax of the logits, or the clipped mean).
    Policy(&'a PolicyFile),
    /// The env's hand-written controller (`Env::heuristic_action`).
    Heuristic,
    /// Uniform-random actions; the episode that resets with seed `s` draws them from
    /// `seeds::stream(s, seeds::RANDOM_ACTIONS)`.
    Random,
}

/// An actor bound to one episode, with its buffers (and, for random actions, its stream).
pub struct EpisodeActor<'a> {
    actor: Actor<'a>,
    runner: Option<PolicyRunner<'a>>,
    rng: Rng,
    continuous: Vec<f32>,
}

impl<'a> Actor<'a> {
    /// The actor of the episode that resets with `episode_seed`, for actions of `outputs`
    /// numbers (the action space's `num_outputs`).
    pub fn for_episode(self, episode_seed: u64, outputs: usize) -> EpisodeActor<'a> {
        EpisodeActor {
            actor: self,
            runner: match self {
                Actor::Policy(p) => Some(p.runner()),
                _ => None,
            },
            rng: seeds::stream(episode_seed, seeds::RANDOM_ACTIONS),
            continuous: vec![0.0; outputs],
        }
    }
}

impl EpisodeActor<'_> {
    /// The action at `obs` in `env`.
    pub fn act<'s>(&'s mut self, env: &dyn Env, obs: &[f32]) -> Result<Action<'s>, EnvError> {
        let discrete = match self.actor {
            Actor::Policy(_) => match self.runner.as_mut().expect("a policy actor has a runner").act(obs) {
                ActionOut::Discrete(a) => Some(a as i64),
                ActionOut::Continuous(v) => {
                    self.continuous.copy_from_slice(v);
                    None
                }
            },
            Actor::Heuristic => env.heuristic_action(obs, &mut self.continuous)?,
            Actor::Random => random_action(&env.spec().action_space, &mut self.rng, &mut self.continuous),
        };
        Ok(match discrete {
            Some(a) => Action::Discrete(a),
            None => Action::Continuous(&self.continuous),
        })
    }
}
