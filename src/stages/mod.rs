//! One function per step of the method, shared by the command line and the pipeline: train,
//! dataset, distill, evaluate, verify, export (with the AVR profile) and render. Each takes its
//! options and a [`Progress`](crate::progress::Progress), does its work, writes its files and
//! plots, and returns what it produced; neither the CLI nor the pipeline adds logic of its own
//! to a stage.

pub mod baseline;
pub mod dataset;
pub mod distill;
pub mod evaluate;
pub mod export;
pub mod imitate;
pub mod profile;
pub mod property;
pub mod reach;
pub mod render;
pub mod report;
pub mod train;
pub mod verify;

use std::path::Path;

/// What can go wrong in a stage.
#[derive(Debug, thiserror::Error)]
pub enum StageError {
    #[error(transparent)]
    Env(#[from] crate::envs::EnvError),
    #[error(transparent)]
    Config(#[from] crate::config::ConfigError),
    #[error(transparent)]
    Ppo(#[from] crate::ppo::PpoError),
    #[error(transparent)]
    Dataset(#[from] crate::distill::DatasetError),
    #[error(transparent)]
    Distill(#[from] crate::distill::DistillError),
    #[error(transparent)]
    Imitate(#[from] crate::imitate::ImitateError),
    #[error(transparent)]
    Schedule(#[from] crate::imitate::ScheduleError),
    #[error(transparent)]
    Policy(#[from] crate::policy::PolicyError),
    #[error(transparent)]
    Export(#[from] crate::export::ExportError),
    #[error(transparent)]
    Render(#[from] crate::render::episode::EpisodeError),
    /// Frames cannot be drawn here: the env has no native drawing, or there is no graphics
    /// adapter. The pipeline goes on without frames.
    #[error("{0}")]
    CannotRender(String),
    #[error("interrupted after {steps} steps; checkpoint saved to {path} (continue with --resume)")]
    Interrupted { steps: u64, path: String },
    #[error("{0}")]
    Invalid(String),
    #[error("{path}: {cause}")]
    Io { path: String, cause: std::io::Error },
}

/// An I/O error at `path`.
pub(crate) fn io(path: &Path) -> impl Fn(std::io::Error) -> StageError + '_ {
    move |cause| StageError::Io { path: path.display().to_string(), cause }
}
