//! The burn learning engine (`ppo.engine = "burn"`): PPO's update through burn's autodiff and
//! Adam on the `flex` CPU backend. The reference the native engine is held to; slower on the
//! small networks PPO trains, where each minibatch is a few hundred dispatched operations.

use super::learner::{Learner, LearnerState, MiniBatch, PiSettings, PiStep};
use super::loss::{categorical_logp, clipped_surrogate, gaussian_logp, sde_logp, value_loss};
use super::model::{to_vec, Actor, Mlp};
use super::PpoError;
use crate::nn::ReluNet;
use burn::module::{Param, ParamId};
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Device, Tensor, TensorData};

/// The actor and the critic as burn modules, with their optimizers.
pub struct BurnLearner {
    device: Device,
    actor: Actor,
    critic: Mlp,
    pi_opt: burn::optim::ModuleOptimizer,
    v_opt: burn::optim::ModuleOptimizer,
    /// Discrete actions: their number (the batch's actions become one-hot rows).
    discrete: Option<usize>,
    use_sde: bool,
}

/// A minibatch as burn tensors.
struct Batch {
    obs: Tensor<2>,
    actions: Tensor<2>,
    old_logp: Tensor<1>,
    adv: Tensor<1>,
    ret: Tensor<1>,
}

fn adam() -> AdamConfig {
    AdamConfig::new().with_epsilon(1e-5)
}

fn scalar(t: Tensor<1>) -> f64 {
    to_vec(t)[0] as f64
}

impl BurnLearner {
    /// The engine for the IR networks `actor` (with `log_std` for a Gaussian head) and `critic`;
    /// `state` restores a checkpoint's parameter ids and optimizers.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        actor: &ReluNet,
        log_std: Option<Vec<f32>>,
        critic: &ReluNet,
        critic_tanh: bool,
        discrete: Option<usize>,
        use_sde: bool,
        state: Option<LearnerState>,
    ) -> Result<Self, PpoError> {
        let device = Device::flex().autodiff();
        let log_std_param = |v: Vec<f32>| {
            let n = v.len();
            Param::from_tensor(Tensor::<1>::from_data(TensorData::new(v, [n]), &device))
        };
        let (mut actor_m, mut critic_m) = (Mlp::from_ir(actor, &device), Mlp::from_ir(critic, &device));
        critic_m.tanh = critic_tanh;
        let mut log_std = log_std.map(log_std_param);
        let (mut pi_opt, mut v_opt) = (adam().init(), adam().init());
        match state {
            None => {}
            Some(LearnerState::Burn { actor_ids, log_std_id, critic_ids, pi_opt: pi, v_opt: v }) => {
                actor_m = Mlp::from_ir_with_ids(actor, &actor_ids, &device);
                critic_m = Mlp::from_ir_with_ids(critic, &critic_ids, &device);
                critic_m.tanh = critic_tanh;
                if let (Some(p), Some(id)) = (&mut log_std, log_std_id) {
                    p.id = ParamId::from(id);
                }
                let load = |bytes: Vec<u8>| {
                    adam()
                        .init()
                        .from_bytes(burn::tensor::Bytes::from_bytes_vec(bytes))
                        .map_err(|e| PpoError::Config(format!("checkpoint optimizer state: {e:?}")))
                };
                (pi_opt, v_opt) = (load(pi)?, load(v)?);
            }
            Some(LearnerState::Native { .. }) => {
                return Err(PpoError::Config(
                    "the checkpoint was trained with ppo.engine = \"native\"; resume it with that engine".into(),
                ))
            }
        }
        let actor = Actor { mlp: actor_m, log_std };
        Ok(BurnLearner { device, actor, critic: critic_m, pi_opt, v_opt, discrete, use_sde })
    }

    fn tensors(&self, b: &MiniBatch) -> Batch {
        let (n, d) = (b.rows, &self.device);
        let od = b.obs.len() / n;
        let (actions, width) = match self.discrete {
            Some(a) => {
                let mut one_hot = vec![0.0f32; n * a];
                for (j, act) in b.actions.iter().enumerate() {
                    one_hot[j * a + *act as usize] = 1.0;
                }
                (one_hot, a)
            }
            None => (b.actions.clone(), b.actions.len() / n),
        };
        let t1 = |v: &[f32]| Tensor::<1>::from_data(TensorData::new(v.to_vec(), [n]), d);
        Batch {
            obs: Tensor::<2>::from_data(TensorData::new(b.obs.clone(), [n, od]), d),
            actions: Tensor::<2>::from_data(TensorData::new(actions, [n, width]), d),
            old_logp: t1(&b.old_logp),
            adv: t1(&b.adv),
            ret: t1(&b.returns),
        }
    }
}

impl Learner for BurnLearner {
    fn pi_step(&mut self, batch: &MiniBatch, s: &PiSettings) -> PiStep {
        let batch = self.tensors(batch);
        let (logp, entropy) = match &self.actor.log_std {
            None => categorical_logp(self.actor.mlp.forward(batch.obs.clone()), batch.actions.clone()),
            Some(ls) if self.use_sde => {
                let (latent, means) = self.actor.mlp.forward_latent(batch.obs.clone(), self.actor.mlp.layers.len() - 1);
                sde_logp(means, latent, ls.val(), batch.actions.clone())
            }
            Some(ls) => gaussian_logp(self.actor.mlp.forward(batch.obs.clone()), ls.val(), batch.actions.clone()),
        };
        let (surrogate, kl, clip_frac) = clipped_surrogate(logp, batch.old_logp, batch.adv, s.clip as f32);
        let approx_kl = scalar(kl);
        let loss = surrogate - entropy.clone().mul_scalar(s.ent_coef as f32);
        let mut step = PiStep {
            loss: scalar(loss.clone().detach()),
            approx_kl,
            entropy: scalar(entropy.detach()),
            clip_frac: scalar(clip_frac),
            stepped: false,
        };
        if s.kl_stop.is_some_and(|limit| approx_kl > limit) {
            return step;
        }
        let mut grads = GradientsParams::from_grads(loss.backward(), &self.actor);
        clip_global_norm(&mut grads, &actor_params(&self.actor), s.max_grad_norm);
        self.actor = self.pi_opt.step(s.lr, self.actor.clone(), grads);
        step.stepped = true;
        step
    }

    fn v_step(&mut self, batch: &MiniBatch, lr: f64, max_grad_norm: f64) -> f64 {
        let batch = self.tensors(batch);
        let loss = value_loss(self.critic.forward(batch.obs), batch.ret);
        let loss_v = scalar(loss.clone().detach());
        let mut grads = GradientsParams::from_grads(loss.backward(), &self.critic);
        clip_global_norm(&mut grads, &mlp_params(&self.critic), max_grad_norm);
        self.critic = self.v_opt.step(lr, self.critic.clone(), grads);
        loss_v
    }

    fn actor_ir(&self) -> ReluNet {
        self.actor.mlp.to_ir(None)
    }

    fn critic_ir(&self) -> ReluNet {
        self.critic.to_ir(None)
    }

    fn log_std(&self) -> Option<Vec<f32>> {
        self.actor.log_std.as_ref().map(|p| to_vec(p.val()))
    }

    fn state(&self) -> LearnerState {
        LearnerState::Burn {
            actor_ids: self.actor.mlp.param_ids(),
            log_std_id: self.actor.log_std.as_ref().map(|p| p.id.val()),
            critic_ids: self.critic.param_ids(),
            pi_opt: self.pi_opt.into_bytes().expect("optimizer state serializes").to_vec(),
            v_opt: self.v_opt.into_bytes().expect("optimizer state serializes").to_vec(),
        }
    }
}

enum AnyParam {
    W(ParamId),
    B(ParamId),
}

fn mlp_params(mlp: &Mlp) -> Vec<AnyParam> {
    let mut v = Vec::new();
    for l in &mlp.layers {
        v.push(AnyParam::W(l.weight.id));
        if let Some(b) = &l.bias {
            v.push(AnyParam::B(b.id));
        }
    }
    v
}

fn actor_params(actor: &Actor) -> Vec<AnyParam> {
    let mut v = mlp_params(&actor.mlp);
    if let Some(ls) = &actor.log_std {
        v.push(AnyParam::B(ls.id));
    }
    v
}

/// Scale all gradients together so that their global L2 norm is at most `max_norm`
/// (as PyTorch's `clip_grad_norm_`; burn's own clipping is per tensor).
fn clip_global_norm(grads: &mut GradientsParams, params: &[AnyParam], max_norm: f64) {
    if max_norm <= 0.0 {
        return;
    }
    let mut sq = 0.0f64;
    for p in params {
        sq += match p {
            AnyParam::W(id) => grads.get::<2>(*id).map_or(0.0, |g| scalar(g.powi_scalar(2).sum())),
            AnyParam::B(id) => grads.get::<1>(*id).map_or(0.0, |g| scalar(g.powi_scalar(2).sum())),
        };
    }
    let norm = sq.sqrt();
    if norm <= max_norm {
        return;
    }
    let coef = (max_norm / (norm + 1e-6)) as f32;
    for p in params {
        match p {
            AnyParam::W(id) => {
                if let Some(g) = grads.remove::<2>(*id) {
                    grads.register(*id, g.mul_scalar(coef));
                }
            }
            AnyParam::B(id) => {
                if let Some(g) = grads.remove::<1>(*id) {
                    grads.register(*id, g.mul_scalar(coef));
                }
            }
        }
    }
}
