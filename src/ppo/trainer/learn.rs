//! Learning from a rollout: the clipped PPO policy steps (with the KL early stop) and the
//! value steps, in the Spinning Up style (full batch) or the minibatch style (SB3, CleanRL),
//! each step computed by the learning engine.

use super::{Trainer, UpdateMetrics};
use crate::envs::Space;
use crate::ppo::config::{KlCheck, UpdateStyle};
use crate::ppo::learner::{PiSettings, PiStep};
use rand::seq::SliceRandom;

/// Sums of the statistics of an update's steps, for their means.
#[derive(Default)]
struct StepSums {
    pi: PiStep,
    pi_count: usize,
    v_loss: f64,
    v_count: usize,
}

impl StepSums {
    fn add_pi(&mut self, s: &PiStep) {
        self.pi.loss += s.loss;
        self.pi.approx_kl += s.approx_kl;
        self.pi.entropy += s.entropy;
        self.pi.clip_frac += s.clip_frac;
        self.pi_count += 1;
    }
    fn add_v(&mut self, loss: f64) {
        self.v_loss += loss;
        self.v_count += 1;
    }
    /// The means into the update's metrics: over every policy step evaluated (the one the
    /// KL early stop refused included) and every value step taken.
    fn record(&self, m: &mut UpdateMetrics) {
        let (p, v) = (self.pi_count.max(1) as f64, self.v_count.max(1) as f64);
        m.pi_loss = self.pi.loss / p;
        m.approx_kl = self.pi.approx_kl / p;
        m.entropy = self.pi.entropy / p;
        m.clip_frac = self.pi.clip_frac / p;
        m.v_loss = self.v_loss / v;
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
            mean_cost: 0.0,
            lagrange: 0.0,
            cv_loss: f64::NAN,
        }
    }
}

impl Trainer {
    /// Gather the rollout rows `idx` into the minibatch buffer, advantages normalized over them.
    fn gather(&mut self, idx: &[usize]) {
        let (od, n) = (self.spec.obs_dim(), idx.len());
        let ad = match &self.spec.action_space {
            Space::Discrete(_) => 1,
            Space::Box(b) => b.dim(),
        };
        let (b, mb) = (&self.buf, &mut self.batch);
        mb.rows = n;
        mb.obs.clear();
        mb.actions.clear();
        mb.old_logp.clear();
        mb.adv.clear();
        mb.returns.clear();
        mb.cost_returns.clear();
        if let Some(c) = &self.cost {
            mb.cost_returns.extend(idx.iter().map(|&k| c.returns[k]));
        }
        for &k in idx {
            mb.obs.extend_from_slice(&b.obs[k * od..(k + 1) * od]);
            mb.actions.extend_from_slice(&b.actions[k * ad..(k + 1) * ad]);
            mb.old_logp.push(b.logp[k]);
            mb.adv.push(b.advantages[k]);
            mb.returns.push(b.returns[k]);
        }
        // PPO-Lagrangian's advantages are normalized over the rollout already (`penalize`)
        if n > 1 && self.cost.is_none() {
            let mean = mb.adv.iter().map(|v| *v as f64).sum::<f64>() / n as f64;
            let var = mb.adv.iter().map(|v| (*v as f64 - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            let sd = var.sqrt() + 1e-8;
            mb.adv.iter_mut().for_each(|v| *v = ((*v as f64 - mean) / sd) as f32);
        }
    }

    /// The update of one rollout in the configured style; metrics of the last policy step.
    pub(super) fn learn(&mut self, frac: f64) -> UpdateMetrics {
        let n = self.cfg.steps_per_update();
        let (pi_lr, v_lr) = (self.cfg.pi_lr * frac, self.cfg.v_lr * frac);
        let clip = self.cfg.clip * if self.cfg.linear_schedule { frac.max(1e-8) } else { 1.0 };
        let settings = PiSettings {
            lr: pi_lr,
            clip: clip as f32 as f64,
            ent_coef: self.cfg.ent_coef,
            kl_stop: (self.cfg.target_kl > 0.0 && self.cfg.kl_check == KlCheck::Minibatch)
                .then_some(1.5 * self.cfg.target_kl),
            max_grad_norm: self.cfg.max_grad_norm,
            joint_clip: (self.cfg.clip_grad == crate::ppo::GradClip::Joint).then_some(self.cfg.vf_coef),
        };
        let mut m = UpdateMetrics::empty(pi_lr);
        let mut sums = StepSums::default();
        let mut cv = (0.0, 0usize);
        self.update_lagrange();
        let mut idx: Vec<usize> = (0..n).collect();
        match self.cfg.style {
            UpdateStyle::Spinup => {
                self.gather(&idx);
                for _ in 0..self.cfg.train_pi_iters {
                    let step = self.learner.pi_step(&self.batch, &settings);
                    sums.add_pi(&step);
                    if !step.stepped {
                        break;
                    }
                    m.pi_steps += 1;
                }
                for _ in 0..self.cfg.train_v_iters {
                    sums.add_v(self.learner.v_step(&self.batch, v_lr, self.cfg.max_grad_norm));
                    self.cost_v_step(v_lr, &mut cv);
                }
            }
            UpdateStyle::Minibatch => {
                'epochs: for _ in 0..self.cfg.n_epochs {
                    idx.shuffle(&mut self.rng);
                    for chunk in idx.chunks(self.cfg.batch_size) {
                        self.gather(chunk);
                        let (step, v_loss) = self.learner.pi_v_step(&self.batch, &settings, v_lr);
                        sums.add_pi(&step);
                        if !step.stepped {
                            break 'epochs;
                        }
                        m.pi_steps += 1;
                        sums.add_v(v_loss);
                        self.cost_v_step(v_lr, &mut cv);
                    }
                    if self.cfg.kl_check == KlCheck::Epoch && self.cfg.target_kl > 0.0 {
                        if self.rollout_kl(&idx, &settings) > self.cfg.target_kl {
                            break 'epochs;
                        }
                    }
                }
            }
        }
        sums.record(&mut m);
        if cv.1 > 0 {
            m.cv_loss = cv.0 / cv.1 as f64;
        }
        m
    }

    /// The approximate KL of the policy now from the rollout's over the whole rollout
    /// (`kl_check = "epoch"`; `all` lists every row, in any order): a policy step on all of it
    /// that the KL stop never lets through measures it without changing anything.
    fn rollout_kl(&mut self, all: &[usize], settings: &PiSettings) -> f64 {
        self.gather(all);
        let measure = PiSettings { kl_stop: Some(f64::NEG_INFINITY), ..*settings };
        let step = self.learner.pi_step(&self.batch, &measure);
        debug_assert!(!step.stepped);
        step.approx_kl
    }

    /// PPO-Lagrangian: the multiplier's step from the mean cost of the episodes that ended in
    /// this rollout, or (`lagrangian_window = n`) of the last `n` finished episodes, OmniSafe's
    /// running window; none ended in this rollout: no step.
    fn update_lagrange(&mut self) {
        let Some(c) = &mut self.cost else { return };
        if self.rollout_costs.1 == 0 {
            return;
        }
        let mean = match self.cfg.lagrangian_window {
            0 => self.rollout_costs.0 / self.rollout_costs.1 as f64,
            n => {
                let n = n.min(self.recent_costs.len());
                self.recent_costs.iter().rev().take(n).sum::<f64>() / n as f64
            }
        };
        c.lagrange.update(mean);
    }

    /// PPO-Lagrangian: one cost-critic step on the gathered minibatch, its loss summed into `cv`.
    fn cost_v_step(&mut self, lr: f64, cv: &mut (f64, usize)) {
        if let Some(c) = &mut self.cost {
            let returns = std::mem::take(&mut self.batch.cost_returns);
            cv.0 += c.critic.v_step_on(&self.batch, &returns, lr, self.cfg.max_grad_norm);
            cv.1 += 1;
            self.batch.cost_returns = returns;
        }
    }
}
