//! The distillation dataset: states visited by the modified policy, with its Layer-M
//! activations and action outputs there.

use crate::envs::{make, Action, EnvError, Space};
use crate::nn::{Dense, ReluNet};
use crate::policy::{argmax, sample_categorical, sample_gaussian, PolicyFile, PolicyNet};
use crate::seeds;

/// Rows of visited states with the policy's Layer-M activations and outputs.
#[derive(Clone, Debug, Default)]
pub struct Dataset {
    pub state_dim: usize,
    pub layer_m: usize,
    pub outputs: usize,
    /// `[n × state_dim]`
    pub states: Vec<f32>,
    /// `[n × layer_m]`
    pub activations: Vec<f32>,
    /// `[n × outputs]` (logits or means)
    pub action_outputs: Vec<f32>,
}

/// What is wrong with a policy given as "modified".
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    #[error("{0}")]
    NotModified(String),
    #[error(transparent)]
    Env(#[from] EnvError),
}

impl Dataset {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.states.len() / self.state_dim.max(1)
    }
    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }
    /// Layer-M neurons that are zero on every state (they get no MAGNet).
    pub fn dead_neurons(&self) -> Vec<usize> {
        (0..self.layer_m)
            .filter(|&i| self.activations.iter().skip(i).step_by(self.layer_m).all(|v| *v <= 0.0))
            .collect()
    }
}

/// The body (state -> Layer-M activations) and head (Layer-M -> outputs) of a modified policy.
pub fn split_modified(policy: &PolicyFile) -> Result<(ReluNet, Dense), DatasetError> {
    let bad = |m: &str| DatasetError::NotModified(format!("not a modified policy: {m}"));
    let m = policy.layer_m.ok_or_else(|| bad("it has no Layer-M (train it with --layer-m M)"))?;
    let net = match &policy.net {
        PolicyNet::Relu(n) => n,
        PolicyNet::Magnets(_) => return Err(bad("it is already a MAGNets policy")),
    };
    let (body, head) = net.split_last().ok_or_else(|| bad("it has a single layer"))?;
    if body.out_dim() != m || head.in_dim() != m || !body.layers().last().expect("non-empty").relu {
        return Err(bad(&format!("its second-to-last layer is not a ReLU Layer-M of {m} units")));
    }
    Ok((body, head))
}

/// Run `det` deterministic and `stoch` sampled episodes of the modified `policy` (episode e
/// from `reset(seed + e)`) and record every visited state.
pub fn collect(
    policy: &PolicyFile,
    env_id: &str,
    det: usize,
    stoch: usize,
    seed: u64,
) -> Result<Dataset, DatasetError> {
    let (body, head) = split_modified(policy)?;
    let mut env = make(env_id)?;
    let spec = env.spec().clone();
    let (mut wb, mut h, mut out) = (body.workspace(), vec![0.0f32; body.out_dim()], vec![0.0f32; head.out_dim()]);
    let mut ds =
        Dataset { state_dim: spec.obs_dim(), layer_m: body.out_dim(), outputs: head.out_dim(), ..Default::default() };
    let mut rng = seeds::stream(seed, seeds::DATASET);
    let mut act = vec![0.0f32; spec.action_space.num_outputs()];
    for e in 0..det + stoch {
        let sample = e >= det;
        let mut obs = env.reset(Some(seed + e as u64));
        loop {
            body.forward(&obs, &mut wb, &mut h);
            head.forward(&h, &mut out);
            ds.states.extend_from_slice(&obs);
            ds.activations.extend_from_slice(&h);
            ds.action_outputs.extend_from_slice(&out);
            let step = match &spec.action_space {
                Space::Discrete(_) => {
                    let a = if sample { sample_categorical(&out, &mut rng).0 } else { argmax(&out) };
                    env.step_into(Action::Discrete(a as i64), &mut obs)?
                }
                Space::Box(b) => {
                    match (&policy.log_std, sample) {
                        (Some(ls), true) => {
                            sample_gaussian(&out, ls, &mut rng, &mut act);
                        }
                        _ => act.copy_from_slice(&out),
                    }
                    for ((v, lo), hi) in act.iter_mut().zip(&b.low).zip(&b.high) {
                        *v = v.clamp(*lo, *hi);
                    }
                    env.step_into(Action::Continuous(&act), &mut obs)?
                }
            };
            if step.terminated || step.truncated {
                break;
            }
        }
    }
    Ok(ds)
}
