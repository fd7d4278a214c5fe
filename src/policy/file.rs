//! The policy file: a trained or distilled policy in the `nn` IR with the env and action
//! space it belongs to, read and written as JSON, checked against an env.

use super::runner::PolicyRunner;
use crate::atomic_file::write_atomic;
use crate::envs::{EnvSpec, Space};
use crate::nn::{DecisionTree, Magnets, ReluNet};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Which stage of the method produced a policy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PolicyKind {
    /// The PPO actor as trained.
    Original,
    /// The PPO actor trained with a Layer-M before its head.
    Modified,
    /// The MAGNets distillation of a modified policy.
    Magnets,
    /// A network trained elsewhere (ONNX, NNet or network JSON), read as a policy of an env.
    Imported,
    /// A VIPER decision tree (`magnets baseline viper`).
    Viper,
    /// A PIRL program (`magnets baseline pirl`).
    Pirl,
}

impl PolicyKind {
    /// The kind as its JSON names it (`original`, `magnets`, `viper`, ...).
    pub fn name(self) -> &'static str {
        match self {
            PolicyKind::Original => "original",
            PolicyKind::Modified => "modified",
            PolicyKind::Magnets => "magnets",
            PolicyKind::Imported => "imported",
            PolicyKind::Viper => "viper",
            PolicyKind::Pirl => "pirl",
        }
    }
}

/// The network of a policy: a plain ReLU network, MAGNets, or a baseline's decision tree.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PolicyNet {
    Relu(ReluNet),
    Magnets(Magnets),
    Tree(DecisionTree),
}

/// A policy file: maps a raw state (observation) to action outputs — logits for a
/// discrete space, means for a box.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyFile {
    /// Gymnasium id of the env it acts in.
    pub env: String,
    pub kind: PolicyKind,
    pub action_space: Space,
    /// Size of Layer-M for modified and MAGNets policies: the network's second-to-last
    /// layer (ReLU) is Layer-M and its last layer the action head.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layer_m: Option<usize>,
    pub net: PolicyNet,
    /// State-independent log standard deviations of a Gaussian policy (box spaces).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub log_std: Option<Vec<f32>>,
    /// For MAGNets policies: the Layer-M neuron each MAGNet imitates (dead ones have none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub live_neurons: Option<Vec<usize>>,
}

/// What can be wrong with a policy file.
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    #[error("{path}: {cause}")]
    Io { path: String, cause: std::io::Error },
    #[error("{path}: not a valid policy file: {cause}")]
    Json { path: String, cause: serde_json::Error },
    #[error("{path}: {msg}")]
    Mismatch { path: String, msg: String },
    #[error("{path}: {msg}")]
    Format { path: String, msg: String },
    #[error(transparent)]
    Net(#[from] crate::nn::NnError),
    #[error(transparent)]
    Env(#[from] crate::envs::EnvError),
}

impl PolicyFile {
    /// Number of state inputs.
    pub fn in_dim(&self) -> usize {
        match &self.net {
            PolicyNet::Relu(n) => n.in_dim(),
            PolicyNet::Magnets(m) => m.in_dim(),
            PolicyNet::Tree(t) => t.in_dim(),
        }
    }
    /// Number of action outputs.
    pub fn out_dim(&self) -> usize {
        match &self.net {
            PolicyNet::Relu(n) => n.out_dim(),
            PolicyNet::Magnets(m) => m.out_dim(),
            PolicyNet::Tree(t) => t.out_dim(),
        }
    }
    /// Number of parameters of the network (a tree's constants).
    pub fn num_params(&self) -> usize {
        match &self.net {
            PolicyNet::Relu(n) => n.num_params(),
            PolicyNet::Magnets(m) => m.num_params(),
            PolicyNet::Tree(t) => t.num_constants(),
        }
    }
    /// The network as one `ReluNet` (MAGNets flattened), as verification and export take it;
    /// `None` for a decision tree, which is no network.
    pub fn relu_net(&self) -> Option<ReluNet> {
        match &self.net {
            PolicyNet::Relu(n) => Some(n.clone()),
            PolicyNet::Magnets(m) => Some(m.flatten().expect("MAGNets of a policy file flatten")),
            PolicyNet::Tree(_) => None,
        }
    }
    /// The network, or an error naming what needs one (`what`, e.g. "ONNX export") for a tree.
    pub fn require_net(&self, what: &str) -> Result<ReluNet, PolicyError> {
        self.relu_net().ok_or_else(|| PolicyError::Format {
            path: format!("the {} {} policy", self.env, self.kind.name()),
            msg: format!("{what} needs a network; a decision tree is not one"),
        })
    }

    /// Check the file's internal consistency; `path` names it in errors.
    pub fn validate(&self, path: &str) -> Result<(), PolicyError> {
        let bad = |msg: String| Err(PolicyError::Mismatch { path: path.to_string(), msg });
        if let PolicyNet::Magnets(m) = &self.net {
            // verification and export take the MAGNets as one network: they must stack
            if let Err(e) = m.flatten() {
                return bad(format!("the MAGNets do not stack into one network ({e})"));
            }
        }
        if self.out_dim() != self.action_space.num_outputs() {
            return bad(format!(
                "network has {} outputs but the action space {} needs {}",
                self.out_dim(),
                self.action_space.describe(),
                self.action_space.num_outputs()
            ));
        }
        match (&self.action_space, &self.log_std) {
            (Space::Box(b), Some(ls)) if ls.len() != b.dim() => {
                bad(format!("log_std has {} values for {} action dimensions", ls.len(), b.dim()))
            }
            (Space::Discrete(_), Some(_)) => bad("a discrete policy has no log_std".into()),
            _ => Ok(()),
        }
    }

    /// Check that the policy fits `spec` (same env, same shapes).
    pub fn check_env(&self, spec: &EnvSpec, path: &str) -> Result<(), PolicyError> {
        let bad = |msg: String| Err(PolicyError::Mismatch { path: path.to_string(), msg });
        if self.env != spec.id {
            return bad(format!("policy is for {}, not {}", self.env, spec.id));
        }
        if self.in_dim() != spec.obs_dim() {
            return bad(format!(
                "policy reads {} inputs, {} observations have {}",
                self.in_dim(),
                spec.id,
                spec.obs_dim()
            ));
        }
        if self.action_space != spec.action_space {
            return bad(format!(
                "policy acts in {}, {} in {}",
                self.action_space.describe(),
                spec.id,
                spec.action_space.describe()
            ));
        }
        Ok(())
    }

    /// Read and validate a policy file (JSON). A file that is not one gets an error saying
    /// what was expected; `load_for` also reads bare networks.
    pub fn load(path: &Path) -> Result<Self, PolicyError> {
        let p = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|cause| PolicyError::Io { path: p.clone(), cause })?;
        let text = String::from_utf8(bytes).map_err(|_| PolicyError::Format {
            path: p.clone(),
            msg: format!("not a policy file (JSON text); a policy is {}", super::NET_FORMATS),
        })?;
        let f: PolicyFile =
            serde_json::from_str(&text).map_err(|cause| PolicyError::Json { path: p.clone(), cause })?;
        f.validate(&p)?;
        Ok(f)
    }

    /// Read a policy for `env` (an id or alias, with options) and check that it fits; returns
    /// it with the env's spec. Any network file is read (`read_net_file`): a bare network (ONNX,
    /// NNet, network JSON) acts as a policy of the env, its outputs the logits (or Q-values) of
    /// a discrete space or the action means of a box.
    pub fn load_for(path: &Path, env: &str) -> Result<(Self, EnvSpec), PolicyError> {
        let spec = crate::envs::make(env)?.spec().clone();
        let name = path.display().to_string();
        let policy = match super::read_net_file(path)? {
            super::NetFile::Policy(p) => p,
            super::NetFile::Net { net, .. } => PolicyFile::imported(net, &spec, &name)?,
        };
        policy.check_env(&spec, &name)?;
        Ok((policy, spec))
    }

    /// A network trained elsewhere as a policy of the env `spec`, its sizes checked.
    pub fn imported(net: ReluNet, spec: &EnvSpec, path: &str) -> Result<Self, PolicyError> {
        let bad = |msg: String| Err(PolicyError::Mismatch { path: path.to_string(), msg });
        if net.in_dim() != spec.obs_dim() {
            return bad(format!(
                "the network reads {} inputs; {} observations have {}",
                net.in_dim(),
                spec.id,
                spec.obs_dim()
            ));
        }
        let want = spec.action_space.num_outputs();
        if net.out_dim() != want {
            return bad(format!(
                "the network has {} outputs; {}'s action space {} needs {want} ({})",
                net.out_dim(),
                spec.id,
                spec.action_space.describe(),
                match spec.action_space {
                    Space::Discrete(_) => "one logit or Q-value per action",
                    Space::Box(_) => "one mean per action dimension",
                }
            ));
        }
        Ok(PolicyFile {
            env: spec.id.clone(),
            kind: PolicyKind::Imported,
            action_space: spec.action_space.clone(),
            layer_m: None,
            net: PolicyNet::Relu(net),
            log_std: None,
            live_neurons: None,
        })
    }

    /// Write the policy as JSON, atomically.
    pub fn save(&self, path: &Path) -> Result<(), PolicyError> {
        let text = serde_json::to_string(self).expect("policy serializes");
        write_atomic(path, text.as_bytes()).map_err(|cause| PolicyError::Io { path: path.display().to_string(), cause })
    }

    /// A reusable evaluator of this policy.
    pub fn runner(&self) -> PolicyRunner<'_> {
        PolicyRunner::new(self)
    }
}
