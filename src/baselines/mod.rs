//! The paper's interpretable baselines, fitted to a teacher (any policy file): VIPER's CART
//! trees (`viper.rs`, over `cart.rs`) and PIRL's programs (`pirl.rs`, tuned by `cmaes.rs`).
//! Both come out as a `PolicyFile` holding a `DecisionTree`, so every command reads them.

pub mod cart;
pub mod cmaes;
mod config;
pub mod pirl;
pub mod viper;

pub use config::{PirlConfig, ViperConfig};

use crate::envs::EnvError;
use crate::imitate::Labelled;
use crate::nn::DecisionTree;
use crate::policy::{PolicyFile, PolicyKind, PolicyNet};
use serde::Serialize;

/// Which baseline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Baseline {
    Viper,
    Pirl,
}

impl Baseline {
    pub const ALL: [Baseline; 2] = [Baseline::Viper, Baseline::Pirl];
    pub fn name(self) -> &'static str {
        match self {
            Baseline::Viper => "viper",
            Baseline::Pirl => "pirl",
        }
    }
    /// The kind of the policy files it writes.
    pub fn kind(self) -> PolicyKind {
        match self {
            Baseline::Viper => PolicyKind::Viper,
            Baseline::Pirl => PolicyKind::Pirl,
        }
    }
}

impl std::str::FromStr for Baseline {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Baseline::ALL
            .into_iter()
            .find(|b| b.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| format!("unknown baseline '{s}'; use viper or pirl"))
    }
}

/// One DAgger round of a baseline: its data and how its best candidate did.
#[derive(Clone, Debug, Serialize)]
pub struct Round {
    /// States in the dataset after this round's episodes.
    pub states: usize,
    /// The round's kept candidate: its mean return on the selection episodes, its nodes and
    /// constants, and its loss on the data it was fitted on.
    pub selection_return: f64,
    pub nodes: usize,
    pub constants: usize,
    pub loss: f64,
}

/// A fitted baseline: the kept policy, every round, and how closely it imitates.
#[derive(Clone, Debug)]
pub struct Fitted {
    pub policy: PolicyFile,
    pub rounds: Vec<Round>,
    /// Index of the kept round.
    pub kept: usize,
    /// Discrete: share of dataset states where it picks the teacher's action. Box: mean
    /// |difference| of the clipped actions.
    pub fidelity: f64,
}

/// What can go wrong.
#[derive(Debug, thiserror::Error)]
pub enum BaselineError {
    #[error("{0}")]
    Config(String),
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Schedule(#[from] crate::imitate::ScheduleError),
}

/// `tree` as a policy file of the teacher's env.
pub fn tree_policy(tree: DecisionTree, teacher: &PolicyFile, kind: PolicyKind) -> PolicyFile {
    PolicyFile {
        env: teacher.env.clone(),
        kind,
        action_space: teacher.action_space.clone(),
        layer_m: None,
        net: PolicyNet::Tree(tree),
        log_std: None,
        live_neurons: None,
    }
}

/// The teacher's outputs (logits, Q-values or means) on every state of `data` from row
/// `from` on, appended to `out`.
fn teacher_outputs(teacher: &PolicyFile, data: &Labelled, from: usize, out: &mut Vec<f32>) {
    let mut run = teacher.runner();
    let sd = data.state_dim;
    for k in from..data.len() {
        out.extend_from_slice(run.outputs(&data.states[k * sd..(k + 1) * sd]));
    }
}

/// The discrete labels of `data` as indices.
fn labels(data: &Labelled) -> Vec<usize> {
    data.actions.iter().map(|a| *a as usize).collect()
}
