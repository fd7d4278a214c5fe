//! Learning from a rollout: the clipped PPO policy steps (with the KL early stop) and the
//! value steps, in the Spinning Up style (full batch) or the minibatch style (SB3, CleanRL),
//! each step computed by the learning engine.

use super::{Trainer, UpdateMetrics};
use crate::envs::Space;
use crate::ppo::config::UpdateStyle;
use crate::ppo::learner::{PiSettings, PiStep};
use rand::seq::SliceRandom;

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
        for &k in idx {
            mb.obs.extend_from_slice(&b.obs[k * od..(k + 1) * od]);
            mb.actions.extend_from_slice(&b.actions[k * ad..(k + 1) * ad]);
            mb.old_logp.push(b.logp[k]);
            mb.adv.push(b.advantages[k]);
            mb.returns.push(b.returns[k]);
        }
        if n > 1 {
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
            kl_stop: (self.cfg.target_kl > 0.0).then_some(1.5 * self.cfg.target_kl),
            max_grad_norm: self.cfg.max_grad_norm,
        };
        let mut m = UpdateMetrics::empty(pi_lr);
        let mut idx: Vec<usize> = (0..n).collect();
        match self.cfg.style {
            UpdateStyle::Spinup => {
                self.gather(&idx);
                for _ in 0..self.cfg.train_pi_iters {
                    let step = self.learner.pi_step(&self.batch, &settings);
                    step.record(&mut m);
                    if !step.stepped {
                        break;
                    }
                    m.pi_steps += 1;
                }
                for _ in 0..self.cfg.train_v_iters {
                    m.v_loss = self.learner.v_step(&self.batch, v_lr, self.cfg.max_grad_norm);
                }
            }
            UpdateStyle::Minibatch => {
                'epochs: for _ in 0..self.cfg.n_epochs {
                    idx.shuffle(&mut self.rng);
                    for chunk in idx.chunks(self.cfg.batch_size) {
                        self.gather(chunk);
                        let (step, v_loss) = self.learner.pi_v_step(&self.batch, &settings, v_lr);
                        step.record(&mut m);
                        if !step.stepped {
                            break 'epochs;
                        }
                        m.pi_steps += 1;
                        m.v_loss = v_loss;
                    }
                }
            }
        }
        m
    }
}
