//! PPO settings. Every default lives in `assets/<env>.toml`; `--config FILE` overrides.

use serde::{Deserialize, Serialize};

/// How the policy is updated from a rollout.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UpdateStyle {
    /// Spinning Up (the paper's Table 4): full-batch, `train_pi_iters` policy steps with KL
    /// early stop at 1.5 x target, then `train_v_iters` value steps.
    Spinup,
    /// SB3/CleanRL: `n_epochs` passes of shuffled minibatches over the rollout.
    Minibatch,
}

/// How observations are standardized before the networks see them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ObsNormalization {
    /// Raw observations.
    #[default]
    None,
    /// Running mean and variance over every observation seen (SB3's VecNormalize without
    /// its clipping, which could not be folded into a ReLU network's first layer). Beware
    /// dimensions whose early variance is tiny (Acrobot's cosines): they blow up later.
    Running,
    /// The fixed affine map of the observation box onto [-1, 1] (unbounded dimensions
    /// pass unchanged).
    Bounds,
}

/// Hidden-layer activation of a network trained by PPO.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Activation {
    #[default]
    Relu,
    Tanh,
}

/// Which engine computes the updates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Engine {
    /// Hand-written forward, backward and Adam for small dense networks (`ppo::native`).
    #[default]
    Native,
    /// burn's autodiff and Adam on its CPU backend (`ppo::burn_learner`), the reference.
    Burn,
}

/// The algorithm: PPO, or PPO-Lagrangian for tasks with a safety cost.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Algo {
    /// Clipped PPO on the reward.
    #[default]
    #[serde(rename = "ppo")]
    Ppo,
    /// PPO-Lagrangian (Ray et al. 2019; OmniSafe's `PPOLag`): a cost critic and cost GAE, a
    /// Lagrange multiplier raised while the mean episode cost exceeds `cost_limit`, and the
    /// policy trained on `(A_r − λ A_c) / (1 + λ)`.
    #[serde(rename = "ppo-lag")]
    PpoLag,
}

/// How PPO-Lagrangian updates its multiplier.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LagrangianUpdate {
    /// One Adam step per update on `−λ (J_c − target)` at `lagrangian_lr` (OmniSafe's PPOLag).
    #[default]
    Adam,
    /// A PID controller on `J_c − target` (`pid_*`; OmniSafe's CPPOPID).
    Pid,
}

/// Where the minibatch style's KL early stop (`target_kl`) is checked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KlCheck {
    /// Before every minibatch step, on that minibatch: past 1.5 x `target_kl` the update ends
    /// (SB3's check). On a minibatch of 64 the estimate is noisy, and an update can end after a
    /// few dozen steps, long before one pass over the rollout.
    #[default]
    Minibatch,
    /// After every pass over the rollout, on the whole rollout: past `target_kl` the update
    /// ends (OmniSafe's check); every update makes at least one pass.
    Epoch,
}

/// How gradients are clipped to `max_grad_norm`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GradClip {
    /// Each network's gradient to `max_grad_norm` on its own.
    #[default]
    PerNetwork,
    /// The actor's and the critic's (times `vf_coef`) gradients together, as one parameter
    /// vector: SB3's and CleanRL's `clip_grad_norm_` over all parameters.
    Joint,
}

/// Every PPO hyper-parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PpoConfig {
    /// `ppo` (the default) or `ppo-lag` (PPO-Lagrangian, for tasks with a cost).
    #[serde(default)]
    pub algo: Algo,
    /// PPO-Lagrangian: the episode cost the policy must keep below. Model selection, DAgger's
    /// choice and the pipeline summary hold the kept policies to it.
    #[serde(default = "default_cost_limit")]
    pub cost_limit: f64,
    /// PPO-Lagrangian: the mean episode cost the multiplier holds the stochastic training policy
    /// to; unset: `cost_limit`. Below `cost_limit` it trains with a margin, so that more of the
    /// deterministic candidates that selection scores are within the limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lagrangian_target: Option<f64>,
    /// PPO-Lagrangian: the multiplier's learning rate (its Adam step) ...
    #[serde(default = "default_lagrangian_lr")]
    pub lagrangian_lr: f64,
    /// ... and its starting value (under `pid`, the integral's).
    #[serde(default = "default_lagrangian_init")]
    pub lagrangian_init: f64,
    /// PPO-Lagrangian: the episodes whose mean cost the multiplier's update sees: 0 (the
    /// default), those that ended in the update's rollout; `n` (1 to 100), the last `n` that
    /// ended, across rollouts (OmniSafe's `window_lens`, 100 in its PPOLag settings).
    #[serde(default)]
    pub lagrangian_window: usize,
    /// PPO-Lagrangian: how the multiplier is updated, `adam` (OmniSafe's `PPOLag`, the default)
    /// or `pid` (Stooke et al. 2020; OmniSafe's `CPPOPID`), with the `pid_*` gains.
    #[serde(default)]
    pub lagrangian: LagrangianUpdate,
    /// `lagrangian = "pid"`: the proportional, integral and derivative gains (OmniSafe's
    /// CPPOPID: 0.1, 0.01, 0.01) ...
    #[serde(default = "default_pid_kp")]
    pub pid_kp: f64,
    #[serde(default = "default_pid_ki")]
    pub pid_ki: f64,
    #[serde(default = "default_pid_kd")]
    pub pid_kd: f64,
    /// ... the updates between the two smoothed costs of the derivative (10) ...
    #[serde(default = "default_pid_d_delay")]
    pub pid_d_delay: usize,
    /// ... and the moving averages' weights on the old proportional error and the old smoothed
    /// cost (0.95, 0.95).
    #[serde(default = "default_pid_ema_alpha")]
    pub pid_delta_p_ema_alpha: f64,
    #[serde(default = "default_pid_ema_alpha")]
    pub pid_delta_d_ema_alpha: f64,
    pub style: UpdateStyle,
    /// The engine that computes the updates (`native` by default; `burn` is the reference).
    #[serde(default)]
    pub engine: Engine,
    /// Total env steps to train for.
    pub total_steps: u64,
    /// Parallel envs of the rollout.
    pub n_envs: usize,
    /// Steps per env per rollout (`n_envs * n_steps` steps per update).
    pub n_steps: usize,
    /// Hidden layer sizes of the actor and the critic.
    pub hidden: Vec<usize>,
    /// Hidden activation of the critic. The actor's is always ReLU: the actor becomes the
    /// policy file, which verification and the exported programs read as a ReLU network; the
    /// critic stays inside training. A tanh critic is what lets PPO solve MountainCar-v0 here
    /// (a ReLU critic never finds the goal, in SB3 as in ours).
    #[serde(default)]
    pub critic_activation: Activation,
    /// Layer-M size (0: none). Set it to train the "modified" policy.
    #[serde(default)]
    pub layer_m: usize,
    pub gamma: f64,
    pub gae_lambda: f64,
    pub clip: f64,
    /// Policy learning rate (initial, when `linear_schedule`).
    pub pi_lr: f64,
    /// Value learning rate.
    pub v_lr: f64,
    /// Decay learning rates and clip range linearly to 0 over training.
    #[serde(default)]
    pub linear_schedule: bool,
    pub ent_coef: f64,
    /// Global gradient-norm clip (0: off), per network or over both (`clip_grad`).
    pub max_grad_norm: f64,
    /// How `max_grad_norm` clips: `per_network` (each network's gradient on its own, the
    /// default) or `joint` (as SB3 and CleanRL: the norm of the actor's gradient and the
    /// critic's scaled by `vf_coef` together; minibatch style, native engine).
    #[serde(default)]
    pub clip_grad: GradClip,
    /// The value loss's weight in the joint loss (`clip_grad = "joint"`; SB3's `vf_coef`). With
    /// separate networks and Adam (invariant to the scale of a gradient) it matters only
    /// through the joint clip.
    #[serde(default = "default_vf_coef")]
    pub vf_coef: f64,
    /// Stop a policy update early once the approximate KL passes this (0: off): 1.5 x this on
    /// a minibatch, or this over the rollout after a pass (`kl_check`).
    pub target_kl: f64,
    #[serde(default)]
    pub kl_check: KlCheck,
    /// Minibatch: passes over the rollout.
    #[serde(default = "default_epochs")]
    pub n_epochs: usize,
    /// Minibatch: minibatch size.
    #[serde(default = "default_batch")]
    pub batch_size: usize,
    /// Spinup: policy gradient steps per update.
    #[serde(default = "default_iters")]
    pub train_pi_iters: usize,
    /// Spinup: value gradient steps per update.
    #[serde(default = "default_iters")]
    pub train_v_iters: usize,
    /// Observation normalization, folded into the saved policy's first layer.
    #[serde(default)]
    pub normalize_obs: ObsNormalization,
    /// Scale rewards for learning by the running std of the discounted return (SB3's
    /// VecNormalize reward normalization, clipped at ±10). Returns reported stay raw.
    #[serde(default)]
    pub normalize_reward: bool,
    /// Initial log-std of a Gaussian policy (with `use_sde`: of every entry of the noise
    /// matrix).
    #[serde(default)]
    pub log_std_init: f64,
    /// Generalized state-dependent exploration (gSDE, Raffin et al. 2022; SB3's `use_sde`), for
    /// Box action spaces: the exploration noise is `latent(s) · Θ`, with `latent` the actor's
    /// last hidden layer (Layer-M when there is one) and `Θ ~ N(0, σ²)` a matrix per env, drawn
    /// again every `sde_sample_freq` steps and at the start of every rollout. The noise is
    /// smooth in the state and holds over many steps: what MountainCarContinuous needs.
    #[serde(default)]
    pub use_sde: bool,
    /// Steps between fresh noise matrices with `use_sde` (0: once per rollout).
    #[serde(default)]
    pub sde_sample_freq: usize,
    /// Model selection: every this many steps (0: never), evaluate the deterministic policy on
    /// `select_episodes` episodes of their own seeds (from `seeds::SELECTION_SEED`, apart from
    /// every range a return is reported on) and keep the best; the saved policy is then the best
    /// one (the last is saved as `policy_last.json`). For envs whose PPO can find a good
    /// policy and lose it again (MountainCarContinuous).
    #[serde(default)]
    pub select_every: u64,
    #[serde(default = "default_select_episodes")]
    pub select_episodes: usize,
    /// A second look (0: none): the `select_finalists` best candidates of the selection
    /// evaluations by each of two rankings — under a cost limit, by return among those whose
    /// cost could be within it (`policy::Score::outranks_as_finalist`), and by the selection
    /// rule itself (`Score::beats`) — are scored again at the end of training on
    /// `select_final_episodes` episodes of their own (from `seeds::FINALIST_SEED`), and the
    /// best of those scores is the saved policy. Where the
    /// choice turns on a noisy mean (an episode cost's standard deviation is about the cost
    /// limit itself), the best of many candidates scored on few episodes is the one whose
    /// score was luckiest; scored again on many, it is not.
    #[serde(default)]
    pub select_finalists: usize,
    #[serde(default)]
    pub select_final_episodes: usize,
    /// Restart on a failed start: at `restart_at` steps (0: never) the deterministic policy is
    /// scored on `select_episodes` selection episodes (an attempt whose model-selection best
    /// already clears the bar passes); below `restart_below` the run starts
    /// again from the next seed of its own (`seeds::restart_seed`), at most `restarts` times;
    /// the clock keeps running across attempts. For envs whose PPO sometimes never finds the
    /// goal (MountainCar, MountainCarContinuous) or settles in a poor optimum (Acrobot, CartPole's
    /// modified policy). A run shorter than `restart_at` (`train --steps`) is never checked.
    #[serde(default)]
    pub restart_at: u64,
    #[serde(default)]
    pub restart_below: f64,
    #[serde(default)]
    pub restarts: usize,
    /// Restart on a dead Layer-M (modified policies only): when fewer than this share of a
    /// rollout's states fire any Layer-M neuron (`Trainer::layer_m_activity`) for
    /// `DEAD_LAYER_M_UPDATES` updates in a row, the attempt starts again from the next seed, at
    /// most `dead_layer_m_restarts` times (beside `restarts`). 0 turns the check off.
    #[serde(default = "default_dead_layer_m_below")]
    pub dead_layer_m_below: f64,
    #[serde(default = "default_dead_layer_m_restarts")]
    pub dead_layer_m_restarts: usize,
}

/// Updates in a row that a Layer-M must stay under `dead_layer_m_below` before its attempt is
/// restarted: a dip is not a death (a dead Layer-M passes no gradient and stays dead).
pub const DEAD_LAYER_M_UPDATES: usize = 5;

/// A Layer-M firing on under 1 % of the states is as good as dead: the actions barely depend on the state.
fn default_dead_layer_m_below() -> f64 {
    0.01
}
fn default_dead_layer_m_restarts() -> usize {
    3
}

/// OmniSafe's PPOLag defaults: cost limit 25, multiplier lr 0.035 from 0.001.
fn default_cost_limit() -> f64 {
    25.0
}
fn default_lagrangian_lr() -> f64 {
    0.035
}
fn default_lagrangian_init() -> f64 {
    0.001
}
/// OmniSafe's CPPOPID gains.
fn default_pid_kp() -> f64 {
    0.1
}
fn default_pid_ki() -> f64 {
    0.01
}
fn default_pid_kd() -> f64 {
    0.01
}
fn default_pid_d_delay() -> usize {
    10
}
fn default_pid_ema_alpha() -> f64 {
    0.95
}

fn default_vf_coef() -> f64 {
    0.5
}

fn default_select_episodes() -> usize {
    10
}

fn default_epochs() -> usize {
    10
}
fn default_batch() -> usize {
    64
}
fn default_iters() -> usize {
    80
}

impl PpoConfig {
    /// Whether the critic's hidden layers are tanh.
    pub fn critic_tanh(&self) -> bool {
        self.critic_activation == Activation::Tanh
    }

    /// The cost limit that training and selection hold to: `cost_limit` under PPO-Lagrangian,
    /// none under plain PPO (which ignores costs).
    pub fn enforced_cost_limit(&self) -> Option<f64> {
        (self.algo == crate::ppo::Algo::PpoLag).then_some(self.cost_limit)
    }

    /// The mean episode cost the Lagrange multiplier steers toward: `lagrangian_target`, or
    /// `cost_limit` when unset.
    pub fn lagrangian_target(&self) -> f64 {
        self.lagrangian_target.unwrap_or(self.cost_limit)
    }

    /// The multiplier this configuration trains with, at its starting value.
    pub fn lagrange(&self) -> crate::ppo::lagrangian::Lagrange {
        use crate::ppo::lagrangian::Lagrange;
        match self.lagrangian {
            LagrangianUpdate::Adam => Lagrange::new(self.lagrangian_init, self.lagrangian_lr, self.lagrangian_target()),
            LagrangianUpdate::Pid => {
                let gains = crate::ppo::pid_lagrangian::PidGains {
                    kp: self.pid_kp,
                    ki: self.pid_ki,
                    kd: self.pid_kd,
                    d_delay: self.pid_d_delay,
                    delta_p_ema_alpha: self.pid_delta_p_ema_alpha,
                    delta_d_ema_alpha: self.pid_delta_d_ema_alpha,
                };
                Lagrange::pid(gains, self.lagrangian_init, self.lagrangian_target())
            }
        }
    }

    /// Env steps collected per update.
    pub fn steps_per_update(&self) -> usize {
        self.n_envs * self.n_steps
    }

    /// Check values that would make training meaningless; the message names the key.
    pub fn validate(&self) -> Result<(), String> {
        let pos = |v: f64, k: &str| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(format!("ppo.{k} must be > 0, got {v}"))
            }
        };
        let unit = |v: f64, k: &str| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(format!("ppo.{k} must be in [0, 1], got {v}"))
            }
        };
        if self.n_envs == 0 || self.n_steps == 0 {
            return Err("ppo.n_envs and ppo.n_steps must be at least 1".into());
        }
        if self.hidden.is_empty() || self.hidden.contains(&0) {
            return Err(format!("ppo.hidden must list positive layer sizes, got {:?}", self.hidden));
        }
        if self.select_every > 0 && self.select_episodes == 0 {
            return Err("ppo.select_episodes must be at least 1 when ppo.select_every is set".into());
        }
        if self.select_finalists > 0 && (self.select_every == 0 || self.select_final_episodes == 0) {
            return Err("ppo.select_finalists needs ppo.select_every > 0 and ppo.select_final_episodes >= 1".into());
        }
        if self.restart_at > 0 {
            if self.restarts == 0 || self.select_episodes == 0 || !self.restart_below.is_finite() {
                return Err(
                    "ppo.restart_at needs ppo.restarts >= 1, ppo.select_episodes >= 1 and a finite ppo.restart_below"
                        .into(),
                );
            }
        }
        if !(0.0..=1.0).contains(&self.dead_layer_m_below) {
            return Err(format!("ppo.dead_layer_m_below must be a share in [0, 1], got {}", self.dead_layer_m_below));
        }
        if self.style == UpdateStyle::Minibatch && (self.batch_size == 0 || self.n_epochs == 0) {
            return Err("ppo.batch_size and ppo.n_epochs must be at least 1".into());
        }
        pos(self.pi_lr, "pi_lr")?;
        pos(self.v_lr, "v_lr")?;
        pos(self.clip, "clip")?;
        unit(self.gamma, "gamma")?;
        unit(self.gae_lambda, "gae_lambda")?;
        if self.total_steps == 0 {
            return Err("ppo.total_steps must be at least 1".into());
        }
        if self.ent_coef < 0.0 || self.max_grad_norm < 0.0 || self.target_kl < 0.0 {
            return Err("ppo.ent_coef, ppo.max_grad_norm and ppo.target_kl must be >= 0".into());
        }
        if self.algo == Algo::PpoLag {
            if self.engine != Engine::Native {
                return Err("ppo.algo = \"ppo-lag\" needs engine = \"native\"".into());
            }
            pos(self.lagrangian_lr, "lagrangian_lr")?;
            if !(self.cost_limit >= 0.0 && self.cost_limit.is_finite()) || !(self.lagrangian_init >= 0.0) {
                return Err(format!(
                    "ppo.cost_limit and ppo.lagrangian_init must be finite and >= 0, got {} and {}",
                    self.cost_limit, self.lagrangian_init
                ));
            }
            if let Some(t) = self.lagrangian_target.filter(|t| !(*t >= 0.0 && t.is_finite())) {
                return Err(format!("ppo.lagrangian_target must be finite and >= 0, got {t}"));
            }
            if self.lagrangian_window > 100 {
                return Err(format!("ppo.lagrangian_window must be 0 to 100 episodes, got {}", self.lagrangian_window));
            }
            if self.lagrangian == LagrangianUpdate::Pid {
                for (k, v) in [("pid_kp", self.pid_kp), ("pid_ki", self.pid_ki), ("pid_kd", self.pid_kd)] {
                    if !(v >= 0.0 && v.is_finite()) {
                        return Err(format!("ppo.{k} must be finite and >= 0, got {v}"));
                    }
                }
                if self.pid_d_delay == 0 {
                    return Err("ppo.pid_d_delay must be at least 1".into());
                }
                for (k, v) in [
                    ("pid_delta_p_ema_alpha", self.pid_delta_p_ema_alpha),
                    ("pid_delta_d_ema_alpha", self.pid_delta_d_ema_alpha),
                ] {
                    if !(0.0..1.0).contains(&v) {
                        return Err(format!("ppo.{k} must be in [0, 1), got {v}"));
                    }
                }
            }
        }
        if self.kl_check == KlCheck::Epoch && self.style != UpdateStyle::Minibatch {
            return Err("ppo.kl_check = \"epoch\" needs style = \"minibatch\"".into());
        }
        if self.clip_grad == GradClip::Joint {
            if self.style != UpdateStyle::Minibatch || self.engine != Engine::Native {
                return Err("ppo.clip_grad = \"joint\" needs style = \"minibatch\" and engine = \"native\"".into());
            }
            pos(self.vf_coef, "vf_coef")?;
        }
        Ok(())
    }
}
