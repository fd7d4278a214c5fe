//! Collecting one rollout: the policy in the plain-Rust IR acts in every env of the `VecEnv`
//! (allocation-free inference), rewards are (optionally) normalized, finished episodes are
//! bootstrapped from their final observation, and GAE gives advantages and returns.

use super::sde::{sde_sample, SdeNets};
use super::Trainer;
use crate::envs::{ActionBatch, Space};
use crate::nn::{ReluNet, Workspace};
use crate::policy::{sample_categorical, sample_gaussian};
use crate::ppo::config::ObsNormalization;
use crate::ppo::gae::gae;
use crate::ppo::model::CriticNet;
use crate::ppo::normalizer::{RunningMeanStd, NORM_EPS};
use crate::ppo::PpoError;

/// The rollout of one update, time-major `[T × N]`.
pub(super) struct Rollout {
    pub obs: Vec<f32>,
    pub raw_obs: Vec<f32>,
    pub actions: Vec<f32>,
    pub logp: Vec<f32>,
    pub values: Vec<f32>,
    pub next_values: Vec<f32>,
    pub rewards: Vec<f32>,
    pub terminated: Vec<bool>,
    pub truncated: Vec<bool>,
    pub advantages: Vec<f32>,
    pub returns: Vec<f32>,
}

impl Rollout {
    /// Buffers for `n` steps of observations of `od` and actions of `ad` numbers.
    pub fn new(n: usize, od: usize, ad: usize) -> Self {
        Rollout {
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
        }
    }
}

/// The networks one rollout acts with, in the IR, with their buffers.
struct RolloutNets {
    actor: ReluNet,
    workspace: Workspace,
    /// The actor's outputs (logits or means) of the current state.
    out: Vec<f32>,
    critic: CriticNet,
    /// gSDE: the actor cut before its head, and the latent features.
    sde: Option<SdeNets>,
    /// The observation normalizer and its standard deviations, fixed during the rollout.
    norm: Option<(RunningMeanStd, Vec<f64>)>,
    log_std: Option<Vec<f32>>,
    /// Scratch for a normalized observation.
    obs_n: Vec<f32>,
    /// PPO-Lagrangian's cost critic.
    cost_critic: Option<CriticNet>,
}

impl RolloutNets {
    /// Normalize an observation in place, as the networks see it.
    fn normalize(&self, x: &mut [f32]) {
        if let Some((n, std)) = &self.norm {
            n.normalize(x, std);
        }
    }
    /// Normalize the scratch observation `obs_n` in place.
    fn normalize_scratch(&mut self) {
        if let Some((n, std)) = &self.norm {
            n.normalize(&mut self.obs_n, std);
        }
    }
}

impl Trainer {
    /// Collect one rollout of `n_steps` steps in every env into `buf`, with advantages.
    pub(super) fn rollout(&mut self) -> Result<(), PpoError> {
        let (n_envs, steps) = (self.cfg.n_envs, self.cfg.n_steps);
        self.rollout_costs = (0.0, 0);
        let mut nets = self.rollout_nets();
        for t in 0..steps {
            if let (Some(sde), Some(ls)) = (&nets.sde, &nets.log_std) {
                let freq = self.cfg.sde_sample_freq;
                if t == 0 || (freq > 0 && t % freq == 0) {
                    sde.resample(ls, n_envs, &mut self.sde_theta, &mut self.rng);
                }
            }
            for i in 0..n_envs {
                self.act(&mut nets, t * n_envs + i, i);
            }
            let batch = match &self.spec.action_space {
                Space::Discrete(_) => ActionBatch::Discrete(&self.env_actions_d),
                Space::Box(_) => ActionBatch::Continuous(&self.env_actions_c),
            };
            self.venv.step(batch)?;
            for i in 0..n_envs {
                self.record(&mut nets, t * n_envs + i, i);
            }
        }
        self.bootstrap(&mut nets);
        self.cost_advantages();
        let b = &mut self.buf;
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
        if let Some(c) = &self.cost {
            c.penalize(&mut b.advantages);
        }
        if let (Some(n), ObsNormalization::Running) = (&mut self.norm, self.cfg.normalize_obs) {
            n.update(&b.raw_obs);
        }
        self.steps += (n_envs * steps) as u64;
        Ok(())
    }

    fn rollout_nets(&self) -> RolloutNets {
        let actor = self.learner.actor_ir();
        let workspace = actor.workspace();
        let out = vec![0.0f32; actor.out_dim()];
        RolloutNets {
            critic: CriticNet::new(self.learner.critic_ir(), self.cfg.critic_tanh()),
            sde: self.cfg.use_sde.then(|| SdeNets::new(self.sde_split())),
            norm: self.norm.as_ref().map(|n| (n.clone(), n.std())),
            log_std: self.learner.log_std(),
            obs_n: vec![0.0f32; self.spec.obs_dim()],
            cost_critic: self.cost.as_ref().map(|c| CriticNet::new(c.critic.to_ir(), c.tanh)),
            actor,
            workspace,
            out,
        }
    }

    /// Env `i`'s observation into row `k`, the critic's value there, and a sampled action.
    fn act(&mut self, nets: &mut RolloutNets, k: usize, i: usize) {
        let od = self.spec.obs_dim();
        let raw = &self.venv.obs()[i * od..(i + 1) * od];
        self.buf.raw_obs[k * od..(k + 1) * od].copy_from_slice(raw);
        let b = &mut self.buf;
        let row = &mut b.obs[k * od..(k + 1) * od];
        row.copy_from_slice(raw);
        nets.normalize(row);
        match &mut nets.sde {
            Some(sde) => sde.forward(row, &mut nets.out),
            None => nets.actor.forward(row, &mut nets.workspace, &mut nets.out),
        }
        b.values[k] = nets.critic.value(row);
        if let (Some(cc), Some(c)) = (&mut nets.cost_critic, &mut self.cost) {
            c.values[k] = cc.value(row);
        }
        match &self.spec.action_space {
            Space::Box(bx) if nets.sde.is_some() => {
                let latent = &nets.sde.as_ref().expect("checked").latent;
                let ls = nets.log_std.as_ref().expect("Gaussian actor has log_std");
                let (ad, l) = (bx.dim(), latent.len());
                let theta = &self.sde_theta[i * l * ad..(i + 1) * l * ad];
                let a = &mut b.actions[k * ad..(k + 1) * ad];
                b.logp[k] = sde_sample(&nets.out, latent, theta, ls, a);
                for d in 0..ad {
                    self.env_actions_c[i * ad + d] = a[d].clamp(bx.low[d], bx.high[d]);
                }
            }
            Space::Discrete(_) => {
                let (a, logp) = sample_categorical(&nets.out, &mut self.rng);
                b.actions[k] = a as f32;
                b.logp[k] = logp;
                self.env_actions_d[i] = a as i64;
            }
            Space::Box(bx) => {
                let ls = nets.log_std.as_ref().expect("Gaussian actor has log_std");
                let ad = bx.dim();
                let a = &mut b.actions[k * ad..(k + 1) * ad];
                b.logp[k] = sample_gaussian(&nets.out, ls, &mut self.rng, a);
                for d in 0..ad {
                    self.env_actions_c[i * ad + d] = a[d].clamp(bx.low[d], bx.high[d]);
                }
            }
        }
    }

    /// Env `i`'s step into row `k`: the (normalized) reward, the flags, and where the episode
    /// ended, its statistics and the value of its final observation.
    fn record(&mut self, nets: &mut RolloutNets, k: usize, i: usize) {
        let od = self.spec.obs_dim();
        let (r, te, tr) = (self.venv.rewards()[i], self.venv.terminated()[i], self.venv.truncated()[i]);
        self.buf.rewards[k] = match &mut self.ret_norm {
            None => r as f32,
            Some(rn) => {
                self.disc_return[i] = self.disc_return[i] * self.cfg.gamma + r;
                rn.update(&[self.disc_return[i] as f32]);
                (r / (rn.var[0] + NORM_EPS).sqrt()).clamp(-10.0, 10.0) as f32
            }
        };
        if te || tr {
            self.disc_return[i] = 0.0;
        }
        let cost = self.venv.costs()[i];
        self.ep_cost[i] += cost;
        if let Some(c) = &mut self.cost {
            c.costs[k] = cost as f32;
        }
        self.buf.terminated[k] = te;
        self.buf.truncated[k] = tr;
        self.ep_return[i] += r;
        self.ep_length[i] += 1;
        if te || tr {
            nets.obs_n.copy_from_slice(&self.venv.final_obs()[i * od..(i + 1) * od]);
            nets.normalize_scratch();
            self.buf.next_values[k] = nets.critic.value(&nets.obs_n);
            if let (Some(cc), Some(c)) = (&mut nets.cost_critic, &mut self.cost) {
                c.next_values[k] = cc.value(&nets.obs_n);
            }
            if self.recent.len() == 100 {
                self.recent.pop_front();
            }
            // on its own count: a run resumed from a checkpoint before costs starts it empty
            if self.recent_costs.len() == 100 {
                self.recent_costs.pop_front();
            }
            self.recent_costs.push_back(self.ep_cost[i]);
            self.rollout_costs.0 += self.ep_cost[i];
            self.rollout_costs.1 += 1;
            self.ep_cost[i] = 0.0;
            self.recent.push_back((self.ep_return[i], self.ep_length[i]));
            self.episodes += 1;
            self.ep_return[i] = 0.0;
            self.ep_length[i] = 0;
        }
    }

    /// Where an episode goes on, the next state's value is the next step's value (or, after
    /// the last step, the value of the current observation).
    fn bootstrap(&mut self, nets: &mut RolloutNets) {
        let (n_envs, steps, od) = (self.cfg.n_envs, self.cfg.n_steps, self.spec.obs_dim());
        for t in 0..steps {
            for i in 0..n_envs {
                let k = t * n_envs + i;
                if self.buf.terminated[k] || self.buf.truncated[k] {
                    continue;
                }
                if t + 1 < steps {
                    self.buf.next_values[k] = self.buf.values[k + n_envs];
                    if let Some(c) = &mut self.cost {
                        c.next_values[k] = c.values[k + n_envs];
                    }
                } else {
                    nets.obs_n.copy_from_slice(&self.venv.obs()[i * od..(i + 1) * od]);
                    nets.normalize_scratch();
                    self.buf.next_values[k] = nets.critic.value(&nets.obs_n);
                    if let (Some(cc), Some(c)) = (&mut nets.cost_critic, &mut self.cost) {
                        c.next_values[k] = cc.value(&nets.obs_n);
                    }
                }
            }
        }
    }

    /// PPO-Lagrangian: GAE over the costs, with the reward's γ and λ.
    fn cost_advantages(&mut self) {
        let Some(c) = &mut self.cost else { return };
        let b = &self.buf;
        gae(
            self.cfg.n_envs,
            &c.costs,
            &c.values,
            &c.next_values,
            &b.terminated,
            &b.truncated,
            self.cfg.gamma as f32,
            self.cfg.gae_lambda as f32,
            &mut c.advantages,
            &mut c.returns,
        );
    }
}
