//! The PPO trainer: rollouts on a `VecEnv` with the policy in the plain-Rust IR (fast,
//! allocation-free inference), updates with burn.

use super::checkpoint::{Checkpoint, CHECKPOINT_FORMAT};
use super::config::{ObsNormalization, PpoConfig, UpdateStyle};
use super::gae::gae;
use super::loss::{categorical_logp, clipped_surrogate, gaussian_logp, sde_logp, value_loss, SDE_EPS};
use super::model::{critic, to_vec, Actor, CriticNet, GaussianNoise, Mlp};
use super::normalizer::RunningMeanStd;
use super::PpoError;
use crate::envs::{ActionBatch, EnvSpec, Space, VecEnv};
use crate::nn::ReluNet;
use crate::policy::{sample_categorical, sample_gaussian, PolicyFile, PolicyKind, PolicyNet};
use crate::seeds::{self, Rng};
use burn::module::ParamId;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Device, Tensor, TensorData};
use rand::seq::SliceRandom;
use serde::Serialize;
use std::collections::VecDeque;
use std::time::Instant;

/// What one update did.
#[derive(Clone, Debug, Serialize)]
pub struct UpdateMetrics {
    pub update: usize,
    pub steps: u64,
    pub wall_s: f64,
    /// Mean return of the last 100 finished episodes (NaN before the first).
    pub mean_return: f64,
    pub mean_length: f64,
    pub episodes: u64,
    pub pi_loss: f64,
    pub v_loss: f64,
    pub approx_kl: f64,
    pub entropy: f64,
    pub clip_frac: f64,
    pub pi_lr: f64,
    /// Policy gradient steps taken (fewer than planned after a KL early stop).
    pub pi_steps: usize,
}

/// The rollout of one update, time-major `[T × N]`.
struct Rollout {
    obs: Vec<f32>,
    raw_obs: Vec<f32>,
    actions: Vec<f32>,
    logp: Vec<f32>,
    values: Vec<f32>,
    next_values: Vec<f32>,
    rewards: Vec<f32>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    advantages: Vec<f32>,
    returns: Vec<f32>,
}

/// PPO on one env.
pub struct Trainer {
    cfg: PpoConfig,
    spec: EnvSpec,
    venv: VecEnv,
    device: Device,
    actor: Actor,
    critic: Mlp,
    pi_opt: burn::optim::ModuleOptimizer,
    v_opt: burn::optim::ModuleOptimizer,
    rng: Rng,
    norm: Option<RunningMeanStd>,
    /// Running statistics of the discounted return, for reward normalization.
    ret_norm: Option<RunningMeanStd>,
    /// Discounted return so far, per env.
    disc_return: Vec<f64>,
    buf: Rollout,
    env_actions_d: Vec<i64>,
    env_actions_c: Vec<f32>,
    ep_return: Vec<f64>,
    ep_length: Vec<u32>,
    recent: VecDeque<(f64, u32)>,
    episodes: u64,
    steps: u64,
    updates: usize,
    seed: u64,
    started: Instant,
    /// Wall seconds of earlier sessions of a resumed run.
    wall_offset: f64,
    /// gSDE noise matrices, one `[L × A]` per env (empty without `use_sde`).
    sde_theta: Vec<f32>,
}

impl Trainer {
    /// A fresh trainer; everything random derives from `seed`.
    pub fn new(env_id: &str, cfg: &PpoConfig, seed: u64) -> Result<Self, PpoError> {
        cfg.validate().map_err(PpoError::Config)?;
        let mut venv = VecEnv::new(env_id, cfg.n_envs)?;
        let spec = venv.spec().clone();
        let device = Device::flex().autodiff();
        let mut rng = seeds::stream(seed, seeds::TRAINER);
        let od = spec.obs_dim();
        let outputs = spec.action_space.num_outputs();
        let gaussian = matches!(spec.action_space, Space::Box(_)).then_some(if cfg.use_sde {
            GaussianNoise::StateDependent(cfg.log_std_init)
        } else {
            GaussianNoise::Diagonal(cfg.log_std_init)
        });
        if cfg.use_sde && gaussian.is_none() {
            return Err(PpoError::Config(format!(
                "ppo.use_sde needs a Box action space; {} has discrete actions",
                spec.id
            )));
        }
        let actor = Actor::new(od, &cfg.hidden, cfg.layer_m, outputs, gaussian, &mut rng, &device);
        let critic = critic(od, &cfg.hidden, cfg.critic_tanh(), &mut rng, &device);
        let adam = AdamConfig::new().with_epsilon(1e-5);
        venv.reset(seed);
        let n = cfg.steps_per_update();
        let ad = match &spec.action_space {
            Space::Discrete(_) => 1,
            Space::Box(b) => b.dim(),
        };
        let buf = Rollout {
            obs: vec![0.0; n * od],
            raw_obs: vec![0.0; n * od],
            actions: vec![0.0; n * ad],
            logp: vec![0.0; n],
            values: vec![0.0; n],
            next_values: vec![0.0; n],
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            advantages: vec![0.0; n],
            returns: vec![0.0; n],
        };
        Ok(Trainer {
            norm: match cfg.normalize_obs {
                ObsNormalization::None => None,
                ObsNormalization::Running => Some(RunningMeanStd::new(od)),
                ObsNormalization::Bounds => {
                    Some(RunningMeanStd::from_bounds(&spec.observation_space.low, &spec.observation_space.high))
                }
            },
            ret_norm: cfg.normalize_reward.then(|| RunningMeanStd::new(1)),
            disc_return: vec![0.0; cfg.n_envs],
            cfg: cfg.clone(),
            spec,
            venv,
            device,
            actor,
            critic,
            pi_opt: adam.init(),
            v_opt: adam.init(),
            rng,
            buf,
            env_actions_d: vec![0; cfg.n_envs],
            env_actions_c: vec![0.0; cfg.n_envs * ad],
            ep_return: vec![0.0; cfg.n_envs],
            ep_length: vec![0; cfg.n_envs],
            recent: VecDeque::with_capacity(100),
            episodes: 0,
            steps: 0,
            updates: 0,
            seed,
            started: Instant::now(),
            wall_offset: 0.0,
            sde_theta: Vec::new(),
        })
    }

    /// Freeze the run between updates.
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            format: CHECKPOINT_FORMAT.to_string(),
            env: self.spec.id.clone(),
            seed: self.seed,
            cfg: self.cfg.clone(),
            steps: self.steps,
            updates: self.updates,
            episodes: self.episodes,
            recent: self.recent.iter().copied().collect(),
            actor: self.actor.mlp.to_ir(None),
            actor_ids: self.actor.mlp.param_ids(),
            log_std: self.actor.log_std.as_ref().map(|p| to_vec(p.val())),
            log_std_id: self.actor.log_std.as_ref().map(|p| p.id.val()),
            critic: self.critic.to_ir(None),
            critic_ids: self.critic.param_ids(),
            norm: self.norm.clone(),
            ret_norm: self.ret_norm.clone(),
            rng: self.rng.clone(),
            pi_opt: self.pi_opt.into_bytes().expect("optimizer state serializes").to_vec(),
            v_opt: self.v_opt.into_bytes().expect("optimizer state serializes").to_vec(),
            wall_s: self.wall_s(),
            selected: None,
        }
    }

    /// Continue a checkpointed run; `total_steps` may raise the step budget.
    pub fn resume(c: Checkpoint, total_steps: Option<u64>) -> Result<Self, PpoError> {
        let mut cfg = c.cfg.clone();
        if let Some(t) = total_steps {
            cfg.total_steps = t;
        }
        let mut t = Trainer::new(&c.env, &cfg, c.seed)?;
        if t.spec.obs_dim() != c.actor.in_dim() || t.spec.action_space.num_outputs() != c.actor.out_dim() {
            return Err(PpoError::Config(format!("checkpoint networks do not fit {}", c.env)));
        }
        t.venv.reset(seeds::mix(c.seed, c.updates as u64 + 1));
        t.actor.mlp = Mlp::from_ir_with_ids(&c.actor, &c.actor_ids, &t.device);
        if let (Some(ls), Some(id)) = (&c.log_std, c.log_std_id) {
            let v = Tensor::<1>::from_data(TensorData::new(ls.clone(), [ls.len()]), &t.device);
            let mut p = burn::module::Param::from_tensor(v);
            p.id = ParamId::from(id);
            t.actor.log_std = Some(p);
        }
        t.critic = Mlp::from_ir_with_ids(&c.critic, &c.critic_ids, &t.device);
        t.critic.tanh = cfg.critic_tanh();
        let adam = AdamConfig::new().with_epsilon(1e-5);
        let load = |bytes: Vec<u8>| {
            adam.init()
                .from_bytes(burn::tensor::Bytes::from_bytes_vec(bytes))
                .map_err(|e| PpoError::Config(format!("checkpoint optimizer state: {e:?}")))
        };
        t.pi_opt = load(c.pi_opt)?;
        t.v_opt = load(c.v_opt)?;
        t.norm = c.norm;
        t.ret_norm = c.ret_norm;
        t.rng = c.rng;
        t.steps = c.steps;
        t.updates = c.updates;
        t.episodes = c.episodes;
        t.recent = c.recent.into_iter().collect();
        t.wall_offset = c.wall_s;
        Ok(t)
    }

    /// Wall seconds of training so far (across resumed sessions).
    pub fn wall_s(&self) -> f64 {
        self.wall_offset + self.started.elapsed().as_secs_f64()
    }

    /// Leave `seconds` (spent on something else, e.g. a periodic evaluation) out of `wall_s`.
    pub fn exclude_from_clock(&mut self, seconds: f64) {
        self.wall_offset -= seconds;
    }

    /// Updates done so far.
    pub fn updates(&self) -> usize {
        self.updates
    }

    /// Env steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Whether the step budget is spent.
    pub fn done(&self) -> bool {
        self.steps >= self.cfg.total_steps
    }
    /// The settings.
    pub fn cfg(&self) -> &PpoConfig {
        &self.cfg
    }
    /// The env's spec.
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// The current actor as a policy file: the IR reads raw states (normalization folded in).
    pub fn policy(&self) -> PolicyFile {
        let norm = self.norm.as_ref().map(|n| (n.mean.clone(), n.std()));
        let net = self.actor.mlp.to_ir(norm.as_ref().map(|(m, s)| (m.as_slice(), s.as_slice())));
        PolicyFile {
            env: self.spec.id.clone(),
            kind: if self.cfg.layer_m > 0 { PolicyKind::Modified } else { PolicyKind::Original },
            action_space: self.spec.action_space.clone(),
            layer_m: (self.cfg.layer_m > 0).then_some(self.cfg.layer_m),
            net: PolicyNet::Relu(net),
            log_std: self.actor.log_std.as_ref().map(|p| {
                let ls = to_vec(p.val());
                if self.cfg.use_sde {
                    self.sde_effective_log_std(&ls)
                } else {
                    ls
                }
            }),
            live_neurons: None,
        }
    }

    /// The actor in the IR cut before its head: (the features gSDE draws its noise from,
    /// the head).
    fn sde_split(&self) -> (ReluNet, ReluNet) {
        let layers = self.actor.mlp.to_ir(None).layers().to_vec();
        let (feat, rest) = layers.split_at(layers.len() - 1);
        (ReluNet::new(feat.to_vec()).expect("valid layers"), ReluNet::new(rest.to_vec()).expect("valid layers"))
    }

    /// gSDE's noise as a state-independent log-std per action dimension, for the policy file
    /// (whose stochastic use, e.g. the MAGNets dataset's stochastic episodes, draws diagonal
    /// Gaussian noise): `ln sqrt(mean over the last rollout's states of Σ_j latent_j² σ_ja²)`.
    fn sde_effective_log_std(&self, log_std: &[f32]) -> Vec<f32> {
        let (body, head) = self.sde_split();
        let (l, ad, od) = (body.out_dim(), head.out_dim(), self.spec.obs_dim());
        let mut ws = body.workspace();
        let mut latent = vec![0.0f32; l];
        let mut var = vec![0.0f64; ad];
        let rows = self.buf.obs.len() / od;
        for o in self.buf.obs.chunks_exact(od) {
            body.forward(o, &mut ws, &mut latent);
            for (d, v) in var.iter_mut().enumerate() {
                *v += latent
                    .iter()
                    .enumerate()
                    .map(|(j, &z)| (z as f64).powi(2) * (2.0 * log_std[j * ad + d] as f64).exp())
                    .sum::<f64>();
            }
        }
        var.iter().map(|v| (0.5 * (v / rows.max(1) as f64 + SDE_EPS as f64).ln()) as f32).collect()
    }

    /// Collect one rollout and update the policy and value networks.
    pub fn update(&mut self) -> Result<UpdateMetrics, PpoError> {
        let progress = self.steps as f64 / self.cfg.total_steps as f64;
        let frac = if self.cfg.linear_schedule { (1.0 - progress).max(0.0) } else { 1.0 };
        self.rollout()?;
        let metrics = self.learn(frac);
        self.updates += 1;
        let (mean_return, mean_length) = if self.recent.is_empty() {
            (f64::NAN, f64::NAN)
        } else {
            let n = self.recent.len() as f64;
            (self.recent.iter().map(|r| r.0).sum::<f64>() / n, self.recent.iter().map(|r| r.1 as f64).sum::<f64>() / n)
        };
        Ok(UpdateMetrics {
            update: self.updates,
            steps: self.steps,
            wall_s: self.wall_s(),
            mean_return,
            mean_length,
            episodes: self.episodes,
            pi_lr: self.cfg.pi_lr * frac,
            ..metrics
        })
    }

    fn rollout(&mut self) -> Result<(), PpoError> {
        let (n_envs, steps) = (self.cfg.n_envs, self.cfg.n_steps);
        let od = self.spec.obs_dim();
        let actor = self.actor.mlp.to_ir(None);
        let mut critic = CriticNet::new(self.critic.to_ir(None), self.critic.tanh);
        let mut wa = actor.workspace();
        let mut out = vec![0.0f32; actor.out_dim()];
        // gSDE: the actor as body (to the latent) and head, and the noise matrices
        let mut sde = self.cfg.use_sde.then(|| {
            let (body, head) = self.sde_split();
            let ws = (body.workspace(), head.workspace());
            let latent = vec![0.0f32; body.out_dim()];
            (body, head, ws, latent)
        });
        let std = self.norm.as_ref().map(|n| n.std());
        let log_std: Option<Vec<f32>> = self.actor.log_std.as_ref().map(|p| to_vec(p.val()));
        let mut obs_n = vec![0.0f32; od];
        let normalize = |x: &mut [f32]| {
            if let (Some(n), Some(s)) = (&self.norm, &std) {
                n.normalize(x, s);
            }
        };
        let b = &mut self.buf;
        for t in 0..steps {
            if let (Some((_, head, _, _)), Some(ls)) = (&sde, &log_std) {
                let freq = self.cfg.sde_sample_freq;
                if t == 0 || (freq > 0 && t % freq == 0) {
                    let n = head.in_dim() * head.out_dim();
                    self.sde_theta.resize(n_envs * n, 0.0);
                    for (j, th) in self.sde_theta.iter_mut().enumerate() {
                        let eps: f64 = rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut self.rng);
                        *th = ((ls[j % n] as f64).exp() * eps) as f32;
                    }
                }
            }
            for i in 0..n_envs {
                let k = t * n_envs + i;
                let raw = &self.venv.obs()[i * od..(i + 1) * od];
                b.raw_obs[k * od..(k + 1) * od].copy_from_slice(raw);
                let o = &mut b.obs[k * od..(k + 1) * od];
                o.copy_from_slice(raw);
                normalize(o);
                match &mut sde {
                    Some((body, head, (wb, wh), latent)) => {
                        body.forward(o, wb, latent);
                        head.forward(latent, wh, &mut out);
                    }
                    None => actor.forward(o, &mut wa, &mut out),
                }
                b.values[k] = critic.value(o);
                match &self.spec.action_space {
                    Space::Box(bx) if sde.is_some() => {
                        let (_, _, _, latent) = sde.as_ref().expect("checked");
                        let ls = log_std.as_ref().expect("Gaussian actor has log_std");
                        let (ad, l) = (bx.dim(), latent.len());
                        let theta = &self.sde_theta[i * l * ad..(i + 1) * l * ad];
                        let a = &mut b.actions[k * ad..(k + 1) * ad];
                        b.logp[k] = sde_sample(&out, latent, theta, ls, a);
                        for d in 0..ad {
                            self.env_actions_c[i * ad + d] = a[d].clamp(bx.low[d], bx.high[d]);
                        }
                    }
                    Space::Discrete(_) => {
                        let (a, logp) = sample_categorical(&out, &mut self.rng);
                        b.actions[k] = a as f32;
                        b.logp[k] = logp;
                        self.env_actions_d[i] = a as i64;
                    }
                    Space::Box(bx) => {
                        let ls = log_std.as_ref().expect("Gaussian actor has log_std");
                        let ad = bx.dim();
                        let a = &mut b.actions[k * ad..(k + 1) * ad];
                        b.logp[k] = sample_gaussian(&out, ls, &mut self.rng, a);
                        for d in 0..ad {
                            self.env_actions_c[i * ad + d] = a[d].clamp(bx.low[d], bx.high[d]);
                        }
                    }
                }
            }
            let batch = match &self.spec.action_space {
                Space::Discrete(_) => ActionBatch::Discrete(&self.env_actions_d),
                Space::Box(_) => ActionBatch::Continuous(&self.env_actions_c),
            };
            self.venv.step(batch)?;
            for i in 0..n_envs {
                let k = t * n_envs + i;
                let (r, te, tr) = (self.venv.rewards()[i], self.venv.terminated()[i], self.venv.truncated()[i]);
                b.rewards[k] = match &mut self.ret_norm {
                    None => r as f32,
                    Some(rn) => {
                        self.disc_return[i] = self.disc_return[i] * self.cfg.gamma + r;
                        rn.update(&[self.disc_return[i] as f32]);
                        (r / (rn.var[0] + super::normalizer::NORM_EPS).sqrt()).clamp(-10.0, 10.0) as f32
                    }
                };
                if te || tr {
                    self.disc_return[i] = 0.0;
                }
                b.terminated[k] = te;
                b.truncated[k] = tr;
                self.ep_return[i] += r;
                self.ep_length[i] += 1;
                if te || tr {
                    obs_n.copy_from_slice(&self.venv.final_obs()[i * od..(i + 1) * od]);
                    normalize(&mut obs_n);
                    b.next_values[k] = critic.value(&obs_n);
                    if self.recent.len() == 100 {
                        self.recent.pop_front();
                    }
                    self.recent.push_back((self.ep_return[i], self.ep_length[i]));
                    self.episodes += 1;
                    self.ep_return[i] = 0.0;
                    self.ep_length[i] = 0;
                }
            }
        }
        // Where the episode goes on, the next state's value is the next step's value (or,
        // after the last step, the value of the current observation).
        for t in 0..steps {
            for i in 0..n_envs {
                let k = t * n_envs + i;
                if b.terminated[k] || b.truncated[k] {
                    continue;
                }
                b.next_values[k] = if t + 1 < steps {
                    b.values[k + n_envs]
                } else {
                    obs_n.copy_from_slice(&self.venv.obs()[i * od..(i + 1) * od]);
                    normalize(&mut obs_n);
                    critic.value(&obs_n)
                };
            }
        }
        gae(
            n_envs,
            &b.rewards,
            &b.values,
            &b.next_values,
            &b.terminated,
            &b.truncated,
            self.cfg.gamma as f32,
            self.cfg.gae_lambda as f32,
            &mut b.advantages,
            &mut b.returns,
        );
        if let (Some(n), ObsNormalization::Running) = (&mut self.norm, self.cfg.normalize_obs) {
            n.update(&b.raw_obs);
        }
        self.steps += (n_envs * steps) as u64;
        Ok(())
    }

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
    /// early-stop bound; returns (loss, kl, entropy, clip fraction, stepped).
    fn pi_step(&mut self, batch: &Batch, lr: f64, clip: f32, check_kl: bool) -> (f64, f64, f64, f64, bool) {
        let (logp, entropy) = match &self.actor.log_std {
            None => categorical_logp(self.actor.mlp.forward(batch.obs.clone()), batch.actions.clone()),
            Some(ls) if self.cfg.use_sde => {
                let (latent, means) = self.actor.mlp.forward_latent(batch.obs.clone(), self.actor.mlp.layers.len() - 1);
                sde_logp(means, latent, ls.val(), batch.actions.clone())
            }
            Some(ls) => gaussian_logp(self.actor.mlp.forward(batch.obs.clone()), ls.val(), batch.actions.clone()),
        };
        let (surrogate, kl, clip_frac) = clipped_surrogate(logp, batch.old_logp.clone(), batch.adv.clone(), clip);
        let kl_v = scalar(kl);
        let loss = surrogate - entropy.clone().mul_scalar(self.cfg.ent_coef as f32);
        let loss_v = scalar(loss.clone().detach());
        let stats = (loss_v, kl_v, scalar(entropy.detach()), scalar(clip_frac));
        if check_kl && self.cfg.target_kl > 0.0 && kl_v > 1.5 * self.cfg.target_kl {
            return (stats.0, stats.1, stats.2, stats.3, false);
        }
        let mut grads = GradientsParams::from_grads(loss.backward(), &self.actor);
        clip_global_norm(&mut grads, &actor_params(&self.actor), self.cfg.max_grad_norm);
        self.actor = self.pi_opt.step(lr, self.actor.clone(), grads);
        (stats.0, stats.1, stats.2, stats.3, true)
    }

    fn v_step(&mut self, batch: &Batch, lr: f64) -> f64 {
        let loss = value_loss(self.critic.forward(batch.obs.clone()), batch.ret.clone());
        let loss_v = scalar(loss.clone().detach());
        let mut grads = GradientsParams::from_grads(loss.backward(), &self.critic);
        clip_global_norm(&mut grads, &mlp_params(&self.critic), self.cfg.max_grad_norm);
        self.critic = self.v_opt.step(lr, self.critic.clone(), grads);
        loss_v
    }

    fn learn(&mut self, frac: f64) -> UpdateMetrics {
        let n = self.cfg.steps_per_update();
        let (pi_lr, v_lr) = (self.cfg.pi_lr * frac, self.cfg.v_lr * frac);
        let clip = (self.cfg.clip * if self.cfg.linear_schedule { frac.max(1e-8) } else { 1.0 }) as f32;
        let mut m = UpdateMetrics {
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
        };
        let record = |m: &mut UpdateMetrics, (loss, kl, ent, cf, _): (f64, f64, f64, f64, bool)| {
            m.pi_loss = loss;
            m.approx_kl = kl;
            m.entropy = ent;
            m.clip_frac = cf;
        };
        match self.cfg.style {
            UpdateStyle::Spinup => {
                let all: Vec<usize> = (0..n).collect();
                let batch = self.batch(&all, true);
                for _ in 0..self.cfg.train_pi_iters {
                    let r = self.pi_step(&batch, pi_lr, clip, true);
                    let stepped = r.4;
                    record(&mut m, r);
                    if !stepped {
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
                        let r = self.pi_step(&batch, pi_lr, clip, true);
                        let stepped = r.4;
                        record(&mut m, r);
                        if !stepped {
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

/// gSDE: `action = mean + latent · Θ` into `out`; returns its log-probability under the
/// per-state Gaussian of `sde_logp` (variance `Σ_j latent_j² σ_ja² + 1e-6`). `theta` and
/// `log_std` are `[L × A]` row-major.
fn sde_sample(mean: &[f32], latent: &[f32], theta: &[f32], log_std: &[f32], out: &mut [f32]) -> f32 {
    let ad = mean.len();
    let mut logp = 0.0f64;
    for d in 0..ad {
        let (mut noise, mut var) = (0.0f64, SDE_EPS as f64);
        for (j, &z) in latent.iter().enumerate() {
            let z = z as f64;
            noise += z * theta[j * ad + d] as f64;
            var += z * z * (2.0 * log_std[j * ad + d] as f64).exp();
        }
        out[d] = (mean[d] as f64 + noise) as f32;
        // the sample is read back as f32, as `sde_logp` will see it
        let dev = out[d] as f64 - mean[d] as f64;
        logp += -0.5 * dev * dev / var - 0.5 * var.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln();
    }
    logp as f32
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
