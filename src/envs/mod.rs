//! Environments: the Gymnasium contract (`Env`), spaces, the registry, `VecEnv`, one file per env.
//!
//! Every env is a [`Dynamics`] (the MDP alone, no time limit) wrapped in [`TimeLimited`],
//! which owns the RNG, the step counter and the input checks, so that truncation,
//! "step before reset" and bad-action errors behave the same for every env.

pub(crate) mod acrobot;
pub mod arch_single_pendulum;
pub mod bipedal_walker;
mod box2d;
pub mod box_dynamics;
mod cartpole;
#[cfg(feature = "gym")]
pub mod gym;
pub mod lunar_lander;
mod mountain_car;
mod mountain_car_continuous;
mod np_random;
mod pendulum;
mod registry;
pub mod safety;
pub mod serve;
mod space;
pub mod throughput;
mod time_limit;
mod vec_env;

pub use acrobot::Acrobot;
pub use arch_single_pendulum::ArchSinglePendulum;
pub use bipedal_walker::BipedalWalker;
pub use cartpole::CartPole;
pub use lunar_lander::{LunarLander, LunarLanderOptions};
pub use mountain_car::MountainCar;
pub use mountain_car_continuous::MountainCarContinuous;
pub use np_random::NpRandom;
pub use pendulum::Pendulum;
pub use registry::{is_gym_id, make, make_group, make_native, registered, resolve_id, split_id, EnvEntry, GYM_PREFIX};
pub use safety::{CarGoal, CostTerms, PointGoal};
pub use space::{describe_brief, BoxSpace, Space};
pub use time_limit::{Dynamics, TimeLimited};
pub use vec_env::{ActionBatch, VecEnv};

use serde::{Deserialize, Serialize};

/// Static description of an env, as Gymnasium's `EnvSpec` plus its spaces.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnvSpec {
    pub id: String,
    pub observation_space: BoxSpace,
    pub action_space: Space,
    /// One identifier per observation component (as Gymnasium's docs name them); exported
    /// programs use them as variable names.
    pub observation_names: Vec<String>,
    pub max_episode_steps: Option<u32>,
    pub reward_threshold: Option<f64>,
}

/// Owned observation names from a literal list.
pub(crate) fn names(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

impl EnvSpec {
    /// Length of an observation vector.
    pub fn obs_dim(&self) -> usize {
        self.observation_space.dim()
    }
}

/// One action, borrowed: a discrete index or a continuous vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action<'a> {
    Discrete(i64),
    Continuous(&'a [f32]),
}

/// What one step returns besides the observation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome {
    pub reward: f64,
    /// The step's safety cost (Safety Gym's `cost`: 1 inside a hazard, ...); 0 for tasks
    /// without costs (`Env::has_costs` false).
    pub cost: f64,
    /// The MDP reached a terminal state.
    pub terminated: bool,
    /// The time limit cut the episode.
    pub truncated: bool,
}

/// One step with an owned observation (convenience; the hot path uses `step_into`).
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    pub obs: Vec<f32>,
    pub reward: f64,
    pub cost: f64,
    pub terminated: bool,
    pub truncated: bool,
}

/// Everything that can go wrong when driving an env.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum EnvError {
    #[error("unknown env '{id}'; known envs: {known}")]
    UnknownEnv { id: String, known: String },
    #[error("{env}: bad env option: {msg}")]
    BadOption { env: String, msg: String },
    #[error("{env}: step called before reset; call reset first")]
    NotReset { env: String },
    #[error("{env}: the episode is over (terminated or truncated); call reset before stepping again")]
    EpisodeOver { env: String },
    #[error("{env}: discrete action {action} is outside Discrete({n}); use 0..{n}")]
    ActionOutOfRange { env: String, action: i64, n: usize },
    #[error("{env}: action has {got} values, the action space needs {expected}")]
    ActionDim { env: String, got: usize, expected: usize },
    #[error("{env}: action value {value} is not finite")]
    ActionNotFinite { env: String, value: f32 },
    #[error("{env}: expected a {expected} action, got a {got} one")]
    ActionKind { env: String, expected: &'static str, got: &'static str },
    #[error("{env}: state has {got} values, expected {expected} ({layout})")]
    StateDim { env: String, got: usize, expected: usize, layout: &'static str },
    #[error("{env}: state value {value} at index {index} is not finite")]
    StateNotFinite { env: String, index: usize, value: f64 },
    #[error("{env}: {msg}")]
    Bridge { env: String, msg: String },
    #[error("{env} has no hand-written controller: give a policy file, or `random`")]
    NoHeuristic { env: String },
    #[error("{env} has no safety cost: --algo ppo-lag needs a task with costs (a Safety Gym task: point-goal1, ...)")]
    NoCosts { env: String },
    #[error("batch of {got} actions for {expected} envs")]
    BatchSize { got: usize, expected: usize },
}

/// An env that cannot go on where the `Env` contract has no error to return (`reset_into`,
/// `state`): a bridged Gymnasium env whose Python raised there, or whose worker is gone. It
/// unwinds as a panic carrying this payload (`EnvFailure::raise`); the command line's panic
/// hook prints it as one error line and exits, and a Gymnasium worker sends it back to its
/// parent as the request's error.
#[derive(Debug)]
pub struct EnvFailure(pub EnvError);

impl EnvFailure {
    /// Unwind with `e` as the payload.
    pub fn raise(e: EnvError) -> ! {
        std::panic::panic_any(EnvFailure(e))
    }
}

/// The Gymnasium contract: `reset(seed)`, `step(action)`; terminated = the MDP ended, truncated = the time limit.
pub trait Env: Send {
    /// The env's id, spaces and limits.
    fn spec(&self) -> &EnvSpec;
    /// Start an episode, writing the first observation into `obs` (length `obs_dim`).
    /// `Some(seed)` reseeds the env's RNG; `None` continues its stream. Native envs cannot
    /// fail here; a bridged env that does raises an [`EnvFailure`].
    fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]);
    /// Advance one step, writing the next observation into `obs`. Allocation-free.
    fn step_into(&mut self, action: Action<'_>, obs: &mut [f32]) -> Result<StepOutcome, EnvError>;
    /// The internal state in Gymnasium's `env.unwrapped.state` layout (f64); a bridged env
    /// whose Python fails to give it raises an [`EnvFailure`].
    fn state(&self) -> Vec<f64>;
    /// Names of the state entries, in order.
    fn state_layout(&self) -> &'static str;
    /// Set the internal state and start a new episode (the step counter restarts); writes the observation.
    fn set_state_into(&mut self, state: &[f64], obs: &mut [f32]) -> Result<(), EnvError>;

    /// What the env looks like now (shapes in world coordinates, as Gymnasium draws it); a
    /// blank scene for envs that do not draw (`has_scene` false: bridged Gymnasium envs).
    fn scene(&self) -> crate::scene::Scene {
        crate::scene::Scene::new([0.0, 0.0, 1.0, 1.0], crate::scene::Rgba::WHITE)
    }
    /// Whether `scene` draws the env (native envs do; bridged Gymnasium envs, whose rendering
    /// is not ours, do not).
    fn has_scene(&self) -> bool {
        false
    }
    /// Gymnasium's frame rate of rendered episodes (its `metadata["render_fps"]`).
    fn render_fps(&self) -> u32 {
        30
    }
    /// The env's hand-written controller (`--policy heuristic`) at `obs`: a discrete action,
    /// or `None` with the continuous action written to `out` (length `num_outputs`). Envs
    /// without one (bridged Gymnasium envs) answer `EnvError::NoHeuristic`.
    fn heuristic_action(&self, obs: &[f32], out: &mut [f32]) -> Result<Option<i64>, EnvError> {
        let _ = (obs, out);
        Err(EnvError::NoHeuristic { env: self.spec().id.clone() })
    }

    /// Whether the env's steps carry a safety cost (Safety Gym's tasks); the others' is always 0.
    fn has_costs(&self) -> bool {
        false
    }

    /// Split-phase stepping, for an env that runs in another process (a bridged Gymnasium env
    /// in a worker); `None` for envs that step in this one.
    fn pipelined(&mut self) -> Option<&mut dyn Pipelined> {
        None
    }

    /// `reset_into` returning an owned observation.
    fn reset(&mut self, seed: Option<u64>) -> Vec<f32> {
        let mut obs = vec![0.0; self.spec().obs_dim()];
        self.reset_into(seed, &mut obs);
        obs
    }
    /// `step_into` returning an owned observation.
    fn step(&mut self, action: Action<'_>) -> Result<Step, EnvError> {
        let mut obs = vec![0.0; self.spec().obs_dim()];
        let o = self.step_into(action, &mut obs)?;
        Ok(Step { obs, reward: o.reward, cost: o.cost, terminated: o.terminated, truncated: o.truncated })
    }
    /// `set_state_into` returning an owned observation.
    fn set_state(&mut self, state: &[f64]) -> Result<Vec<f32>, EnvError> {
        let mut obs = vec![0.0; self.spec().obs_dim()];
        self.set_state_into(state, &mut obs)?;
        Ok(obs)
    }
}

/// Split-phase stepping: `VecEnv` queues every env's request and sends them all before it waits for any answer,
/// so that envs running in worker processes step at the same time. Each `send_*` must be
/// followed by its `recv_*` before the next request.
pub trait Pipelined {
    /// Queue a step request with autoreset (the action is checked here, as `step_into` checks it).
    fn send_step(&mut self, action: Action<'_>) -> Result<(), EnvError>;
    /// Wait for the step's answer. `obs` gets the next observation; where the step ended the
    /// episode, the env has been reset already (continuing its seed stream): `obs` then gets
    /// the new episode's first observation and `final_obs` the finished one's last.
    fn recv_step(&mut self, obs: &mut [f32], final_obs: &mut [f32]) -> Result<StepOutcome, EnvError>;
    /// Queue a reset request.
    fn send_reset(&mut self, seed: Option<u64>);
    /// Send what is queued (receiving sends it too; flushing every env first lets them all work).
    fn flush(&mut self);
    /// Wait for the reset's answer, writing the first observation into `obs`.
    fn recv_reset(&mut self, obs: &mut [f32]);
}

/// Uniform f64 in [low, high), as numpy's `Generator.uniform`: low + (high - low) * U[0, 1).
pub(crate) fn uniform(rng: &mut NpRandom, low: f64, high: f64) -> f64 {
    rng.uniform(low, high)
}

/// `x ** 2` as Python and numpy scalars compute it: libm `pow(x, 2.0)`, which is not
/// always the correctly rounded `x * x` (about 1 in 1200 inputs differ by one ulp).
/// The exponent is hidden from the optimizer so that it is not rewritten into `x * x`.
/// (A fast path returning `x * x` wherever the rounding error, found by a fused multiply-add,
/// is far from a midpoint was measured slower: the branch and the `fma` call cost more than
/// the `pow` calls they save.)
#[inline]
pub(crate) fn py_square(x: f64) -> f64 {
    x.powf(std::hint::black_box(2.0))
}

/// `x ** 2` for a numpy float32 scalar: libm `powf(x, 2.0f)`.
#[inline]
pub(crate) fn np_square_f32(x: f32) -> f32 {
    x.powf(std::hint::black_box(2.0))
}
