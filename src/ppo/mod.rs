//! PPO: the actor-critic (with optional Layer-M), rollouts on `VecEnv`, GAE, the clipped
//! update in two styles (Spinning Up and minibatch), computed by one of two engines — `native`
//! (hand-written, the default) or `burn` (autodiff, the reference). burn appears here and in
//! distillation only; trained actors leave as `nn` IR policy files.

pub mod burn_learner;
pub mod checkpoint;
pub mod config;
pub mod gae;
pub mod init;
pub mod lagrangian;
pub mod learner;
pub mod loss;
pub mod model;
pub mod native;
pub mod normalizer;
pub mod pid_lagrangian;
pub mod trainer;

pub use config::{Algo, Engine, GradClip, KlCheck, LagrangianUpdate, ObsNormalization, PpoConfig, UpdateStyle};
pub use trainer::{Trainer, UpdateMetrics};

/// What can go wrong in training.
#[derive(Debug, thiserror::Error)]
pub enum PpoError {
    #[error("config: {0}")]
    Config(String),
    #[error(transparent)]
    Env(#[from] crate::envs::EnvError),
    #[error("{path}: {cause}")]
    Io { path: String, cause: std::io::Error },
    #[error("{0}")]
    Policy(String),
    #[error(transparent)]
    Checkpoint(#[from] checkpoint::CheckpointError),
}
