//! The native learning engine: PPO's update for small dense networks without a framework —
//! batch forward, hand-derived loss gradients, backward, global-norm clipping and Adam, all in
//! preallocated buffers. burn computes the same update through autodiff (`engine = "burn"`);
//! here it runs several times faster on the small networks PPO trains (one minibatch of a
//! 64 × 64 actor and critic in tens of microseconds instead of about a millisecond, where
//! burn's per-operation dispatch and autodiff bookkeeping dominate). (Running the actor's and
//! the critic's steps side by side on two cores was measured slower: a rayon join per minibatch
//! costs more than the tens of microseconds it would save.)

mod adam;
pub mod loss;
pub mod mlp;

pub use adam::Adam;
pub use mlp::{Grads, Hidden, Layer, Mlp, Tape};

use super::learner::{Learner, LearnerState, MiniBatch, PiSettings, PiStep};
use super::loss::SDE_EPS;
use crate::nn::ReluNet;
use loss::{PolicyStats, Surrogate};

/// The optimizers' ε (as the burn engine's `AdamConfig::with_epsilon(1e-5)`).
const ADAM_EPS: f32 = 1e-5;

/// How the actor's outputs become a distribution over actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActorHead {
    /// Logits of a categorical distribution.
    Categorical,
    /// Means of a diagonal Gaussian with a state-independent log-std per dimension.
    Gaussian,
    /// Means of gSDE's Gaussian, whose variance comes from the head's input (the latent).
    StateDependent,
}

/// The actor: its network, log-std, optimizer and buffers.
pub struct NativeActor {
    mlp: Mlp,
    head: ActorHead,
    log_std: Vec<f32>,
    adam: Adam,
    tape: Tape,
    grads: Grads,
    d_log_std: Vec<f32>,
}

/// The critic: its network, optimizer and buffers.
pub struct NativeCritic {
    mlp: Mlp,
    adam: Adam,
    tape: Tape,
    grads: Grads,
}

/// The native engine.
pub struct NativeLearner {
    actor: NativeActor,
    critic: NativeCritic,
}

/// The factor that brings a gradient of squared norm `norm_sq` down to `max_norm` (PyTorch's
/// `clip_grad_norm_`, as the burn engine clips), 1 when it is within.
fn clip_scale(norm_sq: f64, max_norm: f64) -> f32 {
    let norm = norm_sq.sqrt();
    if max_norm <= 0.0 || norm <= max_norm {
        1.0
    } else {
        (max_norm / (norm + 1e-6)) as f32
    }
}

/// The step a policy loss allows: taken unless the KL early stop applies.
fn pi_step_of(stats: PolicyStats, s: &PiSettings) -> PiStep {
    let stepped = s.kl_stop.is_none_or(|limit| stats.approx_kl <= limit);
    PiStep { loss: stats.loss, approx_kl: stats.approx_kl, entropy: stats.entropy, clip_frac: stats.clip_frac, stepped }
}

impl NativeActor {
    /// An actor from its IR network (ReLU hidden layers), head and initial log-std.
    pub fn new(net: &ReluNet, head: ActorHead, log_std: Vec<f32>, adam: Option<Adam>) -> Self {
        let mlp = Mlp::from_ir(net, Hidden::Relu);
        let lengths = mlp.layers.iter().flat_map(|l| [l.w.len(), l.b.len()]).chain([log_std.len()]);
        let adam = adam.unwrap_or_else(|| Adam::new(lengths, ADAM_EPS));
        let grads = mlp.zero_grads();
        NativeActor { d_log_std: vec![0.0; log_std.len()], mlp, head, log_std, adam, tape: Tape::default(), grads }
    }

    /// The loss on `batch` and its gradient with respect to the outputs (left in the tape).
    fn evaluate(&mut self, batch: &MiniBatch, s: &PiSettings) -> PolicyStats {
        let surrogate = Surrogate { old_logp: &batch.old_logp, adv: &batch.adv, clip: s.clip, ent_coef: s.ent_coef };
        self.mlp.forward(&batch.obs, batch.rows, &mut self.tape);
        let (out, latent, d_out) = self.tape.for_loss(&self.mlp);
        let (ls, d_ls, actions) = (&self.log_std, &mut self.d_log_std, &batch.actions);
        match self.head {
            ActorHead::Categorical => loss::categorical(out, actions, &surrogate, d_out),
            ActorHead::Gaussian => loss::gaussian(out, ls, actions, &surrogate, d_out, d_ls),
            ActorHead::StateDependent => loss::sde(out, latent, ls, actions, SDE_EPS as f64, &surrogate, d_out, d_ls),
        }
    }

    /// Backpropagate the last `evaluate`; returns the gradient's squared norm.
    fn backward(&mut self, batch: &MiniBatch) -> f64 {
        self.mlp.backward(&batch.obs, &mut self.tape, &mut self.grads);
        self.grads.norm_sq() + self.d_log_std.iter().map(|g| (*g as f64).powi(2)).sum::<f64>()
    }

    /// An Adam step with the gradients times `scale`.
    fn apply(&mut self, lr: f64, scale: f32) {
        let params = self.mlp.params_mut().chain(std::iter::once(self.log_std.as_mut_slice()));
        let grads = self.grads.slices().chain(std::iter::once(self.d_log_std.as_slice()));
        self.adam.step(lr, scale, params, grads);
    }

    /// Backpropagate the last `evaluate`, clip the gradient's norm, take an Adam step.
    fn step(&mut self, batch: &MiniBatch, lr: f64, max_grad_norm: f64) {
        let norm_sq = self.backward(batch);
        self.apply(lr, clip_scale(norm_sq, max_grad_norm));
    }

    /// The loss on `batch` and its gradient with respect to every parameter, flattened in
    /// order: per layer the weights (input-major) then the biases, then the log-std. (What a
    /// step would apply before clipping; the tests hold it against burn's autodiff.)
    pub fn gradients(&mut self, batch: &MiniBatch, s: &PiSettings) -> (PiStep, Vec<f32>) {
        let pi = pi_step_of(self.evaluate(batch, s), s);
        self.backward(batch);
        let flat = self.grads.slices().chain(std::iter::once(self.d_log_std.as_slice())).flatten().copied().collect();
        (pi, flat)
    }

    /// One policy step (or none, past the KL early stop).
    fn pi_step(&mut self, batch: &MiniBatch, s: &PiSettings) -> PiStep {
        let pi = pi_step_of(self.evaluate(batch, s), s);
        if pi.stepped {
            self.step(batch, s.lr, s.max_grad_norm);
        }
        pi
    }
}

impl NativeCritic {
    /// A critic from its IR network (hidden layers ReLU, or tanh).
    pub fn new(net: &ReluNet, hidden: Hidden, adam: Option<Adam>) -> Self {
        let mlp = Mlp::from_ir(net, hidden);
        let lengths = mlp.layers.iter().flat_map(|l| [l.w.len(), l.b.len()]);
        let adam = adam.unwrap_or_else(|| Adam::new(lengths, ADAM_EPS));
        let grads = mlp.zero_grads();
        NativeCritic { mlp, adam, tape: Tape::default(), grads }
    }

    /// The value loss on `batch` and its gradient, flattened as `NativeActor::gradients`.
    pub fn gradients(&mut self, batch: &MiniBatch) -> (f64, Vec<f32>) {
        let (loss, _) = self.loss_and_backward(batch);
        (loss, self.grads.slices().flatten().copied().collect())
    }

    /// The value loss on `batch` and its gradient; returns the loss and the squared norm.
    fn loss_and_backward(&mut self, batch: &MiniBatch) -> (f64, f64) {
        self.loss_and_backward_on(batch, &batch.returns)
    }

    /// The value loss of `batch`'s states against `returns`, and its gradient.
    fn loss_and_backward_on(&mut self, batch: &MiniBatch, returns: &[f32]) -> (f64, f64) {
        self.mlp.forward(&batch.obs, batch.rows, &mut self.tape);
        let (values, _, d_values) = self.tape.for_loss(&self.mlp);
        let loss = loss::value(values, returns, d_values);
        self.mlp.backward(&batch.obs, &mut self.tape, &mut self.grads);
        (loss, self.grads.norm_sq())
    }

    /// One value step on `batch`; returns the loss before it.
    fn v_step(&mut self, batch: &MiniBatch, lr: f64, max_grad_norm: f64) -> f64 {
        self.v_step_on(batch, &batch.returns, lr, max_grad_norm)
    }

    /// One value step regressing `batch`'s states on `returns` (a cost critic's cost returns);
    /// returns the loss before it.
    pub fn v_step_on(&mut self, batch: &MiniBatch, returns: &[f32], lr: f64, max_grad_norm: f64) -> f64 {
        let (loss, norm_sq) = self.loss_and_backward_on(batch, returns);
        let scale = clip_scale(norm_sq, max_grad_norm);
        self.adam.step(lr, scale, self.mlp.params_mut(), self.grads.slices());
        loss
    }

    /// The network in the IR (tanh hidden layers written linear).
    pub fn to_ir(&self) -> ReluNet {
        self.mlp.to_ir()
    }

    /// The optimizer's state.
    pub fn adam(&self) -> &Adam {
        &self.adam
    }
}

impl NativeLearner {
    /// The engine for these networks (from a checkpoint's optimizer states, or fresh).
    pub fn new(actor: NativeActor, critic: NativeCritic) -> Self {
        NativeLearner { actor, critic }
    }
}

impl Learner for NativeLearner {
    fn pi_step(&mut self, batch: &MiniBatch, s: &PiSettings) -> PiStep {
        self.actor.pi_step(batch, s)
    }

    fn v_step(&mut self, batch: &MiniBatch, lr: f64, max_grad_norm: f64) -> f64 {
        self.critic.v_step(batch, lr, max_grad_norm)
    }

    /// With `joint_clip`, SB3's step: the actor's gradient and the critic's times `vf_coef` are
    /// clipped together to `max_grad_norm`, then each network takes its Adam step (one Adam
    /// over both networks' parameters is the same, parameter by parameter, when the learning
    /// rates are equal).
    fn pi_v_step(&mut self, batch: &MiniBatch, s: &PiSettings, v_lr: f64) -> (PiStep, f64) {
        let pi = pi_step_of(self.actor.evaluate(batch, s), s);
        if !pi.stepped {
            return (pi, f64::NAN);
        }
        let Some(vf_coef) = s.joint_clip else {
            self.actor.step(batch, s.lr, s.max_grad_norm);
            return (pi, self.critic.v_step(batch, v_lr, s.max_grad_norm));
        };
        let actor_sq = self.actor.backward(batch);
        let (v_loss, critic_sq) = self.critic.loss_and_backward(batch);
        let scale = clip_scale(actor_sq + vf_coef * vf_coef * critic_sq, s.max_grad_norm);
        self.actor.apply(s.lr, scale);
        self.critic.adam.step(v_lr, scale * vf_coef as f32, self.critic.mlp.params_mut(), self.critic.grads.slices());
        (pi, v_loss)
    }

    fn actor_ir(&self) -> ReluNet {
        self.actor.mlp.to_ir()
    }

    fn critic_ir(&self) -> ReluNet {
        self.critic.mlp.to_ir()
    }

    fn log_std(&self) -> Option<Vec<f32>> {
        (self.actor.head != ActorHead::Categorical).then(|| self.actor.log_std.clone())
    }

    fn state(&self) -> LearnerState {
        LearnerState::Native { pi_adam: self.actor.adam.clone(), v_adam: self.critic.adam.clone() }
    }
}
