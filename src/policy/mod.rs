//! Policies as files: the actor of a trained model (original or modified PPO policy) or a
//! MAGNets policy, in the `nn` IR, with the env and action space they belong to. Eval,
//! predict, verification and export read these; nothing here knows about training.

mod eval;
pub mod heuristic;

pub use eval::{evaluate, evaluate_heuristic, evaluate_random, EvalResult};

use crate::atomic_file::write_atomic;
use crate::envs::{EnvSpec, Space};
use crate::nn::{Magnets, ReluNet, Workspace};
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
}

/// The network of a policy: a plain ReLU network or MAGNets.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PolicyNet {
    Relu(ReluNet),
    Magnets(Magnets),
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
}

impl PolicyFile {
    /// Number of state inputs.
    pub fn in_dim(&self) -> usize {
        match &self.net {
            PolicyNet::Relu(n) => n.in_dim(),
            PolicyNet::Magnets(m) => m.in_dim(),
        }
    }
    /// Number of action outputs.
    pub fn out_dim(&self) -> usize {
        match &self.net {
            PolicyNet::Relu(n) => n.out_dim(),
            PolicyNet::Magnets(m) => m.out_dim(),
        }
    }
    /// Number of parameters of the network.
    pub fn num_params(&self) -> usize {
        match &self.net {
            PolicyNet::Relu(n) => n.num_params(),
            PolicyNet::Magnets(m) => m.num_params(),
        }
    }
    /// The network as one `ReluNet` (MAGNets flattened), as verification and export take it.
    pub fn relu_net(&self) -> ReluNet {
        match &self.net {
            PolicyNet::Relu(n) => n.clone(),
            PolicyNet::Magnets(m) => m.flatten().expect("MAGNets of a policy file flatten"),
        }
    }

    /// Check the file's internal consistency; `path` names it in errors.
    pub fn validate(&self, path: &str) -> Result<(), PolicyError> {
        let bad = |msg: String| Err(PolicyError::Mismatch { path: path.to_string(), msg });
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

    /// Read and validate a policy file.
    pub fn load(path: &Path) -> Result<Self, PolicyError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|cause| PolicyError::Io { path: p.clone(), cause })?;
        let f: PolicyFile =
            serde_json::from_str(&text).map_err(|cause| PolicyError::Json { path: p.clone(), cause })?;
        f.validate(&p)?;
        Ok(f)
    }

    /// Write the policy as JSON, atomically.
    pub fn save(&self, path: &Path) -> Result<(), PolicyError> {
        let text = serde_json::to_string(self).expect("policy serializes");
        write_atomic(path, text.as_bytes()).map_err(|cause| PolicyError::Io { path: path.display().to_string(), cause })
    }

    /// A reusable evaluator of this policy.
    pub fn runner(&self) -> PolicyRunner<'_> {
        // MAGNets run as their flattened network: one pass of a few small layers costs less
        // than a pass per MAGNet, and gives the same outputs (the added terms are exact zeros).
        let flat = match &self.net {
            PolicyNet::Relu(_) => None,
            PolicyNet::Magnets(m) => Some(m.flatten().expect("MAGNets of a policy file flatten")),
        };
        let ws = match (&self.net, &flat) {
            (_, Some(f)) => f.workspace(),
            (PolicyNet::Relu(n), None) => n.workspace(),
            (PolicyNet::Magnets(m), None) => m.workspace(),
        };
        PolicyRunner { policy: self, flat, ws, out: vec![0.0; self.out_dim()] }
    }
}

/// A policy with its scratch buffers: answers states without allocating.
pub struct PolicyRunner<'a> {
    policy: &'a PolicyFile,
    flat: Option<ReluNet>,
    ws: Workspace,
    out: Vec<f32>,
}

/// A deterministic action: a discrete index or a continuous vector (borrowed from the runner).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ActionOut<'a> {
    Discrete(usize),
    Continuous(&'a [f32]),
}

impl PolicyRunner<'_> {
    /// The action outputs (logits or means) for `obs`.
    pub fn outputs(&mut self, obs: &[f32]) -> &[f32] {
        match (&self.policy.net, &self.flat) {
            (_, Some(f)) => f.forward(obs, &mut self.ws, &mut self.out),
            (PolicyNet::Relu(n), None) => n.forward(obs, &mut self.ws, &mut self.out),
            (PolicyNet::Magnets(m), None) => m.forward(obs, &mut self.ws, &mut self.out),
        }
        &self.out
    }

    /// The deterministic action: argmax of the logits (first on ties), or the mean clipped to the box.
    pub fn act(&mut self, obs: &[f32]) -> ActionOut<'_> {
        self.outputs(obs);
        match &self.policy.action_space {
            Space::Discrete(_) => ActionOut::Discrete(argmax(&self.out)),
            Space::Box(b) => {
                for ((v, lo), hi) in self.out.iter_mut().zip(&b.low).zip(&b.high) {
                    *v = v.clamp(*lo, *hi);
                }
                ActionOut::Continuous(&self.out)
            }
        }
    }
}

/// A uniform-random action of `space`: `Some(index)`, or `None` with the vector written to `out`
/// (each dimension uniform between its bounds).
pub fn random_action(space: &crate::envs::Space, rng: &mut crate::seeds::Rng, out: &mut [f32]) -> Option<i64> {
    use rand::RngExt;
    match space {
        crate::envs::Space::Discrete(n) => Some(rng.random_range(0..*n as i64)),
        crate::envs::Space::Box(b) => {
            for (c, (lo, hi)) in out.iter_mut().zip(b.low.iter().zip(&b.high)) {
                *c = lo + (hi - lo) * rng.random::<f32>();
            }
            None
        }
    }
}

/// Draw from softmax(logits); returns the action and its log-probability.
pub fn sample_categorical(logits: &[f32], rng: &mut crate::seeds::Rng) -> (usize, f32) {
    use rand::RngExt;
    let max = logits.iter().fold(f32::NEG_INFINITY, |a, b| a.max(*b)) as f64;
    let z: f64 = logits.iter().map(|l| (*l as f64 - max).exp()).sum();
    let u: f64 = rng.random::<f64>() * z;
    let mut acc = 0.0;
    let mut a = logits.len() - 1;
    for (i, l) in logits.iter().enumerate() {
        acc += (*l as f64 - max).exp();
        if u < acc {
            a = i;
            break;
        }
    }
    (a, (logits[a] as f64 - max - z.ln()) as f32)
}

/// Draw `mean + exp(log_std) * N(0, 1)` per dimension into `out`; returns the log-probability.
pub fn sample_gaussian(mean: &[f32], log_std: &[f32], rng: &mut crate::seeds::Rng, out: &mut [f32]) -> f32 {
    use rand_distr::{Distribution, StandardNormal};
    let mut logp = 0.0f64;
    for d in 0..mean.len() {
        let eps: f64 = StandardNormal.sample(rng);
        out[d] = (mean[d] as f64 + (log_std[d] as f64).exp() * eps) as f32;
        logp += -0.5 * eps * eps - log_std[d] as f64 - 0.5 * (2.0 * std::f64::consts::PI).ln();
    }
    logp as f32
}

/// Index of the largest value, the first one on ties (as numpy and torch do).
pub fn argmax(v: &[f32]) -> usize {
    let mut best = 0;
    for (i, x) in v.iter().enumerate() {
        if *x > v[best] {
            best = i;
        }
    }
    best
}
