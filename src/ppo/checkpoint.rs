//! Training checkpoints: everything needed to continue a run after an interruption.
//!
//! A checkpoint is taken between updates. Resuming restores the networks, both Adam states,
//! the observation statistics, the counters and the RNG; the envs restart their episodes
//! (seeded from the run's seed and the update count), so a resumed run is a faithful
//! continuation but not bit-identical to an uninterrupted one.

use super::config::PpoConfig;
use super::normalizer::RunningMeanStd;
use crate::atomic_file::write_atomic;
use crate::nn::ReluNet;
use crate::seeds::Rng;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Format tag of checkpoint files.
pub const CHECKPOINT_FORMAT: &str = "magnets-ppo-checkpoint/2";

/// A training run frozen between two updates.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Checkpoint {
    pub format: String,
    pub env: String,
    pub seed: u64,
    pub cfg: PpoConfig,
    pub steps: u64,
    pub updates: usize,
    pub episodes: u64,
    /// Returns and lengths of the last (up to) 100 episodes.
    pub recent: Vec<(f64, u32)>,
    /// The actor on normalized inputs (not folded), its log-std, and the critic.
    pub actor: ReluNet,
    pub log_std: Option<Vec<f32>>,
    pub critic: ReluNet,
    pub norm: Option<RunningMeanStd>,
    #[serde(default)]
    pub ret_norm: Option<RunningMeanStd>,
    pub rng: Rng,
    /// The engine's optimizer states (and, for burn, its parameter ids).
    pub learner: crate::ppo::learner::LearnerState,
    pub wall_s: f64,
    /// The best policy of the selection evaluations so far (`select_every`).
    #[serde(default)]
    pub selected: Option<SelectedPolicy>,
    /// The best candidates so far for the second look (`select_finalists`), best first: by
    /// return among those whose cost could be within the limit, and by the selection rule.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub finalists: Vec<SelectedPolicy>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub feasible_finalists: Vec<SelectedPolicy>,
    /// The finalist the second look kept (a finished run's, so that reusing it does not score
    /// the finalists again).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub second_look: Option<SelectedPolicy>,
    /// Which attempt of a restarted run this is (0: the first; `ppo.restart_at`, a dead Layer-M).
    #[serde(default)]
    pub attempt: usize,
    /// How many of those restarts a dead Layer-M made (`ppo.dead_layer_m_below`).
    #[serde(default)]
    pub dead_restarts: usize,
    /// Costs of the last 100 finished episodes (tasks with costs).
    #[serde(default)]
    pub recent_costs: Vec<f64>,
    /// PPO-Lagrangian's multiplier and cost critic.
    #[serde(default)]
    pub cost_learner: Option<crate::ppo::lagrangian::CostLearnerState>,
}

/// The policy a selection evaluation scored best, and when.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SelectedPolicy {
    pub steps: u64,
    /// Its mean deterministic return over the selection episodes.
    pub mean: f64,
    /// Its mean episode cost over them (tasks with costs; checkpoints before costs have none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost: Option<f64>,
    /// That mean cost's standard error.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost_se: Option<f64>,
    pub policy: crate::policy::PolicyFile,
}

impl SelectedPolicy {
    /// Its selection score.
    pub fn score(&self) -> crate::policy::Score {
        crate::policy::Score { mean: self.mean, cost: self.cost, cost_se: self.cost_se }
    }
}

/// What is wrong with a checkpoint file.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("{path}: {cause}")]
    Io { path: String, cause: std::io::Error },
    #[error("{path}: not a valid checkpoint: {cause}")]
    Json { path: String, cause: serde_json::Error },
    #[error("{path}: {msg}")]
    Mismatch { path: String, msg: String },
}

impl Checkpoint {
    /// Whether the run had trained all its steps when this was written.
    pub fn finished(&self) -> bool {
        self.steps >= self.cfg.total_steps
    }

    /// Write atomically.
    pub fn save(&self, path: &Path) -> Result<(), CheckpointError> {
        let text = serde_json::to_string(self).expect("checkpoint serializes");
        write_atomic(path, text.as_bytes())
            .map_err(|cause| CheckpointError::Io { path: path.display().to_string(), cause })
    }

    /// Read and check the format tag (first, so that a checkpoint of another version says so).
    pub fn load(path: &Path) -> Result<Self, CheckpointError> {
        #[derive(Deserialize)]
        struct Tag {
            format: String,
        }
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|cause| CheckpointError::Io { path: p.clone(), cause })?;
        let tag: Tag = serde_json::from_str(&text).map_err(|cause| CheckpointError::Json { path: p.clone(), cause })?;
        if tag.format != CHECKPOINT_FORMAT {
            return Err(CheckpointError::Mismatch {
                path: p,
                msg: format!(
                    "format '{}', expected '{CHECKPOINT_FORMAT}': written by another version of magnets, it cannot be resumed by this one",
                    tag.format
                ),
            });
        }
        serde_json::from_str(&text).map_err(|cause| CheckpointError::Json { path: p, cause })
    }
}
