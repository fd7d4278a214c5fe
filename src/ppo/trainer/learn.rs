//! Learning from a rollout: the clipped PPO policy steps (with the KL early stop) and the
//! value steps, in the Spinning Up style (full batch) or the minibatch style (SB3, CleanRL),
//! with gradients clipped by their global norm.

use super::Trainer;
use super::UpdateMetrics;
use crate::envs::Space;
use crate::ppo::config::UpdateStyle;
use crate::ppo::loss::{categorical_logp, clipped_surrogate, gaussian_logp, sde_logp, value_loss};
use crate::ppo::model::{to_vec, Actor, Mlp};
use burn::module::ParamId;
use burn::optim::GradientsParams;
use burn::tensor::{Tensor, TensorData};
use rand::seq::SliceRandom;

/// What one policy step measured (before the step).
struct PiStep {
    loss: f64,
    approx_kl: f64,
    entropy: f64,
    clip_frac: f64,
    /// Whether the step was taken (false: the KL early stop).
    stepped: bool,
}

impl PiStep {
    /// Put the step's statistics into the update's metrics.
    fn record(&self, m: &mut UpdateMetrics) {
        m.pi_loss = self.loss;
        m.approx_kl = self.approx_kl;
        m.entropy = self.entropy;
        m.clip_frac = self.clip_frac;
    }
}

impl UpdateMetrics {
    /// All zero but the learning rate.
    fn empty(pi_lr: f64) -> Self {
        UpdateMetrics {
            update: 0,
            steps: 0,
            wall_s: 0.0,
            mean_return: 0.0,
            mean_length: 0.0,
            episodes: 0,
            pi_loss: 0.0,
            v_loss: 0.0,
            approx_kl: 0.0,
            entropy: 0.0,
            clip_frac: 0.0,
            pi_lr,
            pi_steps: 0,
        }
    }
}

impl Trainer {
    /// Tensors of the rollout rows `idx`: obs, action encoding, old log-probs, advantages, returns.
    fn batch(&self, idx: &[usize], normalize_adv: bool) -> Batch {
        let od = self.spec.obs_dim();
        let b = &self.buf;
        let n = idx.len();
        let mut obs = Vec::with_capacity(n * od);
        for &k in idx {
            obs.extend_from_slice(&b.obs[k * od..(k + 1) * od]);
        }
        let (acts, width) = match &self.spec.action_space {
            Space::Discrete(a) => {
                let mut one_hot = vec![0.0f32; n * a];
                for (j, &k) in idx.iter().enumerate() {
                    one_hot[j * a + b.actions[k] as usize] = 1.0;
                }
                (one_hot, *a)
            }
            Space::Box(bx) => {
                let ad = bx.dim();
                let mut v = Vec::with_capacity(n * ad);
                for &k in idx {
                    v.extend_from_slice(&b.actions[k * ad..(k + 1) * ad]);
                }
                (v, ad)
            }
        };
        let mut adv: Vec<f32> = idx.iter().map(|&k| b.advantages[k]).collect();
        if normalize_adv && n > 1 {
            let mean = adv.iter().map(|v| *v as f64).sum::<f64>() / n as f64;
            let var = adv.iter().map(|v| (*v as f64 - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            let sd = var.sqrt() + 1e-8;
            adv.iter_mut().for_each(|v| *v = ((*v as f64 - mean) / sd) as f32);
        }
        let d = &self.device;
        let t1 = |v: Vec<f32>| Tensor::<1>::from_data(TensorData::new(v, [n]), d);
        Batch {
            obs: Tensor::<2>::from_data(TensorData::new(obs, [n, od]), d),
            actions: Tensor::<2>::from_data(TensorData::new(acts, [n, width]), d),
            old_logp: t1(idx.iter().map(|&k| b.logp[k]).collect()),
            adv: t1(adv),
            ret: t1(idx.iter().map(|&k| b.returns[k]).collect()),
        }
    }

    /// One policy gradient step on `batch`, unless the approximate KL already passed the
    /// early-stop bound (then `stepped` is false and nothing changes).
    fn pi_step(&mut self, batch: &Batch, lr: f64, clip: f32, check_kl: bool) -> PiStep {
        let (logp, entropy) = match &self.actor.log_std {
            None => categorical_logp(self.actor.mlp.forward(batch.obs.clone()), batch.actions.clone()),
            Some(ls) if self.cfg.use_sde => {
                let (latent, means) = self.actor.mlp.forward_latent(batch.obs.clone(), self.actor.mlp.layers.len() - 1);
                sde_logp(means, latent, ls.val(), batch.actions.clone())
            }
            Some(ls) => gaussian_logp(self.actor.mlp.forward(batch.obs.clone()), ls.val(), batch.actions.clone()),
        };
        let (surrogate, kl, clip_frac) = clipped_surrogate(logp, batch.old_logp.clone(), batch.adv.clone(), clip);
        let approx_kl = scalar(kl);
        let loss = surrogate - entropy.clone().mul_scalar(self.cfg.ent_coef as f32);
        let mut step = PiStep {
            loss: scalar(loss.clone().detach()),
            approx_kl,
            entropy: scalar(entropy.detach()),
            clip_frac: scalar(clip_frac),
            stepped: false,
        };
        if check_kl && self.cfg.target_kl > 0.0 && approx_kl > 1.5 * self.cfg.target_kl {
            return step;
        }
        let mut grads = GradientsParams::from_grads(loss.backward(), &self.actor);
        clip_global_norm(&mut grads, &actor_params(&self.actor), self.cfg.max_grad_norm);
        self.actor = self.pi_opt.step(lr, self.actor.clone(), grads);
        step.stepped = true;
        step
    }

    /// One value gradient step on `batch`; returns the value loss before it.
    fn v_step(&mut self, batch: &Batch, lr: f64) -> f64 {
        let loss = value_loss(self.critic.forward(batch.obs.clone()), batch.ret.clone());
        let loss_v = scalar(loss.clone().detach());
        let mut grads = GradientsParams::from_grads(loss.backward(), &self.critic);
        clip_global_norm(&mut grads, &mlp_params(&self.critic), self.cfg.max_grad_norm);
        self.critic = self.v_opt.step(lr, self.critic.clone(), grads);
        loss_v
    }

    /// The update of one rollout in the configured style; metrics of the last policy step.
    pub(super) fn learn(&mut self, frac: f64) -> UpdateMetrics {
        let n = self.cfg.steps_per_update();
        let (pi_lr, v_lr) = (self.cfg.pi_lr * frac, self.cfg.v_lr * frac);
        let clip = (self.cfg.clip * if self.cfg.linear_schedule { frac.max(1e-8) } else { 1.0 }) as f32;
        let mut m = UpdateMetrics::empty(pi_lr);
        match self.cfg.style {
            UpdateStyle::Spinup => {
                let all: Vec<usize> = (0..n).collect();
                let batch = self.batch(&all, true);
                for _ in 0..self.cfg.train_pi_iters {
                    let step = self.pi_step(&batch, pi_lr, clip, true);
                    step.record(&mut m);
                    if !step.stepped {
                        break;
                    }
                    m.pi_steps += 1;
                }
                for _ in 0..self.cfg.train_v_iters {
                    m.v_loss = self.v_step(&batch, v_lr);
                }
            }
            UpdateStyle::Minibatch => {
                let mut idx: Vec<usize> = (0..n).collect();
                'epochs: for _ in 0..self.cfg.n_epochs {
                    idx.shuffle(&mut self.rng);
                    for chunk in idx.chunks(self.cfg.batch_size) {
                        let batch = self.batch(chunk, true);
                        let step = self.pi_step(&batch, pi_lr, clip, true);
                        step.record(&mut m);
                        if !step.stepped {
                            break 'epochs;
                        }
                        m.pi_steps += 1;
                        m.v_loss = self.v_step(&batch, v_lr);
                    }
                }
            }
        }
        m
    }
}

struct Batch {
    obs: Tensor<2>,
    actions: Tensor<2>,
    old_logp: Tensor<1>,
    adv: Tensor<1>,
    ret: Tensor<1>,
}

fn scalar(t: Tensor<1>) -> f64 {
    to_vec(t)[0] as f64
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
