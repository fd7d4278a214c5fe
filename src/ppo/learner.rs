//! What PPO's update asks of a learning engine: one policy step and one value step on a
//! minibatch, the networks in the IR, and the state a checkpoint keeps. Two engines implement
//! it: `native` (hand-written forward, backward and Adam for small dense networks, the default)
//! and `burn` (the same update through burn's autodiff, its reference).

use crate::nn::ReluNet;
use serde::{Deserialize, Serialize};

/// One minibatch of the rollout, gathered into contiguous rows.
#[derive(Clone, Debug, Default)]
pub struct MiniBatch {
    pub rows: usize,
    /// `[rows × obs_dim]`, normalized as the networks see them.
    pub obs: Vec<f32>,
    /// `[rows × act_dim]`: discrete actions as their index, continuous ones as sampled.
    pub actions: Vec<f32>,
    pub old_logp: Vec<f32>,
    /// Advantages (normalized over the minibatch).
    pub adv: Vec<f32>,
    pub returns: Vec<f32>,
    /// PPO-Lagrangian: the cost returns of the same rows.
    pub cost_returns: Vec<f32>,
}

/// The settings of one policy step.
#[derive(Clone, Copy, Debug)]
pub struct PiSettings {
    pub lr: f64,
    pub clip: f64,
    pub ent_coef: f64,
    /// Skip the step when the approximate KL already passed this (1.5 × target; none: never).
    pub kl_stop: Option<f64>,
    pub max_grad_norm: f64,
    /// Clip the actor's and the critic's gradients together, the critic's weighted by this
    /// (`vf_coef`), in `pi_v_step`; none: each on its own.
    pub joint_clip: Option<f64>,
}

/// What one policy step measured (before the step).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PiStep {
    pub loss: f64,
    pub approx_kl: f64,
    pub entropy: f64,
    pub clip_frac: f64,
    /// Whether the step was taken (false: the KL early stop).
    pub stepped: bool,
}

/// The engine's parameters and optimizer states, as a checkpoint keeps them.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LearnerState {
    Native {
        pi_adam: super::native::Adam,
        v_adam: super::native::Adam,
    },
    Burn {
        /// burn's parameter ids (weight, bias per layer) and its serialized Adam states.
        actor_ids: Vec<u64>,
        log_std_id: Option<u64>,
        critic_ids: Vec<u64>,
        pi_opt: Vec<u8>,
        v_opt: Vec<u8>,
    },
}

/// A PPO learning engine: the actor and the critic with their optimizers.
pub trait Learner: Send {
    /// One policy-gradient step on `batch` (unless the KL early stop applies).
    fn pi_step(&mut self, batch: &MiniBatch, s: &PiSettings) -> PiStep;
    /// One value step on `batch`; returns the value loss before it.
    fn v_step(&mut self, batch: &MiniBatch, lr: f64, max_grad_norm: f64) -> f64;
    /// A policy step and a value step on the same minibatch (the minibatch style): the value
    /// step is skipped when the policy step is (the KL early stop ends the update).
    fn pi_v_step(&mut self, batch: &MiniBatch, s: &PiSettings, v_lr: f64) -> (PiStep, f64) {
        let pi = self.pi_step(batch, s);
        let v = if pi.stepped { self.v_step(batch, v_lr, s.max_grad_norm) } else { f64::NAN };
        (pi, v)
    }
    /// The actor in the IR, on normalized inputs.
    fn actor_ir(&self) -> ReluNet;
    /// The critic in the IR (tanh hidden layers written linear).
    fn critic_ir(&self) -> ReluNet;
    /// The Gaussian actor's log-std parameters (`[A]`, or `[L × A]` for gSDE).
    fn log_std(&self) -> Option<Vec<f32>>;
    /// The optimizer state a checkpoint keeps (the networks go in as IR).
    fn state(&self) -> LearnerState;
}
