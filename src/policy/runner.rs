//! Running a policy: its outputs and deterministic action for one state, allocation-free.

use super::{PolicyFile, PolicyNet};
use crate::envs::Space;
use crate::nn::{ReluNet, Workspace};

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

impl<'a> PolicyRunner<'a> {
    /// A runner of `policy` with its buffers.
    pub fn new(policy: &'a PolicyFile) -> Self {
        // MAGNets run as their flattened network: one pass of a few small layers costs less
        // than a pass per MAGNet, and gives the same outputs (the added terms are exact zeros).
        let flat = match &policy.net {
            PolicyNet::Relu(_) | PolicyNet::Tree(_) => None,
            PolicyNet::Magnets(m) => Some(m.flatten().expect("MAGNets of a policy file flatten")),
        };
        let ws = match (&policy.net, &flat) {
            (_, Some(f)) => f.workspace(),
            (PolicyNet::Relu(n), None) => n.workspace(),
            (PolicyNet::Magnets(m), None) => m.workspace(),
            (PolicyNet::Tree(_), None) => Workspace::default(),
        };
        PolicyRunner { policy, flat, ws, out: vec![0.0; policy.out_dim()] }
    }

    /// The action outputs (logits or means) for `obs`.
    pub fn outputs(&mut self, obs: &[f32]) -> &[f32] {
        match (&self.policy.net, &self.flat) {
            (_, Some(f)) => f.forward(obs, &mut self.ws, &mut self.out),
            (PolicyNet::Relu(n), None) => n.forward(obs, &mut self.ws, &mut self.out),
            (PolicyNet::Magnets(m), None) => m.forward(obs, &mut self.ws, &mut self.out),
            (PolicyNet::Tree(t), None) => t.forward(obs, &mut self.out),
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
